"""Per-client state: the contour and its history, μ, the selection, the gripper, edit modes.

A :class:`Session` is plain Python (no viser): callbacks mutate it under its lock, the
compute worker reads an immutable :class:`Snapshot` of it. Contours are immutable
``graspcore`` objects, so history entries and snapshots share them without copying.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.compute import check_contour
from app.views.layout import TableFrame
from graspcore.contour import Contour
from graspcore.errors import ContourError

EditMode = Literal["drag", "insert", "delete", "draw"]
Gripper = Literal["fingers", "plates"]
EDIT_MODES: tuple[EditMode, ...] = ("drag", "insert", "delete", "draw")
GRIPPERS: tuple[Gripper, ...] = ("fingers", "plates")
MU_DEFAULT = 0.3
MU_MAX = 1.5
HISTORY_LIMIT = 200


@dataclass(frozen=True)
class Selection:
    """A selected grasp, held by spline parameters so it follows the shape while editing.

    Attributes
    ----------
    u : spline parameters of fingers 1 and 2.
    source : where it was picked: "seed", "cspace", "contour".
    seed_rank : the seed's rank when picked from a seed (None otherwise).
    """

    u: tuple[float, float]
    source: str
    seed_rank: int | None = None


@dataclass(frozen=True)
class ViewOptions:
    """What the scene shows (view state only)."""

    curves: bool = True
    seeds: bool = True
    hull: bool = True
    control_polygon: bool = True
    landscape: bool = False
    torus: bool = False


@dataclass(frozen=True)
class Snapshot:
    """An immutable copy of the session state for one compute/publish pass."""

    version: int
    contour: Contour
    name: str
    frame: TableFrame
    mu: float
    selection: Selection | None
    pick_u: float | None
    gripper: Gripper
    edit_mode: EditMode
    draw_points: tuple[tuple[float, float], ...]
    dragging: bool
    handles: NDArray[np.float64]
    options: ViewOptions
    document: int


@dataclass
class _Entry:
    contour: Contour
    frame: TableFrame
    name: str


@dataclass
class Session:
    """Mutable per-client state; all methods are thread-safe.

    Parameters
    ----------
    contour : the initial contour.
    name : its display name (a sample name or a file name).
    """

    contour: Contour
    name: str = "contour"
    mu: float = MU_DEFAULT
    gripper: Gripper = "fingers"
    edit_mode: EditMode = "drag"
    selection: Selection | None = None
    options: ViewOptions = field(default_factory=ViewOptions)
    frame: TableFrame = field(init=False)
    version: int = field(init=False, default=0)
    document: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        self.lock = threading.RLock()
        self.frame = TableFrame.fit(self.contour)
        self._reset_to = _Entry(self.contour, self.frame, self.name)
        self._undo: list[_Entry] = []
        self._redo: list[_Entry] = []
        self._pick_u: float | None = None
        self._draw: list[tuple[float, float]] = []
        self._drag_start: _Entry | None = None
        self._handles: NDArray[np.float64] | None = None
        self._inputs: list[float] = []

    # ------------------------------------------------------------------ bookkeeping
    def _changed(self) -> None:
        self.version += 1

    def note_input(self, t: float | None = None) -> None:
        """Record the arrival time of an input message (for latency accounting)."""
        with self.lock:
            self._inputs.append(time.perf_counter() if t is None else t)

    def take_inputs(self) -> list[float]:
        """Arrival times recorded since the last call (oldest first)."""
        with self.lock:
            out, self._inputs = self._inputs, []
            return out

    def snapshot(self) -> Snapshot:
        """Immutable copy of the current state."""
        with self.lock:
            handles = self._handles if self._handles is not None else np.asarray(self.contour.control_points)
            return Snapshot(
                version=self.version,
                contour=self.contour,
                name=self.name,
                frame=self.frame,
                mu=self.mu,
                selection=self.selection,
                pick_u=self._pick_u,
                gripper=self.gripper,
                edit_mode=self.edit_mode,
                draw_points=tuple(self._draw),
                dragging=self._drag_start is not None,
                handles=np.array(handles, dtype=np.float64),
                options=self.options,
                document=self.document,
            )

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    # ------------------------------------------------------------------ documents and history
    def _entry(self) -> _Entry:
        return _Entry(self.contour, self.frame, self.name)

    def _restore(self, e: _Entry) -> None:
        if e.frame != self.frame:
            self.document += 1
        self.contour, self.frame, self.name = e.contour, e.frame, e.name
        self._handles = None
        self._pick_u = None

    def _push_undo(self, e: _Entry) -> None:
        self._undo.append(e)
        del self._undo[:-HISTORY_LIMIT]
        self._redo.clear()

    def load(self, contour: Contour, name: str) -> None:
        """Replace the contour with a new document (a sample or an upload); undoable. Raises
        ContourError (and changes nothing) if graspcore cannot analyse it."""
        check_contour(contour)
        with self.lock:
            self._push_undo(self._entry())
            self.contour, self.name = contour, name
            self.frame = TableFrame.fit(contour)
            self._reset_to = _Entry(contour, self.frame, name)
            self.selection = None
            self._pick_u = None
            self._draw.clear()
            self._handles = None
            self.document += 1
            self._changed()

    def apply(self, contour: Contour) -> None:
        """Replace the contour by an edit of it (same document); undoable. Raises ContourError
        (and changes nothing) if graspcore cannot analyse it."""
        check_contour(contour)
        with self.lock:
            self._push_undo(self._entry())
            self.contour = contour
            self._handles = None
            self._changed()

    def replace(self, contour: Contour, name: str | None = None) -> None:
        """Replace the contour without an undo entry, keeping the document and its table frame
        (a live preview, e.g. a morph blend while its slider moves). Raises ContourError (and
        changes nothing) if graspcore cannot analyse it."""
        check_contour(contour)
        with self.lock:
            self.contour = contour
            if name is not None:
                self.name = name
            self._handles = None
            self._changed()

    def undo(self) -> bool:
        """Step back in the history; False if there is nothing to undo."""
        with self.lock:
            if not self._undo:
                return False
            self._redo.append(self._entry())
            self._restore(self._undo.pop())
            self._changed()
            return True

    def redo(self) -> bool:
        """Step forward in the history; False if there is nothing to redo."""
        with self.lock:
            if not self._redo:
                return False
            self._undo.append(self._entry())
            self._restore(self._redo.pop())
            self._changed()
            return True

    def reset(self) -> None:
        """Back to the document as loaded (undoable)."""
        with self.lock:
            self._push_undo(self._entry())
            self._restore(self._reset_to)
            self.selection = None
            self._draw.clear()
            self._changed()

    # ------------------------------------------------------------------ dragging control points
    def begin_drag(self) -> None:
        """A control-point drag starts: remember the shape to return to on undo."""
        with self.lock:
            if self._drag_start is None:
                self._drag_start = self._entry()
            self._changed()

    def drag_to(self, index: int, point: ArrayLike) -> ContourError | None:
        """Move control point ``index`` to ``point`` (object coordinates) during a drag.

        Returns
        -------
        None if the new shape is valid (it becomes the contour), else the error; the last
        good contour stays and only the handle follows the pointer.
        """
        with self.lock:
            if self._drag_start is None:
                self._drag_start = self._entry()
            base = self._handles if self._handles is not None else np.asarray(self.contour.control_points)
            pts = np.array(base, dtype=np.float64)
            if not 0 <= index < pts.shape[0]:
                return ContourError(f"there is no control point {index}")
            pts[index] = np.asarray(point, dtype=np.float64)
            self._handles = pts
            self._changed()
            try:
                contour = check_contour(Contour.from_control_points(pts, self.contour.degree))
            except ContourError as exc:
                return exc
            self.contour = contour
            return None

    def end_drag(self) -> bool:
        """The drag ends; returns False if the final pointer position was invalid (the handles
        snap back to the last good contour)."""
        with self.lock:
            start, self._drag_start = self._drag_start, None
            handles, self._handles = self._handles, None
            ok = handles is None or np.array_equal(handles, np.asarray(self.contour.control_points))
            if start is not None and start.contour is not self.contour:
                self._push_undo(start)
            self._changed()
            return ok

    # ------------------------------------------------------------------ inserting, deleting, drawing
    def insert_point(self, point: ArrayLike) -> None:
        """Insert a control point at ``point`` on the nearest control-polygon edge (raises ContourError)."""
        p = np.asarray(point, dtype=np.float64)
        with self.lock:
            pts = np.asarray(self.contour.control_points)
            a, b = pts, np.roll(pts, -1, axis=0)
            ab = b - a
            t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
            dist = np.hypot(*(a + t[:, None] * ab - p).T)
            i = int(np.argmin(dist))
            new = np.insert(pts, i + 1, p, axis=0)
            self.apply(Contour.from_control_points(new, self.contour.degree))

    def delete_point(self, index: int) -> None:
        """Delete control point ``index`` (raises ContourError if the result is invalid)."""
        with self.lock:
            pts = np.asarray(self.contour.control_points)
            if pts.shape[0] <= self.contour.degree + 1:
                raise ContourError(
                    f"a degree-{self.contour.degree} contour needs at least {self.contour.degree + 1} control points"
                )
            self.apply(Contour.from_control_points(np.delete(pts, index, axis=0), self.contour.degree))

    def draw_add(self, point: ArrayLike) -> None:
        """Add a control point to the contour being drawn (object coordinates)."""
        p = np.asarray(point, dtype=np.float64)
        with self.lock:
            self._draw.append((float(p[0]), float(p[1])))
            self._changed()

    def draw_finish(self) -> None:
        """Turn the drawn points into the contour (raises ContourError; the drawing is kept then)."""
        with self.lock:
            pts = np.array(self._draw, dtype=np.float64).reshape(-1, 2)
            contour = Contour.from_control_points(pts, self.contour.degree)
            self._draw.clear()
            self.selection = None
            self.apply(contour)
            self.name = "drawing"  # no longer the sample it was drawn over (undo restores that name)
            self._changed()

    def draw_cancel(self) -> None:
        with self.lock:
            self._draw.clear()
            self._changed()

    # ------------------------------------------------------------------ view state
    def set_mu(self, mu: float) -> None:
        with self.lock:
            self.mu = float(np.clip(mu, 0.0, MU_MAX))
            self._changed()

    def set_gripper(self, gripper: Gripper) -> None:
        if gripper not in GRIPPERS:
            raise ValueError(f"unknown gripper {gripper!r}")
        with self.lock:
            self.gripper = gripper
            self._changed()

    def set_edit_mode(self, mode: EditMode) -> None:
        if mode not in EDIT_MODES:
            raise ValueError(f"unknown edit mode {mode!r}")
        with self.lock:
            self.edit_mode = mode
            if mode != "draw":
                self._draw.clear()
            self._pick_u = None
            self._changed()

    def set_options(self, **changes: bool) -> None:
        with self.lock:
            self.options = replace(self.options, **changes)
            self._changed()

    def select(self, selection: Selection | None) -> None:
        with self.lock:
            self.selection = selection
            self._pick_u = None
            self._changed()

    def pick_contact(self, u: float) -> Selection | None:
        """One click on the contour: the first picks finger 1, the second completes the grasp."""
        with self.lock:
            if self._pick_u is None:
                self._pick_u = float(u)
                self._changed()
                return None
            sel = Selection(u=(self._pick_u, float(u)), source="contour")
            self.select(sel)
            return sel

    def mirror(self, other: Snapshot) -> None:
        """Follow a presenter: take its contour, μ, selection and gripper."""
        with self.lock:
            if other.frame != self.frame:
                self.document += 1
            self.contour, self.frame, self.name = other.contour, other.frame, other.name
            self.mu, self.selection, self.gripper = other.mu, other.selection, other.gripper
            self._handles = None if not other.dragging else np.array(other.handles)
            self._changed()


def nearest_index(points: ArrayLike, q: ArrayLike, radius: float) -> int | None:
    """Index of the point (m, 2) nearest to ``q`` within ``radius``, else None."""
    p = np.asarray(points, dtype=np.float64)
    if p.size == 0:
        return None
    d = np.hypot(*(p - np.asarray(q, dtype=np.float64)).T)
    i = int(np.argmin(d))
    return i if d[i] <= radius else None


def as_points(values: Sequence[Sequence[float]]) -> NDArray[np.float64]:
    """Helper: a list of pairs as an (m, 2) float array."""
    return np.array(values, dtype=np.float64).reshape(-1, 2)
