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
  (curves, seeds, jaw profile) published;
- the exact squeeze orientations of the jaw plot (``graspcore.jaws.squeeze_orientations``, run by
  the app on every analysis pass of a drag with plates): CPU ms on every built-in sample and every
  CAD sample in ``samples/cad``, against the issue's 20 ms (``--squeeze N`` runs each, 0 skips);
- the passes' own compute time (the app's ``pass_log``, wall ms): ``heat pass`` (each heat map
  while dragging, at the coarse grid, with the disc fingers' offset when it builds it) during the
  input stream, and ``settled analysis`` (the full-grid analysis once the pointer rests, its
  ``Result.ms``) over ``--settles`` extra short drags (``--burst`` seconds each, then released
  and left to settle), p95 against the issue's budgets (heat pass ≤ 3 ms at grid 128, settled
  analysis ≤ 15 ms at 256, +5 ms with disc fingers).

``--fingers point disc`` (the default) runs every measurement with point fingers and again with
the app's disc fingers on, and ends with a table of both side by side.

Usage: ``python -m benchmarks.latency [--grid 128 256] [--coarse-grid 128] [--seconds 60] [--rate 20]
[--mode drag slider] [--fingers point disc] [--settles 8] [--burst 1.0] [--squeeze 5]``
"""

from __future__ import annotations

import argparse
import bisect
import math
import threading
import time
from collections.abc import Callable, Sequence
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
    disc: bool = False
    heat_pass_ms: np.ndarray | None = None  # compute ms of the heat passes while dragging
    settled_ms: np.ndarray | None = None  # compute ms of the settled full-grid analyses
    settles_ms: np.ndarray | None = None  # release -> full-grid analysis published, per extra drag

    def passes_line(self) -> str:
        """Heat pass and settled analysis p95 (compute ms), and the settle latency."""
        return (
            f"{'disc ' if self.disc else 'point'} {self.mode:6s} heat pass (grid {self.coarse_grid}) p95 "
            f"{_q(self.heat_pass_ms, 95):6.1f} ms (median {_q(self.heat_pass_ms, 50):5.1f}, n {_n(self.heat_pass_ms)})"
            f" | settled analysis (grid {self.grid}) p95 {_q(self.settled_ms, 95):6.1f} ms"
            f" (median {_q(self.settled_ms, 50):5.1f}, n {_n(self.settled_ms)})"
            f" | settle latency p95 {_q(self.settles_ms, 95):6.1f} ms"
        )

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


def _q(a: np.ndarray | None, p: float) -> float:
    return float(np.percentile(a, p)) if a is not None and a.size else math.nan


def _n(a: np.ndarray | None) -> int:
    return 0 if a is None else int(a.size)


def _settles(
    capp: ClientApp, drag_once: Callable[[int], None], count: int, burst: float, rate: float
) -> tuple[list[float], list[float]]:
    """``count`` short drags (``burst`` s of input at ``rate``), each released and left to settle:
    (release -> full-grid analysis published, ms) and the settled analyses' compute ms."""
    s = capp.session
    latency: list[float] = []
    compute: list[float] = []
    k = 0
    for _ in range(count):
        capp.pass_log.clear()
        s.begin_drag()
        t0 = time.perf_counter()
        j = 0
        while time.perf_counter() - t0 < burst:
            t_in = time.perf_counter()
            drag_once(k)
            s.note_input(t_in)
            capp.refresh()
            k += 1
            j += 1
            time.sleep(max(0.0, t0 + j / rate - time.perf_counter()))
        t_end = time.perf_counter()
        n_before = len(capp.pass_log)
        s.end_drag()
        s.note_input()
        capp.refresh()
        if capp.wait_idle(60) and capp.fine_published_at > t_end:
            latency.append((capp.fine_published_at - t_end) * 1e3)
        after = [ms for lane, _, coarse, ms in list(capp.pass_log)[n_before:] if lane == "analysis" and not coarse]
        if after:  # the full-grid analysis of the final shape (later passes of it are cache hits)
            compute.append(max(after))
        time.sleep(0.2)
    return latency, compute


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


def run_once(
    mode: str,
    grid: int,
    coarse_grid: int,
    seconds: float,
    rate: float,
    disc: bool = False,
    settles: int = 0,
    burst: float = 1.0,
) -> Run:
    """One measurement (see the module docstring); ``disc``: with the app's disc fingers on (every
    pass of a drag analyses the new shape's offset); ``settles`` extra short drags of ``burst``
    seconds (drag mode) measure the settled analysis."""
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
        capp.pass_log.clear()
        frames0 = capp.heat_frames
        period = 1.0 / rate

        def drag_once(k: int) -> None:
            ang = 2 * np.pi * k / (2.0 * rate)  # one circle every 2 s
            out = base[0] + (base[0] - centre) * 0.05
            s.drag_to(0, out + radius * np.array([np.cos(ang), np.sin(ang)]))

        t_start = time.perf_counter()
        if mode == "drag":
            s.begin_drag()
        while True:
            now = time.perf_counter()
            if now - t_start >= seconds:
                break
            t_entry = time.perf_counter()
            if mode == "drag":
                drag_once(k)
            else:
                s.set_mu(0.1 + 1.1 * (0.5 + 0.5 * math.sin(k / 7.0)))
            s.note_input(t_entry)
            capp.refresh()
            k += 1
            next_t = t_start + k * period
            time.sleep(max(0.0, next_t - time.perf_counter()))
        n_input = len(capp.pass_log)  # the passes while the input stream ran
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
        heat = np.array([ms for lane, _, _, ms in list(capp.pass_log)[:n_input] if lane == "heat"])
        settle_lat: list[float] = []
        settled: list[float] = []
        if mode == "drag" and settles > 0:
            settle_lat, settled = _settles(capp, drag_once, settles, burst, rate)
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
            disc,
            heat,
            np.array(settled),
            np.array(settle_lat),
        )
    finally:
        probe.close()
        app.stop()


@dataclass
class PassCosts:
    """CPU milliseconds (``time.process_time``, robust to other load) of a drag's passes, in
    this process, on ``shapes`` drag shapes of the app's start sample (control point 0 on the
    benchmark's circle): ``shape`` (the new contour, validated, as the drag builds it),
    ``offset`` (disc fingers: the ρ-offset, 0 otherwise), ``heat`` (S at the heat grid and its
    image; a heat pass is ``offset + heat``: the first pass of a shape builds its offset) and
    ``settled`` (the full analysis at the settled grid on a fresh copy, as the helper process
    receives it; the app keeps the offset its heat pass built)."""

    disc: bool
    heat_grid: int
    settled_grid: int
    shape: np.ndarray
    offset: np.ndarray
    heat: np.ndarray
    settled: np.ndarray

    def line(self) -> str:
        heat_pass = self.offset + self.heat
        settled = self.settled  # the final shape's offset is built by its heat pass, and kept
        return (
            f"{'disc ' if self.disc else 'point'} CPU per drag shape (n {self.heat.size}): shape p95 "
            f"{_q(self.shape, 95):5.2f} ms | offset p95 {_q(self.offset, 95):6.2f} ms | heat pass (grid "
            f"{self.heat_grid}, offset included) p95 {_q(heat_pass, 95):6.2f} ms median {_q(heat_pass, 50):6.2f}"
            f" | settled analysis (grid {self.settled_grid}, the offset built) p95 {_q(settled, 95):6.2f} ms "
            f"median {_q(settled, 50):6.2f}"
        )


def pass_costs(disc: bool, heat_grid: int = 128, settled_grid: int = 256, shapes: int = 20) -> PassCosts:
    """:class:`PassCosts` of ``shapes`` drag shapes (one warm-up shape first, not counted)."""
    from dataclasses import replace

    from app import render
    from app.samples import default_name, load_samples
    from graspcore.analysis import analyze
    from graspcore.contour import Contour
    from graspcore.cspace import friction_map
    from graspcore.families import finger_offset
    from graspcore.gripper import GripperModel

    samples = load_samples()
    part = samples[default_name(samples, None)].contour
    rho = GripperModel().radius if disc else 0.0
    base = np.array(part.control_points)
    centre = base.mean(axis=0)
    radius = float(np.median(np.hypot(*(np.roll(base, -1, axis=0) - base).T)))
    rows: list[tuple[float, float, float, float]] = []
    for k in range(shapes + 1):
        ang = 2 * np.pi * k / 40.0
        pts = base.copy()
        pts[0] = base[0] + (base[0] - centre) * 0.05 + radius * np.array([np.cos(ang), np.sin(ang)])
        t0 = time.process_time()
        c = Contour.from_control_points(pts, part.degree)
        t1 = time.process_time()
        seen = finger_offset(c, rho) if disc else c
        t2 = time.process_time() if disc else t1
        render.heat_rgb(friction_map(seen, heat_grid).friction, 0.3)
        t3 = time.process_time()
        analyze(replace(seen), grid=settled_grid)
        t4 = time.process_time()
        if k:
            rows.append(((t1 - t0) * 1e3, (t2 - t1) * 1e3, (t3 - t2) * 1e3, (t4 - t3) * 1e3))
    a = np.array(rows)
    return PassCosts(disc, heat_grid, settled_grid, a[:, 0], a[:, 1], a[:, 2], a[:, 3])


SQUEEZE_BUDGET_MS = 20.0  # the issue's: the exact squeeze orientations on every pass of a drag


@dataclass
class SqueezeCost:
    """CPU milliseconds of :func:`graspcore.jaws.squeeze_orientations` (the jaw plot's exact
    stable and unstable orientations, computed by the app on every analysis pass of a drag with
    plates: ``ClientApp._squeeze_of``) on one sample, each run on a fresh copy (cold caches, as
    after a drag), ``time.process_time``."""

    name: str
    pieces: int
    found: int
    ms: np.ndarray

    def line(self) -> str:
        return (
            f"  {self.name:24s} pieces {self.pieces:4d} | orientations {self.found:3d} | CPU median "
            f"{_q(self.ms, 50):6.2f} ms max {float(np.max(self.ms)):6.2f} ms"
        )


def squeeze_costs(repeats: int = 5) -> list[SqueezeCost]:
    """:class:`SqueezeCost` of every built-in sample (``samples/*.json``, as the app loads them)
    and every CAD sample in ``samples/cad`` (read as the app's upload reads a file)."""
    from dataclasses import replace

    from app.samples import SAMPLES_DIR, load_samples
    from graspcore.formats import parse_contour_report
    from graspcore.jaws import squeeze_orientations

    shapes = [(name, smp.contour) for name, smp in load_samples().items()]
    cad = SAMPLES_DIR / "cad"
    for path in sorted(cad.iterdir()) if cad.is_dir() else []:
        if path.suffix.lower() in (".dxf", ".svg", ".csv"):
            shapes.append((f"cad/{path.name}", parse_contour_report(path.read_bytes(), path.name, exact="auto")[0]))
    out = []
    for name, contour in shapes:
        found = len(squeeze_orientations(replace(contour)))  # warm-up: imports, first-call costs
        ms = []
        for _ in range(max(1, repeats)):
            c = replace(contour)
            t0 = time.process_time()
            squeeze_orientations(c)
            ms.append((time.process_time() - t0) * 1e3)
        out.append(SqueezeCost(name, contour.n_pieces, found, np.array(ms)))
    return out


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
    p.add_argument("--disc-fingers", action="store_true", help="disc fingers only (the same as --fingers disc)")
    p.add_argument(
        "--fingers", nargs="+", default=["point", "disc"], choices=["point", "disc"], help="point and/or disc fingers"
    )
    p.add_argument("--settles", type=int, default=8, help="extra short drags, each released, for the settled analysis")
    p.add_argument("--burst", type=float, default=1.0, help="seconds of input in each of those drags")
    p.add_argument("--shapes", type=int, default=20, help="drag shapes of the CPU pass costs (0: skip them)")
    p.add_argument("--squeeze", type=int, default=5, help="runs per sample of the squeeze orientations (0: skip)")
    args = p.parse_args(argv)
    fingers = ["disc"] if args.disc_fingers else args.fingers
    if args.squeeze > 0:
        costs = squeeze_costs(args.squeeze)
        worst = max(float(np.max(c.ms)) for c in costs)
        print(
            f"exact squeeze orientations (the jaw plot, every pass of a drag with plates), CPU per sample "
            f"(budget <= {SQUEEZE_BUDGET_MS:g} ms): worst {worst:.2f} ms"
            + (" (over budget)" if worst > SQUEEZE_BUDGET_MS else "")
        )
        for c in costs:
            print(c.line(), flush=True)
    if args.shapes > 0:
        print("CPU per pass, in this process (budgets: heat pass <= 3 ms at 128, settled <= 15 ms at 256, disc +5 ms)")
        for kind in fingers:
            print(pass_costs(kind == "disc", shapes=args.shapes).line(), flush=True)
    runs: list[Run] = []
    for grid in args.grid:
        for mode in args.mode:
            for kind in fingers:
                disc = kind == "disc"
                coarse = args.coarse_grid or grid
                run = run_once(mode, grid, coarse, args.seconds, args.rate, disc, args.settles, args.burst)
                runs.append(run)
                print(("disc fingers | " if disc else "") + run.line(), flush=True)
    print("\nper pass (compute, wall ms; budgets: heat pass <= 3 ms at 128, settled <= 15 ms at 256, disc +5 ms)")
    for run in runs:
        print(run.passes_line(), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
