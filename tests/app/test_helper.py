"""The helper process: results and errors come back, and it stops cleanly at any moment."""

from __future__ import annotations

import operator
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.helper import Helper, HelperDiedError, HelperTimeoutError

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def helper() -> Iterator[Helper]:
    h = Helper(name="test-helper")
    yield h
    h.stop()


def test_results_and_errors_come_back(helper: Helper) -> None:
    assert helper.call(operator.add, 2, 3, timeout=60) == 5
    with pytest.raises(ZeroDivisionError):
        helper.call(operator.truediv, 1, 0, timeout=60)
    assert helper.call(bytes, 3, timeout=60) == b"\0\0\0"  # still serving after an error


def test_a_call_past_its_timeout_stops_the_helper(helper: Helper) -> None:
    helper.call(operator.add, 1, 1, timeout=60)  # up
    with pytest.raises(HelperTimeoutError, match="was stopped"):
        helper.call(time.sleep, 30, timeout=0.2)
    assert not helper.alive  # its late reply must never answer another call
    with pytest.raises(HelperDiedError):
        helper.call(operator.add, 1, 1, timeout=60)


def test_a_killed_helper_is_reported(helper: Helper) -> None:
    helper.call(operator.add, 1, 1, timeout=60)
    helper._proc.kill()
    helper._proc.join(10)
    with pytest.raises(HelperDiedError, match="exited"):
        helper.call(operator.add, 1, 1, timeout=60)
    assert not helper.alive


def test_stopping_frees_a_caller_waiting_for_its_reply(helper: Helper) -> None:
    helper.call(operator.add, 1, 1, timeout=60)
    got: list[BaseException] = []

    def wait() -> None:
        try:
            helper.call(time.sleep, 60, timeout=120)
        except BaseException as exc:
            got.append(exc)

    t = threading.Thread(target=wait)
    t.start()
    time.sleep(0.3)
    helper.stop(wait=0.0)
    t.join(30)
    assert not t.is_alive() and len(got) == 1 and isinstance(got[0], HelperDiedError)


_EXIT_SCRIPT = textwrap.dedent(
    """
    import threading
    from app.helper import Helper, HelperDiedError, HelperTimeoutError

    # Helpers stopped while they send a large reply, on a timeout or from another thread:
    # no thread may stay blocked in recv, or the interpreter's exit hangs.
    for i in range(12):
        h = Helper()
        h.call(bytes, 1, timeout=60)
        if i % 2:
            threading.Timer(0.002 * i, h.stop, kwargs={"wait": 0.0}).start()
        try:
            h.call(bytes, 150_000_000, timeout=0.003 * i if i % 2 == 0 else 60)
        except (HelperDiedError, HelperTimeoutError):
            pass
    left_running = Helper()
    left_running.call(bytes, 1, timeout=60)
    print("done", flush=True)
    """
)


def test_the_interpreter_exits_whatever_state_helpers_were_stopped_in() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _EXIT_SCRIPT], cwd=ROOT, capture_output=True, text=True, timeout=240, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "done"
