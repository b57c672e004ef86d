"""Short load test: a few websocket clients dragging at 20 Hz against a server subprocess.

The full run is ``python -m benchmarks.loadtest --clients 20 --seconds 60 --rate 20``. This one
checks what does not depend on the machine's speed: no errors, every update answered, every
client sees only its own edits, memory does not run away. Latency is reported, not asserted.
"""

from __future__ import annotations

import pytest

from benchmarks.loadtest import run_load


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_four_clients_dragging_for_five_seconds() -> None:
    res = run_load(clients=4, seconds=5.0, rate=20.0, server_args=["--grid", "128", "--coarse-grid", "64"])
    print(res.report())
    assert res.server_exit == 0, res.report()
    assert res.error_count == 0, res.report()
    assert res.notifications == [], res.report()
    assert res.sent == 4 * 100 and res.answered == res.sent, res.report()
    assert res.foreign == 0 and res.stale == 0, res.report()
    assert res.handle_updates > 0 and res.heat_images > 0
    assert res.http_probes >= 3, "the server kept answering HTTP while loaded"
    # generous: a leak of per-update state would grow by far more over 400 updates
    assert res.rss_end_mb - res.rss_ready_mb < 250, res.report()
    assert res.rss_after_disconnect_mb - res.rss_end_mb < 100, res.report()
    assert res.failures(max_p95_ms=None) == [], res.report()
