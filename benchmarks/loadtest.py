"""Load test on loopback: many websocket clients, each dragging a control point of its own.

The explorer is started as a subprocess on a free ``127.0.0.1`` port (``python -m app.main``).
Each client speaks just enough of viser's protocol to be a browser tab: it sends a camera
message, receives the scene (zstd-compressed msgpack frames with binary buffers appended),
then drags one control point with ``SceneNodeDragMessage`` start/update/end messages at a
fixed rate, exactly as the browser's drag layer does. Client ``c`` drags control point
``7 c mod n`` along its own outward spiral, so every position it sends is unique to it.

Measured per update: the time from sending it to receiving the first frame that carries
both this client's control-point positions reflecting that update (or a newer one) and a new
heat-map image for its session. Updates superseded before the server got to them are counted
too: they wait for the frame that shows the newer state (latest-wins), as a user would.

Checked: isolation (every control-point update a client receives shows only its own edit:
the other points at their initial places and its point at a position it sent itself),
errors (server log errors, failed notifications, unanswered updates, dropped connections),
responsiveness (an HTTP request to the server every second), and the server's resident
memory (with its analysis helper process) before, during and after the run.

Usage: ``python -m benchmarks.loadtest [--clients 20] [--seconds 60] [--rate 20]``; the exit
status is 0 if the run passed (see :meth:`LoadResult.failures`).

Only ``127.0.0.1`` is contacted; the run is bounded by ``--seconds`` plus fixed start-up and
settling timeouts and stops by itself.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import msgspec
import numpy as np
import zstandard
from numpy.typing import NDArray

from benchmarks.wsclient import camera_message, viser_subprotocol
from graspcore._types import FloatArray

HOST = "127.0.0.1"
HANDLES = "/contour/handles"
HEAT = "/cspace/heat"
POSITION_TOL = 1e-6  # world units; positions travel as float32 (about 1e-8 here)
START_TIMEOUT = 120.0  # seconds for the server to start
READY_TIMEOUT = 90.0  # seconds for every client to receive its scene
SETTLE_TIMEOUT = 20.0  # seconds after the last drag for the last frames


# ====================================================================== wire format
def decode_frame(frame: bytes, zstd: zstandard.ZstdDecompressor) -> tuple[list[dict[str, Any]], list[memoryview]]:
    """Split one server → client websocket frame into its messages and binary buffers.

    Parameters
    ----------
    frame
        ``[u64 msgpack size][u64 compressed size][zstd msgpack][8-byte aligned binary buffers]``
        (see ``viser.infra._infra._message_producer``).
    zstd
        A decompressor (one per client).

    Returns
    -------
    The message dicts (each has a ``"type"`` key) and the binary buffers that numpy fields
    refer to with ``{"__binary_index": i, "dtype": ...}`` placeholders.
    """
    n_inner = int.from_bytes(frame[:8], "little")
    n_comp = int.from_bytes(frame[8:16], "little")
    inner = zstd.decompress(frame[16 : 16 + n_comp], max_output_size=n_inner)
    payload = msgspec.msgpack.decode(inner)
    view = memoryview(frame)
    offset = 16 + n_comp
    buffers = []
    for length in payload.get("binaryBufferLengths", ()):
        offset += (8 - offset % 8) % 8
        buffers.append(view[offset : offset + length])
        offset += length
    return list(payload["messages"]), buffers


def binary_array(value: Any, buffers: Sequence[memoryview]) -> NDArray[Any] | None:
    """The numpy array a binary placeholder refers to (None if ``value`` is not one)."""
    if isinstance(value, dict) and "__binary_index" in value:
        return np.frombuffer(buffers[int(value["__binary_index"])], dtype=np.dtype(value["dtype"]))
    return None


def drag_message(phase: str, index: int, position: FloatArray, owner: str) -> bytes:
    """A ``SceneNodeDragMessage`` on the control-point handles (world coordinates)."""
    p = (float(position[0]), float(position[1]), float(position[2]))
    return msgspec.msgpack.encode(
        {
            "type": "SceneNodeDragMessage",
            "phase": phase,
            "name": HANDLES,
            "instance_index": int(index),
            "start_position": p,
            "start_screen_pos": (0.0, 0.0),
            "end_position": p,
            "end_screen_pos": (0.0, 0.0),
            "button": "left",
            "modifier": None,
            "owner": owner,
        }
    )


# ====================================================================== one client
@dataclass
class ClientStats:
    """What one client saw."""

    index: int
    point: int = -1
    sent: int = 0
    answered: int = 0
    frames: int = 0
    messages: int = 0
    bytes: int = 0
    heat_images: int = 0
    handle_updates: int = 0
    foreign: int = 0
    stale: int = 0
    notifications: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    latencies_ms: list[float] = field(default_factory=list)


class LoadClient:
    """One simulated browser tab.

    Parameters
    ----------
    index
        Client number (0 based); it chooses the control point and the spiral.
    url
        ``ws://127.0.0.1:PORT``.
    """

    def __init__(self, index: int, url: str) -> None:
        self.index = index
        self.url = url
        self.stats = ClientStats(index)
        self.ready = asyncio.Event()
        self.owner: str | None = None
        self.initial: FloatArray | None = None
        self._handles: FloatArray | None = None
        self._heat_seen = False
        self._sent: list[tuple[float, FloatArray]] = []
        self._matched = -1  # newest update shown in a received control-point update
        self._pending = 0  # first update without a latency yet
        self._zstd = zstandard.ZstdDecompressor()
        self._ws: Any = None
        self._last_frame = time.perf_counter()

    # ------------------------------------------------------------------ connection
    async def connect(self) -> None:
        """Open the websocket and announce the camera."""
        from websockets.asyncio.client import connect

        self._ws = await connect(
            self.url,
            subprotocols=[viser_subprotocol()],
            max_size=None,
            compression=None,
            open_timeout=30,
            close_timeout=5,
        )
        await self._ws.send(camera_message())

    async def close(self) -> None:
        if self._ws is not None:
            with contextlib.suppress(Exception):
                await self._ws.close()

    async def receive(self) -> None:
        """Read frames until the connection closes (an unexpected close is an error)."""
        from websockets.exceptions import ConnectionClosed, ConnectionClosedOK

        try:
            async for frame in self._ws:
                if isinstance(frame, bytes):
                    self._on_frame(frame, time.perf_counter())
        except ConnectionClosedOK:
            pass
        except ConnectionClosed as exc:
            self._error(f"connection closed: {exc}")
        except Exception as exc:  # a decoding bug must show up in the figures, not vanish
            self._error(f"receive failed: {type(exc).__name__}: {exc}")

    def _error(self, text: str) -> None:
        if len(self.stats.errors) < 20:
            self.stats.errors.append(text)
        else:
            self.stats.errors[-1] = f"... and more ({text})"

    # ------------------------------------------------------------------ incoming frames
    def _on_frame(self, frame: bytes, t: float) -> None:
        st = self.stats
        st.frames += 1
        st.bytes += len(frame)
        self._last_frame = t
        messages, buffers = decode_frame(frame, self._zstd)
        st.messages += len(messages)
        heat = False
        for m in messages:
            kind = m.get("type")
            name = m.get("name")
            if name == HANDLES:
                self._on_handles(m, buffers)
            elif name == HEAT and kind in ("ImageMessage", "SceneNodeUpdateMessage"):
                if kind == "ImageMessage" or "_data" in m.get("updates", {}):
                    if self.owner is not None and m.get("owner") != self.owner:
                        self._error(f"heat map for owner {m.get('owner')!r}, not {self.owner!r}")
                    heat = True
            elif kind == "NotificationShowMessage":
                props = m.get("props", {})
                st.notifications.append(f"{props.get('title')}: {props.get('body')}")
        if heat:
            st.heat_images += 1
            self._heat_seen = True
            if self._matched >= self._pending:
                for k in range(self._pending, self._matched + 1):
                    st.latencies_ms.append((t - self._sent[k][0]) * 1e3)
                st.answered += self._matched + 1 - self._pending
                self._pending = self._matched + 1
        if self.initial is not None and self._heat_seen and not self.ready.is_set():
            self.ready.set()

    def _on_handles(self, m: dict[str, Any], buffers: Sequence[memoryview]) -> None:
        kind = m.get("type")
        if kind == "BatchedMeshesMessage":
            arr = binary_array(m["props"]["batched_positions"], buffers)
            if self.owner is None:
                self.owner = str(m.get("owner", ""))
        elif kind == "SceneNodeUpdateMessage" and "batched_positions" in m.get("updates", {}):
            arr = binary_array(m["updates"]["batched_positions"], buffers)
        else:
            return
        if arr is None:
            return
        pos = np.array(arr, dtype=np.float64).reshape(-1, 3)
        if m.get("owner") != self.owner:
            self._error(f"control points for owner {m.get('owner')!r}, not {self.owner!r}")
        if self.initial is None:
            self.initial = pos
            self.stats.point = (7 * self.index) % pos.shape[0]
            return
        self.stats.handle_updates += 1
        self._check_isolation(pos)

    def _check_isolation(self, pos: FloatArray) -> None:
        """Every received control polygon must be the initial one with at most our own point moved."""
        assert self.initial is not None
        st = self.stats
        i = st.point
        if pos.shape != self.initial.shape:
            st.foreign += 1
            self._error(f"received {pos.shape[0]} control points, expected {self.initial.shape[0]}")
            return
        others = np.delete(np.abs(pos - self.initial).max(axis=1), i)
        if others.size and float(others.max()) > POSITION_TOL:
            st.foreign += 1
            self._error(f"control point {int(np.argmax(others > POSITION_TOL))} moved, but this client drags {i}")
            return
        p = pos[i]
        if float(np.abs(p - self.initial[i]).max()) <= POSITION_TOL:
            return  # not dragged yet (or snapped back)
        for j in range(max(self._matched, 0), len(self._sent)):
            if float(np.abs(self._sent[j][1] - p).max()) <= POSITION_TOL:
                self._matched = j
                return
        for j in range(max(self._matched, 0)):
            if float(np.abs(self._sent[j][1] - p).max()) <= POSITION_TOL:
                st.stale += 1  # an older state after a newer one: out of order
                return
        st.foreign += 1
        self._error(f"control point {i} at {p.tolist()}, a position this client never sent")

    # ------------------------------------------------------------------ dragging
    def target(self, k: int, total: int) -> FloatArray:
        """Position of update ``k`` of ``total``: an outward spiral around a point just outside
        the control point, one turn every 40 updates, radius growing by 20 % over the run."""
        assert self.initial is not None
        pts = self.initial
        i = self.stats.point
        centre = pts[:, :2].mean(axis=0)
        edge = float(np.median(np.hypot(*(np.roll(pts[:, :2], -1, axis=0) - pts[:, :2]).T)))
        base = pts[i, :2] + 0.03 * (pts[i, :2] - centre)
        radius = edge * (0.25 + 0.02 * (self.index % 16)) * (1.0 + 0.2 * k / max(total, 1))
        ang = 2.0 * math.pi * k / 40.0 + self.index
        xy = base + radius * np.array([math.cos(ang), math.sin(ang)])
        return np.array([xy[0], xy[1], pts[i, 2]])

    async def drag(self, t0: float, seconds: float, rate: float) -> None:
        """Drag for ``seconds`` at ``rate`` Hz, starting at ``t0`` (perf_counter) plus a phase
        offset of this client's share of one period."""
        assert self.initial is not None and self.owner is not None
        i = self.stats.point
        total = int(seconds * rate)
        period = 1.0 / rate
        await self._ws.send(drag_message("start", i, self.initial[i], self.owner))
        for k in range(total):
            due = t0 + (k + self.index * 0.37 % 1.0) * period
            delay = due - time.perf_counter()
            if delay > 0:
                await asyncio.sleep(delay)
            p = self.target(k, total)
            self._sent.append((time.perf_counter(), p))
            await self._ws.send(drag_message("update", i, p, self.owner))
            self.stats.sent += 1
        last = self._sent[-1][1] if self._sent else self.initial[i]
        await self._ws.send(drag_message("end", i, last, self.owner))

    def settled(self) -> bool:
        return self._pending >= len(self._sent)

    def quiet_for(self) -> float:
        return time.perf_counter() - self._last_frame


# ====================================================================== the server
def process_rss(pid: int) -> int:
    """Resident memory of a process and all its descendants, in bytes (0 if it is gone)."""
    total = 0
    stack = [pid]
    seen: set[int] = set()
    while stack:
        p = stack.pop()
        if p in seen:
            continue
        seen.add(p)
        try:
            with open(f"/proc/{p}/status", encoding="ascii") as fh:
                for line in fh:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1]) * 1024
                        break
            for tid in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{tid}/children", encoding="ascii") as fh:
                    stack.extend(int(c) for c in fh.read().split())
        except (OSError, ValueError):
            continue
    return total


def process_cpu(pid: int) -> float:
    """CPU seconds (user + system) used so far by a process and its live descendants."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    stack, seen = [pid], set()
    while stack:
        p = stack.pop()
        if p in seen:
            continue
        seen.add(p)
        try:
            with open(f"/proc/{p}/stat", encoding="ascii") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
            for tid in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{tid}/children", encoding="ascii") as fh:
                    stack.extend(int(c) for c in fh.read().split())
        except (OSError, ValueError, IndexError):
            continue
    return total


class ServerProcess:
    """``python -m app.main`` on a free 127.0.0.1 port, with its output drained and scanned.

    Parameters
    ----------
    args
        Extra command-line arguments (``--grid``, ``--coarse-grid``).
    """

    def __init__(self, args: Sequence[str] = ()) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "app.main", "--host", HOST, "--port", "0", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        self.log_errors: list[str] = []
        self._tail: deque[str] = deque(maxlen=40)
        self._url: str | None = None
        self._url_ready = threading.Event()
        self._threads = [
            threading.Thread(target=self._drain, args=(self.proc.stdout, True), daemon=True),
            threading.Thread(target=self._drain, args=(self.proc.stderr, False), daemon=True),
        ]
        for t in self._threads:
            t.start()

    def _drain(self, stream: Any, is_stdout: bool) -> None:
        for line in stream:
            self._tail.append(line.rstrip())
            if is_stdout and self._url is None:
                found = re.search(r"running at (http://\S+)", line)
                if found:
                    self._url = found.group(1)
                    self._url_ready.set()
            if not is_stdout and re.search(r"\b(ERROR|CRITICAL)\b|Traceback", line):
                self.log_errors.append(line.rstrip())
        self._url_ready.set()

    def wait_url(self, timeout: float = START_TIMEOUT) -> str:
        """The server's http URL once it is listening."""
        self._url_ready.wait(timeout)
        if self._url is None:
            tail = "\n".join(self._tail)
            raise RuntimeError(f"the server did not start (exit status {self.proc.poll()}):\n{tail}")
        return self._url

    @property
    def pid(self) -> int:
        return self.proc.pid

    def rss(self) -> int:
        return process_rss(self.proc.pid)

    def stop(self, timeout: float = 15.0) -> int | None:
        """SIGTERM (the app stops cleanly on it), then SIGKILL after ``timeout``."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        for t in self._threads:
            t.join(2)
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream is not None:
                stream.close()
        return self.proc.returncode


class MemorySampler:
    """Samples the server's RSS in a background thread."""

    def __init__(self, server: ServerProcess, every: float = 0.5) -> None:
        self.samples: list[tuple[float, int]] = []
        self._server = server
        self._every = every
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            self.samples.append((time.perf_counter(), self._server.rss()))
            self._stop.wait(self._every)

    def at(self, t: float) -> int:
        """The sample nearest to time ``t`` (perf_counter)."""
        return min(self.samples, key=lambda s: abs(s[0] - t))[1] if self.samples else 0

    def peak(self, t_from: float, t_to: float) -> int:
        vals = [r for t, r in self.samples if t_from <= t <= t_to]
        return max(vals) if vals else 0

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2)


async def http_probe(port: int, stop: asyncio.Event, times_ms: list[float], failures: list[str]) -> None:
    """An HTTP GET of the page every second while the load runs (the server must keep answering)."""
    while not stop.is_set():
        t = time.perf_counter()
        try:
            reader, writer = await asyncio.wait_for(asyncio.open_connection(HOST, port), 10)
            writer.write(f"GET / HTTP/1.1\r\nHost: {HOST}:{port}\r\nConnection: close\r\n\r\n".encode())
            await writer.drain()
            head = await asyncio.wait_for(reader.readline(), 10)
            await asyncio.wait_for(reader.read(), 10)
            writer.close()
            if b" 200 " not in head:
                failures.append(f"HTTP status line {head[:40]!r}")
            times_ms.append((time.perf_counter() - t) * 1e3)
        except (OSError, TimeoutError) as exc:
            failures.append(f"HTTP probe: {type(exc).__name__}: {exc}")
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), 1.0)


# ====================================================================== the run
@dataclass
class LoadResult:
    """Figures of one run (times in ms, memory in MB)."""

    clients: int
    seconds: float
    rate: float
    server_args: list[str]
    sent: int = 0
    answered: int = 0
    lost: int = 0
    frames: int = 0
    messages: int = 0
    megabytes: float = 0.0
    heat_images: int = 0
    handle_updates: int = 0
    foreign: int = 0
    stale: int = 0
    p50_ms: float = math.nan
    p95_ms: float = math.nan
    p99_ms: float = math.nan
    max_ms: float = math.nan
    per_client_p95_ms: list[float] = field(default_factory=list)
    http_probes: int = 0
    http_p95_ms: float = math.nan
    http_max_ms: float = math.nan
    rss_idle_mb: float = 0.0
    rss_ready_mb: float = 0.0
    rss_peak_mb: float = 0.0
    rss_end_mb: float = 0.0
    rss_after_disconnect_mb: float = 0.0
    rss_quarters_mb: list[float] = field(default_factory=list)
    notifications: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    server_log_errors: list[str] = field(default_factory=list)
    server_exit: int | None = None
    wall_seconds: float = 0.0
    server_cpu_s: float = 0.0
    client_cpu_s: float = 0.0
    load_average: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def error_count(self) -> int:
        return len(self.errors) + len(self.server_log_errors) + self.lost

    def failures(self, max_p95_ms: float | None = 200.0, max_growth_mb: float = 400.0) -> list[str]:
        """Why the run failed (empty if it passed).

        Parameters
        ----------
        max_p95_ms
            Latency bound (None: do not judge latency, e.g. in the short test).
        max_growth_mb
            Allowed growth of the server's memory from all clients connected to the end of the
            drags (caches and buffers fill up first); a quarter of it is allowed over the second
            half of the drags (a leak keeps growing there) and after the clients disconnected.
        """
        out = []
        if self.error_count:
            out.append(f"{self.error_count} errors")
        if self.foreign or self.stale:
            out.append(f"isolation: {self.foreign} foreign and {self.stale} out-of-order states")
        if self.notifications:
            out.append(f"{len(self.notifications)} notifications")
        if self.sent == 0 or self.answered != self.sent:
            out.append(f"{self.answered} of {self.sent} updates answered")
        if max_p95_ms is not None and not self.p95_ms <= max_p95_ms:
            out.append(f"p95 latency {self.p95_ms:.0f} ms > {max_p95_ms:.0f} ms")
        if self.rss_end_mb - self.rss_ready_mb > max_growth_mb:
            out.append(f"memory grew {self.rss_end_mb - self.rss_ready_mb:.0f} MB during the run")
        if len(self.rss_quarters_mb) == 4 and self.rss_quarters_mb[3] - self.rss_quarters_mb[1] > max_growth_mb / 4:
            out.append("memory kept growing in the second half of the run")
        if self.rss_after_disconnect_mb - self.rss_end_mb > max_growth_mb / 4:
            out.append("memory grew after the clients disconnected")
        return out

    def report(self) -> str:
        mb = self.megabytes
        lines = [
            f"load test: {self.clients} clients x {self.seconds:g} s at {self.rate:g} Hz on {HOST} "
            f"(server args: {' '.join(self.server_args) or 'defaults'}; wall {self.wall_seconds:.0f} s)",
            f"  updates sent {self.sent}, answered {self.answered}, lost {self.lost}",
            f"  latency update -> own heat map: p50 {self.p50_ms:.1f} ms, p95 {self.p95_ms:.1f} ms, "
            f"p99 {self.p99_ms:.1f} ms, max {self.max_ms:.1f} ms "
            f"(worst client p95 {max(self.per_client_p95_ms, default=math.nan):.1f} ms)",
            f"  received {self.frames} frames, {self.messages} messages, {mb:.1f} MB; "
            f"{self.heat_images} heat maps, {self.handle_updates} control-point updates",
            f"  isolation: {self.foreign} foreign states, {self.stale} out-of-order states",
            f"  responsiveness: {self.http_probes} HTTP probes, p95 {self.http_p95_ms:.1f} ms, "
            f"max {self.http_max_ms:.1f} ms",
            f"  server RSS (with helper): idle {self.rss_idle_mb:.0f} MB, clients ready {self.rss_ready_mb:.0f} MB, "
            f"peak {self.rss_peak_mb:.0f} MB, end {self.rss_end_mb:.0f} MB, "
            f"after disconnect {self.rss_after_disconnect_mb:.0f} MB; at 1/4, 1/2, 3/4, 4/4 of the drags "
            + ", ".join(f"{v:.0f}" for v in self.rss_quarters_mb)
            + " MB",
            f"  CPU during the drags: server (with helper) {self.server_cpu_s:.0f} s, these clients "
            f"{self.client_cpu_s:.0f} s; load average before the run {self.load_average[0]:.2f} "
            f"on {os.cpu_count()} cores",
            f"  errors {self.error_count} (client {len(self.errors)}, server log {len(self.server_log_errors)}, "
            f"lost {self.lost}); notifications {len(self.notifications)}; server exit status {self.server_exit}",
        ]
        lines.extend(f"    error: {e}" for e in (self.errors + self.server_log_errors)[:10])
        lines.extend(f"    notification: {n}" for n in self.notifications[:5])
        return "\n".join(lines)


def _percentile(values: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if len(values) else math.nan


async def _run(n_clients: int, seconds: float, rate: float, server: ServerProcess, res: LoadResult) -> None:
    url = server.wait_url()
    port = int(url.rsplit(":", 1)[1].strip("/"))
    sampler = MemorySampler(server)
    await asyncio.sleep(1.0)
    res.rss_idle_mb = server.rss() / 2**20
    clients = [LoadClient(i, url.replace("http://", "ws://")) for i in range(n_clients)]
    receivers: list[asyncio.Task[None]] = []
    try:
        for c in clients:  # one after another, as tabs are opened
            await c.connect()
            receivers.append(asyncio.create_task(c.receive()))
        try:
            await asyncio.wait_for(asyncio.gather(*(c.ready.wait() for c in clients)), READY_TIMEOUT)
        except TimeoutError:
            missing = [c.index for c in clients if not c.ready.is_set()]
            raise RuntimeError(f"clients {missing} did not receive their scene in {READY_TIMEOUT:.0f} s") from None
        # let the start-up analyses finish, so that "ready" memory is the steady state
        deadline = time.perf_counter() + 30.0
        while time.perf_counter() < deadline and min(c.quiet_for() for c in clients) < 1.0:
            await asyncio.sleep(0.2)
        for c in clients:
            c.stats.notifications.clear()  # start-up notices (none expected) are not load
        res.rss_ready_mb = server.rss() / 2**20
        stop_probe = asyncio.Event()
        http_ms: list[float] = []
        http_fail: list[str] = []
        probe = asyncio.create_task(http_probe(port, stop_probe, http_ms, http_fail))
        t_start = time.perf_counter() + 0.2
        cpu0, own0 = process_cpu(server.pid), time.process_time()
        await asyncio.gather(*(c.drag(t_start, seconds, rate) for c in clients))
        deadline = time.perf_counter() + SETTLE_TIMEOUT
        while time.perf_counter() < deadline and not all(c.settled() for c in clients):
            await asyncio.sleep(0.1)
        await asyncio.sleep(1.0)
        t_end = time.perf_counter()
        res.server_cpu_s = process_cpu(server.pid) - cpu0
        res.client_cpu_s = time.process_time() - own0
        stop_probe.set()
        await probe
        res.rss_end_mb = server.rss() / 2**20
        res.rss_peak_mb = sampler.peak(t_start, t_end) / 2**20
        res.rss_quarters_mb = [sampler.at(t_start + q * seconds / 4) / 2**20 for q in (1, 2, 3, 4)]
        res.http_probes = len(http_ms)
        res.http_p95_ms = _percentile(http_ms, 95)
        res.http_max_ms = max(http_ms, default=math.nan)
        res.errors.extend(http_fail)
    finally:
        for c in clients:
            await c.close()
        for t in receivers:
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await asyncio.wait_for(t, 5)
        await asyncio.sleep(3.0)
        res.rss_after_disconnect_mb = server.rss() / 2**20
        sampler.stop()
    lat: list[float] = []
    for c in clients:
        s = c.stats
        res.sent += s.sent
        res.answered += s.answered
        res.frames += s.frames
        res.messages += s.messages
        res.megabytes += s.bytes / 2**20
        res.heat_images += s.heat_images
        res.handle_updates += s.handle_updates
        res.foreign += s.foreign
        res.stale += s.stale
        res.notifications.extend(f"client {c.index}: {n}" for n in s.notifications)
        res.errors.extend(f"client {c.index}: {e}" for e in s.errors)
        res.per_client_p95_ms.append(_percentile(s.latencies_ms, 95))
        lat.extend(s.latencies_ms)
    res.lost = res.sent - res.answered
    res.p50_ms, res.p95_ms, res.p99_ms = (_percentile(lat, q) for q in (50, 95, 99))
    res.max_ms = max(lat, default=math.nan)


def run_load(
    clients: int = 20, seconds: float = 60.0, rate: float = 20.0, server_args: Sequence[str] = ()
) -> LoadResult:
    """Start the server, run the load, stop the server; see the module docstring.

    Parameters
    ----------
    clients
        Number of simulated tabs.
    seconds
        Duration of the drags.
    rate
        Drag updates per second per client.
    server_args
        Extra ``app.main`` arguments, e.g. ``["--grid", "128"]``.

    Returns
    -------
    LoadResult
        The figures; :meth:`LoadResult.failures` judges them.
    """
    if not (1 <= clients <= 200 and 0 < seconds <= 3600 and 0 < rate <= 100):
        raise ValueError("clients must be 1..200, seconds 0..3600 and rate 0..100")
    t0 = time.perf_counter()
    res = LoadResult(clients, seconds, rate, list(server_args))
    res.load_average = os.getloadavg()
    server = ServerProcess(server_args)
    try:
        asyncio.run(_run(clients, seconds, rate, server, res))
    finally:
        res.server_exit = server.stop()
        res.server_log_errors = list(server.log_errors)
        res.wall_seconds = time.perf_counter() - t0
    return res


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.loadtest", description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--clients", type=int, default=20)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--rate", type=float, default=20.0, help="drag updates per second per client")
    p.add_argument("--grid", type=int, default=None, help="server C-space grid (default: the app's)")
    p.add_argument("--coarse-grid", type=int, default=None, help="server grid while dragging (default: the app's)")
    p.add_argument("--max-p95-ms", type=float, default=200.0, help="fail above this p95 latency (default 200)")
    p.add_argument(
        "--max-growth-mb",
        type=float,
        default=400.0,
        help="fail if the server grows more than this from all clients ready to the end (default 400), "
        "a quarter of it over the second half of the drags, or a quarter of it after they disconnect",
    )
    p.add_argument("--json", metavar="OUT", help="also write the figures as JSON")
    args = p.parse_args(argv)
    server_args: list[str] = []
    if args.grid is not None:
        server_args += ["--grid", str(args.grid)]
    if args.coarse_grid is not None:
        server_args += ["--coarse-grid", str(args.coarse_grid)]
    res = run_load(args.clients, args.seconds, args.rate, server_args)
    print(res.report(), flush=True)
    failures = res.failures(args.max_p95_ms, args.max_growth_mb)
    print("verdict: " + ("PASS" if not failures else "FAIL (" + "; ".join(failures) + ")"), flush=True)
    if args.json:
        d = asdict(res)
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(d, fh, indent=2, default=float)
    return 0 if not failures else 1


if __name__ == "__main__":
    raise SystemExit(main())
