"""Reliability of the server: binding, bad uploads, injected failures, per-client state.

Every test talks to a real in-process server through a websocket client (no browser): failures
are injected by monkeypatching the analysis, the heat map or a session method, and the checks
are that the session notifies once, keeps going, and that nothing of a closed tab survives.
"""

from __future__ import annotations

import asyncio
import io
import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import pytest
import viser

from app import compute, controller
from app.controller import ClientApp
from app.main import parse_args
from app.server import App
from app.uploads import MAX_NAME_CHARS, display_name
from benchmarks.latency import ProbeClient
from graspcore.formats import MAX_UPLOAD_BYTES, contour_to_json

ROOT = Path(__file__).resolve().parents[2]

TIMEOUT = 30.0


# ====================================================================== fixtures
@pytest.fixture(scope="module")
def server() -> Iterator[App]:
    app = App(host="127.0.0.1", port=0, grid=64, coarse_grid=32)
    yield app
    app.stop()


class Tab:
    """A websocket client with its session, and the notifications the session sent."""

    def __init__(self, app: App, probe: ProbeClient, capp: ClientApp) -> None:
        self.app = app
        self.probe = probe
        self.capp = capp
        self.notices: list[tuple[str, str]] = []
        original = capp.notify

        def record(title: str, body: str, *args: Any, **kwargs: Any) -> None:
            self.notices.append((title, body))
            original(title, body, *args, **kwargs)

        capp.notify = record  # type: ignore[method-assign]

    def idle(self) -> None:
        assert self.capp.wait_idle(TIMEOUT), "the session did not settle"

    def send(self, message: dict[str, Any]) -> None:
        self.probe._ws.send(msgspec.msgpack.encode(message))


def open_tab(app: App) -> Tab:
    before = set(app.clients)
    probe = ProbeClient(app.url)
    capp = wait_for(lambda: next((app.clients[c] for c in app.clients if c not in before), None))
    tab = Tab(app, probe, capp)
    tab.idle()
    return tab


def wait_for(fn: Callable[[], Any], timeout: float = TIMEOUT) -> Any:
    """Poll ``fn`` until it returns something truthy (and return it)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = fn()
        if got:
            return got
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {fn}")


@pytest.fixture
def tab(server: App) -> Iterator[Tab]:
    t = open_tab(server)
    yield t
    t.probe.close()


def threads_of(client_id: int) -> list[str]:
    return [t.name for t in threading.enumerate() if t.name.endswith(f"-{client_id}") and t.is_alive()]


# ====================================================================== binding
def test_binds_to_loopback_unless_told_otherwise(server: App) -> None:
    assert parse_args([]).host == "127.0.0.1"
    assert parse_args(["--host", "0.0.0.0"]).host == "0.0.0.0"
    assert App.__init__.__defaults__ is not None and App.__init__.__defaults__[0] == "127.0.0.1"
    assert server.host == "127.0.0.1"
    # the listening socket itself, from the kernel's table: 0100007F is 127.0.0.1
    with open("/proc/net/tcp", encoding="ascii") as fh:
        rows = [line.split() for line in fh.readlines()[1:]]
    listening = {r[1] for r in rows if r[3] == "0A"}
    assert f"0100007F:{server.port:04X}" in listening
    assert f"00000000:{server.port:04X}" not in listening


# ====================================================================== uploads
def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=True)
    return buf.getvalue()


BAD_UPLOADS: dict[str, tuple[str, bytes]] = {
    "json-syntax": ("shape.json", b'{"kind": "bspline", "control_points": [[0, 0], [1, 0]'),
    "json-schema": ("shape.json", b'{"kind": "bspline", "degree": 3, "control_points": [[0, 0], [1, 1]]}'),
    "json-nan": ("shape.json", b'{"kind": "points", "points": [[0, 0], [NaN, 1], [1, 1], [1, 0]]}'),
    "json-deep": ("shape.json", b"[" * 50_000 + b"]" * 50_000),
    "svg-malformed": ("shape.svg", b"<svg xmlns='http://www.w3.org/2000/svg'><path d='M 0 0 L 1"),
    "svg-entities": (
        "shape.svg",
        b'<?xml version="1.0"?><!DOCTYPE s [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]><svg>&b;</svg>',
    ),
    "svg-open-path": ("shape.svg", b"<svg xmlns='http://www.w3.org/2000/svg'><path d='M 0 0 L 10 0 L 10 10'/></svg>"),
    "csv-garbage": ("pts.csv", b"x,y\n0,0\n1,zero\n"),
    "csv-one-column": ("pts.csv", b"1\n2\n3\n4\n"),
    "npy-pickle": ("pts.npy", _npy(np.array([{"a": 1}, None], dtype=object))),
    "npy-shape": ("pts.npy", _npy(np.zeros((5, 3)))),
    "npy-truncated": ("pts.npy", _npy(np.zeros((50, 2)))[:100]),
    "png-corrupt": ("photo.png", b"\x89PNG\r\n\x1a\n" + os.urandom(200)),
    "jpeg-corrupt": ("photo.jpg", b"\xff\xd8\xff\xe0" + os.urandom(200)),
    "mp4-corrupt": ("clip.mp4", b"\x00\x00\x00\x18ftypmp42" + os.urandom(200)),
    "binary": ("data.bin", bytes(range(256)) * 4),
    "empty": ("empty.json", b""),
    "self-crossing": ("eight.json", json.dumps([[0, 0], [1, 1], [1, 0], [0, 1], [0.5, 1.5]]).encode()),
    "too-large": ("big.csv", b"0,0\n" * (MAX_UPLOAD_BYTES // 4 + 1)),
}


def _upload(tab: Tab, name: str, content: bytes) -> None:
    """What viser does when an upload completes: set the value, run the (guarded) callback."""
    tab.capp.panel.upload._impl.value = viser.UploadedFile(name=name, content=content)
    tab.capp.guard(tab.capp._on_upload)(None)


@pytest.mark.parametrize("case", sorted(BAD_UPLOADS))
def test_malformed_upload_gives_one_notification_and_changes_nothing(tab: Tab, case: str) -> None:
    name, content = BAD_UPLOADS[case]
    s = tab.capp.session
    before = (s.version, s.document, s.contour, s.name, s.can_undo)
    _upload(tab, name, content)
    assert (s.version, s.document, s.contour, s.name, s.can_undo) == before
    assert len(tab.notices) == 1, tab.notices
    title, body = tab.notices[0]
    assert title.startswith("Could not import") and body.endswith("The current contour is kept.")
    assert "\n" not in body and "Traceback" not in body


def test_upload_is_typed_by_content_and_its_name_is_made_safe(tab: Tab) -> None:
    contour = tab.capp.app.samples["kidney"].contour
    evil = "../../<img src=x onerror=alert(1)>" + "x" * 200 + ".svg"  # JSON content, SVG name
    _upload(tab, evil, contour_to_json(contour).encode())
    s = tab.capp.session
    assert s.contour.n_control == contour.n_control
    assert s.name == display_name(evil) and len(s.name) <= MAX_NAME_CHARS
    assert "<" not in s.name and "/" not in s.name and s.name.endswith(".svg")
    assert tab.notices[-1][0] == "Imported"
    tab.idle()
    assert "<img" not in tab.capp.panel.status.content
    assert s.undo() and s.name != display_name(evil)  # an import is one undo step


def test_display_name() -> None:
    assert display_name("C:\\Users\\me\\part.csv") == "part.csv"
    assert display_name("a\u202eb\x00c.json") == "abc.json"  # bidi override and NUL removed
    assert display_name(None) == display_name("") == display_name(" / ") == "upload"
    assert display_name("$x$ <b>.svg") == "_x_ _b_.svg"


def _start_upload(tab: Tab, transfer: str, size: int, parts: int) -> None:
    tab.send(
        {
            "type": "FileTransferStartUpload",
            "source_component_uuid": tab.capp.panel.upload._impl.uuid,
            "transfer_uuid": transfer,
            "filename": "huge.csv",
            "mime_type": "text/csv",
            "part_count": parts,
            "size_bytes": size,
        }
    )


def _part(tab: Tab, transfer: str, index: int, content: bytes) -> None:
    tab.send(
        {
            "type": "FileTransferPart",
            "source_component_uuid": tab.capp.panel.upload._impl.uuid,
            "transfer_uuid": transfer,
            "part_index": index,
            "content": content,
        }
    )


def test_oversized_upload_is_dropped_while_it_arrives(tab: Tab) -> None:
    states = tab.capp.client.gui._current_file_upload_states
    limit = tab.capp.upload_limit
    # declared too large: dropped at the start message, before any part is held
    _start_upload(tab, "t-declared", MAX_UPLOAD_BYTES + 1, 41)
    wait_for(lambda: limit.refused == 1)
    _part(tab, "t-declared", 0, b"0" * 1000)
    time.sleep(0.2)
    assert "t-declared" not in states
    # declared small, sent large: dropped as soon as the bytes pass the cap
    limit.set_limit(tab.capp.panel.upload, 10_000)
    _start_upload(tab, "t-lying", 5_000, 4)
    for i in range(3):
        _part(tab, "t-lying", i, b"1" * 6_000)
    wait_for(lambda: limit.refused == 2)
    time.sleep(0.2)
    assert "t-lying" not in states and not states
    assert [t for t, _ in tab.notices] == ["Could not import huge.csv"] * 2
    assert "too large" in tab.notices[0][1]


# ====================================================================== injected failures
def test_a_failing_callback_notifies_and_the_session_goes_on(
    tab: Tab, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    s = tab.capp.session
    real = s.set_mu
    calls = {"n": 0}

    def flaky(mu: float) -> None:
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError("injected")
        real(mu)

    monkeypatch.setattr(s, "set_mu", flaky)
    tab.capp.panel.mu._impl.value = 0.7  # what viser sets before running the callback
    cb = tab.capp.guard_async(tab.capp._on_mu)
    with caplog.at_level(logging.ERROR, logger="app.controller"):
        asyncio.run(cb(None))  # must not raise
    assert [t for t, _ in tab.notices] == ["Something went wrong"]
    assert "injected" in tab.notices[0][1]
    assert any("failed" in r.getMessage() and r.exc_info for r in caplog.records)
    asyncio.run(cb(None))
    assert s.mu == pytest.approx(0.7)
    tab.idle()


@pytest.mark.parametrize(
    ("control", "method", "values", "where"),
    [("grasp_button", "request", (True, True), "on grasp"), ("pose_x", "set_pose", (0.3, 0.31), "on pose slider")],
)
def test_a_failing_arm_callback_notifies_and_the_session_goes_on(
    tab: Tab,
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
    control: str,
    method: str,
    values: tuple[Any, Any],
    where: str,
) -> None:
    """A click or a slider move in the arm cell that raises: one notification to that client,
    the connection and the session stay, and the next event reaches the callback."""
    arm = tab.capp.arm
    assert arm.enabled
    calls: list[Any] = []

    def flaky(*args: Any) -> None:
        calls.append(args)
        if len(calls) == 1:
            raise RuntimeError("injected arm failure")

    monkeypatch.setattr(arm, method, flaky)
    s = tab.capp.session
    before = (s.version, s.contour, s.name)
    uuid = getattr(arm, control)._impl.uuid
    with caplog.at_level(logging.ERROR, logger="app.controller"):
        tab.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": values[0]}})  # from the browser
        wait_for(lambda: tab.notices)
    assert tab.notices == [("Something went wrong", f"{where}: RuntimeError: injected arm failure")]
    assert any("failed" in r.getMessage() and r.exc_info for r in caplog.records)
    tab.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": values[1]}})
    wait_for(lambda: len(calls) == 2)
    assert len(tab.notices) == 1
    assert tab.probe.error is None and tab.capp.client.client_id in tab.app.clients
    assert (s.version, s.contour, s.name) == before
    tab.idle()


@pytest.mark.parametrize("stage", ["full", "heat"])
def test_a_failing_compute_pass_is_reported_and_the_lane_recovers(
    tab: Tab, monkeypatch: pytest.MonkeyPatch, stage: str
) -> None:
    real = getattr(compute, stage)
    calls = {"n": 0}

    def flaky(*args: Any) -> Any:
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError(f"injected {stage} failure")
        return real(*args)

    monkeypatch.setattr(compute, stage, flaky)
    s = tab.capp.session
    s.set_mu(0.42)
    s.apply(s.contour.transformed(scale=1.01))  # a new contour: both lanes have work
    tab.capp.refresh()
    wait_for(lambda: tab.notices)
    tab.idle()
    assert tab.notices == [("Something went wrong", f"compute: RuntimeError: injected {stage} failure")]
    # the next input is served: the lanes are alive and the published state is current
    s.set_mu(0.43)
    tab.capp.refresh()
    tab.idle()
    assert tab.capp.worker_heat.alive and tab.capp.worker_analysis.alive
    assert tab.capp.result is not None and tab.capp.result.contour is s.contour
    assert tab.capp.worker_heat.errors + tab.capp.worker_analysis.errors == 1


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")
def test_a_dead_worker_thread_is_restarted(tab: Tab, monkeypatch: pytest.MonkeyPatch) -> None:
    w = tab.capp.worker_heat
    real = w._step
    calls = {"n": 0}

    def dies(refine: bool) -> bool:
        calls["n"] += 1
        if calls["n"] == 1:
            raise SystemExit("the thread dies")  # not an Exception: escapes the per-pass guard
        return real(refine)

    monkeypatch.setattr(w, "_step", dies)
    w = tab.capp.worker_heat
    first = w._thread
    assert first is not None and first.is_alive()
    passes = w.passes
    tab.capp.refresh()
    wait_for(lambda: calls["n"] >= 1 and not first.is_alive())
    tab.capp.session.set_mu(0.5)
    tab.capp.refresh()  # the next input starts a new thread
    wait_for(lambda: w.alive and w._thread is not first and w.passes > passes)
    tab.idle()
    assert calls["n"] >= 2


def test_a_killed_helper_process_is_replaced(server: App, monkeypatch: pytest.MonkeyPatch) -> None:
    if not compute.USE_PROCESS:
        pytest.skip("the analysis runs in this process")
    monkeypatch.setattr(compute, "_HELPER_FAILURES", 0)
    helper = compute._helper()
    assert helper is not None
    compute.full(server.samples["ellipse"].contour.transformed(scale=1.02), 32)  # the helper is up
    assert helper.pid is not None
    os.kill(helper.pid, signal.SIGKILL)
    c1 = server.samples["ellipse"].contour.transformed(scale=1.03)
    assert compute.full(c1, 32).contour is c1  # served anyway (in this process, this once)
    c2 = server.samples["ellipse"].contour.transformed(scale=1.04)
    assert compute.full(c2, 32).contour is c2
    assert compute._HELPER is not None and compute._HELPER is not helper  # a new helper
    assert compute._HELPER_FAILURES == 1


def test_a_hung_helper_process_is_stopped_and_replaced(server: App, monkeypatch: pytest.MonkeyPatch) -> None:
    if not compute.USE_PROCESS:
        pytest.skip("the analysis runs in this process")
    monkeypatch.setattr(compute, "_HELPER_FAILURES", 0)
    monkeypatch.setattr(compute, "ANALYSIS_TIMEOUT", 0.01)  # any analysis "hangs" this long
    helper = compute._helper()
    assert helper is not None
    c1 = server.samples["kidney"].contour.transformed(scale=1.05)
    with pytest.raises(compute.AnalysisTimeoutError, match="was stopped"):
        compute.full(c1, 512)
    assert compute._HELPER is not helper and not helper.alive
    monkeypatch.setattr(compute, "ANALYSIS_TIMEOUT", 120.0)
    c2 = server.samples["kidney"].contour.transformed(scale=1.06)
    assert compute.full(c2, 32).contour is c2
    assert compute._HELPER is not None and compute._HELPER is not helper


_TIMEOUT_THEN_EXIT = """
from app import compute
from app.samples import load_samples

kidney = load_samples()["kidney"].contour
for i, timeout in enumerate((0.008, 0.01, 0.012, 0.015, 0.02)):
    compute.ANALYSIS_TIMEOUT = 120.0
    compute.full(kidney.transformed(scale=0.9 - 0.01 * i), 32)  # a helper up and warm
    compute.ANALYSIS_TIMEOUT = timeout  # about the analysis's own time: stopped mid-reply at times
    try:
        compute.full(kidney.transformed(scale=1.0 + 0.01 * i), 512)
    except compute.AnalysisTimeoutError:
        pass
compute.ANALYSIS_TIMEOUT = 120.0
compute.full(kidney.transformed(scale=0.8), 32)  # a helper left running at exit
print("done", flush=True)
"""


def test_the_app_exits_after_helpers_stopped_on_timeouts() -> None:
    if not compute.USE_PROCESS:
        pytest.skip("the analysis runs in this process")
    # with concurrent.futures' pool, 3 of 6 runs of this script never exited (a thread blocked in recv)
    proc = subprocess.run(
        [sys.executable, "-c", _TIMEOUT_THEN_EXIT], cwd=ROOT, capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "done"


# ====================================================================== per-client state
def test_state_is_per_client_and_removed_on_disconnect(server: App) -> None:
    a, b = open_tab(server), open_tab(server)
    ca, cb = a.capp, b.capp
    ca.session.set_mu(0.9)
    ca.session.apply(ca.session.contour.transformed(scale=1.1))
    assert cb.session.mu != 0.9 and cb.session.contour is not ca.session.contour
    server.set_presenter(ca, True)
    server.set_follower(cb, True)
    ida, idb = ca.client.client_id, cb.client.client_id
    assert threads_of(ida) and threads_of(idb)
    a.probe.close()
    wait_for(lambda: ida not in server.clients)
    wait_for(lambda: not threads_of(ida))
    assert server.presenter is None and ida not in server.followers
    assert idb in server.clients and cb.worker_heat.alive  # the other tab is untouched
    b.probe.close()
    wait_for(lambda: idb not in server.clients and not threads_of(idb))
    assert idb not in server.followers


@pytest.mark.filterwarnings("ignore:Queued a:UserWarning")  # viser: messages to the closed tab are dropped
def test_a_tab_closed_while_its_session_is_built_leaves_nothing(server: App, monkeypatch: pytest.MonkeyPatch) -> None:
    real = controller.ClientApp.__init__
    built = threading.Event()

    def slow(self: ClientApp, app: App, client: viser.ClientHandle) -> None:
        time.sleep(1.0)  # the tab closes meanwhile
        real(self, app, client)
        built.set()

    monkeypatch.setattr(controller.ClientApp, "__init__", slow)
    before = set(server.clients)
    probe = ProbeClient(server.url)
    time.sleep(0.3)
    probe.close()
    assert built.wait(TIMEOUT)
    time.sleep(0.5)
    assert set(server.clients) == before
    new_ids = {c.client_id for c in server.server.get_clients().values()} - before
    assert not new_ids
    leftover = [t.name for t in threading.enumerate() if t.name.startswith(("heat-", "analysis-"))]
    assert all(int(n.rsplit("-", 1)[1]) in server.clients for n in leftover), leftover
