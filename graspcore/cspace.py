"""The friction function on a grid over the C-space torus (MATH.md, "A grasp").

Axis 0 of every grid is finger 1 (s1), axis 1 is finger 2 (s2); node ``i`` sits at arc length
``s_i = i L / n``. Both axes wrap (the C-space is a torus).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from graspcore import _kernels
from graspcore._types import FloatArray
from graspcore.contour import Contour, Frame


@dataclass(frozen=True, eq=False)
class CSpaceMap:
    """S, α1, α2 and feasibility on an ``n × n`` arc-length grid.

    Attributes
    ----------
    perimeter : L.
    s, u : (n,) arc length and spline parameter of the grid nodes (``s_i = i L / n``).
    friction : (n, n) S(s1_i, s2_j); +inf where infeasible. Symmetric.
    feasible : (n, n) both fingers push into the body.
    alpha1, alpha2 : (n, n) paper angles in radians (properties, computed on first use).
    """

    perimeter: float
    s: FloatArray
    u: FloatArray
    friction: FloatArray
    feasible: NDArray[np.bool_]
    _frame: Frame
    _pairs: GridPairs | None = None
    _contact_radius: float = 0.0

    @property
    def n(self) -> int:
        return int(self.s.size)

    def __getstate__(self) -> dict[str, Any]:
        # A map crossing a process boundary (the app's analysis helper) leaves the angle grids
        # behind: six n × n arrays, 7/8 of its pickle. They follow on first use, bitwise equal.
        state = dict(self.__dict__)
        state["_pairs"] = None
        for derived in ("_angle_pairs", "alpha1", "alpha2"):
            state.pop(derived, None)
        return state

    @cached_property
    def _angle_pairs(self) -> GridPairs:
        # a map made by friction_map holds S only: the angles' grids on first use
        return self._pairs if self._pairs is not None else _grid_pairs(self._frame, self._contact_radius)

    @cached_property
    def alpha1(self) -> FloatArray:
        """(n, n) α1 in radians (computed on first use)."""
        return self._angle_pairs.alpha1

    @cached_property
    def alpha2(self) -> FloatArray:
        """(n, n) α2 in radians (computed on first use)."""
        return self._angle_pairs.alpha2

    def region(self, mu: float) -> NDArray[np.bool_]:
        """Force-closure region {S < μ}, shape (n, n)."""
        return self.friction < mu

    def region_labels(self, mu: float) -> tuple[NDArray[np.int32], int]:
        """Connected components of {S < μ} on the torus (4-connected, seams joined).

        Returns
        -------
        labels : (n, n) int32, 0 outside the region, 1..k inside.
        k : number of components.
        """
        return _torus_labels(self.region(mu))

    def count_regions(self, mu: float, distinct_grasps: bool = True) -> int:
        """Number of regions of {S < μ}.

        With ``distinct_grasps`` a region and its mirror image across s1 = s2 (the same grasps
        with the fingers swapped) count once.
        """
        labels, k = self.region_labels(mu)
        if not distinct_grasps or k == 0:
            return k
        return int(np.unique(mirror_roots(labels, k)[1:]).size)


def union_roots(k: int, pairs: NDArray[np.integer[Any]]) -> NDArray[np.intp]:
    """Union-find over labels 0..k joined by ``pairs`` (m, 2): the smallest label of each
    label's class, shape (k + 1,)."""
    parent = np.arange(k + 1)

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = int(parent[x])
        return x

    for a, b in pairs:
        ra, rb = find(int(a)), find(int(b))
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([find(i) for i in range(k + 1)], dtype=np.intp)


def mirror_roots(labels: NDArray[np.int32], k: int) -> NDArray[np.intp]:
    """Per label (0..k) the representative of its grasp region: a region and its mirror image
    across s1 = s2 are the same grasps with the fingers swapped."""
    inside = labels > 0
    a, b = labels[inside].astype(np.int64), labels.T[inside].astype(np.int64)
    # only the cells whose mirror carries another label join anything; one 1-D unique of
    # their pairs (a row-wise unique over every inside cell took 10 ms at μ = 1, grid 256)
    differ = a != b
    keys = np.unique(a[differ] * (k + 1) + b[differ])
    return union_roots(k, np.stack([keys // (k + 1), keys % (k + 1)], axis=1))


def _torus_labels(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int32], int]:
    labels, k = _kernels.label_components(mask)  # scipy.ndimage.label's numbering
    if k == 0:
        return labels, 0
    seams = []
    for a_edge, b_edge in ((labels[:, 0], labels[:, -1]), (labels[0, :], labels[-1, :])):
        both = (a_edge > 0) & (b_edge > 0)
        seams.append(np.stack([a_edge[both], b_edge[both]], axis=1))
    roots = union_roots(k, np.concatenate(seams))
    uniq, dense = np.unique(roots, return_inverse=True)
    # root 0 is the background and stays 0
    relabel = dense.astype(np.int32)
    return relabel[labels], int(uniq.size - 1)


@dataclass(frozen=True, eq=False)
class GridPairs:
    """Grasp fields at all node pairs, shape (n, n) each (axis 0 = finger 1).

    The same names as :class:`graspcore.grasp.PairFields`, so curve and seed code reads
    either.
    """

    friction: FloatArray
    symmetry: FloatArray
    anti_symmetry: FloatArray
    critical: FloatArray
    cos_b1: FloatArray
    sin_b1: FloatArray
    cos_b2: FloatArray
    sin_b2: FloatArray

    @cached_property
    def feasible(self) -> NDArray[np.bool_]:
        """Finite S (read by the map, the three tracers and the three seed systems)."""
        feasible = np.isfinite(self.friction)
        feasible.flags.writeable = False
        return feasible

    @property
    def alpha1(self) -> FloatArray:
        return np.arctan2(self.sin_b1, self.cos_b1)

    @property
    def alpha2(self) -> FloatArray:
        return -np.arctan2(self.sin_b2, self.cos_b2)


@dataclass(frozen=True, eq=False)
class GridFields:
    """Everything evaluated at the grid nodes, shared by the map, the curves and the seeds.

    Attributes
    ----------
    frame : geometry at the n nodes.
    pairs : :class:`GridPairs` of shape (n, n).
    """

    contour: Contour
    frame: Frame
    pairs: GridPairs

    @property
    def n(self) -> int:
        return int(self.frame.u.size)

    @cached_property
    def cspace(self) -> CSpaceMap:
        pf = self.pairs
        feasible = pf.feasible
        for a in (pf.friction, feasible):
            a.flags.writeable = False
        return CSpaceMap(
            perimeter=self.contour.perimeter,
            s=self.frame.s,
            u=self.frame.u,
            friction=pf.friction,
            feasible=feasible,
            _frame=self.frame,
            _pairs=pf,
            _contact_radius=self.contour.contact_radius,
        )


def _node_frame(contour: Contour, n: int) -> Frame:
    """Geometry at the ``n`` grid nodes ``s_i = i L / n``."""
    if n < 8:
        raise ValueError("the C-space grid needs at least 8 nodes per side")
    s = np.arange(n, dtype=np.float64) * (contour.perimeter / n)
    u = contour.u_of_s(s)
    # the grid kernels read r, t and κ: dκ/ds (a Python pass over third derivatives) is left NaN
    fr = contour.frame(u, with_s=False, with_dkappa=False)
    return Frame(u=fr.u, s=s, r=fr.r, t=fr.t, n=fr.n, kappa=fr.kappa, dkappa=fr.dkappa, speed=fr.speed)


def _node_rows(fr: Frame) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    c = np.ascontiguousarray
    return c(fr.r[:, 0]), c(fr.r[:, 1]), c(fr.t[:, 0]), c(fr.t[:, 1]), c(fr.kappa)


def _grid_pairs(fr: Frame, contact_radius: float = 0.0) -> GridPairs:
    arrays = _kernels.grid_fields(*_node_rows(fr), contact_radius)
    for a in arrays:
        a.flags.writeable = False
    friction, sym, anti, crit, cos_b1, sin_b1 = arrays
    # swapping the fingers exchanges β1 and β2: their grids are transposes
    return GridPairs(friction, sym, anti, crit, cos_b1, sin_b1, cos_b1.T, sin_b1.T)


def grid_fields(contour: Contour, n: int) -> GridFields:
    """Evaluate the grasp fields on the ``n × n`` arc-length grid."""
    return grid_fields_at(contour, _node_frame(contour, n))


def grid_fields_at(contour: Contour, frame: Frame) -> GridFields:
    """The grasp fields on the grid of the nodes of ``frame`` (any spacing; u, s, r, t and κ are read)."""
    return GridFields(contour=contour, frame=frame, pairs=_grid_pairs(frame, contour.contact_radius))


def friction_map(contour: Contour, n: int = 256) -> CSpaceMap:
    """S, α1, α2 and feasibility on an ``n × n`` arc-length grid (see :class:`CSpaceMap`).

    Only S is computed here (one n × n array, not the six the curves and seeds need: a sixth
    of the memory written); α1 and α2 follow on first use. The values are those of
    ``grid_fields(contour, n).cspace``, bitwise.
    """
    fr = _node_frame(contour, n)
    friction = _kernels.grid_friction(*_node_rows(fr), contour.contact_radius)
    feasible = np.isfinite(friction)
    for a in (friction, feasible):
        a.flags.writeable = False
    return CSpaceMap(
        perimeter=contour.perimeter, s=fr.s, u=fr.u, friction=friction, feasible=feasible, _frame=fr,
        _contact_radius=contour.contact_radius,
    )  # fmt: skip
