"""The listening port: 8080 by default; if it is taken the server takes the next free one and
says so (viser tries the following ports itself)."""

from __future__ import annotations

DEFAULT_PORT = 8080


def port_note(requested: int, actual: int) -> str | None:
    """One line for the console when the server did not get the port asked for (None if it did,
    or if any free port was asked for with 0)."""
    if requested == 0 or requested == actual:
        return None
    return f"grasp-explorer: port {requested} is taken; listening on port {actual} instead"
