"""Latency of the explorer under a sustained 20 Hz input stream.

Starts the app in-process on a free port, connects a minimal websocket client (it speaks just
enough of viser's protocol to be a connected client and timestamps every frame it receives),
then feeds drag or slider input at a fixed rate for N seconds, exactly as the callbacks do
(session update + worker kick, stamped at callback entry). Reported per run:

- ``publish``: callback entry → end of the atomic publish of the updated heat map (every
  input counts, including those superseded by a newer one: they wait for the next frame);
- ``received``: callback entry → first websocket frame received by the client after that
  publish (includes viser's send tick);
- drift: median of the first and of the last 10 s, to show the latency does not grow;
- ``seeds``: input → curves and seeds published by the first analysis pass whose snapshot
  holds it (the slow lane, analysing in the helper process);
- ``settle`` (drag): the last input → the worker idle, every view of the full-grid analysis
  (curves, seeds, jaw profile) published.

Usage: ``python -m benchmarks.latency [--grid 128 256] [--seconds 60] [--rate 20] [--mode drag slider]
[--disc-fingers]``
"""

from __future__ import annotations

import argparse
import bisect
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from app.controller import ClientApp
from app.server import App
from benchmarks.wsclient import camera_message, viser_subprotocol


class ProbeClient:
    """A websocket client that registers as a viser client and timestamps incoming frames."""

    def __init__(self, url: str) -> None:
        from websockets.sync.client import connect

        self.arrivals: list[float] = []
        self.error: Exception | None = None
        self._ws = connect(
            url.replace("http://", "ws://"),
            subprotocols=[viser_subprotocol()],
            max_size=None,
            open_timeout=10,
        )
        self._ws.send(camera_message())
        self._stop = False
        self._thread = threading.Thread(target=self._recv, daemon=True)
        self._thread.start()

    def _recv(self) -> None:
        while not self._stop:
            try:
                self._ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            except Exception as exc:
                self.error = exc
                return
            self.arrivals.append(time.perf_counter())

    def close(self) -> None:
        self._stop = True
        self._ws.close()
        self._thread.join(2)


@dataclass
class Run:
    mode: str
    grid: int
    coarse_grid: int
    publish_ms: np.ndarray
    received_ms: np.ndarray
    first_ms: float
    last_ms: float
    inputs: int
    frames: int
    settle_ms: float = math.nan
    seeds_ms: np.ndarray | None = None

    def line(self) -> str:
        def q(a: np.ndarray, p: float) -> float:
            return float(np.percentile(a, p)) if a.size else math.nan

        return (
            f"{self.mode:6s} grid {self.grid:3d} (coarse {self.coarse_grid:3d}): inputs {self.inputs:5d}, heat frames "
            f"{self.frames:5d} | publish median {q(self.publish_ms, 50):6.1f} ms p95 {q(self.publish_ms, 95):6.1f} ms"
            f" | received median {q(self.received_ms, 50):6.1f} ms p95 {q(self.received_ms, 95):6.1f} ms"
            f" | drift: first 10 s {self.first_ms:5.1f} ms, last 10 s {self.last_ms:5.1f} ms"
            + (
                f" | seeds median {q(self.seeds_ms, 50):6.1f} ms p95 {q(self.seeds_ms, 95):6.1f} ms"
                if self.seeds_ms is not None and self.seeds_ms.size
                else ""
            )
            + (f" | settle {self.settle_ms:6.1f} ms" if math.isfinite(self.settle_ms) else "")
        )


def _wait_client(app: App, probe: ProbeClient, timeout: float = 60.0) -> ClientApp:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if app.clients:
            capp = next(iter(app.clients.values()))
            if capp.wait_idle(timeout):
                return capp
        time.sleep(0.05)
    import faulthandler
    import sys

    faulthandler.dump_traceback(file=sys.stderr)
    raise RuntimeError(f"the probe client did not get a session (connection: {probe.error!r})")


def run_once(mode: str, grid: int, coarse_grid: int, seconds: float, rate: float, disc: bool = False) -> Run:
    """One measurement (see the module docstring); ``disc``: with the app's disc fingers on (every
    pass of a drag analyses the new shape's offset)."""
    app = App(port=0, grid=grid, coarse_grid=coarse_grid)
    probe = ProbeClient(app.url)
    try:
        capp = _wait_client(app, probe)
        s = capp.session
        if disc:
            s.set_disc_fingers(True)
            capp.refresh()
            capp.wait_idle(60)
        base = np.array(s.contour.control_points)
        centre = base.mean(axis=0)
        k = 0
        # circle radius: one control-polygon edge, a firm but valid change of shape
        radius = float(np.median(np.hypot(*(np.roll(base, -1, axis=0) - base).T)))
        capp.input_log.clear()
        capp.analysis_log.clear()
        frames0 = capp.heat_frames
        period = 1.0 / rate
        t_start = time.perf_counter()
        if mode == "drag":
            s.begin_drag()
        while True:
            now = time.perf_counter()
            if now - t_start >= seconds:
                break
            t_entry = time.perf_counter()
            if mode == "drag":
                ang = 2 * np.pi * k / (2.0 * rate)  # one circle every 2 s
                out = base[0] + (base[0] - centre) * 0.05
                s.drag_to(0, out + radius * np.array([np.cos(ang), np.sin(ang)]))
            else:
                s.set_mu(0.1 + 1.1 * (0.5 + 0.5 * math.sin(k / 7.0)))
            s.note_input(t_entry)
            capp.refresh()
            k += 1
            next_t = t_start + k * period
            time.sleep(max(0.0, next_t - time.perf_counter()))
        settle = math.nan
        if mode == "drag":
            t_end = time.perf_counter()
            s.end_drag()
            s.note_input()
            capp.refresh()
            if capp.wait_idle(30) and capp.fine_published_at > t_end:
                settle = (capp.fine_published_at - t_end) * 1e3
        capp.wait_idle(30)
        time.sleep(0.3)
        arrivals = sorted(probe.arrivals)
        pub, rec, t_in = [], [], []
        for t, t_pub in capp.input_log:
            pub.append((t_pub - t) * 1e3)
            a = bisect.bisect_left(arrivals, t_pub)
            if a < len(arrivals):
                rec.append((arrivals[a] - t) * 1e3)
            t_in.append(t - t_start)
        pub_a, rec_a, t_a = np.array(pub), np.array(rec), np.array(t_in)
        entries = sorted(t for t, _ in capp.input_log)
        seeds: dict[int, float] = {}
        for t_snap, t_done in capp.analysis_log:
            i = bisect.bisect_right(entries, t_snap) - 1
            # the first pass that saw input i; later ones republish it (or refine it, once idle)
            if i >= 0 and i not in seeds and t_snap - entries[i] < 1.0:
                seeds[i] = (t_done - entries[i]) * 1e3
        window = min(10.0, seconds / 3)
        first = float(np.median(pub_a[t_a < window])) if np.any(t_a < window) else math.nan
        last = float(np.median(pub_a[t_a > seconds - window])) if np.any(t_a > seconds - window) else math.nan
        return Run(
            mode,
            grid,
            min(coarse_grid, grid),
            pub_a,
            rec_a,
            first,
            last,
            len(pub),
            capp.heat_frames - frames0,
            settle,
            np.array(list(seeds.values())),
        )
    finally:
        probe.close()
        app.stop()


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.latency", description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--grid", type=int, nargs="+", default=[128, 256])
    p.add_argument(
        "--coarse-grid",
        type=int,
        default=None,
        help="grid while dragging (default: the same as --grid, i.e. full resolution throughout)",
    )
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--rate", type=float, default=20.0)
    p.add_argument("--mode", nargs="+", default=["drag", "slider"], choices=["drag", "slider"])
    p.add_argument("--disc-fingers", action="store_true", help="with the app's disc fingers on")
    args = p.parse_args(argv)
    for grid in args.grid:
        for mode in args.mode:
            run = run_once(mode, grid, args.coarse_grid or grid, args.seconds, args.rate, args.disc_fingers)
            print(("disc fingers | " if args.disc_fingers else "") + run.line(), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
