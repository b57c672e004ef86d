"""``grasp-explorer export-static OUT [--lesson NAME ...]``: the lessons as a folder of static web
pages that play in any browser without a server.

``--sample NAME --grasp S1 S2 --mu MU`` exports one chosen analysis and its arm animation
instead; ``--list`` lists the lessons. Exit status: 0 written, 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from app.export_static.explorer import DEFAULT_GRID

PROG = "grasp-explorer export-static"
EXIT_BAD_INPUT = 2
MU_RANGE = (0.0, 10.0)
GRID_RANGE = (32, 1024)


class BadInputError(Exception):
    """Bad command-line input (reported as one line, exit status 2)."""


def _lesson_list() -> str:
    from app.lessons import default_lessons

    rows = [f"  {les.key:<18} {les.title}: {les.description}" for les in default_lessons()]
    return "lessons (default: all):\n" + "\n".join(rows)


def _one_line_error(parser: argparse.ArgumentParser, message: str) -> NoReturn:
    print(f"{PROG}: {message}", file=sys.stderr)
    raise SystemExit(EXIT_BAD_INPUT)


def _define(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", nargs="?", metavar="OUT", help="folder to write (created if missing)")
    p.add_argument(
        "--lesson", action="append", metavar="NAME", default=None, help="export this lesson (repeat for several)"
    )
    p.add_argument("--sample", metavar="NAME", help="export one analysis of this built-in sample and its arm animation")
    p.add_argument("--grasp", nargs=2, type=float, metavar=("S1", "S2"), help="the grasp's arc lengths (m)")
    p.add_argument("--mu", type=float, default=None, help="friction coefficient of that analysis (default 0.3)")
    p.add_argument("--grid", type=int, default=DEFAULT_GRID, help=f"C-space grid size (default {DEFAULT_GRID})")
    p.add_argument("--list", action="store_true", help="list the lessons and exit")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")


def add_parser(subparsers: Any) -> None:
    """Define the ``export-static`` subcommand on an argparse subparsers object."""
    p = subparsers.add_parser(
        "export-static",
        prog=PROG,
        help="write the lessons as static web pages that play without a server",
        description=textwrap.dedent(
            """\
            Write the explorer's lessons as a folder of static web pages: OUT/index.html (the
            lesson index), OUT/viewer/ (the viser client) and one recording per lesson. Put the
            folder on any static web server (e.g. python -m http.server, a course website)."""
        ),
        epilog=_lesson_list(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _define(p)
    p.error = lambda message: _one_line_error(p, message)  # type: ignore[method-assign]
    p.set_defaults(run=run)


def build_parser() -> argparse.ArgumentParser:
    """A stand-alone parser of the subcommand's arguments (what :func:`main` uses)."""
    root = argparse.ArgumentParser(prog="grasp-explorer")
    root.error = lambda message: _one_line_error(root, message)  # type: ignore[method-assign]
    sub = root.add_subparsers(dest="command")
    add_parser(sub)
    return root


def _choose(args: argparse.Namespace) -> list[Any]:
    from app.lessons import default_lessons, sample_lesson
    from app.samples import default_name, load_samples

    lessons = {les.key: les for les in default_lessons()}
    chosen: list[Any] = []
    for name in args.lesson or []:
        if name not in lessons:
            raise BadInputError(f"no lesson named {name!r}; lessons: {', '.join(lessons)}")
        if lessons[name] not in chosen:
            chosen.append(lessons[name])
    if args.sample is None:
        if args.grasp is not None or args.mu is not None:
            raise BadInputError("--grasp and --mu need --sample NAME")
        chosen = chosen or list(lessons.values())
        installed = load_samples()
        for les in chosen:
            missing = [n for n in les.needs if n not in installed]
            if missing:
                raise BadInputError(
                    f"lesson {les.key!r} needs the sample {missing[0]!r}, which is not installed "
                    f"(samples: {', '.join(installed)})"
                )
        return chosen
    if args.grasp is None:
        raise BadInputError("--sample needs --grasp S1 S2 (the grasp's arc lengths in metres)")
    mu = 0.3 if args.mu is None else float(args.mu)
    if not (math.isfinite(mu) and MU_RANGE[0] <= mu <= MU_RANGE[1]):
        raise BadInputError(f"--mu must be between {MU_RANGE[0]:g} and {MU_RANGE[1]:g}")
    s1, s2 = (float(v) for v in args.grasp)
    if not (math.isfinite(s1) and math.isfinite(s2)):
        raise BadInputError("--grasp needs two finite arc lengths")
    samples = load_samples()
    try:
        sample = samples[default_name(samples, args.sample)]
    except KeyError as exc:
        raise BadInputError(str(exc.args[0])) from None
    L = sample.contour.perimeter
    if not (0.0 <= s1 < L and 0.0 <= s2 < L):
        raise BadInputError(f"--grasp arc lengths must be in [0, {L:.4g}) m, the perimeter of {sample.name}")
    gap = abs(s1 - s2) % L
    if min(gap, L - gap) < 1e-3 * L:
        raise BadInputError("--grasp needs the two fingers at different points of the contour")
    chosen.append(sample_lesson(sample, (s1, s2), mu))
    return chosen


def run(args: argparse.Namespace) -> int:
    """Run the subcommand on parsed arguments; bad input is one line on stderr and status 2."""
    try:
        if args.list:
            print(_lesson_list())
            return 0
        if args.out is None:
            raise BadInputError("the output folder OUT is required (or --list)")
        if not GRID_RANGE[0] <= args.grid <= GRID_RANGE[1]:
            raise BadInputError(f"--grid must be between {GRID_RANGE[0]} and {GRID_RANGE[1]}")
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise BadInputError(f"{out} exists and is not a folder")
        lessons = _choose(args)
        from app.export_static.site import ExportError, export_static, fmt_duration, fmt_size

        def progress(en: Any) -> None:
            if not args.quiet:
                print(
                    f"{en.key:<18} {fmt_duration(en.duration):>12}  {fmt_size(en.size):>8}  "
                    f"(recorded in {en.seconds:.1f} s)",
                    flush=True,
                )

        try:
            entries = export_static(out, lessons, grid=args.grid, progress=progress)
        except ExportError as exc:
            raise BadInputError(str(exc)) from None
    except BadInputError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"wrote {out / 'index.html'}: {len(entries)} lesson{'s' if len(entries) != 1 else ''}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the subcommand (``argv`` without the subcommand's name)."""
    args = build_parser().parse_args(["export-static", *(sys.argv[1:] if argv is None else argv)])
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
