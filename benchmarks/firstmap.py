"""The explorer's first results after start: ``python -m benchmarks.firstmap [--json OUT]``.

What a user waits for after typing ``grasp-explorer``, timed from the moment the process is
started:

- ``url_s``: the server prints its URL (it listens);
- ``heat_map_s``: a websocket client (counted by viser as a browser tab) that connects as soon
  as the URL is printed receives its first heat-map image;
- ``bifurcation_s``: in a fresh interpreter, the fig. 9 bifurcation diagram (``trace_morph`` of
  the wedge → perturbed wedge blend, as the explorer's Morph button computes it), imports
  included.

Run it with the interpreter of a fresh install (``benchmarks.coldstart`` does) to measure a new
user's first start; nothing is cached between runs but the installed package.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import zstandard

from benchmarks.loadtest import HEAT, ServerProcess, decode_frame
from benchmarks.wsclient import camera_message, viser_subprotocol

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT = 120.0

_BIFURCATION = """
import time
t0 = time.perf_counter()
from graspcore.formats import load_contour
from graspcore.morph import make_blend, trace_morph
blend = make_blend(load_contour("samples/wedge.json"), load_contour("samples/wedge_perturbed.json"))
trace_morph(blend)
print(time.perf_counter() - t0)
"""


async def _first_heat_map(url: str, deadline: float) -> None:
    import websockets

    ws_url = url.replace("http://", "ws://", 1)
    async with websockets.connect(ws_url, subprotocols=[viser_subprotocol()], max_size=None) as ws:
        await ws.send(camera_message())
        zstd = zstandard.ZstdDecompressor()
        while time.perf_counter() < deadline:
            frame = await asyncio.wait_for(ws.recv(), timeout=max(0.1, deadline - time.perf_counter()))
            if not isinstance(frame, bytes):
                continue
            messages, _ = decode_frame(frame, zstd)
            for m in messages:
                if m.get("name") == HEAT and m.get("type") in ("ImageMessage", "SceneNodeUpdateMessage"):
                    return
        raise TimeoutError("no heat map received")


def measure() -> dict[str, float]:
    """Start the explorer, wait for its first heat map, then time a first bifurcation diagram."""
    t0 = time.perf_counter()
    server = ServerProcess()
    try:
        url = server.wait_url(TIMEOUT)
        url_s = time.perf_counter() - t0
        asyncio.run(_first_heat_map(url, t0 + TIMEOUT))
        heat_s = time.perf_counter() - t0
    finally:
        server.stop()
    t1 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _BIFURCATION], cwd=ROOT, capture_output=True, text=True, check=True, timeout=TIMEOUT
    )
    return {
        "url_s": url_s,
        "heat_map_s": heat_s,
        "bifurcation_s": time.perf_counter() - t1,
        "bifurcation_compute_s": float(out.stdout.split()[-1]),
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", metavar="OUT", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    fig = measure()
    print(
        f"URL printed {fig['url_s']:.2f} s, first heat map {fig['heat_map_s']:.2f} s after start; "
        f"first bifurcation diagram {fig['bifurcation_s']:.2f} s in a fresh interpreter "
        f"({fig['bifurcation_compute_s']:.2f} s after its start)"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
