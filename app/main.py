"""Command line: ``grasp-explorer [--host H] [--port P] [--sample NAME] [--grid N]``."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Sequence

from app.ports import DEFAULT_PORT, port_note
from app.server import DEFAULT_COARSE_GRID, DEFAULT_GRID, App


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="grasp-explorer",
        description="Explore the C-space of two-fingered planar grasps (Blake 1992) in the browser.",
        epilog="Subcommand: grasp-explorer plan-reach CONTOUR --grasp S1 S2 --json OUT (see plan-reach --help).",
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
    return p


def main(argv: Sequence[str] | None = None) -> int:
    raw = list(sys.argv[1:] if argv is None else argv)
    if raw and raw[0] == "plan-reach":  # subcommand: plan the arm's reach for a grasp (app/arm/cli.py)
        from app.arm.cli import main as plan_reach_main

        return plan_reach_main(raw[1:])
    args = build_parser().parse_args(raw)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    if not 16 <= args.grid <= 1024:
        print("grasp-explorer: --grid must be between 16 and 1024", file=sys.stderr)
        return 2
    try:
        app = App(host=args.host, port=args.port, grid=args.grid, coarse_grid=args.coarse_grid, sample=args.sample)
    except KeyError as exc:
        print(f"grasp-explorer: {exc.args[0]}", file=sys.stderr)
        return 2
    note = port_note(args.port, app.port)
    if note:
        print(note, flush=True)
    print(f"grasp-explorer is running at {app.url}  (Ctrl-C to stop)", flush=True)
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


if __name__ == "__main__":
    sys.exit(main())
