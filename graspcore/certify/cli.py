"""``graspcore verify-certificate OUT.json``: re-check an ``analyze --certify`` certificate."""

from __future__ import annotations

import argparse
import json
from typing import Any

from graspcore.errors import ContourError


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "verify-certificate",
        help="re-check a seed certificate (analyze --certify --json OUT) from the contour alone",
    )
    p.add_argument("file", help="the JSON written by analyze --certify --json")


def run(args: argparse.Namespace) -> int:
    from graspcore.certify.verify import verify

    try:
        with open(args.file, encoding="utf-8") as fh:
            data: Any = json.load(fh)
    except json.JSONDecodeError as exc:
        raise ContourError(f"{args.file} is not JSON: {exc}") from exc
    if not isinstance(data, dict) or "certificate" not in data or "contour" not in data:
        raise ContourError(f"{args.file} holds no certificate (write one with analyze --certify --json)")
    try:
        rep = verify(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise ContourError(f"{args.file}: malformed certificate ({exc})") from exc
    if rep.ok:
        done = "complete" if data["certificate"]["complete"] else "not complete (as it says)"
        print(
            f"certificate verified: {rep.unique_checked} unique boxes re-proven, {rep.cover_boxes} cover boxes; {done}"
        )
        return 0
    print("certificate REJECTED:")
    for p in rep.problems:
        print(f"  {p}")
    return 1
