"""The latest-wins worker: no backlog, last state wins, idle refinement, errors survive."""

from __future__ import annotations

import threading
import time

from app.worker import LatestWorker


def test_latest_wins_and_no_backlog() -> None:
    state = {"value": 0}
    seen: list[int] = []

    def step(refine: bool) -> bool:
        seen.append(state["value"])
        time.sleep(0.01)
        return False

    w = LatestWorker(step, lambda e: None, idle_seconds=0.05)
    w.start()
    for i in range(1, 101):
        state["value"] = i
        w.kick()
        time.sleep(0.001)
    assert w.wait_idle(5)
    w.stop()
    assert seen[-1] == 100  # the final frame shows the final state
    assert len(seen) < 60  # inputs coalesce: far fewer passes than inputs


def test_refine_pass_after_idle() -> None:
    calls: list[bool] = []
    done = threading.Event()

    def step(refine: bool) -> bool:
        calls.append(refine)
        if refine:
            done.set()
        return not refine  # ask for a refinement after a coarse pass

    w = LatestWorker(step, lambda e: None, idle_seconds=0.05)
    w.start()
    w.kick()
    assert done.wait(2)
    w.stop()
    assert calls[:2] == [False, True]


def test_errors_are_reported_and_the_worker_goes_on() -> None:
    errors: list[Exception] = []
    ok: list[int] = []
    n = {"i": 0}

    def step(refine: bool) -> bool:
        n["i"] += 1
        if n["i"] == 1:
            raise RuntimeError("boom")
        ok.append(n["i"])
        return False

    w = LatestWorker(step, errors.append, idle_seconds=0.05)
    w.start()
    w.kick()
    assert w.wait_idle(2)
    w.kick()
    assert w.wait_idle(2)
    w.stop()
    assert len(errors) == 1 and str(errors[0]) == "boom"
    assert ok == [2] and w.errors == 1


def test_kick_restarts_a_dead_thread() -> None:
    ran = threading.Event()
    w = LatestWorker(lambda r: bool(ran.set()), lambda e: None)
    assert not w.alive
    w.kick()  # never started: kick starts it
    assert ran.wait(2)
    w.stop()
    assert not w.alive
