"""Per-client state: the contour and its history, μ, the selection, the gripper, edit modes.

A :class:`Session` is plain Python (no viser) and the single owner of a tab's state: it
changes only through its methods, which emit the new :class:`Snapshot` to its subscribers
(the panel follows it); the compute workers read snapshots. Contours are immutable
``graspcore`` objects, so history entries and snapshots share them without copying.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.compute import check_contour
from app.editing import PolygonShape, nearest_edge, polygon_from_clicks
from app.views.layout import TableFrame
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.gripper import GripperModel

EditMode = Literal["drag", "insert", "delete", "draw", "polygon"]
Gripper = Literal["fingers", "plates", "thumb_pair"]
EDIT_MODES: tuple[EditMode, ...] = ("drag", "insert", "delete", "draw", "polygon")
GRIPPERS: tuple[Gripper, ...] = ("fingers", "plates", "thumb_pair")
MU_DEFAULT = 0.3
MU_MAX = 1.5
HISTORY_LIMIT = 200
SPACING_DEFAULT = 0.01  # the thumb-and-pair gripper's pair spacing d (metres of arc length)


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
    can_undo: bool = False
    can_redo: bool = False
    shape: PolygonShape | None = None  # the editable polygon the contour is built from, if any
    corner: int | None = None  # the polygon vertex whose fillet the radius control sets (None: all)
    disc_fingers: bool = False  # the analysis sees disc fingers of the gripper's radius (offset contour)
    finger_radius: float = 0.0  # that radius (metres) when disc_fingers, else 0: point fingers
    sizes: GripperModel = field(default_factory=GripperModel)
    tour: tuple[str, int] | None = None
    spacing: float = SPACING_DEFAULT  # the pair's spacing d (arc length, metres) of the thumb-and-pair gripper


@dataclass
class _Entry:
    contour: Contour
    frame: TableFrame
    name: str
    shape: PolygonShape | None = None


class Session:
    """Mutable per-client state, the single source of truth of one tab; thread-safe.

    The state changes only through the methods below. Each change bumps :attr:`version` and,
    once the outermost call returns (outside the lock), every callback registered with
    :meth:`subscribe` receives the new :class:`Snapshot`; attributes are read-only.

    Parameters
    ----------
    contour : the initial contour.
    name : its display name (a sample name or a file name).
    """

    def __init__(self, contour: Contour, name: str = "contour") -> None:
        self.lock = threading.RLock()
        self._contour = contour
        self._name = name
        self._mu = MU_DEFAULT
        self._gripper: Gripper = "fingers"
        self._sizes = GripperModel()  # finger sizes; the finger type is ``gripper``
        self._edit_mode: EditMode = "drag"
        self._selection: Selection | None = None
        self._options = ViewOptions()
        self._frame = TableFrame.fit(contour)
        self._version = 0
        self._document = 0
        self._auto_selected = -1  # the last document offered its automatic selection
        self._reset_to = _Entry(contour, self._frame, name)
        self._undo: list[_Entry] = []
        self._redo: list[_Entry] = []
        self._pick_u: float | None = None
        self._draw: list[tuple[float, float]] = []
        self._drag_start: _Entry | None = None
        self._shape: PolygonShape | None = None
        self._corner: int | None = None
        self._disc = False
        self._handles: NDArray[np.float64] | None = None
        self._inputs: list[float] = []
        self._tour: tuple[str, int] | None = None  # (tour title, step index) shown in the tours folder
        self._spacing = SPACING_DEFAULT
        self._depth = 0
        self._dirty = False
        self._observers: list[Callable[[Snapshot], None]] = []

    # ------------------------------------------------------------------ read-only state
    @property
    def contour(self) -> Contour:
        return self._contour

    @property
    def name(self) -> str:
        return self._name

    @property
    def mu(self) -> float:
        return self._mu

    @property
    def gripper(self) -> Gripper:
        return self._gripper

    @property
    def edit_mode(self) -> EditMode:
        return self._edit_mode

    @property
    def selection(self) -> Selection | None:
        return self._selection

    @property
    def options(self) -> ViewOptions:
        return self._options

    @property
    def frame(self) -> TableFrame:
        return self._frame

    @property
    def version(self) -> int:
        """Bumped by every change."""
        return self._version

    @property
    def document(self) -> int:
        """Bumped when a new document (a sample, an upload, a new table frame) replaces the old."""
        return self._document

    @property
    def shape(self) -> PolygonShape | None:
        """The editable polygon the contour is built from (None for other contours)."""
        return self._shape

    @property
    def tour(self) -> tuple[str, int] | None:
        """The guided tour shown and its step: (tour title, step index), or None."""
        return self._tour

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def gripper_model(self) -> GripperModel:
        """The gripper: the finger type of :attr:`gripper` with the sizes of :meth:`set_gripper_sizes`."""
        with self.lock:
            return replace(self._sizes, finger="plates" if self._gripper == "plates" else "thin")

    # ------------------------------------------------------------------ changes and their callbacks
    def subscribe(self, callback: Callable[[Snapshot], None]) -> None:
        """Call ``callback(snapshot)`` after every change (on the thread that made it, outside the lock)."""
        with self.lock:
            self._observers.append(callback)

    @contextmanager
    def _mutate(self) -> Iterator[None]:
        """Hold the lock for a change; the outermost one emits the new snapshot after releasing it."""
        emit: tuple[Snapshot, list[Callable[[Snapshot], None]]] | None = None
        with self.lock:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1
                if self._depth == 0 and self._dirty:
                    self._dirty = False
                    emit = (self.snapshot(), list(self._observers))
        if emit is not None:
            snap, observers = emit
            for callback in observers:
                callback(snap)

    def _changed(self) -> None:
        self._version += 1
        self._dirty = True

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
            handles = self._handles if self._handles is not None else self._base_handles()
            radius = self._sizes.radius if self._disc and self._gripper == "fingers" else 0.0
            return Snapshot(
                version=self._version,
                contour=self._contour,
                name=self._name,
                frame=self._frame,
                mu=self._mu,
                selection=self._selection,
                pick_u=self._pick_u,
                gripper=self._gripper,
                edit_mode=self._edit_mode,
                draw_points=tuple(self._draw),
                dragging=self._drag_start is not None,
                handles=np.array(handles, dtype=np.float64),
                options=self._options,
                document=self._document,
                can_undo=bool(self._undo),
                can_redo=bool(self._redo),
                shape=self._shape,
                corner=self._corner,
                disc_fingers=self._disc,
                finger_radius=float(radius),
                sizes=self._sizes,
                tour=self._tour,
                spacing=self._spacing,
            )

    def _base_handles(self) -> NDArray[np.float64]:
        """The draggable points of the contour: polygon vertices, B-spline control points, or
        none (a piecewise contour that is no editable polygon)."""
        if self._shape is not None:
            return np.asarray(self._shape.vertices)
        if self._contour.control_points is None:
            return np.zeros((0, 2))
        return np.asarray(self._contour.control_points)

    # ------------------------------------------------------------------ documents and history
    def _entry(self) -> _Entry:
        return _Entry(self._contour, self._frame, self._name, self._shape)

    def _restore(self, e: _Entry) -> None:
        if e.frame != self._frame:
            self._document += 1
        self._contour, self._frame, self._name = e.contour, e.frame, e.name
        self._set_shape(e.shape)
        self._handles = None
        self._pick_u = None

    def _push_undo(self, e: _Entry) -> None:
        self._undo.append(e)
        del self._undo[:-HISTORY_LIMIT]
        self._redo.clear()

    def _set_shape(self, shape: PolygonShape | None) -> None:
        self._shape = shape
        if shape is None or (self._corner is not None and self._corner >= shape.n_vertices):
            self._corner = None

    def load(
        self,
        contour: Contour,
        name: str,
        *,
        frame: TableFrame | None = None,
        auto_select: bool = True,
        shape: PolygonShape | None = None,
    ) -> None:
        """Replace the contour with a new document (a sample or an upload); undoable. Raises
        ContourError (and changes nothing) if graspcore cannot analyse it.

        ``frame``: where the document sits on the table (default: fitted to the contour).
        ``auto_select=False``: the caller chooses the selection, the new document's most stable
        seed is not selected for it (see :meth:`auto_select`).
        ``shape``: the editable polygon ``contour`` was built from (its vertices become the handles).
        """
        check_contour(contour)
        with self._mutate():
            self._push_undo(self._entry())
            self._contour, self._name = contour, name
            self._set_shape(shape)
            self._frame = TableFrame.fit(contour) if frame is None else frame
            self._reset_to = _Entry(contour, self._frame, name, shape)
            self._selection = None
            self._pick_u = None
            self._draw.clear()
            self._handles = None
            self._document += 1
            if not auto_select:
                self._auto_selected = self._document
            self._changed()

    def apply(self, contour: Contour, shape: PolygonShape | None = None) -> None:
        """Replace the contour by an edit of it (same document); undoable. Raises ContourError
        (and changes nothing) if graspcore cannot analyse it. ``shape``: the editable polygon
        ``contour`` is built from (None: it is no polygon)."""
        check_contour(contour)
        with self._mutate():
            self._push_undo(self._entry())
            self._contour = contour
            self._set_shape(shape)
            self._handles = None
            self._changed()

    def replace(self, contour: Contour, name: str | None = None) -> None:
        """Replace the contour without an undo entry, keeping the document and its table frame
        (a live preview, e.g. a morph blend while its slider moves). Raises ContourError (and
        changes nothing) if graspcore cannot analyse it."""
        check_contour(contour)
        with self._mutate():
            self._contour = contour
            self._set_shape(None)
            if name is not None:
                self._name = name
            self._handles = None
            self._changed()

    def undo(self) -> bool:
        """Step back in the history; False if there is nothing to undo."""
        with self._mutate():
            if not self._undo:
                return False
            self._redo.append(self._entry())
            self._restore(self._undo.pop())
            self._changed()
            return True

    def redo(self) -> bool:
        """Step forward in the history; False if there is nothing to redo."""
        with self._mutate():
            if not self._redo:
                return False
            self._undo.append(self._entry())
            self._restore(self._redo.pop())
            self._changed()
            return True

    def reset(self) -> None:
        """Back to the document as loaded (undoable)."""
        with self._mutate():
            self._push_undo(self._entry())
            self._restore(self._reset_to)
            self._selection = None
            self._draw.clear()
            self._changed()

    # ------------------------------------------------------------------ dragging control points
    def begin_drag(self) -> None:
        """A control-point drag starts: remember the shape to return to on undo."""
        with self._mutate():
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
        with self._mutate():
            if self._drag_start is None:
                self._drag_start = self._entry()
            base = self._handles if self._handles is not None else self._base_handles()
            pts = np.array(base, dtype=np.float64)
            if not 0 <= index < pts.shape[0]:
                return ContourError(f"there is no control point {index}")
            pts[index] = np.asarray(point, dtype=np.float64)
            self._handles = pts
            self._changed()
            try:
                if self._shape is not None:  # a polygon: move the vertex, edges stay straight
                    shape = PolygonShape.build(pts, self._shape.radii)
                    self._contour = check_contour(shape.contour)
                    self._shape = shape
                    return None
                contour = check_contour(Contour.from_control_points(pts, self._contour.degree))
            except ContourError as exc:
                return exc
            self._contour = contour
            return None

    def end_drag(self) -> bool:
        """The drag ends; returns False if the final pointer position was invalid (the handles
        snap back to the last good contour)."""
        with self._mutate():
            start, self._drag_start = self._drag_start, None
            handles, self._handles = self._handles, None
            ok = handles is None or np.array_equal(handles, self._base_handles())
            if start is not None and start.contour is not self._contour:
                self._push_undo(start)
            self._changed()
            return ok

    # ------------------------------------------------------------------ inserting, deleting, drawing
    def insert_point(self, point: ArrayLike) -> None:
        """Insert a control point at ``point`` on the nearest control-polygon edge (raises ContourError)."""
        p = np.asarray(point, dtype=np.float64)
        with self._mutate():
            if self._shape is not None:
                shape = self._shape.inserted(p)
                self.apply(shape.contour, shape)
                return
            if self._contour.control_points is None:
                raise ContourError("this contour has no control points to edit")
            pts = np.asarray(self._contour.control_points)
            new = np.insert(pts, nearest_edge(pts, p) + 1, p, axis=0)
            self.apply(Contour.from_control_points(new, self._contour.degree))

    def delete_point(self, index: int) -> None:
        """Delete control point ``index`` (raises ContourError if the result is invalid)."""
        with self._mutate():
            if self._shape is not None:
                shape = self._shape.deleted(index)
                self.apply(shape.contour, shape)
                return
            if self._contour.control_points is None:
                raise ContourError("this contour has no control points to edit")
            pts = np.asarray(self._contour.control_points)
            k = self._contour.degree
            if pts.shape[0] <= k + 1:
                raise ContourError(f"a degree-{k} contour needs at least {k + 1} control points")
            self.apply(Contour.from_control_points(np.delete(pts, index, axis=0), k))

    def draw_add(self, point: ArrayLike) -> None:
        """Add a control point to the contour being drawn (object coordinates)."""
        p = np.asarray(point, dtype=np.float64)
        with self._mutate():
            self._draw.append((float(p[0]), float(p[1])))
            self._changed()

    def draw_finish(self) -> None:
        """Turn the drawn points into the contour (raises ContourError; the drawing is kept then)."""
        with self._mutate():
            pts = np.array(self._draw, dtype=np.float64).reshape(-1, 2)
            contour = Contour.from_control_points(pts, self._contour.degree or 3)  # a piecewise one has none
            self._draw.clear()
            self._selection = None
            self.apply(contour)
            self._name = "drawing"  # no longer the sample it was drawn over (undo restores that name)
            self._changed()

    def draw_close_polygon(self) -> PolygonShape:
        """Turn the clicked vertices into the contour, an exact polygon (undoable). Raises
        ContourError with one line if they make no valid polygon; nothing changes then (the
        drawing is kept, to be finished or cancelled)."""
        with self._mutate():
            shape = polygon_from_clicks(np.array(self._draw, dtype=np.float64).reshape(-1, 2))
            check_contour(shape.contour)
            self._draw.clear()
            self._selection = None
            self.apply(shape.contour, shape)
            self._corner = None
            self._name = "polygon"  # no longer the sample it was drawn over (undo restores that name)
            self._changed()
            return shape

    def select_corner(self, index: int | None) -> None:
        """Choose the polygon vertex whose fillet :meth:`set_fillet` sets (None: every vertex)."""
        with self._mutate():
            shape = self._shape
            value = None if shape is None or index is None or not 0 <= index < shape.n_vertices else int(index)
            if value != self._corner:
                self._corner = value
                self._changed()

    def set_fillet(self, radius: float) -> bool:
        """Set the fillet radius (metres) of the selected polygon corner, or of every corner if
        none is selected; undoable. False if nothing changes; raises ContourError (changing
        nothing) if the contour is no polygon or the fillet does not fit."""
        with self._mutate():
            shape = self._shape
            if shape is None:
                raise ContourError("only a polygon's corners can be filleted: draw one with Draw polygon")
            i = self._corner
            current = shape.radii if i is None else shape.radii[i : i + 1]
            if np.all(current == float(radius)):
                return False
            new = shape.with_radius(i, radius)
            self.apply(new.contour, new)
            return True

    def set_disc_fingers(self, on: bool) -> None:
        """Analyse disc fingers of the gripper's radius (centres on the offset, judged at their contacts)."""
        with self._mutate():
            if bool(on) != self._disc:
                self._disc = bool(on)
                self._changed()

    def draw_cancel(self) -> None:
        with self._mutate():
            self._draw.clear()
            self._changed()

    # ------------------------------------------------------------------ view state
    def set_mu(self, mu: float) -> None:
        """Set μ (clipped to [0, MU_MAX]); setting the current value changes nothing."""
        value = float(np.clip(mu, 0.0, MU_MAX))
        with self._mutate():
            if value != self._mu:
                self._mu = value
                self._changed()

    def set_gripper(self, gripper: Gripper) -> None:
        if gripper not in GRIPPERS:
            raise ValueError(f"unknown gripper {gripper!r}")
        with self._mutate():
            if gripper != self._gripper:
                self._gripper = gripper
                self._changed()

    def set_spacing(self, spacing: float) -> None:
        """Set the thumb-and-pair gripper's pair spacing d (arc length, metres; ContourError
        unless finite and >= 0: the map refuses d >= L/2 with its own message)."""
        d = float(spacing)
        if not np.isfinite(d) or d < 0:
            raise ContourError("the pair's spacing must be a finite length >= 0")
        with self._mutate():
            if d != self._spacing:
                self._spacing = d
                self._changed()

    def set_gripper_sizes(self, **sizes: float) -> None:
        """Set finger sizes of the gripper (fields of :class:`graspcore.gripper.GripperModel`, metres)."""
        with self._mutate():
            new = replace(self._sizes, **sizes)
            if new != self._sizes:
                self._sizes = new
                self._changed()

    def set_edit_mode(self, mode: EditMode) -> None:
        if mode not in EDIT_MODES:
            raise ValueError(f"unknown edit mode {mode!r}")
        with self._mutate():
            if mode != self._edit_mode or mode not in ("draw", "polygon"):
                self._draw.clear()  # a half-drawn outline stays only while its drawing mode does
            self._edit_mode = mode
            self._pick_u = None
            self._changed()

    def set_options(self, **changes: bool) -> None:
        """Change view toggles (fields of :class:`ViewOptions`); the current values change nothing."""
        with self._mutate():
            new = replace(self._options, **changes)
            if new != self._options:
                self._options = new
                self._changed()

    def set_tour(self, title: str | None, step: int = 0) -> None:
        """Show guided tour ``title`` at step ``step`` (None: no tour). Only the position: the
        teaching tools apply the step's shape, μ and views through the other methods."""
        tour = None if title is None else (str(title), int(step))
        with self._mutate():
            if tour != self._tour:
                self._tour = tour
                self._changed()

    def select(self, selection: Selection | None) -> None:
        with self._mutate():
            self._selection = selection
            self._pick_u = None
            self._changed()

    def follow_selection(self, old: Selection, new: Selection) -> bool:
        """Replace the selection ``old`` by ``new`` (the same seed on a changed shape); False, and
        nothing changes, if the selection is no longer ``old``."""
        with self._mutate():
            if self._selection != old:
                return False
            self._selection = new
            self._changed()
            return True

    def auto_select(self, document: int, selection: Selection | None) -> bool:
        """Once per document: select ``selection`` (its most stable seed) if nothing is selected.

        Returns True if it was selected. Later calls for the same document, calls for a
        document that is no longer current and documents loaded with ``auto_select=False``
        change nothing.
        """
        with self._mutate():
            if document == self._auto_selected:
                return False
            self._auto_selected = document
            if selection is None or self._selection is not None or self._document != document:
                return False
            self._selection = selection
            self._pick_u = None
            self._changed()
            return True

    def pick_contact(self, u: float) -> Selection | None:
        """One click on the contour: the first picks finger 1, the second completes the grasp."""
        with self._mutate():
            if self._pick_u is None:
                self._pick_u = float(u)
                self._changed()
                return None
            sel = Selection(u=(self._pick_u, float(u)), source="contour")
            self.select(sel)
            return sel

    def mirror(self, other: Snapshot) -> None:
        """Follow a presenter: take the whole view of its snapshot (contour, μ, selection, the
        gripper and its sizes, the view toggles, the edit mode with a drawing or a first contact
        in progress, and the tour step). The history stays this session's own."""
        with self._mutate():
            if other.frame != self._frame:
                self._document += 1
            self._contour, self._frame, self._name = other.contour, other.frame, other.name
            self._set_shape(other.shape)
            self._corner = other.corner
            self._mu, self._selection, self._gripper = other.mu, other.selection, other.gripper
            self._disc = other.disc_fingers
            self._sizes, self._options, self._tour = other.sizes, other.options, other.tour
            self._spacing = other.spacing
            self._edit_mode, self._pick_u = other.edit_mode, other.pick_u
            self._draw = list(other.draw_points)
            self._handles = None if not other.dragging else np.array(other.handles)
            self._auto_selected = self._document  # the presenter chose the selection: none of our own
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
