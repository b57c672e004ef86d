"""Disc-finger offsets (part ⊕ disc) of real parts: every one must exist and match shapely.

``python -m benchmarks.offset [--count 60] [--seed 0]`` offsets the CAD catalogue
(``samples/cad``) at ρ = 2 and 4 mm and the random outlines of :mod:`benchmarks.realparts`
(SVG lines and arcs, and B-spline fits of their noisy samples) at ρ = 2, 5, 10 and 20 % of
their size, with :func:`graspcore.families.finger_offset`. Reported: the share offset, every
refusal with its reason, the largest relative area and perimeter differences against
shapely's buffer of the part's polygon (its holes filled; the polygonisation's own error is
about 1e-5), and the median, 95th percentile and largest offset time (``--cpu``: CPU time,
``time.process_time``, robust to other load).

``--drag`` times instead the offset of a drag of each built-in B-spline sample (control point 0
moved on a small circle, as ``benchmarks.latency``'s pass costs do), with the app's disc radius:
CPU milliseconds per drag shape, median and largest, each shape offset after the previous one
(the cache of the unmoved spans' Bézier offsets warm, as in the app).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path as FsPath

import numpy as np
import shapely

from benchmarks.realparts import outlines
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.families import finger_offset, path_of
from graspcore.formats import load_contour, parse_contour
from graspcore.path import Arc, Line

CAD = FsPath(__file__).resolve().parents[1] / "samples" / "cad"


def _reference(contour: Contour, rho: float) -> tuple[float, float]:
    """Area and perimeter of shapely's dilation of the part's polygon (:func:`_ring`), holes
    filled: the union of the polygon and the buffers of its edges (GEOS's buffer of a whole
    dense polygon now and then cuts a chord across a region, or adds one, by up to 5e-4 of the
    area)."""
    ring = _ring(contour)
    closed = np.vstack([ring, ring[:1]])
    edges = shapely.linestrings(np.stack([closed[:-1], closed[1:]], axis=1))
    union = shapely.union_all([shapely.Polygon(ring), *shapely.buffer(edges, rho, quad_segs=64)])
    outer = shapely.Polygon(max(getattr(union, "geoms", [union]), key=lambda g: g.area).exterior)
    return float(outer.area), float(outer.length)


def _ring(contour: Contour) -> np.ndarray:
    """The part's polygon: arcs at 512 chords per turn and chords at most 1e-3 of the size
    (a flat arc of radius 2 m spans a few chords per turn only), Béziers at 512 chords, a
    B-spline's dense points."""
    if not contour.is_piecewise:
        return np.asarray(contour.dense_points)
    path = path_of(contour)
    out = []
    for seg in path.segments:
        if isinstance(seg, Line):
            out.append(seg.start[None, :])
            continue
        k = 512
        if isinstance(seg, Arc):
            k = max(2, math.ceil(abs(seg.dtheta) / (2 * math.pi) * 512), math.ceil(seg.length / (1e-3 * path.size)))
        out.append(seg.point(np.arange(k) / k))
    return np.vstack(out)


def _parts(count: int, seed: int) -> list[tuple[str, Contour, list[float]]]:
    out = []
    for f in sorted(CAD.iterdir()):
        if f.suffix in (".dxf", ".svg", ".csv"):
            out.append((f"cad/{f.name}", load_contour(str(f)), [0.002, 0.004]))
    for ident, data, name in outlines(count, seed):
        try:
            contour = parse_contour(data, name)
        except ContourError:
            continue  # the reader's refusals are benchmarks.realparts' business
        out.append((ident, contour, [f * contour.size for f in (0.02, 0.05, 0.1, 0.2)]))
    return out


def drag(shapes: int = 12) -> dict[str, float]:
    """CPU ms per offset of a drag shape of every built-in B-spline sample (see the docstring)."""
    from app.samples import load_samples
    from graspcore.gripper import GripperModel

    rho = GripperModel().radius
    out: dict[str, float] = {}
    for name, sample in load_samples().items():
        part = sample.contour
        if part.is_piecewise:
            continue
        base = np.array(part.control_points)
        centre = base.mean(axis=0)
        radius = float(np.median(np.hypot(*(np.roll(base, -1, axis=0) - base).T)))
        ms = []
        for k in range(shapes + 1):
            pts = base.copy()
            ang = 2 * np.pi * k / 40.0
            pts[0] = base[0] + (base[0] - centre) * 0.05 + radius * np.array([np.cos(ang), np.sin(ang)])
            try:
                c = Contour.from_control_points(pts, part.degree)
            except ContourError:
                continue  # a drag shape that crosses itself
            t0 = time.process_time()
            off = finger_offset(c, rho)
            if k:  # the first shape warms the caches
                ms.append((time.process_time() - t0) * 1e3)
        out[name] = float(np.median(ms))
        print(
            f"{name:16s} ρ={rho * 1e3:g} mm pieces={off.n_pieces:4d} offset CPU per drag shape: median "
            f"{np.median(ms):6.1f} ms, max {max(ms):6.1f} ms ({len(ms)} shapes)"
        )
    return out


def run(count: int = 60, seed: int = 0, verbose: bool = False, cpu: bool = False) -> dict[str, float]:
    clock = time.process_time if cpu else time.perf_counter
    parts = _parts(count, seed)
    finger_offset(parts[0][1], parts[0][2][0] * 1.5)  # imports and caches warm, not timed
    times: list[float] = []
    refused: list[str] = []
    rows: list[tuple[float, float, float, str]] = []  # (dA, dL, ms, id)
    for ident, contour, radii in parts:
        for rho in radii:
            t0 = clock()
            try:
                off = finger_offset(contour, rho)
            except ContourError as exc:
                refused.append(f"{ident} ρ={rho:.3g}: {exc}")
                continue
            times.append(clock() - t0)
            area, length = _reference(contour, rho)
            da, dl = abs(off.signed_area - area) / area, abs(off.perimeter - length) / length
            rows.append((da, dl, times[-1] * 1e3, f"{ident} ρ={rho:.3g} ({off.n_pieces} pieces)"))
            if verbose:
                print(
                    f"{ident:28s} ρ={rho:.4g} pieces={off.n_pieces:4d} dA={da:.1e} dL={dl:.1e} {times[-1] * 1e3:.0f} ms"
                )
    total = sum(len(r) for _, _, r in parts)
    ms = np.array(times) * 1e3
    print(f"offsets: {len(times)}/{total} built ({len(parts)} parts)")
    for line in refused:
        print(f"  refused: {line}")
    worst_area = max((r[0] for r in rows), default=0.0)
    worst_len = max((r[1] for r in rows), default=0.0)
    print(f"largest relative difference to shapely's buffer: area {worst_area:.2e}, perimeter {worst_len:.2e}")
    for da, dl, _t, ident in sorted(rows, key=lambda r: -max(r[0], r[1]))[:3]:
        print(f"  {ident}: dA {da:.1e}, dL {dl:.1e}")
    if ms.size:
        print(
            f"{'CPU ' if cpu else ''}time: median {np.median(ms):.1f} ms, "
            f"p95 {np.percentile(ms, 95):.1f} ms, max {ms.max():.1f} ms"
        )
        for _, _, t, ident in sorted(rows, key=lambda r: -r[2])[:3]:
            print(f"  {ident}: {t:.0f} ms")
    return {
        "built": float(len(times)),
        "total": float(total),
        "worst_area": worst_area,
        "worst_length": worst_len,
        "median_ms": float(np.median(ms)) if ms.size else math.nan,
    }


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.offset", description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=60, help="random outlines (each as SVG and as samples)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--verbose", action="store_true", help="one line per offset")
    ap.add_argument("--cpu", action="store_true", help="CPU time (time.process_time) instead of wall time")
    ap.add_argument("--drag", action="store_true", help="the offsets of drags of the built-in B-spline samples")
    ap.add_argument("--shapes", type=int, default=12, help="drag shapes per sample (with --drag)")
    args = ap.parse_args()
    if args.drag:
        drag(args.shapes)
        return
    run(args.count, args.seed, args.verbose, args.cpu)


if __name__ == "__main__":
    main()
