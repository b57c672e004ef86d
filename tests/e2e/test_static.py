"""The static export in a real browser: served by Python's http.server on loopback, the index
and every lesson open, each lesson's canvas renders and its playback advances, and no request
leaves the export folder.

The export here is a short subset (one tour with a 3D step, the morph, the friction sweep and
the arm): the full default export is checked for sizes and the index by
tests/app/test_static_export.py.
"""

from __future__ import annotations

import contextlib
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import unquote, urlsplit

import numpy as np
import pytest

from app.export_static.site import Entry, export_static
from app.lessons import lesson_by_key

if TYPE_CHECKING:
    from playwright.sync_api import ViewportSize

pytestmark = [pytest.mark.browser, pytest.mark.timeout(1200)]

LESSONS = ("friction_function", "morph", "sweep", "arm")
VIEWPORT: ViewportSize = {"width": 640, "height": 400}
APART_MS = 4000  # between the two screenshots of a lesson
SHOT_TIMEOUT_MS = 120_000  # software rendering on a loaded 2-core machine is slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def exported() -> Iterator[tuple[Path, list[Entry]]]:
    with tempfile.TemporaryDirectory(prefix="grasp-static-") as tmp:
        out = Path(tmp) / "site"
        lessons = [lesson_by_key(k) for k in LESSONS]
        entries = export_static(out, [les for les in lessons if les is not None])
        yield out, entries


@pytest.fixture(scope="module")
def site(exported: tuple[Path, list[Entry]]) -> Iterator[str]:
    """``python -m http.server`` serving the export on 127.0.0.1."""
    out, _ = exported
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1", "--directory", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 20
        while True:
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=0.5):
                break
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError("http.server did not start")
            time.sleep(0.1)
        yield f"http://127.0.0.1:{port}"
    finally:
        proc.terminate()
        proc.wait(10)


@pytest.fixture(scope="module")
def page(browser: Any) -> Iterator[Any]:
    # the suite's one browser (a second sync Playwright cannot start inside the first one's loop)
    pg = browser.new_page()
    pg.set_viewport_size(VIEWPORT)
    pg.requests = []  # type: ignore[attr-defined]
    pg.on("request", lambda r: pg.requests.append(r.url))  # type: ignore[attr-defined]
    yield pg
    pg.close()


def _canvas(page: Any) -> np.ndarray:
    import cv2

    buf = page.locator("canvas").first.screenshot(timeout=SHOT_TIMEOUT_MS)
    img = cv2.imdecode(np.frombuffer(buf, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    return img.astype(np.int16)


def _close_toasts(page: Any) -> None:
    for btn in page.locator(".mantine-Notification-closeButton").all():
        with contextlib.suppress(Exception):  # a toast may close itself meanwhile
            btn.click(timeout=1000)


def _assert_local(requests: list[str], base: str, out: Path) -> None:
    """Every request is to the loopback server, for a file of the export (or a blob of it)."""
    assert requests
    host = urlsplit(base).netloc
    for url in requests:
        if url.startswith(("blob:", "data:")):
            # the viewer decodes images from the recording into blob:/data: URLs of the page's own origin
            assert url.startswith(f"blob:{base}/") or url.startswith("data:"), url
            continue
        parts = urlsplit(url)
        assert parts.scheme == "http" and parts.netloc == host, url
        path = (out / unquote(parts.path).lstrip("/")).resolve()
        assert path.is_relative_to(out.resolve()), url
        assert path.is_file() or (path.is_dir() and (path / "index.html").is_file()), url


def test_index_and_every_lesson_play_offline(page: Any, site: str, exported: tuple[Path, list[Entry]]) -> None:
    out, entries = exported
    page.goto(f"{site}/index.html")
    cards = page.locator("li.lesson a")
    assert cards.count() == len(entries)
    for en in entries:
        assert page.locator(f"#lesson-{en.key} .title").inner_text() == en.title
        # the thumbnail loaded
        assert page.locator(f"#lesson-{en.key} img").evaluate("(img) => img.complete && img.naturalWidth > 0")
    timings = {}
    for en in entries:
        t0 = time.monotonic()
        page.goto(f"{site}/index.html")
        page.locator(f"#lesson-{en.key} a").click()  # the index's own link opens the lesson
        page.wait_for_url(f"**/viewer/index.html?playbackPath=../lessons/{en.key}.viser", timeout=30_000)
        page.wait_for_function(
            "() => { const t = window.__viserSceneTree; const s = t && t.getState();"
            " return s && s['/caption/header'] !== undefined; }",
            timeout=120_000,
        )
        page.wait_for_timeout(1500)
        _close_toasts(page)
        a = _canvas(page)
        page.wait_for_timeout(APART_MS)
        b = _canvas(page)
        # the canvas renders: a picture, not a blank canvas
        assert float(a.std()) > 10 and float(b.std()) > 10, en.key
        # the playback advances: the pixels change over time (the caption's bar fills, frames play)
        changed = float(np.mean(np.any(np.abs(a - b) > 24, axis=2)))
        assert changed > 1e-3, (en.key, changed)
        timings[en.key] = time.monotonic() - t0
    _assert_local(page.requests, site, out)
    print("seconds per lesson:", {k: round(v, 1) for k, v in timings.items()})


def test_chromium_from_path() -> None:
    assert shutil.which("chromium") or shutil.which("chromium-browser")
