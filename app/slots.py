"""The server's compute slots: how many clients' passes may run Python at the same time.

The heat and analysis passes are mostly Python around the compiled kernels (which release the
interpreter lock only inside their loops), so two of them rarely run in parallel anyway; what
the slots decide is *who waits where*. Without them,
20 tabs dragging meant 20+ runnable threads, and viser's event loop (which reads every input
message and writes every frame) waited ~100 ms for each turn of the interpreter lock: it fell
behind the incoming drags, latencies grew to tens of seconds and the server stopped answering
HTTP. Queued on :data:`CPU_SLOTS`, waiting passes sleep instead of competing for the lock.

The queue is first come, first served with direct hand-off: ``threading.Semaphore`` lets the
thread that releases it take it straight back (a worker loops from one pass to the next while
holding the interpreter lock), which starved other clients for seconds.
"""

from __future__ import annotations

import threading
from collections import deque
from types import TracebackType


class FairSlots:
    """A counting semaphore that serves its waiters in arrival order, urgent ones first.

    Two queues: *urgent* holders (the heat passes, which a user is watching) and *background*
    ones (analysis publishing, the arm view). When both wait, at most ``urgent_run`` urgent
    holders in a row are served before one background holder, so that the background work is
    slowed down under load but never starved.

    Parameters
    ----------
    n
        Number of holders at a time (at least 1).
    urgent_run
        Urgent hand-offs in a row while background holders wait (at least 1).
    """

    def __init__(self, n: int = 1, urgent_run: int = 32) -> None:
        if n < 1 or urgent_run < 1:
            raise ValueError("FairSlots needs at least one slot and an urgent run of at least 1")
        self._lock = threading.Lock()
        self._free = int(n)
        self._urgent: deque[threading.Event] = deque()
        self._background: deque[threading.Event] = deque()
        self._urgent_run = int(urgent_run)
        self._run = 0
        self.urgent = _Urgent(self)
        """Context manager taking a slot with urgent priority."""

    def acquire(self, urgent: bool = False) -> None:
        """Take a slot, waiting behind everyone of the same priority who asked earlier."""
        with self._lock:
            if self._free > 0 and not self._urgent and not self._background:
                self._free -= 1
                return
            turn = threading.Event()
            (self._urgent if urgent else self._background).append(turn)
        turn.wait()  # release() handed its slot to us

    def release(self) -> None:
        """Hand the slot to the next waiter (see the class docstring), or free it."""
        with self._lock:
            if self._urgent and not (self._background and self._run >= self._urgent_run):
                self._run = self._run + 1 if self._background else 0
                self._urgent.popleft().set()
            elif self._background:
                self._run = 0
                self._background.popleft().set()
            else:
                self._free += 1

    @property
    def waiting(self) -> int:
        """Number of threads waiting for a slot."""
        return len(self._urgent) + len(self._background)

    @property
    def waiting_urgent(self) -> int:
        """Number of urgent holders waiting for a slot (a measure of the interactive load)."""
        return len(self._urgent)

    def __enter__(self) -> FairSlots:
        self.acquire()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.release()


class _Urgent:
    """``with slots.urgent:`` takes a slot of ``slots`` with urgent priority."""

    def __init__(self, slots: FairSlots) -> None:
        self._slots = slots

    def __enter__(self) -> FairSlots:
        self._slots.acquire(urgent=True)
        return self._slots

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self._slots.release()


CPU_SLOTS = FairSlots(1)
"""Shared by every client's passes: ``with CPU_SLOTS.urgent:`` for the heat lane, ``with CPU_SLOTS:``
for background work."""
