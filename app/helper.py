"""One helper process that runs calls for the app, and that can be stopped at any moment.

The parent holds only its own end of a socket pair, so a helper that dies, even in the middle
of sending a result, shows up as end-of-file: the caller gets :class:`HelperDiedError`, and no
thread of the parent is left waiting. The helper is a daemon process, which multiprocessing
terminates when the parent exits. A helper stopped on a timeout therefore never keeps the
server (or a test run) from exiting.

``concurrent.futures.ProcessPoolExecutor`` was used before, and it did not do this. When its
worker was killed on a timeout while it was sending a result, the pool's manager thread stayed
blocked in ``recv`` for good, and the interpreter waited for that thread at exit (3 hangs in 15
runs of a 10-20 ms timeout on a 512 grid; see tests/app/test_helper.py).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from multiprocessing.connection import Connection
from typing import Any


class HelperDiedError(RuntimeError):
    """The helper exited, could not start, or was stopped."""


class HelperTimeoutError(TimeoutError):
    """A call did not finish in time. If it was running in the helper, the helper has been
    stopped; if it was still waiting behind other callers, the helper is left as it is."""


def _serve(conn: Connection, initializer: Callable[[], None] | None) -> None:
    """The helper's loop: one ``(fn, args)`` in, one ``(ok, value)`` out, until end-of-file."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent stops us
    if initializer is not None:
        with contextlib.suppress(Exception):  # an optimisation: a failure shows up in the first call
            initializer()
    while True:
        try:
            fn, args = conn.recv()
        except (EOFError, OSError):  # the parent closed its end or died
            return
        try:
            reply: tuple[bool, Any] = (True, fn(*args))
        except Exception as exc:
            reply = (False, exc)
        try:
            conn.send(reply)
        except (OSError, ValueError):
            return
        except Exception as exc:  # the result or the exception would not pickle
            with contextlib.suppress(OSError, ValueError):
                conn.send((False, RuntimeError(f"the helper's reply could not be sent: {exc}")))


@contextlib.contextmanager
def _main_not_reimported() -> Iterator[None]:
    """Hide the main script from ``spawn`` while the helper starts.

    The helper needs only the module of the function it runs; without this, a script that
    starts the app outside an ``if __name__ == "__main__":`` guard would be re-run by the
    child and kill it.
    """
    main = sys.modules.get("__main__")
    saved = {k: main.__dict__[k] for k in ("__file__", "__spec__") if main is not None and k in main.__dict__}
    try:
        if main is not None:
            main.__dict__.pop("__file__", None)
            main.__dict__["__spec__"] = None
        yield
    finally:
        if main is not None:
            main.__dict__.pop("__spec__", None)
            main.__dict__.update(saved)


_START_LOCK = threading.Lock()  # spawning edits __main__ for a moment (see _main_not_reimported)


class Helper:
    """A spawned daemon process running one call at a time; callers queue on a lock.

    Parameters
    ----------
    initializer
        Run in the helper once, before its first call (a module-level function).
    name
        The process name.
    """

    def __init__(self, initializer: Callable[[], None] | None = None, name: str = "helper") -> None:
        ctx = multiprocessing.get_context("spawn")
        parent, child = ctx.Pipe(duplex=True)
        self._conn = parent
        self._lock = threading.Lock()  # one call in flight: requests and replies pair up in order
        self._stopped = False
        proc = ctx.Process(target=_serve, args=(child, initializer), name=name, daemon=True)
        try:
            with _START_LOCK, _main_not_reimported():
                proc.start()
        except Exception as exc:
            parent.close()
            raise HelperDiedError(f"the helper process could not start: {exc}") from exc
        finally:
            child.close()  # else the parent would hold the child's end open and never see EOF
        self._proc = proc

    @property
    def pid(self) -> int | None:
        """The helper's process id."""
        return self._proc.pid

    @property
    def alive(self) -> bool:
        """Whether the helper runs and has not been stopped."""
        return not self._stopped and self._proc.is_alive()

    def call(self, fn: Callable[..., Any], *args: Any, timeout: float) -> Any:
        """Run ``fn(*args)`` in the helper and return its result, or raise what it raised.

        ``timeout`` (seconds) counts the wait behind other callers too. Raises
        :class:`HelperTimeoutError` past it; if the helper was already running this call, it
        is stopped (its late reply would answer the next call). :class:`HelperDiedError` if
        the helper is gone.
        """
        deadline = time.monotonic() + timeout
        if not self._lock.acquire(timeout=max(timeout, 0.0)):
            raise HelperTimeoutError(f"the helper stayed busy with other calls for {timeout:g} s")
        try:
            if self._stopped:
                raise HelperDiedError("the helper process was stopped")
            ok: bool = False
            value: Any = None
            try:
                self._conn.send((fn, args))
                answered = self._conn.poll(max(deadline - time.monotonic(), 0.0))
                if answered:
                    ok, value = self._conn.recv()
                else:
                    self._stopped = True  # before the lock is released: no call may follow this one
            except (EOFError, OSError) as exc:
                self._stopped = True
                self._conn.close()
                raise HelperDiedError(f"the helper process exited (code {self._proc.exitcode})") from exc
        finally:
            self._lock.release()
        if not answered:
            self.stop(wait=0.0)
            raise HelperTimeoutError(f"the helper did not answer in {timeout:g} s and was stopped")
        if not ok:
            raise value
        return value

    def stop(self, wait: float = 2.0) -> None:
        """Stop the helper: end-of-file, then after ``wait`` s SIGTERM, then SIGKILL.

        Safe from any thread, at any time, more than once. A call waiting for its reply gets
        :class:`HelperDiedError` (the helper's end of the socket closes when it dies).
        """
        self._stopped = True
        if self._lock.acquire(blocking=False):  # no call in flight: EOF ends the helper's loop
            try:
                self._conn.close()
            finally:
                self._lock.release()
            self._proc.join(wait)
        for end in (self._proc.terminate, self._proc.kill):
            if not self._proc.is_alive():
                break
            end()
            self._proc.join(1.0)
