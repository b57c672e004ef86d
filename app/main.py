"""Command line: ``grasp-explorer [serve] [--host H] [--port P] [--sample NAME] [--grid N]``,
``grasp-explorer plan-reach ...`` and the commands registered in :data:`_COMMANDS`.

``serve`` (the explorer) is the default: ``grasp-explorer`` alone, or with serve's options
only, starts it. Bad input exits with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from app.ports import DEFAULT_PORT, port_note
from app.server import DEFAULT_COARSE_GRID, DEFAULT_GRID
from graspcore.cli import register_command

PROG = "grasp-explorer"
EXIT_BAD_INPUT = 2
DEFAULT_COMMAND = "serve"

# The subcommands besides ``serve``, one module per line: each module defines
# ``add_parser(subparsers) -> None`` (adding its subcommand parsers) and ``run(args) -> int``.
_COMMANDS: tuple[str, ...] = (
    "app.arm.cli",  # plan-reach: the arm's reach for a grasp, as JSON
    "app.export_static.cli",  # export-static: lessons as web pages that play without a server
    "app.arm.pick_place_cli",  # plan-pick-place: carry an object of a scene around the others
)


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line, ``grasp-explorer: ...`` with exit status 2 (``-h`` shows the usage)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{PROG}: {message} (try '{self.prog} --help')\n")


def _add_serve(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "serve",
        help="start the explorer in the browser (the default command)",
        description="Explore the C-space of two-fingered planar grasps (Blake 1992) in the browser.",
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="interface to listen on (default 127.0.0.1; use 0.0.0.0 to expose it on the network)",
    )
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; if taken, the next free one)"
    )
    p.add_argument("--sample", default=None, help="sample to start on (default: ellipse)")
    p.add_argument("--grid", type=int, default=DEFAULT_GRID, help=f"C-space grid size (default {DEFAULT_GRID})")
    p.add_argument(
        "--coarse-grid",
        type=int,
        default=DEFAULT_COARSE_GRID,
        help=f"grid size while dragging (default {DEFAULT_COARSE_GRID})",
    )
    p.add_argument("--verbose", action="store_true", help="log more")
    p.set_defaults(run=serve)


def build_parser() -> argparse.ArgumentParser:
    """The parser with every subcommand (``serve`` and the modules of :data:`_COMMANDS`)."""
    parser = _Parser(
        prog=PROG,
        description="Explore the C-space of two-fingered planar grasps (Blake 1992) in the browser.",
        epilog=f"Without a command, {PROG} runs '{DEFAULT_COMMAND}' (see '{PROG} {DEFAULT_COMMAND} --help').",
    )
    sub: argparse._SubParsersAction[argparse.ArgumentParser] = parser.add_subparsers(  # type: ignore[assignment]
        dest="command", metavar="COMMAND"
    )
    _add_serve(sub)
    for name in _COMMANDS:
        register_command(sub, name)
    return parser


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Parse a command line, ``serve`` when no command is named."""
    raw = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not raw or (raw[0].startswith("-") and raw[0] not in ("-h", "--help")):
        raw.insert(0, DEFAULT_COMMAND)
    return parser.parse_args(raw)


def serve(args: argparse.Namespace) -> int:
    """Run the explorer until Ctrl-C or SIGTERM."""
    from app.server import App

    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    if not 16 <= args.grid <= 1024:
        print(f"{PROG}: --grid must be between 16 and 1024", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        app = App(host=args.host, port=args.port, grid=args.grid, coarse_grid=args.coarse_grid, sample=args.sample)
    except KeyError as exc:
        print(f"{PROG}: {exc.args[0]}", file=sys.stderr)
        return EXIT_BAD_INPUT
    note = port_note(args.port, app.port)
    if note:
        print(note, flush=True)
    print(f"{PROG} is running at {app.url}  (Ctrl-C to stop)", flush=True)
    print(f"presenter key: {app.presenter_key}  (asked for by 'Present this session')", flush=True)
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    try:
        done.wait()
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``grasp-explorer``."""
    args = parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    sys.exit(main())
