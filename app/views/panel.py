"""The control panel: sample and editing controls, import/export, the μ slider, the grasp
readout, the seed table, the gripper and jaw plot, view toggles and presenter mode.

The panel only builds widgets and formats text; the controller attaches the callbacks. Its
inputs follow the session: :meth:`Panel.show_state` sets them from each snapshot the session
emits, and the callbacks read them with :meth:`Panel.read`, so a value the session already
holds is never sent back to it (and a change made elsewhere, e.g. by a tour, reaches the panel).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Container, Sequence
from typing import Any

import numpy as np
import viser
import viser.uplot as uplot

from app.session import MU_DEFAULT, MU_MAX, SPACING_DEFAULT, Snapshot
from app.three import SPACING_MAX_MM, spacing_max_mm
from app.views.legend import SEED_KINDS_NOTE, legend_markdown
from graspcore.heal import DEFAULT_HEAL

EDIT_LABELS = {
    "drag": "Drag points",
    "insert": "Insert point",
    "delete": "Delete point",
    "draw": "Draw new",
    "polygon": "Draw polygon",
}
GRIPPER_LABELS = {"fingers": "Thin fingers", "plates": "Parallel plates", "thumb_pair": "Thumb and pair"}
SORT_LABELS = (
    "Widest safe range first", "Lowest S first", "By type", "Largest ε first", "Highest p_hold first",
)  # what each sorts by; ε and p_hold at the session's μ (graspcore.quality)  # fmt: skip
SHADE_LABELS = ("friction S", "quality ε (L1) at μ")  # what the C-space heat map shows
# view option (app.session.ViewOptions) -> its checkbox
VIEW_BOXES = {
    "curves": "show_curves",
    "seeds": "show_seeds",
    "hull": "show_hull",
    "control_polygon": "show_polygon",
    "landscape": "show_landscape",
    "torus": "show_torus",
}
MAX_SEED_ROWS = 24
CORNER_SLIDER_MM = 20.0  # the fillet slider's range until a polygon sets it
HELP = (
    "**grasp-explorer** — two-finger grasps after Blake (1992).  \n"
    "Left: the object. Right: its C-space (finger 1 along *s₁*, finger 2 along *s₂*).  \n"
    "Select a grasp: click a seed marker or the heat map, or click two points on the contour."
)


class Panel:
    """Widgets of one client's control panel (see the module docstring)."""

    def __init__(self, gui: viser.GuiApi, samples: Sequence[str], sample: str) -> None:
        self.gui = gui
        gui.add_markdown(HELP)
        self.status = gui.add_markdown("_computing…_")
        with gui.add_folder("Friction and grasp"):
            self.mu = gui.add_slider("Friction μ", min=0.0, max=MU_MAX, step=0.01, initial_value=MU_DEFAULT)
            self.shade = gui.add_dropdown("C-space shows", SHADE_LABELS, initial_value=SHADE_LABELS[0])
            self.regions = gui.add_markdown("")
            self.readout = gui.add_markdown("_No grasp selected._")
            self.clear_selection = gui.add_button("Clear selection", disabled=True)
        self.seed_folder = gui.add_folder("Seeds")
        with self.seed_folder:
            self.sort = gui.add_dropdown("Sort seeds", SORT_LABELS, initial_value=SORT_LABELS[0])
            self.seed_note = gui.add_markdown("")
            self.seed_kinds = gui.add_markdown(SEED_KINDS_NOTE)
        with gui.add_folder("Legend", expand_by_default=False):
            self.legend = gui.add_markdown(legend_markdown())
        self.seed_rows: list[viser.GuiButtonHandle] = []
        self.seed_row_notes: list[viser.GuiMarkdownHandle] = []  # a row's reason, under its button
        with gui.add_folder("Shape"):
            names = list(samples) or [sample]
            self.sample = gui.add_dropdown("Sample", names, initial_value=sample if sample in names else names[0])
            self.edit_mode = gui.add_dropdown(
                "Edit mode", tuple(EDIT_LABELS.values()), initial_value=EDIT_LABELS["drag"]
            )
            self.edit_hint = gui.add_markdown(edit_hint("drag"))
            self.finish_draw = gui.add_button("Finish drawing", visible=False)
            self.close_polygon = gui.add_button("Close polygon", visible=False)
            self.cancel_draw = gui.add_button("Cancel drawing", visible=False)
            # a polygon's corners: one fillet radius for the selected corner, or for all of them
            self.corner_folder = gui.add_folder("Polygon corners", visible=False)
            with self.corner_folder:
                self.corner_note = gui.add_markdown("")
                self.corner_radius = gui.add_slider(
                    "Fillet radius (mm)", min=0.0, max=CORNER_SLIDER_MM, step=0.1, initial_value=0.0
                )
                self.all_corners = gui.add_button("Fillet all corners")
            with gui.add_folder("History", expand_by_default=True):
                self.undo = gui.add_button("Undo", disabled=True)
                self.redo = gui.add_button("Redo", disabled=True)
                self.reset = gui.add_button("Reset")
            self.upload = gui.add_upload_button(
                "Import contour (JSON, SVG, CSV, NPY)", icon=viser.Icon.UPLOAD, mime_type="*/*"
            )
            self.heal_um = gui.add_number(
                "Heal tessellation (µm)", DEFAULT_HEAL * 1e6, min=0.0, max=1000.0, step=0.1,
                hint="When a file is imported, runs of short lines within this distance of a circle or a line "
                "become one arc or line (0 = as drawn)",
            )  # fmt: skip
        # photos and video (app/capture.py fills it)
        self.capture_folder = gui.add_folder("Capture", expand_by_default=False)
        with gui.add_folder("Export", expand_by_default=False):
            self.export_json = gui.add_button("Contour JSON", icon=viser.Icon.DOWNLOAD)
            self.export_svg = gui.add_button("Contour SVG", icon=viser.Icon.DOWNLOAD)
            self.export_analysis = gui.add_button("Analysis JSON", icon=viser.Icon.DOWNLOAD)
            self.export_seeds = gui.add_button("Seeds CSV", icon=viser.Icon.DOWNLOAD)
            self.export_png = gui.add_button("C-space PNG (paper style)", icon=viser.Icon.DOWNLOAD)
            self.export_status = gui.add_markdown("")  # what is being prepared, what was sent
        self._gripper_folder = gui.add_folder("Gripper & arm")
        self.gripper_folder = self._gripper_folder  # the arm view (app/views/arm_view.py) adds its controls here
        with self._gripper_folder:
            self.gripper = gui.add_dropdown(
                "Gripper", tuple(GRIPPER_LABELS.values()), initial_value=GRIPPER_LABELS["fingers"]
            )
            self.gripper_note = gui.add_markdown("")
            self.spacing = gui.add_slider(
                "Pair spacing d (mm)", min=0.0, max=SPACING_MAX_MM, step=0.5, initial_value=SPACING_DEFAULT * 1e3,
                hint="Thumb and pair: the arc length between the pair's two fingers (0: one finger, μ* = S)",
                visible=False,
            )  # fmt: skip
            self.disc_fingers = gui.add_checkbox(
                "Disc fingers of the finger radius",
                False,
                hint="Analyse round fingers of the radius below: centres on the offset, judged at their contacts",
            )
            self.jaw_plot: viser.GuiUplotHandle | None = None
        with gui.add_folder("Views", expand_by_default=False):
            self.show_curves = gui.add_checkbox("Curve sets", True)
            self.show_seeds = gui.add_checkbox("Seed markers", True)
            self.show_hull = gui.add_checkbox("Convex hull", True)
            self.show_polygon = gui.add_checkbox("Control polygon", True)
            self.show_landscape = gui.add_checkbox("S landscape (3D)", False)
            self.show_torus = gui.add_checkbox("C-space on a torus", False)
            self.view_top = gui.add_button("Camera: top view")
            self.view_3d = gui.add_button("Camera: landscape and torus")
        with gui.add_folder("Presenter", expand_by_default=False):
            self.presenter_key = gui.add_text("Presenter key", "", hint="printed on the server's console")
            self.present = gui.add_checkbox("Present this session", False)
            self.follow = gui.add_checkbox("Follow the presenter", False)
            self.presenter_note = gui.add_markdown("_No presenter._")
        self._seed_key: Any = None
        self._jaw_key: Any = None
        self._state_lock = threading.Lock()
        # the value each session-backed input last showed or reported, by attribute name
        inputs = ("mu", "sample", "gripper", "edit_mode", "corner_radius", "disc_fingers", "spacing")
        self._shown: dict[str, Any] = {name: getattr(self, name).value for name in (*inputs, *VIEW_BOXES.values())}

    # ------------------------------------------------------------------ inputs that follow the session
    def read(self, name: str) -> Any:
        """The value of input ``name`` (an attribute), remembered as the one the session gets."""
        with self._state_lock:
            value = getattr(self, name).value
            self._shown[name] = value
            return value

    def read_changed(self, name: str) -> tuple[Any, bool]:
        """Like :meth:`read`, and whether the value differs from the one last shown or read (False
        for the echo of a value the session set)."""
        with self._state_lock:
            value = getattr(self, name).value
            changed = self._shown.get(name) != value
            self._shown[name] = value
            return value, changed

    def show_state(self, snap: Snapshot, samples: Container[str]) -> None:
        """Set the inputs from a session snapshot: μ, the sample (if a built-in one is shown),
        the gripper, the edit mode and its hint, and the view toggles."""
        want: dict[str, Any] = {
            "mu": snap.mu,
            "gripper": GRIPPER_LABELS[snap.gripper],
            "edit_mode": EDIT_LABELS[snap.edit_mode],
            "disc_fingers": snap.disc_fingers,
            "spacing": round(snap.spacing * 1e3, 6),
            **{box: bool(getattr(snap.options, key)) for key, box in VIEW_BOXES.items()},
        }
        shape = snap.shape
        if shape is not None:
            radii = shape.radii if snap.corner is None else shape.radii[snap.corner : snap.corner + 1]
            want["corner_radius"] = round(float(np.max(radii)) * 1e3, 6)
            # room for the largest fillet that fits (at least the current value)
            top = max(float(np.floor(shape.max_radius(snap.corner) * 1e4) / 10.0), want["corner_radius"], 0.1)
            _set(self.corner_radius, "max", top)
        # room for the largest spacing this part takes (at least the current value)
        _set(self.spacing, "max", max(spacing_max_mm(snap.contour), want["spacing"], 0.5))
        if snap.name in samples:
            want["sample"] = snap.name
        changed = []
        with self._state_lock:
            for name, value in want.items():
                if self._shown.get(name) != value:
                    self._shown[name] = value
                    changed.append((name, value))
        # outside the lock: an assignment runs the input's synchronous callbacks
        for name, value in changed:
            getattr(self, name).value = value
        _set(self.edit_hint, "content", edit_hint(snap.edit_mode))
        _set(self.finish_draw, "visible", snap.edit_mode == "draw")
        _set(self.close_polygon, "visible", snap.edit_mode == "polygon")
        _set(self.cancel_draw, "visible", snap.edit_mode in ("draw", "polygon"))
        _set(self.corner_folder, "visible", shape is not None)
        _set(self.disc_fingers, "visible", snap.gripper == "fingers")  # plates have no radius
        _set(self.spacing, "visible", snap.gripper == "thumb_pair")
        if shape is not None:
            _set(self.corner_note, "content", corner_note(shape.radii, snap.corner))
            _set(self.all_corners, "disabled", snap.corner is None)
        _set(self.undo, "disabled", not snap.can_undo)
        _set(self.redo, "disabled", not snap.can_redo)

    # ------------------------------------------------------------------ seed table
    def set_seed_rows(
        self,
        labels: Sequence[str],
        key: Any,
        on_click: Callable[[int], Callable[[viser.GuiEvent], None]],
        notes: Sequence[str] = (),
    ) -> bool:
        """Rebuild the seed buttons (one per seed, in display order), each with its note (why the
        gripper, the arm or the physics check refuses it) as wrapped text under the button, which
        shows one line only; ``on_click(i)`` is row i's (guarded) callback. False if unchanged."""
        if key == self._seed_key:
            return False
        self._seed_key = key
        for b in self.seed_rows:
            b.remove()
        for m in self.seed_row_notes:
            m.remove()
        self.seed_rows, self.seed_row_notes = [], []
        with self.seed_folder:
            for i, text in enumerate(labels[:MAX_SEED_ROWS]):
                b = self.gui.add_button(text, color="gray")
                b.on_click(on_click(i))
                self.seed_rows.append(b)
                note = notes[i].strip() if i < len(notes) else ""
                if note:
                    self.seed_row_notes.append(self.gui.add_markdown(f"_{text.split()[0]}: {note}_"))
        more = len(labels) - MAX_SEED_ROWS
        self.seed_note.content = (
            "_No seeds found._" if not labels else f"_… and {more} more (see Export → Seeds CSV)._" if more > 0 else ""
        )
        return True

    # ------------------------------------------------------------------ jaw plot
    def set_jaw(
        self,
        theta: np.ndarray | None,
        friction: np.ndarray | None,
        key: Any,
        visible: bool,
        width: np.ndarray | None = None,
        squeeze: Sequence[tuple[float, float, str]] = (),
    ) -> None:
        """S and the jaw opening (Goldberg's squeeze function) against jaw angle θ for the
        parallel-jaw gripper, with the stable (minima of the opening) and unstable (maxima)
        squeeze orientations marked on the opening curve."""
        if theta is None or friction is None:
            if self.jaw_plot is not None:
                self.jaw_plot.visible = False
            return
        if key != self._jaw_key:
            self._jaw_key = key
            data, y_top, w_range = jaw_plot_data(theta, friction, width, squeeze)
            scales = {
                "x": uplot.Scale(time=False, auto=False, range=(0.0, 180.0)),
                "y": uplot.Scale(auto=False, range=(0.0, y_top)),
                "mm": uplot.Scale(auto=False, range=w_range),
            }
            if self.jaw_plot is None:
                with self._gripper_folder:
                    self.jaw_plot = self.gui.add_uplot(
                        data,
                        (
                            uplot.Series(label="jaw angle θ (deg)"),
                            uplot.Series(label="S", stroke="#e8590c", width=2),
                            uplot.Series(label="opening (mm)", stroke="#1c7ed6", width=1.5, scale="mm"),
                            uplot.Series(
                                label="stable squeeze",
                                stroke="#2f9e44",
                                width=0,
                                scale="mm",
                                points=uplot.Series_Points(show=True, size=9, fill="#2f9e44"),
                            ),
                            uplot.Series(
                                label="unstable squeeze",
                                stroke="#868e96",
                                width=0,
                                scale="mm",
                                points=uplot.Series_Points(show=True, size=7, fill="#ffffff"),
                            ),
                        ),
                        title="S and jaw opening against jaw angle θ",
                        scales=scales,
                        axes=(
                            uplot.Axis(),
                            uplot.Axis(scale="y", label="S"),
                            uplot.Axis(scale="mm", side=1, label="opening (mm)", grid=uplot.Axis_Grid(show=False)),
                        ),
                        aspect=1.6,
                        visible=visible,
                    )
            else:
                self.jaw_plot.data = data
                self.jaw_plot.scales = scales
        if self.jaw_plot is not None:
            self.jaw_plot.visible = visible


def jaw_plot_data(
    theta: np.ndarray,
    friction: np.ndarray,
    width: np.ndarray | None,
    squeeze: Sequence[tuple[float, float, str]],
) -> tuple[tuple[np.ndarray, ...], float, tuple[float, float]]:
    """The jaw plot's columns and ranges.

    Parameters
    ----------
    theta, friction, width : (m,) sampled jaw angles (radians, [0, π)), S and opening (metres).
    squeeze : exact ``(theta, width, "stable" | "unstable")`` orientations (graspcore.jaws).

    Returns
    -------
    (x in degrees, S clipped to [0, 3], opening in mm, stable marks, unstable marks), each
    (m + q,): the squeeze angles are inserted into the x column, where the marks hold their
    exact opening (NaN elsewhere: no mark); the S range top; the opening range (mm).
    """
    th = np.asarray(theta, dtype=np.float64)
    f = np.asarray(friction, dtype=np.float64)
    w = np.full(th.shape, np.nan) if width is None else np.asarray(width, dtype=np.float64)
    extra = np.array([float(t) for t, _, _ in squeeze], dtype=np.float64)
    x = np.concatenate([th, extra])
    order = np.argsort(x, kind="stable")
    # S and the sampled opening at the inserted angles: periodic interpolation (display only)
    period = np.pi
    fs = np.where(np.isfinite(f), f, 3.0)
    s_all = np.concatenate([fs, np.interp(extra, th, fs, period=period)]) if th.size else fs
    w_all = np.concatenate([w, np.array([float(wd) for _, wd, _ in squeeze])])
    marks = {cls: np.full(x.shape, np.nan) for cls in ("stable", "unstable")}
    for k, (_, wd, cls) in enumerate(squeeze):
        if cls in marks:
            marks[cls][th.size + k] = wd * 1e3
    y = np.clip(s_all, 0.0, 3.0)
    y_top = float(max(1.0, min(3.0, float(np.max(y, initial=0.0)) * 1.1)))
    wmm = w_all * 1e3
    fin = wmm[np.isfinite(wmm)]
    lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 1.0)
    pad = max(0.08 * (hi - lo), 0.02 * max(hi, 1e-9), 1e-6)
    cols = (np.degrees(x[order]), y[order], wmm[order], marks["stable"][order], marks["unstable"][order])
    return cols, y_top, (max(0.0, lo - pad), hi + pad)


def _set(handle: Any, attr: str, value: Any) -> None:
    """Assign a handle property only when it changes (each assignment is a message)."""
    if getattr(handle, attr) != value:
        setattr(handle, attr, value)


def edit_hint(mode: str) -> str:
    """One line telling what a click or drag does in an edit mode."""
    return {
        "drag": "_Drag the orange points. Click two points on the contour to select a grasp._",
        "insert": "_Click near the contour to insert a control point on the nearest polygon edge._",
        "delete": "_Click an orange control point to delete it._",
        "draw": "_Click on the table to place control points, then **Finish drawing**._",
        "polygon": "_Click on the table to place the vertices; click the first one again (or **Close polygon**)._",
    }.get(mode, "")


def corner_note(radii: np.ndarray, corner: int | None) -> str:
    """Which corners the fillet slider sets, and their radii."""
    if corner is None:
        return f"_All {len(radii)} corners. Click (or drag) a vertex to fillet it alone._"
    r = float(radii[corner]) * 1e3
    return f"_Corner **{corner + 1}** of {len(radii)} (fillet {r:.1f} mm). Click it again for all corners._"


def shape_summary(snap: Snapshot, offset_failed: bool = False) -> str:
    """What the contour is made of, for the status line. ``offset_failed``: the disc fingers'
    offset could not be built, so point fingers are analysed (the line says so)."""
    c = snap.contour
    disc = ""
    if snap.finger_radius > 0:
        r_mm = snap.finger_radius * 1e3
        disc = (
            f", point fingers analysed: the offset for R = {r_mm:.1f} mm discs failed"
            if offset_failed
            else f", disc fingers R = {r_mm:.1f} mm"
        )
    if snap.shape is not None:
        arcs = int(np.count_nonzero(snap.shape.radii))
        return f"polygon of {snap.shape.n_vertices} vertices" + (f", {arcs} filleted" if arcs else "") + disc
    if c.is_piecewise:
        return f"{c.n_pieces} exact pieces{disc}"
    return f"{c.n_control} control points{disc}"


def fmt(x: float, digits: int = 3) -> str:
    """A number for the readouts ('—' if not finite)."""
    return f"{x:.{digits}f}" if np.isfinite(x) else "—"
