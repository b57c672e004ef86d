"""The C-space diagram over (s1, s2): heat map of S with a legend, the region {S < μ}, the
symmetry (short dashes), anti-symmetry (long dashes) and critical (solid) sets as in the
paper's fig. 11, seeds by type and kind, the torus seams, and the selected grasp."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from app import render
from app.views import _nodes as nd
from app.views.layout import (
    CSPACE_ORIGIN,
    CSPACE_SIZE,
    FONT_AXIS,
    FONT_BAR,
    FONT_TICK,
    FONT_TITLE,
    LABEL_BOX,
    LEGEND_WIDTH,
    LEGEND_X,
    MIN_SAFE_BOX,
    TICK_GAP,
    Z_CURVES,
    Z_HEAT,
    Z_SEEDS,
    Z_SELECTION,
    enlarged_span,
    s_to_cspace,
)
from app.views.legend import add_marks_legend
from graspcore._types import FloatArray

# Dash patterns in world units (the square is 1 unit wide).
SYMMETRY_DASH = (0.012, 0.012)
ANTI_SYMMETRY_DASH = (0.045, 0.018)
CURVE_THICKNESS = 0.0045
SEED_RADIUS = {"1": 0.024, "2a": 0.014, "2s": 0.014}
TITLE = "C-space: S = max(|tan α₁|, |tan α₂|)\nred square edges: torus seams (s = 0 ≡ L)"
AXIS_S1 = "s₁ (finger 1) →"
AXIS_S2 = "↑ s₂ (finger 2)"


BAND_RGB = (225, 225, 225)


def band_segments(band: float, perimeter: float) -> FloatArray:
    """Segments (k, 2, 3) of the edges of the diagonal band |s1 - s2| < band on the torus (where
    the critical set is not drawn): s2 = s1 ± band, and the same across the seams."""
    if not band > 0:
        return nd.empty_segments()
    L, w = perimeter, band
    lines = [((0.0, w), (L - w, L)), ((w, 0.0), (L, L - w)), ((L - w, 0.0), (L, w)), ((0.0, L - w), (w, L))]
    segs = [nd.segments3(s_to_cspace(np.array(line, dtype=np.float64), L), Z_CURVES) for line in lines]
    return np.concatenate(segs)


def seed_marker_points(seeds: Sequence[Any], perimeter: float) -> list[tuple[int, FloatArray]]:
    """(seed index, world point) for each seed and its mirror image (s2, s1)."""
    out = []
    for i, sd in enumerate(seeds):
        s = np.asarray(sd.grasp.s, dtype=np.float64)
        for pair in (s, s[::-1]):
            out.append((i, s_to_cspace(pair[None], perimeter)[0]))
    return out


class CSpaceView:
    """Scene nodes under ``/cspace`` for one client."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        self.diff = nd.Diff()
        self._heat: viser.ImageHandle | None = None
        self._zoom: viser.ImageHandle | None = None
        # world size of the seed and selection marks relative to the whole view's; a zoomed view
        # draws them smaller by its zoom so they keep their screen size and do not hide the event
        self.mark_scale = 1.0
        c = CSPACE_ORIGIN + CSPACE_SIZE / 2
        self._centre = (float(c[0]), float(c[1]))
        self._sel = scene.add_frame("/cspace/sel", show_axes=False, visible=False)
        self._seed_nodes: list[viser.BatchedMeshHandle] = []
        self.labels: dict[str, viser.LabelHandle] = {}  # the axis labels and titles (a gripper mode renames them)
        self._static()

    def _static(self) -> None:
        x0, y0 = (float(v) for v in CSPACE_ORIGIN)
        size = CSPACE_SIZE
        sc = self.scene
        # torus seams: the square's edges are identified in pairs
        e = np.array([[x0, y0], [x0 + size, y0], [x0 + size, y0 + size], [x0, y0 + size]])
        sc.add_line_segments("/cspace/seams", nd.segments3(e, Z_CURVES, closed=True), nd.SEAM_RGB, thickness=0.006)
        tick_box = LABEL_BOX * FONT_TICK
        s2_y = y0 + size + 0.045  # above the y axis, clear of its top tick ("L")
        for name, text, pos, anchor, font in (
            ("s1", AXIS_S1, (x0 + size / 2, y0 - TICK_GAP - tick_box - 0.005), "top-center", FONT_AXIS),
            ("s2", AXIS_S2, (x0 - 0.14, s2_y), "bottom-left", FONT_AXIS),
            ("title", TITLE, (x0 - 0.14, s2_y + LABEL_BOX * FONT_AXIS + 0.01), "bottom-left", FONT_TITLE),
        ):
            self.labels[name] = sc.add_label(
                f"/labels/cspace_{name}",
                text,
                position=(pos[0], pos[1], 0.0),
                anchor=anchor,  # type: ignore[arg-type]
                font_size_mode="scene",
                font_scene_height=font,
            )
        for k, lab in enumerate(("0", "L/4", "L/2", "3L/4", "L")):
            f = k / 4
            sc.add_label(
                f"/labels/cspace_x{k}",
                lab,
                position=(x0 + f * size, y0 - TICK_GAP, 0.0),
                anchor="top-center",
                font_size_mode="scene",
                font_scene_height=FONT_TICK,
            )
            sc.add_label(
                f"/labels/cspace_y{k}",
                lab,
                position=(x0 - TICK_GAP, y0 + f * size, 0.0),
                anchor="center-right",
                font_size_mode="scene",
                font_scene_height=FONT_TICK,
            )
        # legend
        leg = render.legend_rgb()
        sc.add_image(
            "/cspace/legend",
            leg,
            LEGEND_WIDTH,
            size,
            format="png",
            position=(LEGEND_X + LEGEND_WIDTH / 2, y0 + size / 2, Z_HEAT),
            cast_shadow=False,
            receive_shadow=False,
        )
        for k, (val, frac) in enumerate(render.legend_positions()):
            sc.add_label(
                f"/labels/legend{k}",
                f"{val:g}",
                position=(LEGEND_X + LEGEND_WIDTH + 0.012, y0 + frac * size, 0.0),
                anchor="center-left",
                font_size_mode="scene",
                font_scene_height=FONT_BAR,
            )
        self.labels["legend_title"] = sc.add_label(
            "/labels/legend_title",
            "S",
            position=(LEGEND_X + LEGEND_WIDTH / 2, y0 + size + 0.012, 0.0),
            anchor="bottom-center",
            font_size_mode="scene",
            font_scene_height=FONT_AXIS,
        )
        sc.add_label(
            "/labels/legend_inf",
            "∞",
            position=(LEGEND_X + LEGEND_WIDTH + 0.012, y0 + size, 0.0),
            anchor="center-left",
            font_size_mode="scene",
            font_scene_height=FONT_BAR,
        )
        add_marks_legend(sc)  # what each line, marker and tint means, below the square

    # ------------------------------------------------------------------ heat map
    def show_heat(self, rgb: NDArray[np.uint8]) -> bool:
        """The heat-map image (from :func:`app.render.heat_rgb`); False if it was unchanged."""
        if not self.diff.changed("heat", rgb):
            return False
        n = rgb.shape[0]
        # node i sits at s_i = i L / n: centre pixel i on it (half a pixel to the left/bottom)
        off = -0.5 * CSPACE_SIZE / n
        pos = (self._centre[0] + off, self._centre[1] + off, Z_HEAT)
        if self._heat is None:
            self._heat = self.scene.add_image(
                "/cspace/heat",
                rgb,
                CSPACE_SIZE,
                CSPACE_SIZE,
                format="jpeg",
                jpeg_quality=render.JPEG_QUALITY,
                position=pos,
                cast_shadow=False,
                receive_shadow=False,
            )
        else:
            self._heat.image = rgb
            self._heat.position = pos
        return True

    def show_zoom(self, rgb: NDArray[np.uint8] | None, centre: FloatArray | None = None, side: float = 0.0) -> None:
        """The zoomed window's own heat patch (from :func:`app.compute.friction_patch`, coloured by
        :func:`app.render.heat_rgb`) over the grid's heat map, ``side`` wide around ``centre``
        (world); None hides it."""
        key = None if rgb is None or centre is None else (rgb, centre.tobytes(), side)
        if not self.diff.changed("zoom", key):
            return
        if rgb is None or centre is None:
            if self._zoom is not None:
                self._zoom.visible = False
            return
        pos = (float(centre[0]), float(centre[1]), Z_HEAT + 0.001)
        self._zoom = self.scene.add_image(
            "/cspace/zoom_heat", rgb, side, side, format="png", position=pos, cast_shadow=False, receive_shadow=False
        )  # the same name: it replaces the last patch

    # ------------------------------------------------------------------ curves and seeds
    def show_curves(self, curves: Any, perimeter: float, key: Any, visible: bool, plates: bool) -> None:
        """The three curve sets; with plates only the anti-symmetry set (the jaw's C-space)."""
        if not self.diff.changed("curves", (key, visible, plates, self.mark_scale)):
            return
        k = self.mark_scale  # line widths and dashes are world lengths: a zoomed view scales them
        styles = (
            ("symmetry", nd.SYMMETRY_RGB, SYMMETRY_DASH, not plates),
            ("anti_symmetry", nd.ANTI_SYMMETRY_RGB, ANTI_SYMMETRY_DASH, True),
            ("critical", nd.CRITICAL_RGB, (0.0, 0.0), not plates),
        )
        for name, rgb, (dash, gap), show in styles:
            pieces = (
                []
                if curves is None
                else list(curves.by_name(name) if hasattr(curves, "by_name") else getattr(curves, name))
            )
            segs = []
            for piece in pieces:
                w = s_to_cspace(np.asarray(piece, dtype=np.float64), perimeter)
                segs.append(nd.dashes3(w, Z_CURVES, dash * k, gap * k) if gap > 0 else nd.segments3(w, Z_CURVES))
            arr = np.concatenate(segs) if segs and sum(s.shape[0] for s in segs) else nd.empty_segments()
            thick = CURVE_THICKNESS * k * (1.8 if plates and name == "anti_symmetry" else 1.0)
            self.scene.add_line_segments(
                f"/cspace/curves/{name}", arr, rgb, thickness=thick, visible=visible and show and bool(segs)
            )
        band = float(getattr(curves, "diagonal_band", 0.0) or 0.0)
        self.scene.add_line_segments(
            "/cspace/curves/band", band_segments(band, perimeter), BAND_RGB, thickness=0.002 * k,
            visible=visible and not plates and band > 0,
        )  # fmt: skip

    def show_seeds(self, seeds: Sequence[Any], perimeter: float, key: Any, visible: bool, plates: bool) -> None:
        """Seed markers: discs for minima, diamonds for saddles, small grey dots for regular
        points; type 1 large, type 2 small; each seed also at its mirror image."""
        if not self.diff.changed("seeds", (key, visible, plates, self.mark_scale)):
            return
        groups: dict[str, list[tuple[FloatArray, float, tuple[int, int, int]]]] = {
            "min": [],
            "saddle": [],
            "regular": [],
        }
        for i, w in seed_marker_points(seeds, perimeter):
            sd = seeds[i]
            if plates and not (sd.on_hull and sd.type in ("1", "2a")):
                continue
            rgb = nd.SEED_RGB.get(sd.type, (200, 200, 200)) if sd.kind != "regular" else (170, 170, 170)
            rgb = nd.mesh_input_rgb(rgb)  # lit meshes: shown as the legend's colour, not a lighter one
            r = SEED_RADIUS.get(sd.type, 0.014) * (0.6 if sd.kind == "regular" else 1.0) * self.mark_scale
            groups.setdefault(sd.kind, []).append((w, r, rgb))
        meshes = {"min": nd.disc_mesh(1.0), "saddle": nd.diamond_mesh(1.3), "regular": nd.disc_mesh(1.0)}
        for h in self._seed_nodes:
            h.remove()
        self._seed_nodes = []
        if not visible:
            return
        for kind, items in groups.items():
            if not items:
                continue
            v, f = meshes[kind]
            pos = nd.with_z(np.array([it[0] for it in items]), Z_SEEDS)
            scales = np.array([it[1] for it in items])
            quat = np.tile([1.0, 0.0, 0.0, 0.0], (len(items), 1))
            # a black rim under each marker keeps it readable on any colour
            for suffix, dz, k, colours in (
                ("_rim", -0.001, 1.3, np.zeros((len(items), 3), np.uint8)),
                ("", 0.0, 1.0, np.array([it[2] for it in items], np.uint8)),
            ):
                self._seed_nodes.append(
                    self.scene.add_batched_meshes_simple(
                        f"/cspace/seeds/{kind}{suffix}",
                        vertices=v,
                        faces=f,
                        batched_wxyzs=quat,
                        batched_positions=pos + np.array([0.0, 0.0, dz]),
                        batched_scales=scales * k,
                        batched_colors=colours,
                        material="toon3",
                        lod="off",
                        cast_shadow=False,
                        receive_shadow=False,
                    )
                )

    # ------------------------------------------------------------------ selection
    def show_selection(self, s: FloatArray | None, perimeter: float, interval: FloatArray | None) -> None:
        """Cross-hair at the selected (s1, s2) (and a faint one at the mirror (s2, s1)), and the
        static safe rectangle [s1 + lo1, s1 + hi1] x [s2 + lo2, s2 + hi2] at μ = 0.05."""
        key = (
            None if s is None else s.tobytes(),
            perimeter,
            None if interval is None else interval.tobytes(),
            self.mark_scale,
        )
        if not self.diff.changed("selection", key):
            return
        self._sel.visible = s is not None
        if s is None:
            return
        z = Z_SELECTION
        k = self.mark_scale
        arm = 0.03 * k
        segs = []
        for pair, full in ((s, True), (s[::-1], False)):
            c = s_to_cspace(pair[None], perimeter)[0]
            a = arm if full else arm * 0.6
            segs.append([[c[0] - a, c[1]], [c[0] + a, c[1]]])
            segs.append([[c[0], c[1] - a], [c[0], c[1] + a]])
        v, f = nd.ring_mesh(0.016 * k, 0.024 * k)
        c0 = s_to_cspace(s[None], perimeter)[0]
        self.scene.add_line_segments(
            "/cspace/sel/cross", nd.with_z3(np.array(segs), z), nd.SELECT_RGB, thickness=0.005 * k
        )
        self.scene.add_mesh_simple(
            "/cspace/sel/ring",
            v.astype(np.float32),
            f,
            color=nd.SELECT_RGB,
            position=(float(c0[0]), float(c0[1]), z),
            side="double",
        )
        ok = interval is not None and bool(np.all(np.isfinite(interval)))
        if ok and interval is not None:
            lo = s_to_cspace((s + interval[:, 0])[None], perimeter)[0]
            hi = s_to_cspace((s + interval[:, 1])[None], perimeter)[0]
            # at least MIN_SAFE_BOX wide, and above the cross-hair and its ring, so it shows
            x0, x1, _ = enlarged_span(float(lo[0]), float(hi[0]), MIN_SAFE_BOX * k)
            y0, y1, _ = enlarged_span(float(lo[1]), float(hi[1]), MIN_SAFE_BOX * k)
            box = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
            self.scene.add_line_segments(
                "/cspace/sel/safe", nd.segments3(box, z + 0.003, closed=True), (255, 255, 0), thickness=0.004 * k
            )
        else:
            self.scene.add_line_segments("/cspace/sel/safe", nd.empty_segments(), (255, 255, 0), visible=False)
