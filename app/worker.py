"""One compute thread per client that keeps only the newest request.

Callbacks only record input in the session and :meth:`LatestWorker.kick` the worker; the
worker wakes, reads the newest session snapshot, computes and publishes. Inputs that arrive
while it is busy coalesce into one wake-up, so there is never a backlog and the last frame
always shows the last state. After a coarse pass (a drag in progress) it waits
``idle_seconds`` and, if nothing new came, runs a refinement pass at full resolution.

Exceptions from a pass go to ``on_error`` (a notification and a log line) and the thread
keeps going; if the thread itself dies, the next :meth:`kick` starts a new one.
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections.abc import Callable
from typing import Any

from app.slots import CPU_SLOTS

__all__ = ["CPU_SLOTS", "IDLE_SECONDS", "LatestWorker"]

log = logging.getLogger(__name__)

IDLE_SECONDS = 0.15


class LatestWorker:
    """Latest-wins worker thread.

    Parameters
    ----------
    step : one pass; called as ``step(refine)`` where ``refine`` is True for the idle
        refinement pass. It returns True if it would like a refinement pass once idle.
    on_error : called with the exception when a pass raises.
    name : thread name (for logs).
    idle_seconds : quiet time before the refinement pass.
    expected : exception types that are bad input, not bugs: logged in one line, no traceback.
    slots : optional context manager held during each pass (e.g. :data:`app.slots.CPU_SLOTS`),
        so that many clients' passes queue for the interpreter instead of starving the event loop.
    """

    def __init__(
        self,
        step: Callable[[bool], bool],
        on_error: Callable[[Exception], None],
        name: str = "grasp-worker",
        idle_seconds: float = IDLE_SECONDS,
        expected: tuple[type[Exception], ...] = (),
        slots: contextlib.AbstractContextManager[Any] | None = None,
    ) -> None:
        self._step = step
        self._slots = slots
        self._on_error = on_error
        self._name = name
        self.idle_seconds = idle_seconds
        self._expected = expected
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self.passes = 0
        self.errors = 0
        self.busy = threading.Event()

    def start(self) -> None:
        """Start (or restart) the thread."""
        with self._lock:
            if self._thread is not None and self._thread.is_alive():
                return
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name=self._name, daemon=True)
            self._thread.start()

    def kick(self) -> None:
        """Ask for a pass with the newest state (cheap; safe from any thread)."""
        self._wake.set()
        if (self._thread is None or not self._thread.is_alive()) and not self._stop.is_set():
            self.start()

    def pending(self) -> bool:
        """True if new input arrived since the current pass started (a pass may bail out early)."""
        return self._wake.is_set()

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the thread and wait for it."""
        self._stop.set()
        self._wake.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout)

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until no pass is running or pending (tests and benchmarks)."""
        import time

        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if not self._wake.is_set() and not self.busy.is_set():
                return True
            time.sleep(0.005)
        return False

    def _run(self) -> None:
        want_refine = False
        while not self._stop.is_set():
            woke = self._wake.wait(timeout=self.idle_seconds if want_refine else None)
            if self._stop.is_set():
                break
            if not woke and not want_refine:
                continue
            self.busy.set()
            self._wake.clear()
            try:
                with self._slots or contextlib.nullcontext():
                    want_refine = bool(self._step(not woke))
                self.passes += 1
            except Exception as exc:  # every failure is reported, the thread goes on
                want_refine = False
                self.errors += 1
                if isinstance(exc, self._expected):
                    log.info("%s: %s", self._name, exc)
                else:
                    log.exception("%s: compute pass failed", self._name)
                try:
                    self._on_error(exc)
                except Exception:
                    log.exception("%s: error handler failed", self._name)
            finally:
                self.busy.clear()
