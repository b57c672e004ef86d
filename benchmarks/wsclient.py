"""The client side of viser's websocket protocol, as far as the measuring tools speak it.

Shared by the latency benchmark (:mod:`benchmarks.latency`) and the load test
(:mod:`benchmarks.loadtest`): each opens plain websockets to the explorer and must be counted by viser
as a connected browser tab.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import msgspec

if TYPE_CHECKING:
    from websockets.typing import Subprotocol


def viser_subprotocol() -> Subprotocol:
    """The websocket subprotocol a client of this viser version must ask for.

    Returns
    -------
    Subprotocol
        ``"viser-v<version>"``; viser refuses a connection that offers another one.
    """
    import viser
    from websockets.typing import Subprotocol

    return Subprotocol(f"viser-v{viser.__version__}")


def camera_message() -> bytes:
    """The first message a browser sends: its camera (viser counts a client as connected then).

    Returns
    -------
    bytes
        A msgpack-encoded ``ViewerCameraMessage`` of an 800 x 500 view looking down the z axis.
    """
    return msgspec.msgpack.encode(
        {
            "type": "ViewerCameraMessage",
            "wxyz": (1.0, 0.0, 0.0, 0.0),
            "position": (0.0, 0.0, 5.0),
            "fov": 0.5,
            "near": 0.01,
            "far": 1000.0,
            "image_height": 500,
            "image_width": 800,
            "look_at": (0.0, 0.0, 0.0),
            "up_direction": (0.0, 1.0, 0.0),
        }
    )
