"""The table: the object's contour, its control polygon or polygon vertices (draggable handles),
the selected corner, the offset contour disc fingers follow, the convex hull, and the selected
grasp drawn on it (fingers or plates, chord, friction cones, osculating circles and
their centres, per-finger stability rectangles)."""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

import numpy as np
import viser

from app.views import _nodes as nd
from app.views.layout import (
    FONT_TICK,
    FONT_TITLE,
    MIN_SAFE_MARK,
    TABLE_CENTRE,
    TABLE_SIZE,
    Z_CONTOUR,
    Z_HANDLES,
    Z_SELECTION,
    TableFrame,
    circle_points,
    clip_segments,
    enlarged_span,
    on_table,
    table_box,
)
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import Grasp

DragCallback = Callable[[viser.SceneNodeDragEvent[viser.BatchedMeshHandle]], Coroutine[Any, Any, None]]

HANDLE_RADIUS = 0.016
CONE_LENGTH = 0.16
FINGER_RADIUS = 0.018
PLATE_LENGTH = 0.3
PLATE_THICKNESS = 0.016
RECT_WIDTH = 0.014
MAX_OSC_RADIUS = 2.5  # world units: flatter osculating circles are not drawn


class WorkspaceView:
    """Scene nodes under ``/table`` for one client.

    Parameters
    ----------
    scene : the client's scene API.
    on_drag : async callback for drags of the control-point handles.
    """

    def __init__(self, scene: viser.SceneApi, on_drag: DragCallback) -> None:
        self.scene = scene
        self._on_drag = on_drag
        self.diff = nd.Diff()
        self._handles: viser.BatchedMeshHandle | None = None
        self._handle_count = -1
        self._sel = scene.add_frame("/grasp/sel", show_axes=False, visible=False)
        # the parent of the top view's labels (table, C-space, legend): hidden in the 3D view, where
        # they are seen edge-on and pile up
        self.labels = scene.add_frame("/labels", show_axes=False)
        scene.add_box(
            "/table",
            color=nd.TABLE_RGB,
            dimensions=(TABLE_SIZE, TABLE_SIZE, 0.02),
            position=(float(TABLE_CENTRE[0]), float(TABLE_CENTRE[1]), -0.011),
            receive_shadow=False,
            cast_shadow=False,
        )
        scene.add_label(
            "/labels/table",
            "Object on the table: drag the orange control points",
            position=(float(TABLE_CENTRE[0] - TABLE_SIZE / 2), float(TABLE_CENTRE[1] + TABLE_SIZE / 2 + 0.02), 0.0),
            anchor="bottom-left",
            font_size_mode="scene",
            font_scene_height=FONT_TITLE,
        )

    # ------------------------------------------------------------------ contour
    def show_contour(self, contour: Contour, frame: TableFrame, show_polygon: bool, show_hull: bool) -> None:
        """Contour, control polygon, hull and the s = 0 mark."""
        if self.diff.changed("contour", (id(contour), frame)):
            pts = frame.to_world(contour.dense_points)
            self.scene.add_line_segments(
                "/contour/curve", nd.segments3(pts, Z_CONTOUR, closed=True), nd.CONTOUR_RGB, thickness=0.006
            )
            p0 = frame.to_world(contour.point([0.0]))[0]
            p1 = frame.to_world(contour.point([0.004]))[0]
            t = (p1 - p0) / max(float(np.hypot(*(p1 - p0))), 1e-12)
            inward = np.array([-t[1], t[0]])  # the contour is counter-clockwise: +90° from t is inside
            arrow = np.array([[p0, p0 + 0.07 * t]])
            self.scene.add_line_segments(
                "/contour/seam", nd.with_z3(arrow, Z_CONTOUR + 0.001), nd.SEAM_RGB, thickness=0.01
            )
            # inside the contour, extending inwards: the finger labels sit outside it
            q = p0 + inward * 0.03
            anchor = (
                ("center-left" if inward[0] > 0 else "center-right")
                if abs(inward[0]) >= abs(inward[1])
                else ("bottom-center" if inward[1] > 0 else "top-center")
            )
            self.scene.add_label(
                "/contour/seam_label",
                "s = 0",
                position=(float(q[0]), float(q[1]), Z_CONTOUR),
                anchor=anchor,  # type: ignore[arg-type]
                font_size_mode="scene",
                font_scene_height=FONT_TICK,
            )
        if self.diff.changed("hull", (id(contour), frame, show_hull)):
            hull = frame.to_world(contour.hull_polygon)
            self.scene.add_line_segments(
                "/contour/hull",
                nd.dashes3(np.vstack([hull, hull[:1]]), Z_CONTOUR - 0.002, 0.02, 0.012),
                nd.HULL_RGB,
                thickness=0.004,
                visible=show_hull,
            )

    def show_handles(self, handles: FloatArray, frame: TableFrame, show_polygon: bool) -> None:
        """Control polygon and its draggable handles at ``handles`` (object coordinates)."""
        if not self.diff.changed("handles", (handles, frame, show_polygon)):
            return
        if handles.shape[0] == 0:  # an exact contour that is no editable polygon: nothing to drag
            self.scene.add_line_segments("/contour/polygon", nd.empty_segments(), nd.CONTROL_RGB, visible=False)
            if self._handles is not None:
                self._handles.visible = False
            return
        w = frame.to_world(handles)
        self.scene.add_line_segments(
            "/contour/polygon",
            nd.segments3(w, Z_CONTOUR - 0.001, closed=True),
            nd.CONTROL_RGB,
            thickness=0.003,
            visible=show_polygon,
        )
        pos = nd.with_z(w, Z_HANDLES)
        n = w.shape[0]
        if self._handles is None or self._handle_count != n:
            gaps = np.hypot(*(np.roll(w, -1, axis=0) - w).T)
            radius = float(np.clip(0.35 * np.median(gaps), 0.006, HANDLE_RADIUS))  # dense polygons: smaller discs
            v, f = nd.disc_mesh(radius)
            self._handles = self.scene.add_batched_meshes_simple(
                "/contour/handles",
                vertices=v,
                faces=f,
                batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
                batched_positions=pos,
                batched_colors=np.tile(np.array(nd.mesh_input_rgb(nd.HANDLE_RGB), np.uint8), (n, 1)),
                material="toon3",
                lod="off",
                cast_shadow=False,
                receive_shadow=False,
                visible=show_polygon,
            )
            self._handles.on_drag(self._on_drag)
            self._handle_count = n
        else:
            self._handles.batched_positions = pos.astype(np.float32)
            self._handles.visible = show_polygon

    def show_corner(self, point: FloatArray | None, frame: TableFrame) -> None:
        """A ring around the polygon vertex whose fillet the radius slider sets (None: hide)."""
        if not self.diff.changed("corner", (None if point is None else point.tobytes(), frame)):
            return
        if point is None:
            self.scene.add_line_segments("/contour/corner", nd.empty_segments(), nd.SEAM_RGB, visible=False)
            return
        ring = circle_points(frame.to_world(point[None])[0], 1.6 * HANDLE_RADIUS, 48)
        self.scene.add_line_segments(
            "/contour/corner", nd.segments3(ring, Z_HANDLES, closed=True), nd.SEAM_RGB, thickness=0.004
        )

    def show_offset(self, offset: Contour | None, frame: TableFrame) -> None:
        """The path the centre of a disc finger follows (the finger-radius offset; None: hide)."""
        if not self.diff.changed("offset", (id(offset), frame)):
            return
        if offset is None:
            self.scene.add_line_segments("/contour/offset", nd.empty_segments(), nd.CONTOUR_RGB, visible=False)
            return
        pts = frame.to_world(offset.dense_points)
        self.scene.add_line_segments(
            "/contour/offset",
            nd.dashes3(np.vstack([pts, pts[:1]]), Z_CONTOUR, 0.012, 0.008),
            nd.CONTOUR_RGB,
            thickness=0.003,
        )

    def show_draft(self, points: FloatArray, frame: TableFrame) -> None:
        """The polygon being drawn in draw mode (object coordinates; empty to hide)."""
        if not self.diff.changed("draft", (points, frame)):
            return
        if points.shape[0] == 0:
            self.scene.add_line_segments("/draft/lines", nd.empty_segments(), nd.HANDLE_RGB, visible=False)
            self.scene.add_point_cloud(
                "/draft/points", np.zeros((1, 3), np.float32), colors=(0, 0, 0), point_size=0.0, visible=False
            )
            return
        w = frame.to_world(points)
        closed = w.shape[0] >= 3
        self.scene.add_line_segments(
            "/draft/lines",
            nd.dashes3(np.vstack([w, w[:1]]) if closed else w, Z_HANDLES, 0.015, 0.01)
            if w.shape[0] > 1
            else nd.empty_segments(),
            nd.HANDLE_RGB,
            thickness=0.005,
        )
        self.scene.add_point_cloud(
            "/draft/points",
            nd.with_z(w, Z_HANDLES).astype(np.float32),
            colors=nd.HANDLE_RGB,
            point_size=0.03,
            point_shape="circle",
        )

    # ------------------------------------------------------------------ grasp
    def show_pick(self, point: FloatArray | None, frame: TableFrame) -> None:
        """The first finger of a two-click selection on the contour (object coordinates)."""
        if not self.diff.changed("pick", (point, frame)):
            return
        if point is None:
            self.scene.add_icosphere("/grasp/pick", FINGER_RADIUS, nd.FINGER_RGB[0], visible=False)
            return
        w = frame.to_world(point[None])[0]
        self.scene.add_icosphere(
            "/grasp/pick", FINGER_RADIUS, nd.FINGER_RGB[0], position=(float(w[0]), float(w[1]), Z_SELECTION)
        )

    def show_grasp(
        self,
        grasp: Grasp | None,
        frame: TableFrame,
        mu: float,
        interval: FloatArray | None,
        gripper: str,
        finger_radius: float = 0.0,
    ) -> None:
        """Draw (or hide, for None) the selected grasp; see the module docstring.

        ``finger_radius`` > 0: the grasp is on the offset contour, its points are the centres of
        disc fingers of that radius (object units), drawn to scale.
        """
        key = (
            None if grasp is None else (grasp.u.tobytes(), id(grasp)),
            frame,
            mu,
            gripper,
            finger_radius,
            None if interval is None else interval.tobytes(),
        )
        if not self.diff.changed("grasp", key):
            return
        self._sel.visible = grasp is not None
        if grasp is None:
            return
        p = frame.to_world(grasp.points)
        nrm = grasp.normals
        tan = np.stack([-nrm[:, 1], nrm[:, 0]], axis=1)
        z = Z_SELECTION
        holds = bool(grasp.feasible and grasp.friction < mu)
        # chord
        self.scene.add_line_segments("/grasp/sel/chord", nd.with_z3(p[None], z), nd.CHORD_RGB, thickness=0.004)
        # fingers or plates
        for i in range(2):
            if gripper == "plates":
                c = p[i] + nrm[i] * (PLATE_THICKNESS / 2)
                ang = float(np.arctan2(tan[i, 1], tan[i, 0]))
                self.scene.add_box(
                    f"/grasp/sel/finger{i + 1}",
                    color=nd.FINGER_RGB[i],
                    dimensions=(PLATE_LENGTH, PLATE_THICKNESS, 0.03),
                    position=(float(c[0]), float(c[1]), z),
                    wxyz=nd.rot_z(ang),
                    opacity=0.85,
                )
            else:
                disc = frame.length_to_world(finger_radius) if finger_radius > 0 else 0.0
                c = p[i] if disc > 0 else p[i] + nrm[i] * FINGER_RADIUS
                self.scene.add_icosphere(
                    f"/grasp/sel/finger{i + 1}",
                    disc if disc > 0 else FINGER_RADIUS,
                    nd.FINGER_RGB[i],
                    position=(float(c[0]), float(c[1]), z + 0.01),
                )
            self.scene.add_label(
                f"/grasp/sel/label{i + 1}",
                f"{i + 1}",
                position=(float(c[0] + nrm[i, 0] * 0.03), float(c[1] + nrm[i, 1] * 0.03), z),
                anchor="center-center",
                font_size_mode="scene",
                font_scene_height=FONT_TICK,
            )
        # friction cones: half-angle atan(μ) around the inward normal
        half = float(np.arctan(mu))
        cone_rgb = nd.CONE_OK_RGB if holds else nd.CONE_BAD_RGB
        segs = []
        verts = []
        for i in range(2):
            inward = -nrm[i]
            base = np.arctan2(inward[1], inward[0])
            ends = [p[i] + CONE_LENGTH * np.array([np.cos(base + s * half), np.sin(base + s * half)]) for s in (-1, 1)]
            segs += [[p[i], ends[0]], [p[i], ends[1]]]
            verts += [p[i], ends[0], ends[1]]
        self.scene.add_line_segments("/grasp/sel/cones", nd.with_z3(np.array(segs), z), cone_rgb, thickness=0.003)
        self.scene.add_mesh_simple(
            "/grasp/sel/cone_fill",
            vertices=nd.with_z(np.array(verts), z - 0.001).astype(np.float32),
            faces=np.array([[0, 1, 2], [3, 4, 5]], np.int32),
            color=cone_rgb,
            opacity=0.25,
            side="double",
        )
        # osculating circles, their centres and the line joining them (fig. 12)
        centres_w = []
        circ = []
        for i in range(2):
            k = float(grasp.kappa[i])
            if not np.isfinite(grasp.centres[i]).all() or k == 0:
                continue
            r_w = frame.length_to_world(1.0 / abs(k))
            c_w = frame.to_world(grasp.centres[i][None])[0]
            if r_w > MAX_OSC_RADIUS:
                continue
            centres_w.append(c_w)
            ring = circle_points(c_w, r_w, 128)
            dashes = nd.dashes3(np.vstack([ring, ring[:1]]), z - 0.002, 0.012, 0.01)
            circ.append(clip_segments(dashes, *table_box()))  # the parts on the table only
        circ = [c for c in circ if len(c)]
        self.scene.add_line_segments(
            "/grasp/sel/osculating",
            np.concatenate(circ) if circ else nd.empty_segments(),
            nd.OSC_RGB,
            thickness=0.0025,
            visible=bool(circ),
        )
        cen = np.array(centres_w).reshape(-1, 2)
        line = clip_segments(nd.with_z3(cen[None], z - 0.002), *table_box()) if cen.shape[0] == 2 else cen[:0]
        cen = cen[[on_table(c) for c in cen]] if cen.size else cen
        self.scene.add_point_cloud(
            "/grasp/sel/centres",
            nd.with_z(cen if cen.size else np.zeros((1, 2)), z).astype(np.float32),
            colors=nd.OSC_RGB,
            point_size=0.022,
            point_shape="circle",
            visible=bool(cen.size),
        )
        self.scene.add_line_segments(
            "/grasp/sel/centre_line",
            line if len(line) else nd.empty_segments(),
            nd.OSC_RGB,
            thickness=0.002,
            visible=bool(len(line)),
        )
        # stability rectangles: each finger's safe range at μ = 0.05 (figs. 3 and 4)
        for i in range(2):
            ok = interval is not None and bool(np.all(np.isfinite(interval[i])))
            name = f"/grasp/sel/rect{i + 1}"
            if not ok or interval is None:
                self.scene.add_mesh_simple(
                    name, np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int32), visible=False
                )
                continue
            lo, hi = (frame.length_to_world(float(x)) for x in interval[i])
            lo, hi, _ = enlarged_span(lo, hi, MIN_SAFE_MARK)  # visible even where the range is sub-pixel
            off = nrm[i] * (RECT_WIDTH * 0.5 + 0.004)
            a = p[i] + off + tan[i] * lo
            b = p[i] + off + tan[i] * hi
            h = nrm[i] * RECT_WIDTH
            quad = np.array([a, b, b + h, a + h])
            self.scene.add_mesh_simple(
                name,
                vertices=nd.with_z(quad, z + 0.002).astype(np.float32),
                faces=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                color=nd.FINGER_RGB[i],
                opacity=0.9,
                side="double",
            )
