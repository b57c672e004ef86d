"""Certified seeds: a proof, in ball arithmetic, of where every root of the seed systems lies
(MATH.md, "Certified seeds").

``certify(contour, seeds)`` runs branch and prune (:mod:`graspcore.certify.solver`) over the
torus for each seed system and returns a :class:`Certificate`: the unique boxes (each holding
exactly one root, narrowed to at most 1e-9 of the perimeter, with the seed it holds), the
unknown boxes with their reasons, and the counts. ``complete`` is true only when every leaf
was excluded or unique.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError

if TYPE_CHECKING:
    from graspcore.certify.solver import Leaf

SYSTEMS = ("1", "2s", "2a")
NARROW = 1e-9  # unique boxes are at most this fraction of the perimeter wide
# the arc-length map s(u) is the contour's table, accurate to ~3e-15 L (MATH.md, "Arc length"):
# box ends in s are moved outward by this fraction of L
S_MARGIN = 1e-13


@dataclass(frozen=True)
class CertBox:
    """One unique or unknown leaf.

    Attributes
    ----------
    system : "1", "2s" or "2a".
    s : (2, 2) arc-length box ``[[s1_lo, s1_hi], [s2_lo, s2_hi]]`` in metres; ``s_lo`` is in
        [0, L) and ``s_hi`` may pass L (read mod L).
    status : "unique" (exactly one root), "family" (a continuum of type 1 roots on two
        lines or two concentric arcs, in closed form: every root in the box lies on the segment
        ``extent``, or within 1e-9 spans of its ends; or a degenerate type 2 cell) or "unknown".
    seed : index into the analysis' seeds of the seed in the box (either finger order), or
        None (a unique root that is no seed: a finger would pull, S > 10, or it lies in the
        1 % diagonal band).
    reason : why an unknown box is unknown ("" for unique boxes).
    g : (2, 2) the box in the knot coordinate g = n u (piece coordinate g = m u on a
        piecewise contour) where it was proven.
    extent : family boxes: (2, 2) ``[[s1a, s2a], [s1b, s2b]]``, the arc lengths at the
        family's two ends (each finger's s is linear along it); else None.
    family : family boxes: ``"edges"`` (parallel lines) or ``"arcs"`` (concentric arcs), type
        1; ``"degenerate"``, type 2: a cell of two lines or of one circle, where G (or det J)
        vanishes identically, so its type 2 points are continua (no ``extent``; ``reason``).
    corner : which fingers sit on a convex corner (piecewise contours).
    """

    system: str
    s: FloatArray
    status: str
    seed: int | None
    reason: str
    g: FloatArray
    extent: FloatArray | None = None
    family: str = ""
    corner: tuple[bool, bool] = (False, False)

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"system": self.system, "s": self.s.tolist(), "status": self.status, "seed": self.seed}
        if self.status == "unknown":
            out["reason"] = self.reason
        if self.status == "family":
            out["family"] = self.family
            if self.extent is not None:
                out["extent"] = self.extent.tolist()
            if self.reason:
                out["reason"] = self.reason
        if any(self.corner):
            out["corner"] = list(self.corner)
        return out


@dataclass(frozen=True)
class Certificate:
    """Where every root of the seed systems lies (:func:`certify`).

    Attributes
    ----------
    complete : every leaf of every system was excluded or unique, and every seed of those
        systems sits in a unique box (so the seed list holds every type 1 seed, and every type 2
        point with S <= 10; on piece tables, outside the type 2 band).
    boxes : the unique and unknown leaves.
    leaves, excluded, unknown : leaf counts over all systems (unknown leaves that touch are
        listed as one box, their hull) (``band`` leaves are counted in
        ``leaves`` and ``band``, neither excluded nor unknown).
    band : type 2 leaves inside the band of ``band_spans`` knot spans about the diagonal,
        where type 2 is not certified (piece tables only; on splines ``band_spans`` is 0 and the
        band is examined like the rest of the torus, MATH.md "The type 2 band").
    seconds : wall time of the search.
    systems : the systems certified.
    """

    complete: bool
    boxes: tuple[CertBox, ...]
    leaves: int
    excluded: int
    unknown: int
    band: int
    band_spans: float
    seconds: float
    systems: tuple[str, ...]
    families: int = 0

    def _loose_text(self) -> str:
        """Why a certificate without unknown boxes is not complete: a seed outside every unique
        box, inside the type 2 band (not examined) or not (a seed off its root)."""
        if self.band_spans > 0 and self.band:
            return f"a seed may lie in no unique box (the type 2 band of {self.band_spans:g} spans is not examined)"
        return "a seed lies in no unique box (a seed off its root, or on a mirror line's unknown stretch)"

    @property
    def certified_seeds(self) -> frozenset[int]:
        """Indices of the seeds that sit in a unique box (or, a family seed, in its family's box)."""
        return frozenset(b.seed for b in self.boxes if b.status in ("unique", "family") and b.seed is not None)

    def to_dict(self) -> dict[str, object]:
        """The ``"certificate"`` JSON object of issue 27 (plus ``band``, ``band_spans`` and
        ``systems``, and ``reason`` on unknown boxes)."""
        return {
            "complete": self.complete,
            "boxes": [b.to_dict() for b in self.boxes],
            "leaves": self.leaves,
            "excluded": self.excluded,
            "unknown": self.unknown,
            "seconds": self.seconds,
            "band": self.band,
            "band_spans": self.band_spans,
            "systems": list(self.systems),
            "families": self.families,
        }

    def describe(self) -> str:
        """One or a few lines for the command line."""
        n_unique = sum(b.status == "unique" for b in self.boxes)
        fam = f"{self.families} families, " if self.families else ""
        head = (
            f"certificate ({', '.join(self.systems)}): {self.leaves} leaves, {self.excluded} excluded, "
            f"{n_unique} unique, {fam}{self.unknown} unknown, {self.seconds:.2f} s"
        )
        if any(s != "1" for s in self.systems) and self.band_spans > 0:
            head += (
                f"\ntype 2 is certified outside {self.band_spans:g} knot spans (pieces) of the diagonal "
                f"({self.band} leaves there are not examined)"
            )
        if self.complete:
            return (
                head + "\nthe seed list is proven complete (seeds marked * sit in a unique box or their family's box)"
            )
        lines = [head, "the seed list is NOT proven complete: roots may lie in the unknown boxes"]
        if self.unknown == 0:
            lines[-1] = "the seed list is NOT proven complete: " + self._loose_text()
        for b in self.boxes:
            if b.status == "unknown":
                lines.append(
                    f"  type {b.system}: s1 in [{b.s[0, 0]:.6g}, {b.s[0, 1]:.6g}], "
                    f"s2 in [{b.s[1, 0]:.6g}, {b.s[1, 1]:.6g}] m: {b.reason}"
                )
                if len(lines) > 12:
                    lines.append("  ...")
                    break
        return "\n".join(lines)


def certify(contour: Contour, seeds: Sequence[object] = (), systems: Sequence[str] = SYSTEMS) -> Certificate:
    """Prove where every root of the seed systems lies on ``contour``.

    Parameters
    ----------
    contour : a uniform periodic B-spline of degree >= 3, or a piecewise contour: type 1 on
        lines, arcs and convex corners in closed form (:mod:`graspcore.certify.piecewise`);
        cells with a curved polynomial piece, and type 2 on piecewise contours, are reported
        unknown.
    seeds : the analysis' seeds (objects with ``type`` and ``grasp.u``); each unique box names
        the seed it holds.
    systems : the seed systems to certify ("1", "2s", "2a").

    Raises
    ------
    ContourError
        For splines of degree below 3, or an unknown system name.
    """
    from graspcore.certify.balls import SplineBalls
    from graspcore.certify.solver import SPLINE_BAND, Solver, Tally

    bad = [s for s in systems if s not in SYSTEMS]
    if bad or not systems:
        raise ContourError(f"unknown seed systems {bad!r}; choose from {SYSTEMS}")
    if contour.control_points is None:
        return _certify_pieces(contour, seeds, tuple(systems))
    if contour.degree < 3:
        raise ContourError(
            f"certificates need a B-spline of degree >= 3 (C2: its fields continuous); got {contour.degree}"
        )
    t0 = time.perf_counter()
    solver = Solver(SplineBalls(contour.control_points.tolist(), contour.degree), SPLINE_BAND)
    _mirror_lemma(contour, solver)
    tally = Tally()
    leaves = []
    for name in systems:
        leaves.extend(solver.solve(name, tally))
    n = contour.n_control
    n_unknown = sum(lf.status == "unknown" for lf in leaves)
    leaves = [lf for lf in leaves if lf.status == "unique"] + _mirror_reasons(
        contour, _merge_unknown([lf for lf in leaves if lf.status != "unique"])
    )
    boxes: list[CertBox] = []
    for lf in leaves:
        g = np.array([[lf.narrow[0], lf.narrow[1]], [lf.narrow[2], lf.narrow[3]]])
        seed = None
        if lf.status == "unique":
            big = np.array([[lf.box[0], lf.box[1]], [lf.box[2], lf.box[3]]])
            seed, g = _match_seed(seeds, lf.system, big, g, n)
        boxes.append(CertBox(lf.system, _to_s(contour, g), lf.status, seed, lf.reason, g))
    boxes.sort(key=lambda b: (SYSTEMS.index(b.system), b.status != "unique", b.s[0, 0], b.s[1, 0]))
    unknown = n_unknown
    held = {b.seed for b in boxes if b.seed is not None}
    if "2s" in systems and solver.mirror is not None:
        from graspcore.certify.band import band_seed_boxes

        # a 2s seed inside the band on a mirror line: proven by the mirror lemmas
        for i, g in band_seed_boxes(solver.mirror, seeds, held, n):
            boxes.append(CertBox("2s", _to_s(contour, g), "unique", i, "", g))
        boxes.sort(key=lambda b: (SYSTEMS.index(b.system), b.status != "unique", b.s[0, 0], b.s[1, 0]))
        held = {b.seed for b in boxes if b.seed is not None}
    # a seed outside every unique box (a type 2 point inside the band) leaves the list unproven
    loose = [i for i, sd in enumerate(seeds) if getattr(sd, "type", None) in systems and i not in held]
    return Certificate(
        complete=unknown == 0 and not loose,
        boxes=tuple(boxes),
        leaves=tally.leaves,
        excluded=tally.excluded,
        unknown=unknown,
        band=tally.band,
        band_spans=SPLINE_BAND,
        seconds=time.perf_counter() - t0,
        systems=tuple(systems),
    )


MIRROR_REASON = (
    "on the mirror pairs g1 + g2 = {c:g} (mod n) of the contour's mirror symmetry, where the symmetric "
    "field vanishes identically: det J holds 0 (a root of G along the line, or a near-continuum)"
)


KNOT_REASON = (
    "; at the knot point (g1, g2) = ({}, {}), where every region about the root crosses a knot "
    "(r‴ jumps there) and the mirror lemma, which needs one cell of spans, does not apply"
)


def _mirror_lemma(contour: Contour, solver: object) -> None:
    """Give the solver the mirror lemma (:mod:`graspcore.certify.mirror`) for the contour's
    mirror-pair lines, if it has any."""
    from graspcore.certify.mirror import MirrorLemma, exact_mirror_lines

    lines = exact_mirror_lines(contour)
    if lines:
        solver.mirror = MirrorLemma(solver.balls, lines)  # type: ignore[attr-defined]


def _mirror_reasons(contour: Contour, leaves: list[Leaf]) -> list[Leaf]:
    """Unknown 2s boxes (hulls of touching leaves) that meet a mirror-pair line
    (:mod:`graspcore.certify.symmetry`) say so."""
    from dataclasses import replace

    from graspcore.certify.symmetry import knot_point, meets_line, mirror_lines

    if not any(lf.status == "unknown" and lf.system == "2s" for lf in leaves):
        return leaves
    lines = mirror_lines(contour)
    out = []
    for lf in leaves:
        if lf.status == "unknown" and lf.system == "2s":
            hit = next((c for c in lines if meets_line(lf.box, c, contour.n_control)), None)
            if hit is not None:
                knot = knot_point(lf.box, hit, contour.n_control)
                why = MIRROR_REASON.format(c=hit) + ("" if knot is None else KNOT_REASON.format(*knot))
                lf = replace(lf, reason=why)
        out.append(lf)
    return out


def _certify_pieces(contour: Contour, seeds: Sequence[object], systems: tuple[str, ...]) -> Certificate:
    """The certificate of a piecewise contour: type 1 in closed form (MATH.md, "Certified
    seeds", "Piecewise contours"); type 2 is not certified there yet (one unknown box each)."""
    from graspcore.certify.piecewise import Pieces
    from graspcore.certify.solver import TYPE2_BAND

    t0 = time.perf_counter()
    m, big_l = contour.n_pieces, contour.perimeter
    boxes: list[CertBox] = []
    leaves = excluded = unknown = n_fam = 0
    if "1" in systems:
        res = Pieces(contour).solve()
        leaves, excluded, unknown = res.leaves, res.excluded, len(res.unknown)
        for r in res.roots:
            g = np.array([[_lower(r.g1), _upper(r.g1)], [_lower(r.g2), _upper(r.g2)]])
            s = _to_s(contour, g, m)
            seed, s = _match_seed_s(seeds, "1", s, big_l)
            boxes.append(CertBox("1", s, "unique", seed, "", g, corner=r.corner))
        for f in res.families:
            ends = np.array([[f.a[0].mid(), f.a[1].mid()], [f.b[0].mid(), f.b[1].mid()]], dtype=np.float64)
            g = np.array(
                [
                    [min(_lower(f.a[0]), _lower(f.b[0])), max(_upper(f.a[0]), _upper(f.b[0]))],
                    [min(_lower(f.a[1]), _lower(f.b[1])), max(_upper(f.a[1]), _upper(f.b[1]))],
                ]
            )
            s = _to_s(contour, g, m)
            ext = _s_of_g(contour, ends, m, s)
            boxes.append(CertBox("1", s, "family", _match_family(seeds, f, m), "", g, extent=ext, family=f.kind))
            n_fam += 1
        for o in res.unknown:
            g = np.array([[o.box[0], o.box[1]], [o.box[2], o.box[3]]])
            boxes.append(CertBox("1", _to_s(contour, g, m), "unknown", None, o.reason, g))
    band = 0
    if any(name != "1" for name in systems):
        got = _type2_pieces(contour, seeds, [x for x in systems if x != "1"])
        boxes += got[0]
        leaves, excluded, unknown, band, n_fam = (
            leaves + got[1],
            excluded + got[2],
            unknown + got[3],
            got[4],
            n_fam + got[5],
        )
    boxes.sort(
        key=lambda b: (SYSTEMS.index(b.system), ("unique", "family", "unknown").index(b.status), b.s[0, 0], b.s[1, 0])
    )
    held = {b.seed for b in boxes if b.seed is not None}
    loose = [i for i, sd in enumerate(seeds) if getattr(sd, "type", None) in systems and i not in held]
    return Certificate(
        complete=unknown == 0 and not loose,
        boxes=tuple(boxes),
        leaves=leaves,
        excluded=excluded,
        unknown=unknown,
        band=band,
        band_spans=TYPE2_BAND if any(x != "1" for x in systems) else 0.0,
        seconds=time.perf_counter() - t0,
        systems=systems,
        families=n_fam,
    )


DEGENERATE = {
    "lines": "the critical polynomial G vanishes identically on two lines: type 2 points here form continua, not seeds",
    "circle": "det J vanishes identically on one circle: type 2 points here form continua, not seeds",
}


def _type2_pieces(
    contour: Contour, seeds: Sequence[object], systems: list[str]
) -> tuple[list[CertBox], int, int, int, int, int]:
    """Type 2 on a piecewise contour, cell by cell (MATH.md, "Certified seeds", "Piecewise
    contours"): two lines or one circle are degenerate (G or det J ≡ 0: a ``family`` box of kind
    ``"degenerate"`` over the cell, or excluded for 2a on non-parallel lines, where r1' x r2' is a
    non-zero constant); every other cell by branch and prune on the pieces' own formulas.
    Returns (boxes, leaves, excluded, unknown, band, families)."""
    from graspcore.certify.piecewise import PARALLEL, PieceBalls, cell_boxes, read_pieces
    from graspcore.certify.solver import Solver, Tally

    m = contour.n_pieces
    pcs = read_pieces(contour)
    size = float(contour.size)
    solver = Solver(PieceBalls(contour))
    tally = Tally()
    boxes: list[CertBox] = []
    n_fam = 0
    raw: list[Leaf] = []
    for name in systems:
        for i in range(m):
            for j in range(m):
                a, b = pcs[i], pcs[j]
                kind = ""
                if a.kind == b.kind == "line":
                    cr = float(a.d[0] * b.d[1] - a.d[1] * b.d[0])
                    norm = math.hypot(float(a.d[0]), float(a.d[1])) * math.hypot(float(b.d[0]), float(b.d[1]))
                    if name == "2a" and abs(cr) > PARALLEL * norm:
                        tally.leaves += 1
                        tally.excluded += 1  # r1' x r2' = d1 x d2, a non-zero constant
                        continue
                    kind = "lines"
                elif a.kind == b.kind == "arc":
                    same = math.hypot(float(a.c[0] - b.c[0]), float(a.c[1] - b.c[1])) <= 1e-9 * size
                    if same and abs(float(a.r - b.r)) <= 1e-9 * size:
                        kind = "circle"
                if kind:
                    tally.leaves += 1
                    g = np.array([[float(i), float(i + 1)], [float(j), float(j + 1)]])
                    boxes.append(
                        CertBox(name, _to_s(contour, g, m), "family", None, DEGENERATE[kind], g, family="degenerate")
                    )
                    n_fam += 1
                    continue
                for box in cell_boxes(i, j):
                    raw.extend(solver.solve(name, tally, start=box))
    n_unknown = sum(lf.status == "unknown" for lf in raw)
    for lf in [lf for lf in raw if lf.status == "unique"] + _merge_unknown([lf for lf in raw if lf.status != "unique"]):
        g = np.array([[lf.narrow[0], lf.narrow[1]], [lf.narrow[2], lf.narrow[3]]])
        seed = None
        if lf.status == "unique":
            big = np.array([[lf.box[0], lf.box[1]], [lf.box[2], lf.box[3]]])
            seed, g = _match_seed(seeds, lf.system, big, g, m)
        boxes.append(CertBox(lf.system, _to_s(contour, g, m), lf.status, seed, lf.reason, g))
    return boxes, tally.leaves, tally.excluded, n_unknown, tally.band, n_fam


def _lower(x: object) -> float:
    from graspcore.certify.solver import _lower as lo

    return lo(x)  # type: ignore[arg-type]


def _upper(x: object) -> float:
    from graspcore.certify.solver import _upper as hi

    return hi(x)  # type: ignore[arg-type]


MATCH = 0.4e-9  # of the perimeter: a seed this close to a closed-form root is that root's


def _circ_in(x: float, lo: float, hi: float, big_l: float) -> bool:
    return any(lo <= x + k * big_l <= hi for k in (-1, 0, 1))


def _match_seed_s(seeds: Sequence[object], system: str, s: FloatArray, big_l: float) -> tuple[int | None, FloatArray]:
    """The seed of ``system`` within MATCH L of the closed-form root's box ``s`` (either finger
    order), and the box widened to hold it (a closed-form root is the only one so near)."""
    tol = MATCH * big_l
    for i, sd in enumerate(seeds):
        if getattr(sd, "type", None) != system or hasattr(sd, "extent"):
            continue
        ss = np.asarray(sd.grasp.s, dtype=np.float64)  # type: ignore[attr-defined]
        for a, b in ((ss[0], ss[1]), (ss[1], ss[0])):
            if _circ_in(a, s[0, 0] - tol, s[0, 1] + tol, big_l) and _circ_in(b, s[1, 0] - tol, s[1, 1] + tol, big_l):
                out = s.copy()
                for row, x in ((0, a), (1, b)):
                    x = next(x + k * big_l for k in (-1, 0, 1) if s[row, 0] - tol <= x + k * big_l <= s[row, 1] + tol)
                    out[row] = (min(out[row, 0], x), max(out[row, 1], x))
                return i, out
    return None, s


def _match_family(seeds: Sequence[object], f: object, m: int) -> int | None:
    """The family seed whose representative lies on the family ``f`` (either finger order)."""
    from flint import arb

    from graspcore.certify.piecewise import Root, _on_family

    for i, sd in enumerate(seeds):
        if not hasattr(sd, "extent"):
            continue
        g = np.asarray(sd.grasp.u, dtype=np.float64) * m  # type: ignore[attr-defined]
        for a, b in ((g[0], g[1]), (g[1], g[0])):
            if _on_family(Root(arb(float(a)), arb(float(b))), f, m, tol=1e-7):  # type: ignore[arg-type]
                return i
    return None


def _s_of_g(contour: Contour, ends: FloatArray, m: int, box: FloatArray) -> FloatArray:
    """Arc lengths (2, 2) of a family's two ends (rows), each read in the box's turn."""
    big_l = contour.perimeter
    s = contour.s_of_u(np.mod(ends / m, 1.0).ravel()).reshape(2, 2)
    for col in range(2):
        for row in range(2):
            x = s[row, col]
            s[row, col] = min(
                (x + k * big_l for k in (-1, 0, 1, 2)), key=lambda y: abs(y - 0.5 * (box[col, 0] + box[col, 1]))
            )
    return s


def _merge_unknown(leaves: list[Leaf]) -> list[Leaf]:
    """Unknown leaves of one system that touch (share a point) merged into their hulls, the
    reason of the first kept (a fold's or a continuum's cluster of leaves is one box)."""
    from graspcore.certify.solver import Leaf

    out: list[Leaf] = []
    for name in SYSTEMS:
        group = sorted((lf for lf in leaves if lf.system == name), key=lambda lf: lf.box)
        parent = list(range(len(group)))
        for i, a in enumerate(group):
            for j in range(i + 1, len(group)):
                b = group[j]
                if b.box[0] > a.box[1]:
                    break  # sorted by p_lo: no later box reaches back to a
                if b.box[2] <= a.box[3] and a.box[2] <= b.box[3]:
                    parent[_find(parent, j)] = _find(parent, i)
        hulls: dict[int, Leaf] = {}
        for i, lf in enumerate(group):
            r = _find(parent, i)
            h = hulls.get(r)
            if h is None:
                hulls[r] = lf
            else:
                box = (
                    min(h.box[0], lf.box[0]),
                    max(h.box[1], lf.box[1]),
                    min(h.box[2], lf.box[2]),
                    max(h.box[3], lf.box[3]),
                )
                hulls[r] = Leaf(name, "unknown", box, box, h.reason)
        out.extend(hulls.values())
    return out


def _find(parent: list[int], i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def _match_seed(
    seeds: Sequence[object], system: str, big: FloatArray, narrow: FloatArray, n: int
) -> tuple[int | None, FloatArray]:
    """The seed of ``system`` inside the proven box ``big`` (either finger order, g mod n), and
    the reported box: the hull of ``narrow`` and the seed (still inside ``big``, so it holds the
    one root and the seed)."""
    for i, sd in enumerate(seeds):
        if getattr(sd, "type", None) != system:
            continue
        u = np.asarray(sd.grasp.u, dtype=np.float64)  # type: ignore[attr-defined]
        for pair in (u, u[::-1]):
            g = pair * n
            g = g + n * np.floor((big[:, 0] - g) / n + 1.0)  # the copy at or above the box's start
            g = np.where(g - n >= big[:, 0], g - n, g)
            if np.all((big[:, 0] <= g) & (g <= big[:, 1])):
                hull = np.stack([np.minimum(narrow[:, 0], g), np.maximum(narrow[:, 1], g)], axis=1)
                return i, hull
    return None, narrow


def _to_s(contour: Contour, g: FloatArray, n: int | None = None) -> FloatArray:
    """Arc-length box of a knot-coordinate box (2, 2) (``n`` spans: the control points, or
    the pieces of a piecewise contour), ends moved out by S_MARGIN L."""
    big_l = contour.perimeter
    n = contour.n_control if n is None else n
    out = np.empty((2, 2))
    for i in range(2):
        lo, hi = float(g[i, 0]), float(g[i, 1])
        turns = math.floor(lo / n)
        lo_u, hi_u = lo / n - turns, hi / n - turns
        s = contour.s_of_u(np.mod(np.array([lo_u, hi_u]), 1.0))
        s_lo = float(s[0]) - S_MARGIN * big_l
        s_hi = float(s[1]) + (big_l if hi_u >= 1.0 else 0.0) + S_MARGIN * big_l
        if s_lo < 0:
            s_lo, s_hi = s_lo + big_l, s_hi + big_l
        out[i] = (s_lo, s_hi)
    return out
