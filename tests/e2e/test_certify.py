"""The Certify button in a real browser: a click runs the certificate in the background and the
Seeds folder shows its status line and the certified seeds' marks."""

from __future__ import annotations

import pytest

from app.certification import CERT_MARK
from tests.e2e.conftest import Tab

pytestmark = [pytest.mark.browser]


def test_certify_shows_the_status_line(shared_tab: Tab) -> None:
    tab = shared_tab
    lane = tab.app.certify
    lane.systems.value = "type 1 only (fast)"  # a fraction of a second; the button path is the same
    # the button's DOM click event, as a click sends it: a software-rendered page under load can
    # keep Playwright's pointer click waiting on its frames for tens of seconds
    tab.page.locator(f"[id='{lane.button._impl.uuid}']").dispatch_event("click")
    tab.wait_text("Type 1 seeds proven complete", timeout=60)
    assert lane.wait(30.0) and lane.cert is not None and lane.cert.complete
    tab.idle()
    tab.wait_text(CERT_MARK, timeout=30)  # the seed table marks them, after their rank
    text = " ".join(tab.page.locator("body").inner_text().split())
    assert f"{CERT_MARK} type 1" in text, text[:2000]
