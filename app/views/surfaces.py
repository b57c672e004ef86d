"""S as a 3D landscape (seeds at the valley floors) and the C-space wrapped on a torus.

viser meshes carry one colour, so each surface is split into colour bands of the heat-map
colour table (faces binned by their S).

With the thumb-and-pair gripper both surfaces show its μ* map instead (on the same colour scale
as its heat map, :func:`app.three.mu_star_rgb`): the faces with μ* = 0 at every corner in pink,
the exact μ* = 0 curve points and its seeds (pink: families; white: minima; each once, the axes
having no swap symmetry), and no two-finger curve sets.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from app import render
from app.three import FAMILY_RGB, MINIMUM_RGB, ZERO_RGB
from app.views import _nodes as nd
from app.views.layout import LANDSCAPE_CENTRE, TORUS_CENTRE
from graspcore._types import FloatArray

MESH_NODES = 72  # the surfaces are drawn on a coarser grid than the heat map
BANDS = 14
LANDSCAPE_SIZE = 1.0
LANDSCAPE_HEIGHT = 0.45
TORUS_R = 0.42
TORUS_r = 0.18


def _downsample(friction: FloatArray, m: int) -> FloatArray:
    n = friction.shape[0]
    idx = (np.arange(m) * n) // m
    return friction[np.ix_(idx, idx)]


def grid_faces(m: int) -> NDArray[np.int32]:
    """Triangles of a periodic m × m vertex grid (vertex (i, j) at i * m + j), shape (2 m², 3)."""
    i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    a = i * m + j
    b = ((i + 1) % m) * m + j
    c = ((i + 1) % m) * m + (j + 1) % m
    d = i * m + (j + 1) % m
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]).astype(
        np.int32
    )


def open_grid_faces(m: int) -> NDArray[np.int32]:
    """Triangles of a non-periodic m × m vertex grid."""
    i, j = np.meshgrid(np.arange(m - 1), np.arange(m - 1), indexing="ij")
    a = i * m + j
    b = (i + 1) * m + j
    c = (i + 1) * m + j + 1
    d = i * m + j + 1
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]).astype(
        np.int32
    )


def _markers(res: Any, three: Any) -> list[tuple[tuple[float, float], float, tuple[int, int, int]]]:
    """The seed markers ((s1, s2), height value, colour): the two-finger seeds both ways round
    (the C-space's swap symmetry), or the thumb-and-pair seeds once each."""
    if three is not None:
        found = three[1]
        seeds = () if found is None else found.seeds
        fam = ("band", "curve")
        return [(sd.s, sd.mu_star, FAMILY_RGB if sd.kind in fam else MINIMUM_RGB) for sd in seeds]
    out = []
    for sd in res.seeds:
        if sd.kind == "regular":
            continue
        for pair in (sd.grasp.s, sd.grasp.s[::-1]):
            out.append((pair, sd.grasp.friction, nd.SEED_RGB.get(sd.type, (255, 255, 255))))
    return out


def _zero_points(three: Any) -> FloatArray:
    """(m, 2) the exact μ* = 0 curve points of the thumb and pair (none for two fingers)."""
    found = None if three is None else three[1]
    return np.zeros((0, 2)) if found is None else np.asarray(found.zero, dtype=np.float64).reshape(-1, 2)


class SurfacesView:
    """Nodes under ``/landscape`` and ``/torus`` for one client."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        self.diff = nd.Diff()
        self._nodes: dict[str, list[Any]] = {"landscape": [], "torus": []}
        self._roots = {
            "landscape": scene.add_frame("/landscape", show_axes=False, visible=False),
            "torus": scene.add_frame("/torus", show_axes=False, visible=False),
        }

    def show(self, res: Any, mu: float, landscape: bool, torus: bool, curves: bool, three: Any = None) -> None:
        """Draw (or hide) both surfaces for an analysis result; ``three`` (thumb and pair): the
        (:class:`graspcore.three.ThreeMap`, :class:`app.three.ThreeFound` or None) they show instead."""
        self._roots["landscape"].visible = landscape
        self._roots["torus"].visible = torus
        tri = None if three is None else (id(three[0]), id(three[1]))
        if landscape and self.diff.changed("landscape", (id(res), tri)):
            self._landscape(res, three)
        if torus and self.diff.changed("torus", (id(res), curves, tri)):
            self._torus(res, curves, three)

    def _clear(self, which: str) -> None:
        for h in self._nodes[which]:
            h.remove()
        self._nodes[which] = []

    def _bands(
        self, which: str, verts: FloatArray, faces: NDArray[np.int32], values: FloatArray, zero: bool = False
    ) -> None:
        v = render.s_to_unit(values)
        face_v = np.nanmean(np.where(np.isfinite(v), v, 1.0)[faces], axis=1)
        band = np.minimum((face_v * BANDS).astype(int), BANDS - 1)
        lut = render.colormap_lut()
        if zero:  # thumb and pair: the faces in frictionless equilibrium (μ* = 0 at every corner) in pink
            flat = np.all(np.asarray(values)[faces] == 0.0, axis=1)
            band[flat] = -1
            if flat.any():
                self._nodes[which].append(
                    self.scene.add_mesh_simple(
                        f"/{which}/band_zero", verts.astype(np.float32), faces[flat], color=ZERO_RGB,
                        side="double", flat_shading=False, cast_shadow=False, receive_shadow=False,  # type: ignore[arg-type]
                    )
                )  # fmt: skip
        for b in range(BANDS):
            sel = faces[band == b]
            if sel.size == 0:
                continue
            r, g, bl = (int(x) for x in lut[int((b + 0.5) / BANDS * 255)])
            colour = (r, g, bl)
            self._nodes[which].append(
                self.scene.add_mesh_simple(
                    f"/{which}/band{b}",
                    verts.astype(np.float32),
                    sel,
                    color=colour,
                    side="double",  # type: ignore[arg-type]
                    flat_shading=False,
                    cast_shadow=False,
                    receive_shadow=False,
                )
            )

    def _landscape(self, res: Any, three: Any = None) -> None:
        self._clear("landscape")
        f = _downsample(np.asarray(res.cspace.friction if three is None else three[0].mu_star), MESH_NODES)
        m = f.shape[0]
        g = np.linspace(0.0, LANDSCAPE_SIZE, m)
        x, y = np.meshgrid(g, g, indexing="ij")  # axis 0 = s1 = x
        h = render.s_to_unit(f)
        z = LANDSCAPE_HEIGHT * np.where(np.isfinite(h), h, 1.0)
        ox, oy = LANDSCAPE_CENTRE - LANDSCAPE_SIZE / 2
        verts = np.stack([x + ox, y + oy, z], -1).reshape(-1, 3)
        self._bands("landscape", verts, open_grid_faces(m), f.reshape(-1), zero=three is not None)
        L = res.contour.perimeter
        pts, cols = [], []
        for pair, value, rgb in _markers(res, three):
            px, py = np.asarray(pair) / L * LANDSCAPE_SIZE + [ox, oy]
            hz = LANDSCAPE_HEIGHT * float(render.s_to_unit(np.array([value]))[0])
            pts.append([px, py, hz + 0.012])
            cols.append(rgb)
        zero = _zero_points(three)
        if zero.size:
            xy = zero / L * LANDSCAPE_SIZE + [ox, oy]
            self._nodes["landscape"].append(
                self.scene.add_point_cloud(
                    "/landscape/zero", np.c_[xy, np.full(len(xy), 0.004)].astype(np.float32), colors=ZERO_RGB,
                    point_size=0.008, point_shape="circle",
                )
            )  # fmt: skip
        if pts:
            self._nodes["landscape"].append(
                self.scene.add_point_cloud(
                    "/landscape/seeds",
                    np.array(pts, np.float32),
                    np.array(cols, np.uint8),
                    point_size=0.035,
                    point_shape="circle",
                )
            )
        self._nodes["landscape"].append(
            self.scene.add_label(
                "/landscape/title",
                "S landscape over (s₁, s₂): seeds sit at valley floors"
                if three is None
                else f"μ* landscape of the thumb and pair, d = {three[0].spacing * 1e3:.1f} mm, over (s₁ thumb, "
                "s₂ pair centre): pink μ* = 0",
                position=(float(ox), float(oy + LANDSCAPE_SIZE + 0.05), 0.0),
                anchor="bottom-left",
                font_size_mode="scene",
                font_scene_height=0.04,
            )
        )

    def _torus_xyz(self, s: FloatArray, L: float, lift: float = 0.0) -> FloatArray:
        phi = 2 * np.pi * s[..., 0] / L
        th = 2 * np.pi * s[..., 1] / L
        rr = TORUS_r + lift
        x = (TORUS_R + rr * np.cos(th)) * np.cos(phi) + TORUS_CENTRE[0]
        y = (TORUS_R + rr * np.cos(th)) * np.sin(phi) + TORUS_CENTRE[1]
        z = rr * np.sin(th) + TORUS_r + 0.02
        return np.stack([x, y, z], -1)

    def _torus(self, res: Any, curves: bool, three: Any = None) -> None:
        self._clear("torus")
        f = _downsample(np.asarray(res.cspace.friction if three is None else three[0].mu_star), MESH_NODES)
        m = f.shape[0]
        L = res.contour.perimeter
        g = np.arange(m) / m * L
        s = np.stack(np.meshgrid(g, g, indexing="ij"), -1)
        verts = self._torus_xyz(s, L).reshape(-1, 3)
        self._bands("torus", verts, grid_faces(m), f.reshape(-1), zero=three is not None)
        zero = _zero_points(three)
        if zero.size:
            self._nodes["torus"].append(
                self.scene.add_point_cloud(
                    "/torus/zero", self._torus_xyz(zero, L, lift=0.004).astype(np.float32), colors=ZERO_RGB,
                    point_size=0.008, point_shape="circle",
                )
            )  # fmt: skip
        if curves and res.curves is not None and three is None:  # the curve sets are the two-finger S's
            styles = (
                ("symmetry", nd.SYMMETRY_RGB),
                ("anti_symmetry", nd.ANTI_SYMMETRY_RGB),
                ("critical", nd.CRITICAL_RGB),
            )
            for name, rgb in styles:
                segs = [np.stack([p[:-1], p[1:]], 1) for p in getattr(res.curves, name) if len(p) > 1]
                if not segs:
                    continue
                ss = np.concatenate(segs)
                w = self._torus_xyz(ss, L, lift=0.004)
                self._nodes["torus"].append(self.scene.add_line_segments(f"/torus/{name}", w, rgb, thickness=0.004))
        pts, cols = [], []
        for pair, _, rgb in _markers(res, three):
            pts.append(self._torus_xyz(np.asarray(pair, dtype=np.float64), L, lift=0.01))
            cols.append(rgb)
        if pts:
            self._nodes["torus"].append(
                self.scene.add_point_cloud(
                    "/torus/seeds",
                    np.array(pts, np.float32),
                    np.array(cols, np.uint8),
                    point_size=0.035,
                    point_shape="circle",
                )
            )
        self._nodes["torus"].append(
            self.scene.add_label(
                "/torus/title",
                "C-space on the torus (s₁ around, s₂ through the tube)"
                if three is None
                else f"μ* of the thumb and pair (d = {three[0].spacing * 1e3:.1f} mm) on the torus "
                "(s₁ thumb around, s₂ pair through the tube)",
                position=(float(TORUS_CENTRE[0] - 0.6), float(TORUS_CENTRE[1] + 0.7), 0.0),
                anchor="bottom-left",
                font_size_mode="scene",
                font_scene_height=0.04,
            )
        )
