"""``graspcore`` command line: ``graspcore analyze``, ``capture``, ``track`` and the commands
registered in :data:`_COMMANDS`. Bad input exits with status 2 and one line on stderr."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NoReturn, cast

from graspcore.errors import ContourError

if TYPE_CHECKING:
    from graspcore.analysis import Analysis
    from graspcore.quality import GraspQuality

EXIT_BAD_INPUT = 2
# graspcore.quality's SIGMA_S and SIGMA_MU (tested equal), here so that --help imports no numpy
SIGMA_S, SIGMA_MU = 1e-3, 0.01

# The subcommands besides ``analyze``, one module per line: each module defines
# ``add_parser(subparsers) -> None`` (adding its subcommand parsers) and ``run(args) -> int``
# (raising ContourError on bad input).
_COMMANDS: tuple[str, ...] = (
    "graspcore.capture_cli",  # capture and track: images and video to contours
    "graspcore.simulate_cli",  # simulate: a grasp squeezed and lifted in MuJoCo
    "graspcore.batch.cli",  # batch: a part catalogue against gripper designs on Dask
    "graspcore.three_cli",  # three: a thumb against a pair of fingers (μ*)
    "graspcore.certify.cli",  # verify-certificate: re-check an analyze --certify certificate
)


def _kind(seed: object) -> str:
    """A family of type 1 grasps shows as "family", other seeds by their kind."""
    return str(getattr(seed, "display_kind", getattr(seed, "kind", "")))


def _table(
    analysis: Analysis, mu: float, quality: Sequence[GraspQuality] = (), certified: frozenset[int] | None = None
) -> str:
    """The seed table; ``quality`` (one per seed, :func:`graspcore.quality.seed_qualities`)
    adds the ε (L1) and p_hold columns, ``certified`` marks the certified seeds with ``*``."""
    c = analysis.contour
    lines = [
        f"contour: {f'{c.n_pieces} pieces' if c.is_piecewise else f'{c.n_control} control points'}, "
        f"perimeter {c.perimeter:.6g} m, size {c.size:.6g} m",
        f"regions at mu = {mu:g}: {analysis.regions(mu)} (distinct force-closure regions, exact)",
    ]
    if analysis.finger_radius > 0:
        lines.append(
            f"analysed on: {analysis.analysed_on} (disc fingers; s1, s2 along the offset, contacts at c - R n)"
        )
    lines += [
        "",
        f"{'rank':>4} {'type':>4} {'kind':>8} {'stability':>11} {'s1':>9} {'s2':>9} {'S':>9} "
        f"{'alpha1':>8} {'alpha2':>8} {'det J':>10} {'hull':>4} {'safe1 mm':>9} {'safe2 mm':>9}"
        + (f" {'eps L1':>8} {'p_hold':>7}" if quality else ""),
    ]
    for i, sd in enumerate(analysis.seeds):
        g = sd.grasp
        safe = sd.safe_range * 1e3
        mark = "" if certified is None else "*" if i in certified else " "
        lines.append(
            f"{sd.rank:>4}{mark} {sd.type:>4} {_kind(sd):>8} {sd.stability or '-':>11} {g.s[0]:>9.5f} {g.s[1]:>9.5f} "
            f"{g.friction:>9.5f} {g.alpha_deg[0]:>8.3f} {g.alpha_deg[1]:>8.3f} {g.det_j:>10.4g} "
            f"{'yes' if sd.on_hull else 'no':>4} {safe[0]:>9.4f} {safe[1]:>9.4f}"
            + (f" {quality[i].epsilon_l1:>8.4f} {quality[i].p_hold:>7.4f}" if quality else "")
        )
    if quality:
        q = quality[0]
        lines.append(
            f"eps: Ferrari-Canny L1 at mu = {mu:g}, torque scale {q.torque_scale:.6g} m; "
            f"p_hold: sigma_s = {q.sigma_s:g} m per finger, sigma_mu = {q.sigma_mu:g}"
        )
    return "\n".join(lines)


def _cmd_analyze(args: argparse.Namespace) -> int:
    from graspcore.analysis import analyze_fingers  # here, not at the top: --help needs none of it
    from graspcore.formats import load_contour_report

    contour, healed = load_contour_report(args.contour, heal=args.heal)
    if healed is not None and healed.changed:
        print(healed.describe())
    if not 8 <= args.grid <= 2048:
        raise ContourError("--grid must be between 8 and 2048")
    if not 0 < args.mu < 100:
        raise ContourError("--mu must be a positive friction coefficient below 100")
    # disc fingers: centres on the R-offset, judged at their contacts (the catalogue run's function)
    analysis = analyze_fingers(contour, args.finger_radius, grid=args.grid, mu_static=args.mu)
    from graspcore.quality import seed_qualities, torque_scale

    quality = seed_qualities(analysis, args.mu, args.sigma_s, args.sigma_mu)
    cert = analysis.certify(tuple(x.strip() for x in args.certify.split(","))) if args.certify else None
    print(_table(analysis, args.mu, quality, None if cert is None else cert.certified_seeds))
    if cert is not None:
        print(cert.describe())
    if args.json:
        data = analysis.to_dict()  # of the offset for disc fingers: its perimeter, s and points
        if args.finger_radius:
            data["part_perimeter"] = contour.perimeter
        if cert is not None:
            data["certificate"] = cert.to_dict()
        ts = torque_scale(contour)
        data["quality"] = {
            "mu": args.mu,
            "sigma_s": args.sigma_s,
            "sigma_mu": args.sigma_mu,
            "torque_scale": ts.rho,
            "centroid": ts.centroid.tolist(),
        }
        seeds = cast(list[dict[str, object]], data["seeds"])
        for row, q in zip(seeds, quality, strict=True):
            row.update(q.to_dict())
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=2)
    return 0


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line as well, ``graspcore: ...`` with exit status 2 (``-h`` shows the usage)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"graspcore: {message} (try '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    description = "Grasp C-space analysis of planar contours."
    parser = cast(argparse.ArgumentParser, _Parser(prog="graspcore", description=description))
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    p = sub.add_parser("analyze", help="find and classify the seed grasps of a contour")
    p.add_argument("contour", help="contour file: JSON, SVG, DXF, CSV or .npy")
    p.add_argument("--grid", type=int, default=256, help="C-space grid per side (default 256)")
    p.add_argument("--mu", type=float, default=0.05, help="friction for the static safe ranges (default 0.05)")
    p.add_argument("--json", metavar="OUT", help="write the analysis as JSON")
    p.add_argument(
        "--sigma-s", type=float, default=SIGMA_S, metavar="M",
        help=f"finger placement error (std, metres along the outline) of p_hold (default {SIGMA_S:g})",
    )  # fmt: skip
    p.add_argument(
        "--sigma-mu", type=float, default=SIGMA_MU, metavar="S",
        help=f"friction uncertainty (std of mu) of p_hold (default {SIGMA_MU:g})",
    )  # fmt: skip
    p.add_argument(
        "--finger-radius", type=float, default=0.0, metavar="R", help="disc finger radius in metres (default 0: points)"
    )
    p.add_argument(
        "--certify", nargs="?", const="1,2s,2a", default=None, metavar="SYSTEMS",
        help="prove where every root of the seed systems (default 1,2s,2a) lies, in ball arithmetic; "
        "certified seeds are marked *",
    )  # fmt: skip
    add_heal_argument(p)
    p.set_defaults(run=_cmd_analyze)
    for name in _COMMANDS:
        register_command(sub, name)
    return parser


def add_heal_argument(p: argparse.ArgumentParser) -> None:
    """``--heal TOL``: tessellation healing tolerance in metres when the file is read (0: as drawn)."""
    from graspcore.heal import DEFAULT_HEAL

    p.add_argument(
        "--heal", type=float, default=DEFAULT_HEAL, metavar="TOL",
        help=f"merge runs of short lines within TOL metres of a circle or a line into arcs and lines "
        f"(default {DEFAULT_HEAL:g}; 0 keeps the file as drawn)",
    )  # fmt: skip


def register_command(sub: argparse._SubParsersAction[argparse.ArgumentParser], module_name: str) -> None:
    """Add a command module's parsers; each runs the module's ``run`` (``args.run(args)``).

    The module defines ``add_parser(subparsers) -> None`` and ``run(args) -> int``; the
    explorer's command line (``app.main``) registers its commands the same way."""
    module = importlib.import_module(module_name)
    before = set(sub.choices)
    module.add_parser(sub)
    run: Callable[[argparse.Namespace], int] = module.run
    for name in set(sub.choices) - before:
        sub.choices[name].set_defaults(run=run)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input gives exit status 2 and one line on stderr."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except ContourError as exc:
        print(f"graspcore: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"graspcore: cannot read or write a file: {exc.strerror or exc}", file=sys.stderr)
    except Exception as exc:  # a bug must still not show a traceback to the user
        print(f"graspcore: internal error ({type(exc).__name__}: {exc})", file=sys.stderr)
        return 1
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
