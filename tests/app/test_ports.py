"""The default address 127.0.0.1:8080, and the next free port when it is taken."""

from __future__ import annotations

import socket

from app.main import parse_args
from app.ports import DEFAULT_PORT, port_note
from app.server import App


def test_defaults_are_localhost_8080() -> None:
    args = parse_args([])
    assert (args.host, args.port) == ("127.0.0.1", 8080) and DEFAULT_PORT == 8080


def test_a_taken_port_gives_the_next_free_one_and_says_so() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        app = App(host="127.0.0.1", port=port, grid=32, coarse_grid=32)
        try:
            assert app.port != port and port < app.port <= port + 20
            assert port_note(port, app.port) == (
                f"grasp-explorer: port {port} is taken; listening on port {app.port} instead"
            )
            assert str(app.port) in app.url and app.url.startswith("http://127.0.0.1:")
        finally:
            app.stop()
    assert port_note(8080, 8080) is None and port_note(0, 41234) is None
