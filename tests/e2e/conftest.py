"""Fixtures for the end-to-end tests: one in-process server, one headless Chromium.

Chromium is Debian's (``/usr/bin/chromium``), driven by python-playwright; never run
``playwright install``. Each test opens its own tab, which is its own session.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from app.controller import ClientApp
from app.server import App

if TYPE_CHECKING:
    from playwright.sync_api import ViewportSize

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
VIEWPORT: ViewportSize = {"width": 800, "height": 500}

_PROJECT_JS = """
([x, y, z]) => {
  const m = window.__viserMutable;
  const cam = m.camera;
  const root = m.nodeRefFromName[""];
  const V = cam.position.constructor;
  const v = new V(x, y, z);
  if (root) { root.updateMatrixWorld(true); v.applyMatrix4(root.matrixWorld); }
  cam.updateMatrixWorld(true);
  v.project(cam);
  const r = m.canvas.getBoundingClientRect();
  return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}
"""


@pytest.fixture(scope="session")
def chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    return path


@pytest.fixture(scope="session")
def server() -> Iterator[App]:
    """The explorer on a free 127.0.0.1 port, in this process (grid 128 keeps tests quick)."""
    app = App(host="127.0.0.1", port=0, grid=128, coarse_grid=64)
    yield app
    app.stop()


@pytest.fixture(scope="session")
def browser(chromium_path: str) -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p, tempfile.TemporaryDirectory(prefix="grasp-e2e-") as profile:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=chromium_path, headless=True, args=CHROMIUM_ARGS, viewport=VIEWPORT
        )
        yield ctx
        ctx.close()


@dataclass
class Tab:
    """A browser tab connected to its own session."""

    page: Any
    app: ClientApp

    def project(self, xyz: Any) -> tuple[float, float]:
        """Screen position of a world point, with the browser's own camera."""
        x, y = self.page.evaluate(_PROJECT_JS, [float(v) for v in xyz])
        return float(x), float(y)

    def idle(self, timeout: float = 30.0) -> None:
        assert self.app.wait_idle(timeout), "the worker did not settle"
        self.page.wait_for_timeout(250)  # let the browser apply the last messages

    def fill_slider(self, handle: Any, value: float) -> None:
        """Type a value in the number box beside a slider."""
        box = self.page.locator(f"[id='{handle._impl.uuid}']").locator("xpath=../..").locator("input").last
        box.fill(f"{value}")
        box.press("Enter")

    def click_button(self, handle: Any) -> None:
        btn = self.page.locator(f"[id='{handle._impl.uuid}']")
        try:
            btn.click(timeout=10_000)
        except Exception:
            # the pointer's scroll-into-view step stalls on a starved renderer (see choose);
            # the button's own click event is what its handler listens to
            btn.dispatch_event("click", timeout=10_000)

    def close_toasts(self) -> None:
        for btn in self.page.locator(".mantine-Notification-closeButton").all():
            with contextlib.suppress(Exception):  # a toast may close itself meanwhile
                btn.click(timeout=500)

    def wait_text(self, *texts: str, timeout: float = 15.0) -> None:
        """Wait until the page shows every one of ``texts``."""
        self.page.wait_for_function(
            "(ts) => ts.every((t) => document.body.innerText.includes(t))",
            arg=list(texts),
            timeout=timeout * 1000,
            polling=100,
        )

    def notifications(self) -> str:
        return " | ".join(self.page.locator(".mantine-Notification-root").all_inner_texts())


def open_tab(
    browser: Any,
    server: App,
    timeout: float = 90.0,
    *,
    size: tuple[int, int] | None = None,
    nodes: tuple[str, ...] = ("/cspace/heat", "/contour/handles"),
    init_script: str | None = None,
) -> Tab:
    """Open a new tab (of viewport ``size``, running ``init_script`` first), wait until its
    session exists, the scene ``nodes`` are built and its worker is idle."""
    before = set(server.clients)
    page = browser.new_page()
    if size is not None:
        page.set_viewport_size({"width": size[0], "height": size[1]})
    if init_script is not None:
        page.add_init_script(init_script)
    page.goto(server.url)
    deadline = time.monotonic() + timeout
    capp = None
    while time.monotonic() < deadline:
        new = [cid for cid in server.clients if cid not in before]
        if new:
            capp = server.clients[max(new)]
            break
        page.wait_for_timeout(100)
    assert capp is not None, "the session did not start"
    page.wait_for_function(
        "(ns) => { const s = window.__viserSceneTree && window.__viserSceneTree.getState();"
        " return s && ns.every((n) => s[n] !== undefined); }",
        arg=list(nodes),
        timeout=timeout * 1000,
        polling=200,  # not per animation frame: a software-rendered frame can take seconds under load
    )
    tab = Tab(page, capp)
    tab.idle()
    tab.close_toasts()
    return tab


@pytest.fixture
def tab(browser: Any, server: App) -> Iterator[Tab]:
    """A fresh tab (its own session) for a test that changes the shape."""
    t = open_tab(browser, server)
    yield t
    t.page.close()


@pytest.fixture(scope="module")
def shared_tab(browser: Any, server: App) -> Iterator[Tab]:
    """One tab shared by a module's tests that only select and re-shade."""
    t = open_tab(browser, server)
    yield t
    t.page.close()


@pytest.fixture(scope="module")
def tab_pair(shared_tab: Tab, browser: Any, server: App) -> Iterator[tuple[Tab, Tab]]:
    """Two tabs, two sessions: the module's shared tab, back on the start sample as a user would
    put it (a tab costs Chromium 10-20 s of CPU to open), and a fresh one."""
    a = shared_tab
    if a.app.session.name != server.start_sample:
        choose(a, a.app.panel.sample, server.start_sample)
        deadline = time.monotonic() + 30
        while a.app.session.name != server.start_sample and time.monotonic() < deadline:
            a.page.wait_for_timeout(100)
        assert a.app.session.name == server.start_sample, "the shared tab did not go back to the start sample"
    a.idle()
    a.close_toasts()
    b = open_tab(browser, server)
    yield a, b
    b.page.close()


def canvas_png(tab: Tab) -> np.ndarray:
    """The 3D canvas as an RGB array."""
    import cv2

    buf = tab.page.locator("canvas").last.screenshot()
    img = cv2.imdecode(np.frombuffer(buf, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    return img[:, :, ::-1]


def choose(tab: Tab, handle: Any, option: str, attempts: int = 4) -> None:
    """Pick an option of a dropdown in the browser.

    Under load the list can fail to open (the click lands while the panel re-renders), open
    before it is laid out, or open below the small viewport; so each attempt waits briefly for
    the option and, if it does not show, closes the list and opens it again. A pointer click
    first scrolls the box into view, and on a starved renderer that step alone has outlasted
    10 s four times over (a CI run): then the box's own click event, which opens the list
    just the same, is dispatched without it.
    """
    box = tab.page.locator(f"[id='{handle._impl.uuid}']")
    item = tab.page.get_by_role("option", name=option, exact=True)
    last: Exception | None = None
    for k in range(attempts):
        try:
            if k % 2 == 0:
                box.click(timeout=5_000)
            else:
                box.dispatch_event("click", timeout=5_000)
            item.wait_for(state="attached", timeout=5_000)
            try:
                item.scroll_into_view_if_needed(timeout=5_000)
                item.click(timeout=5_000)
            except Exception:
                # the open list never held still for the pointer (a re-render per frame under
                # load): the option's own click event picks it just the same
                item.dispatch_event("click", timeout=5_000)
            return
        except Exception as exc:  # playwright's TimeoutError, or a detached element
            last = exc
            tab.page.keyboard.press("Escape")
            tab.page.wait_for_timeout(200)
    raise AssertionError(f"could not pick {option!r} from the dropdown") from last
