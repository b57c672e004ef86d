"""What a feature of one client may use: the narrow interface between the controller and the
features built on it (tours, teaching tools, capture, the arm view).

Features receive a :class:`ClientContext` (the client's controller implements it) and never
import :mod:`app.controller`. They change the explorer's state only through
``ctx.session``'s methods; the panel and the views follow the session (its change
callbacks and the worker lanes' snapshots), so a feature never sets a panel widget.

:class:`ServerContext` is what a client's controller needs from the server-wide application
(:class:`app.server.App` implements it), so the controller does not import the server either.
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine, Mapping
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import viser

    from app import compute
    from app.samples import Sample
    from app.session import Session, Snapshot

Callback = Callable[[Any], None]
AsyncCallback = Callable[[Any], Coroutine[Any, Any, None]]


class ClientContext(Protocol):
    """One browser tab as its features see it.

    Attributes
    ----------
    session : the tab's state, the single source of truth (change it through its methods).
    client : the viser client (its GUI, scene and downloads).
    samples : the built-in samples by name.
    grid : the full C-space grid size.
    """

    @property
    def session(self) -> Session: ...

    @property
    def client(self) -> viser.ClientHandle: ...

    @property
    def samples(self) -> Mapping[str, Sample]: ...

    @property
    def grid(self) -> int: ...

    @property
    def result(self) -> compute.Result | None:
        """The latest published analysis (None before the first)."""
        ...

    def notify(self, title: str, body: str, color: str = "red", key: str | None = None, every: float = 0.0) -> None:
        """Show a notification (at most once per ``every`` seconds for a given ``key``)."""
        ...

    def report(self, where: str, exc: BaseException) -> None:
        """A failure as a notification and a log line (invalid contours as a short notice)."""
        ...

    def guard(self, fn: Callback) -> Callback:
        """``fn`` wrapped so that an exception is reported, never raised into viser."""
        ...

    def guard_async(self, fn: AsyncCallback) -> AsyncCallback:
        """The same guard for ``async`` callbacks."""
        ...

    def refresh(self) -> None:
        """Ask for a fast pass (heat map, contour, selection, panel) with the newest state."""
        ...

    def request_analysis(self) -> None:
        """Ask for a slow pass (curves, seeds, seed table, 3D views) with the newest state."""
        ...

    def select_seed(self, rank: int) -> None:
        """Select the seed of a given rank in the latest analysis."""
        ...

    def set_camera(self, which: str, *, zoom: float | None = None) -> None:
        """Point the camera at the main views ("top") or at the landscape and torus ("3d");
        ``zoom`` (top only): at a C-space window of that half side (a fraction of L) around the
        selected grasp."""
        ...


class ServerContext(Protocol):
    """What a client's controller needs from the server-wide application."""

    @property
    def samples(self) -> Mapping[str, Sample]: ...

    @property
    def start_sample(self) -> str: ...

    @property
    def grid(self) -> int: ...

    @property
    def coarse_grid(self) -> int: ...

    @property
    def coarse_analysis_grid(self) -> int: ...

    @property
    def presenter_key(self) -> str:
        """The key a tab types to present (printed on the server's console)."""
        ...

    def set_presenter(self, capp: Any, on: bool) -> None:
        """Make the client ``capp`` the presenter (or stop presenting)."""
        ...

    def set_follower(self, capp: Any, on: bool) -> None:
        """Let ``capp`` follow the presenter (or stop following)."""
        ...

    def is_follower(self, capp: Any) -> bool: ...

    def presenter_changed(self, capp: Any, snap: Snapshot) -> None:
        """After each of ``capp``'s passes: its followers mirror it if it presents."""
        ...
