"""Closed planar contours: uniform periodic B-splines and piecewise chains of lines and arcs.

Conventions (docs/MATH.md, "Contour"): the curve is closed and simple, oriented
counter-clockwise; ``u`` in [0, 1) is the global parameter and ``s`` in [0, L) arc length from
``u = 0``. ``t = dr/ds`` is the unit tangent, ``n = (t_y, -t_x)`` the outward unit normal and
``kappa`` the signed curvature, positive where convex. Every contour is evaluated through its
piece table (:mod:`graspcore.pieces`): piece ``j`` covers ``u`` in ``[j/m, (j+1)/m)``. A
B-spline contour (C², from control points; segment ``j`` uses ``P_j .. P_{j+k}``, indices mod
``n``) has one POLY piece per segment; a piecewise contour (:meth:`Contour.from_pieces`) is
given by its table and may have corners at the joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore import _kernels
from graspcore import pieces as _pieces
from graspcore._types import FloatArray
from graspcore.errors import ContourError
from graspcore.pieces import Corners, _piece_matrix

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(12)
_GL6_NODES, _GL6_WEIGHTS = np.polynomial.legendre.leggauss(6)
# Samples per segment used for validity checks, hulls and root bracketing.
_DENSE = 32
_MAX_DEGREE = 7


def _poly_derivative(coef: FloatArray) -> FloatArray:
    """Derivative of power-basis coefficients along axis 1 (shape kept, top term zero)."""
    out = np.zeros_like(coef)
    powers = np.arange(1, coef.shape[1])
    out[:, :-1] = coef[:, 1:] * powers[None, :, None]
    return out


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class Frame:
    """Differential geometry of a contour at ``m`` parameters.

    Attributes
    ----------
    u, s : (m,) spline parameter and arc length.
    r : (m, 2) points.
    t : (m, 2) unit tangents (direction of increasing ``s``).
    n : (m, 2) outward unit normals ``(t_y, -t_x)``.
    kappa : (m,) signed curvature, > 0 at convex points.
    dkappa : (m,) derivative of curvature with respect to arc length.
    speed : (m,) ``|dr/du|`` (so ``ds = speed * du``).
    """

    u: FloatArray
    s: FloatArray
    r: FloatArray
    t: FloatArray
    n: FloatArray
    kappa: FloatArray
    dkappa: FloatArray
    speed: FloatArray


@dataclass(frozen=True, eq=False)
class Contour:
    """A closed, simple, counter-clockwise contour: a uniform periodic B-spline or a piecewise
    chain of lines, arcs and polynomial pieces.

    Build one with :meth:`from_control_points` (or :func:`fit_points` for sampled outlines) or
    :meth:`from_pieces`. Construction validates the input and raises :class:`ContourError`
    with a reason.

    Attributes
    ----------
    control_points : (n, 2) control polygon in metres, counter-clockwise, read-only; None for
        a piecewise contour.
    degree : spline degree ``k`` (3 by default, 3 to 7 accepted); 0 for a piecewise contour.
    input_was_clockwise : True if the given polygon (or table) was reversed to make it CCW.
    piece_table : the (m, 14) table of a piecewise contour (None for a B-spline, whose table
        :attr:`pieces` is derived from its control points).
    contact_radius : R of the disc fingers whose centres this contour carries (m, >= 0; 0
        for point fingers). For R > 0 (the R-offset of a part, :func:`graspcore.families.finger_offset`)
        the grasp quantities (S, α, J, the curve sets) are taken at the contact points
        p = r - R n on the part (MATH.md, "Disc fingers: S at the contact points"); the frames
        (:meth:`frame`) stay those of this curve, the disc centres.
    """

    control_points: FloatArray | None
    degree: int = 3
    input_was_clockwise: bool = False
    piece_table: FloatArray | None = None
    contact_radius: float = 0.0

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_control_points(cls, points: ArrayLike, degree: int = 3) -> Contour:
        """Validate a control polygon, orient it CCW and build the contour.

        Parameters
        ----------
        points : (n, 2) control points ``P_0 .. P_{n-1}`` (any orientation).
        degree : spline degree, 3 to 7.
        """
        if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)):
            raise ContourError("degree must be a whole number")
        k = int(degree)
        if not 3 <= k <= _MAX_DEGREE:
            raise ContourError(f"degree must be between 3 and {_MAX_DEGREE} (C² curvature is needed), got {k}")
        try:
            pts = np.array(points, dtype=np.float64)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ContourError("control points must be an (n, 2) array of numbers") from exc
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ContourError(f"control points must be an (n, 2) array, got shape {pts.shape}")
        n = pts.shape[0]
        if n < k + 1:
            raise ContourError(f"a degree-{k} contour needs at least {k + 1} control points, got {n}")
        if not np.all(np.isfinite(pts)):
            bad = int(np.argwhere(~np.isfinite(pts))[0, 0])
            raise ContourError(f"control point {bad} is not a finite number (NaN or infinity)")
        size = _extent(pts)
        if not 1e-9 < size < 1e9:
            raise ContourError(f"contour size {size:.3g} m is outside the supported range 1e-9 .. 1e9 m")
        _check_offset(pts, size, "the contour")
        gaps = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
        if np.any(gaps <= 1e-12 * size):
            i = int(np.argmax(gaps <= 1e-12 * size))
            raise ContourError(
                f"control points {i} and {(i + 1) % n} coincide (duplicate consecutive points)",
                where=(float(pts[i, 0]), float(pts[i, 1])),
            )
        area = _control_polygon_spline_area(pts, k)
        if abs(area) <= 1e-10 * size * size:
            probe = cls(control_points=pts, degree=k)
            spread = np.linalg.svd(probe.dense_points - probe.dense_points.mean(axis=0), compute_uv=False)
            if spread[1] > 1e-6 * spread[0]:
                probe._check_simple()  # lobes of opposite sign cancel: say where it crosses
            raise ContourError("contour encloses no area (collinear or coincident control points)")
        clockwise = area < 0
        if clockwise:
            pts = pts[::-1].copy()
        pts.flags.writeable = False
        contour = cls(control_points=pts, degree=k, input_was_clockwise=bool(clockwise))
        contour._check_regular()
        contour._check_simple()
        return contour

    @classmethod
    def from_pieces(cls, pieces: ArrayLike) -> Contour:
        """Validate a piece table (:mod:`graspcore.pieces`), orient it CCW and build the contour.

        Parameters
        ----------
        pieces : (m, 14) table of POLY and ARC rows, consecutive pieces joined, closed.
        """
        tab = _pieces.check_pieces(pieces)
        span = np.ptp(np.vstack(_pieces.end_points(tab)), axis=0)
        size = max(float(np.hypot(span[0], span[1])), float(np.max(tab[:, _pieces.ARC_R], initial=0.0)))
        area = _pieces.signed_area(tab)
        if abs(area) <= 1e-10 * size * size:
            raise ContourError("contour encloses no area (collinear or coincident pieces)")
        clockwise = area < 0
        if clockwise:
            tab = _pieces.reversed_pieces(tab)
        contour = cls(control_points=None, degree=0, input_was_clockwise=bool(clockwise), piece_table=tab)
        _check_offset(np.asarray(contour.dense_points), contour.size, "the contour")
        contour._check_regular()
        contour._check_simple()
        return contour

    def __post_init__(self) -> None:
        rad = self.contact_radius
        if isinstance(rad, bool) or not isinstance(rad, (int, float)) or not (math.isfinite(rad) and rad >= 0):
            raise ContourError(f"the contact radius must be a finite number >= 0, got {rad!r}")
        object.__setattr__(self, "contact_radius", float(rad))
        if self.piece_table is not None:
            tab = np.asarray(self.piece_table, dtype=np.float64)
            if self.control_points is not None or tab.ndim != 2 or tab.shape[1] < _pieces.WIDTH:
                raise ContourError("use Contour.from_pieces to build a piecewise contour")
            last = tab[:, -1]
            if np.any(last != 0):
                # a table read back from :attr:`pieces` (e.g. sent to another process) carries R
                # in its last column: the contact radius, kept as such and stripped from the table
                r0 = float(last[0])
                if not (np.all(last == r0) and r0 > 0) or self.contact_radius not in (0.0, r0):
                    raise ContourError(
                        "the last column of a piece table holds the contact radius of disc fingers: "
                        "one value >= 0 on every row"
                    )
                object.__setattr__(self, "contact_radius", r0)
                tab = tab.copy()
                tab[:, -1] = 0.0
            if tab.flags.writeable:
                tab = tab.copy()
                tab.flags.writeable = False
            object.__setattr__(self, "piece_table", tab)
            return
        pts = np.asarray(self.control_points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < self.degree + 1:
            raise ContourError("use Contour.from_control_points to build a contour")
        if pts.flags.writeable:
            pts = pts.copy()
            pts.flags.writeable = False
        object.__setattr__(self, "control_points", pts)

    # ----------------------------------------------------------------- basics
    @property
    def is_piecewise(self) -> bool:
        """True for a contour built from a piece table (no control points)."""
        return self.piece_table is not None

    @property
    def spline_control_points(self) -> FloatArray:
        """The B-spline's control points (n, 2): what the snake and the tracker move.

        Raises
        ------
        ContourError
            For a piecewise contour, which has none.
        """
        if self.control_points is None:
            raise ContourError("an outline of lines, arcs and Béziers has no B-spline control points to track")
        return self.control_points

    @property
    def n_control(self) -> int:
        """Number of control points (and of spline segments); 0 for a piecewise contour."""
        return 0 if self.control_points is None else int(self.control_points.shape[0])

    @cached_property
    def memo(self) -> dict[Any, Any]:
        """Derived objects other modules build once per contour (its disc-finger offsets, for
        one), kept on the contour so they live and die with it: a module-level weak-keyed cache
        whose values refer back to their key (an offset names its part) would never let either go."""
        return {}

    @cached_property
    def pieces(self) -> FloatArray:
        """The piece table every kernel evaluates, (m, W) read-only (:mod:`graspcore.pieces`):
        the given table, or the B-spline's segments converted exactly to POLY rows. With a
        :attr:`contact_radius` R > 0 its last column (unused by the rows) holds R, which is how
        every kernel learns where the contacts are."""
        if self.piece_table is not None:
            tab = self.piece_table
        else:
            assert self.control_points is not None  # a B-spline
            tab = _pieces.bspline_to_pieces(self.control_points, self.degree)
        if self.contact_radius == 0:
            return tab
        tab = tab.copy()
        tab[:, -1] = self.contact_radius
        tab.flags.writeable = False
        return tab

    def with_contact_radius(self, radius: float) -> Contour:
        """This curve as the centre path of disc fingers of radius ``radius`` (see
        :attr:`contact_radius`; 0 gives point fingers). The curve itself is unchanged."""
        return replace(self, contact_radius=float(radius))

    @property
    def n_pieces(self) -> int:
        """Number of pieces m (the B-spline's segment count)."""
        return int(self.pieces.shape[0])

    @cached_property
    def corners(self) -> Corners:
        """Joints where the tangent direction jumps, with turning angles and normal cones
        (none on a B-spline)."""
        return _pieces.corners(self.pieces)

    def derivatives(self, u: ArrayLike, order: int = 2) -> list[FloatArray]:
        """Point and u-derivatives up to ``order`` (at most 3).

        Parameters
        ----------
        u : (m,) global parameters (taken mod 1).

        Returns
        -------
        list of ``order + 1`` arrays of shape (m, 2): ``r, dr/du, d²r/du², ...``.
        """
        return _pieces.evaluate(self.pieces, u, order)

    def point(self, u: ArrayLike) -> FloatArray:
        """Points ``r(u)``, shape (m, 2)."""
        return self.derivatives(u, order=0)[0]

    def frame(self, u: ArrayLike, with_s: bool = True, with_dkappa: bool = True) -> Frame:
        """Differential geometry at parameters ``u`` (shape (m,)); see :class:`Frame`.

        ``with_s=False`` / ``with_dkappa=False`` skip arc length / dκ/ds (left NaN) on hot paths.
        """
        uu = np.mod(np.atleast_1d(np.asarray(u, dtype=np.float64)), 1.0)
        # compiled: the kernels' own frame evaluation (arcs in closed form)
        rows = _kernels.curve_frames(self.pieces, uu)
        t = rows[:, 2:4]
        speed = rows[:, 5]
        if with_dkappa:
            _, r1, r2, r3 = self.derivatives(uu, order=3)
            c12 = _cross(r1, r2)
            dk_du = _cross(r1, r3) / speed**3 - 3.0 * c12 * np.einsum("ij,ij->i", r1, r2) / speed**5
            dkappa = dk_du / speed
            arc = self.pieces[_pieces.locate(self.n_pieces, uu)[0], _pieces.KIND] == _pieces.PieceKind.ARC
            dkappa[arc] = 0.0  # constant curvature, without the rounding of the formula
        else:
            dkappa = np.full_like(uu, np.nan)
        return Frame(
            u=uu,
            s=self.s_of_u(uu) if with_s else np.full_like(uu, np.nan),
            r=rows[:, 0:2],
            t=t,
            n=np.stack([t[:, 1], -t[:, 0]], axis=1),
            kappa=rows[:, 4],
            dkappa=dkappa,
            speed=speed,
        )

    # ----------------------------------------------------------------- arc length
    @cached_property
    def arc_table(self) -> tuple[int, FloatArray, FloatArray, FloatArray]:
        """(sub-intervals per segment Q, cumulative arc length at the nQ + 1 breakpoints, and
        the Gauss-Legendre nodes and weights for partial sub-intervals).

        Q doubles until the 12-point totals agree to 1e-14. Points then integrate from their
        sub-interval's start; if a finer table makes 6 points agree with 12 on every
        sub-interval to 1e-16 of L, that table and rule are used (half the cost per point,
        and a shorter partial interval only integrates more exactly); else the 12-point one.
        """
        n, tab = self.n_pieces, self.pieces
        previous: FloatArray | None = None
        q = 1
        while True:
            lengths = _kernels.subinterval_lengths(tab, n * q, _GL_NODES, _GL_WEIGHTS)
            total = float(lengths.sum())
            if previous is not None and abs(total - float(previous.sum())) <= 1e-14 * total:
                break
            if q >= 256:
                break
            previous = lengths
            q *= 2
        nodes, weights = _GL_NODES, _GL_WEIGHTS
        q6 = q
        while q6 <= 256:
            fine = lengths if q6 == q else _kernels.subinterval_lengths(tab, n * q6, _GL_NODES, _GL_WEIGHTS)
            coarse = _kernels.subinterval_lengths(tab, n * q6, _GL6_NODES, _GL6_WEIGHTS)
            if float(np.max(np.abs(fine - coarse))) <= 1e-16 * total:
                q, lengths, nodes, weights = q6, fine, _GL6_NODES, _GL6_WEIGHTS
                break
            q6 *= 2
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        cum.flags.writeable = False
        return q, cum, nodes, weights

    @cached_property
    def arc_kernel_args(self) -> _kernels.ArcTable:
        """:attr:`arc_table` as the arc-length kernels take it."""
        q, cum, nodes, weights = self.arc_table
        return _kernels.ArcTable(self.pieces, self.n_pieces * q, cum, nodes, weights)

    @property
    def perimeter(self) -> float:
        """Total arc length L in metres."""
        return float(self.arc_table[1][-1])

    def s_of_u(self, u: ArrayLike) -> FloatArray:
        """Arc length from ``u = 0`` to ``u`` (u taken mod 1), shape (m,)."""
        uu = np.ascontiguousarray(np.atleast_1d(np.asarray(u, dtype=np.float64)))
        return _kernels.arc_length(self.arc_kernel_args, uu)

    def u_of_s(self, s: ArrayLike) -> FloatArray:
        """Spline parameter at arc length ``s`` (s taken mod L), shape (m,); Newton to ~1e-15."""
        ss = np.mod(np.atleast_1d(np.asarray(s, dtype=np.float64)), self.perimeter)
        return _kernels.param_of_arc_length(self.arc_kernel_args, ss)

    # ----------------------------------------------------------------- global shape
    @cached_property
    def signed_area(self) -> float:
        """Enclosed area (positive: the contour is stored counter-clockwise)."""
        if self.control_points is None:
            return _pieces.signed_area(self.pieces)
        return _control_polygon_spline_area(self.control_points, self.degree)

    @cached_property
    def size(self) -> float:
        """Characteristic size: the diagonal of the curve's bounding box (metres)."""
        x, y = self.dense_frames[:, 0], self.dense_frames[:, 1]
        # per column: numpy's axis-0 reduction of an (m, 2) array is 10x slower
        return float(np.hypot(x.max() - x.min(), y.max() - y.min()))

    @cached_property
    def dense_u(self) -> FloatArray:
        """Parameters of ``_DENSE`` uniform samples per piece, shape (32 m,)."""
        u = np.arange(self.n_pieces * _DENSE) / (self.n_pieces * _DENSE)
        u.flags.writeable = False
        return u

    @cached_property
    def dense_frames(self) -> FloatArray:
        """Rows (rx, ry, tx, ty, κ, |dr/du|) at :attr:`dense_u`, shape (32 n, 6): one compiled
        pass shared by the points, the regularity check and the curvature bound."""
        rows = _kernels.curve_frames(self.pieces, np.asarray(self.dense_u))
        rows.flags.writeable = False
        return rows

    @cached_property
    def dense_points(self) -> FloatArray:
        """Curve points at :attr:`dense_u`, shape (32 n, 2)."""
        p = np.ascontiguousarray(self.dense_frames[:, 0:2])
        p.flags.writeable = False
        return p

    def inflections(self) -> FloatArray:
        """Parameters u where the curvature changes sign, sorted, shape (m,)."""
        return self._sign_change_roots(lambda u: self.frame(u, with_s=False).kappa)

    def _sign_change_roots(self, fn: object) -> FloatArray:
        """Roots of a smooth periodic function of u bracketed on the dense grid (bisection)."""
        f = fn  # type: ignore[assignment]
        u0 = np.asarray(self.dense_u)
        v0 = f(u0)  # type: ignore[operator]
        sign_change = np.sign(v0) != np.sign(np.roll(v0, -1))
        lo = u0[sign_change]
        hi = lo + 1.0 / u0.size
        flo = v0[sign_change]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            fm = f(mid)  # type: ignore[operator]
            left = np.sign(fm) == np.sign(flo)
            lo = np.where(left, mid, lo)
            flo = np.where(left, fm, flo)
            hi = np.where(left, hi, mid)
        return np.sort(np.mod(0.5 * (lo + hi), 1.0))

    @cached_property
    def _hull_normals(self) -> tuple[FloatArray, FloatArray, float, FloatArray]:
        """Hull vertices of 8-per-segment samples: (u, unwrapped normal angle, sample spacing,
        the vertices' points (m, 2)).

        Around the hull of a smooth curve the normal angle increases monotonically by 2π
        (constant along bitangent bridges), so the two sampled vertices bracketing a direction
        give a quick lower bound of its support (:meth:`supports_at`'s prefilter; the support
        itself is exact, :meth:`support`).
        """
        from graspcore._hull import convex_hull

        step = _DENSE // 8
        u = np.asarray(self.dense_u[::step])
        pts = np.asarray(self.dense_points[::step])
        if self._straight_edged:
            # a polygon's hull vertices are among its vertices: those alone (any curve points
            # give the prefilter's lower bound; 8 samples an edge were 12,700 to sort at 1,600)
            u = np.arange(self.n_pieces) / self.n_pieces
            pts, _ = _pieces.end_points(self.pieces)
        verts = convex_hull(pts)  # CCW
        uh, ph = u[verts], pts[verts]
        nrm = self.frame(uh, with_s=False, with_dkappa=False).n
        ang = np.unwrap(np.arctan2(nrm[:, 1], nrm[:, 0]))
        first = int(np.argmin(ang))
        uh, ang, ph = np.roll(uh, -first), np.roll(ang, -first), np.roll(ph, -first, axis=0)
        ang = np.maximum.accumulate(np.unwrap(ang))
        return uh, ang, 1.0 / u.size, ph

    @cached_property
    def _straight_edged(self) -> bool:
        """Every piece a straight line (a POLY row with no term beyond the linear one)."""
        tab = np.asarray(self.pieces)
        nc = _pieces.poly_terms(tab)
        return bool(np.all(tab[:, _pieces.KIND] == _pieces.PieceKind.POLY)) and not (
            np.any(tab[:, 3 : 1 + nc]) or np.any(tab[:, 3 + nc : 1 + 2 * nc])
        )

    def _bracketing_hull_vertices(self, e: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """For unit directions ``e`` (m, 2): the two sampled hull vertices whose normal angles
        bracket each direction's angle (indices into :attr:`_hull_normals`)."""
        uh, ang, _, _ = self._hull_normals
        phi = np.arctan2(e[:, 1], e[:, 0])
        phi = ang[0] + np.remainder(phi - ang[0], 2 * np.pi)
        k = np.clip(np.searchsorted(ang, phi, side="right") - 1, 0, uh.size - 1)
        return k, (k + 1) % uh.size

    @cached_property
    def _support_table(self) -> Any:
        """The pieces that can carry a support point (:func:`graspcore._hull.support_table`),
        pruned against the hull of :attr:`dense_points`."""
        from graspcore._hull import support_table

        return support_table(self.pieces, np.asarray(self.dense_points))

    def support(self, directions: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Exact support function ``h(e) = max_u e . r(u)`` and its maximiser.

        The maximum over every candidate (docs/MATH.md, "Exact support and hull"): the piece
        ends, the roots of ``e . r'(t)`` on POLY pieces and the point ``c + R e`` of convex
        arcs whose range holds ``e``, on the pieces that can reach the hull.

        Parameters
        ----------
        directions : (m, 2) unit vectors ``e``.

        Returns
        -------
        h : (m,) support values; u : (m,) a parameter where the maximum is attained (on a flat
        edge along ``e⊥``, one of its points).
        """
        h, u, _ = self.support_points(directions)
        return h, u

    def support_points(self, directions: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`support` and the support points ``r(u)`` (m, 2)."""
        from graspcore._hull import support

        e = np.atleast_2d(np.asarray(directions, dtype=np.float64))
        tab = self._support_table
        if self._support_compiled:
            # a B-spline of degree <= 3: the same query compiled in one pass (the same floats)
            from graspcore import _smooth_c

            e = np.ascontiguousarray(e)
            return _smooth_c.support_poly(
                tab.m, tab.vert_p, tab.vert_u, tab.vert_ang, tab.poly_index, tab.poly_coef, tab.poly_dcoef,
                tab.poly_bins, tab.poly_list, e, np.arctan2(e[:, 1], e[:, 0]),
            )  # fmt: skip
        return support(tab, e)

    @property
    def _support_compiled(self) -> bool:
        """Whether :meth:`support_points` runs compiled (a B-spline of degree <= 3: no arcs)."""
        if self.is_piecewise:
            return False
        tab = self._support_table
        return bool(tab.arc_index.size == 0 and tab.poly_dcoef.shape[1] <= 3)

    def on_hull(self, u: ArrayLike, rtol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether ``r(u)`` lies on the convex hull (its tangent line supports the curve)."""
        fr = self.frame(u, with_s=False, with_dkappa=False)
        return self.supports_at(fr.r, fr.n, rtol)

    def supports_at(self, points: FloatArray, normals: FloatArray, rtol: float = 1e-9) -> NDArray[np.bool_]:
        """:meth:`on_hull` for curve points (m, 2) with their outward normals (m, 2): whether
        each point is a support point of the curve along that normal, ``n·r >= h(n) - rtol size``
        with the exact support ``h``. At a corner pass the normal the grasp uses there (one of
        its cone): a corner is on the hull for some normals of its cone and not for others."""
        own = np.einsum("ij,ij->i", normals, points)
        tol = rtol * self.size
        if self._support_compiled:
            # the exact support of every normal costs less than the prefilter below (which only
            # skips points under a lower bound of h: the same answers)
            h, _ = self.support(normals)
            return own >= h - tol
        # the sampled hull vertices bound the support from below: a point under that bound is
        # not on the hull and needs no Newton (exact: h(e) >= e . r at any curve point)
        _, _, _, ph = self._hull_normals
        k, k1 = self._bracketing_hull_vertices(normals)
        lower = np.maximum(np.einsum("ij,ij->i", normals, ph[k]), np.einsum("ij,ij->i", normals, ph[k1]))
        out = np.zeros(own.shape, dtype=np.bool_)
        maybe = np.flatnonzero(own >= lower - tol)
        if maybe.size:
            h, _ = self.support(normals[maybe])
            out[maybe] = own[maybe] >= h - tol
        return out

    @cached_property
    def hull_polygon(self) -> FloatArray:
        """Convex hull of the curve as a CCW polygon of dense samples, shape (m, 2); every
        piece end is a sample, so every corner on the hull is one of its vertices, exactly."""
        from graspcore._hull import convex_hull  # the same vertices as qhull, 30x faster

        ends, _ = _pieces.end_points(self.pieces)
        pts = np.vstack([self.dense_points, ends])  # the ends exactly (u = i / m may round)
        poly = pts[convex_hull(pts)]
        poly.flags.writeable = False
        return poly

    # ----------------------------------------------------------------- derived contours
    def transformed(self, rotation: float = 0.0, translation: ArrayLike = (0.0, 0.0), scale: float = 1.0) -> Contour:
        """A rigidly moved and scaled copy: ``x -> scale * R(rotation) x + translation``."""
        if self.control_points is None:
            assert self.piece_table is not None
            moved = Contour.from_pieces(_pieces.transformed_pieces(self.piece_table, rotation, translation, scale))
            return moved.with_contact_radius(abs(scale) * self.contact_radius) if self.contact_radius else moved
        c, s = math.cos(rotation), math.sin(rotation)
        rot = np.array([[c, -s], [s, c]])
        pts = scale * self.control_points @ rot.T + np.asarray(translation, dtype=np.float64)
        out = Contour.from_control_points(pts, self.degree)
        return out.with_contact_radius(abs(scale) * self.contact_radius) if self.contact_radius else out

    def to_dict(self) -> dict[str, object]:
        """The canonical JSON form of MATH.md (a piecewise contour: its raw table)."""
        if self.control_points is None:
            assert self.piece_table is not None
            return {"kind": "pieces", "pieces": self.piece_table.tolist()}
        return {"kind": "bspline", "degree": self.degree, "control_points": self.control_points.tolist()}

    # ----------------------------------------------------------------- validation
    def _check_regular(self) -> None:
        sp = self.dense_frames[:, 5]
        if self.is_piecewise:  # pieces may differ in speed: compare within each
            per = sp.reshape(self.n_pieces, _DENSE)
            bad = per.min(axis=1) <= 1e-6 * per.mean(axis=1)
            i = int(np.argmax(bad)) * _DENSE + int(np.argmin(per[int(np.argmax(bad))])) if bad.any() else -1
        else:
            i = int(np.argmin(sp)) if sp.min() <= 1e-6 * sp.mean() else -1
        if i >= 0:
            x, y = self.dense_points[i]
            raise ContourError(
                f"contour has a cusp (zero speed) near ({x:.6g}, {y:.6g}): control points are degenerate there",
                where=(float(x), float(y)),
            )

    def _check_simple(self) -> None:
        import shapely

        ring = shapely.LinearRing(self.dense_points)
        if shapely.is_simple(ring):
            return
        where = _first_crossing(np.asarray(self.dense_points))
        msg = "contour crosses itself"
        if where is not None:
            msg += f" near ({where[0]:.6g}, {where[1]:.6g})"
        raise ContourError(msg, where=where)


def _first_crossing(poly: FloatArray) -> tuple[float, float] | None:
    """A point where a closed polyline (m, 2) crosses itself, via shapely's node set."""
    import shapely

    ring = shapely.LineString(np.vstack([poly, poly[:1]]))
    reason = shapely.is_valid_reason(shapely.Polygon(poly))
    if "[" in reason:
        try:
            xs = reason[reason.index("[") + 1 : reason.index("]")].split()
            return float(xs[0]), float(xs[1])
        except (ValueError, IndexError):
            pass
    noded = shapely.node(ring)
    pts = shapely.get_coordinates(noded)
    _, counts = np.unique(np.round(pts, 12), axis=0, return_counts=True)
    if np.any(counts > 2):
        uniq = np.unique(np.round(pts, 12), axis=0)
        p = uniq[np.argmax(counts > 2)]
        return float(p[0]), float(p[1])
    return None


def _control_polygon_spline_area(pts: FloatArray, k: int) -> float:
    """Exact signed area enclosed by the spline of control polygon ``pts`` (n, 2)."""
    n = pts.shape[0]
    mat = _piece_matrix(k)
    idx = (np.arange(n)[:, None] + np.arange(k + 1)[None, :]) % n
    c = np.einsum("me,jmd->jed", mat, pts[idx])  # (n, k+1, 2) in t
    dc = _poly_derivative(c)
    # area = 1/2 sum_j int_0^1 cross(r, r') dt ; product of power series integrates exactly
    e = np.arange(k + 1)
    inv = 1.0 / (e[:, None] + e[None, :] + 1.0)
    cr = np.einsum("jax,jby->jabxy", c, dc)
    cross = cr[..., 0, 1] - cr[..., 1, 0]
    return float(0.5 * np.sum(cross * inv[None]))


@dataclass(frozen=True, eq=False)
class FitResult:
    """A contour fitted to sampled points.

    Attributes
    ----------
    contour : the fitted contour.
    rms, max_error : distances (metres) from the input points to the fitted curve.
    u : (m,) parameters of the input points' closest curve points (input order).
    """

    contour: Contour
    rms: float
    max_error: float
    u: FloatArray


_CANDIDATE_COUNTS = (8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512)


def fit_points(
    points: ArrayLike,
    n_control: int | None = None,
    degree: int = 3,
    smoothing: float = 0.0,
    tol: float = 1e-4,
) -> FitResult:
    """Least-squares periodic B-spline fit of a sampled closed outline.

    Parameters
    ----------
    points : (m, 2) samples along the outline in order, either orientation; a repeated
        closing point is dropped.
    n_control : number of control points; by default the smallest count in
        8, 12, 16, ... 512 whose largest residual is below ``tol * size`` (or, for noisy data,
        where more points stop paying off).
    degree : spline degree.
    smoothing : weight of a second-difference penalty on the control polygon (0 = none);
        dimensionless, relative to the data term.
    tol : residual target relative to the outline size (bounding-box diagonal).
    """
    return _spline_fit(points, n_control, degree, smoothing, tol).result()


@dataclass(frozen=True, eq=False)
class _SplineFit:
    """:func:`fit_points` before its contour is built: the control points and the residual,
    for a caller that may not need the contour (the description-length choice of
    ``formats._fit_sampled`` when the path wins). :meth:`result` builds and validates it.

    ``pts`` are the samples in canonical order (CCW from the lowest-leftmost), ``order`` the
    input index of each, ``u`` (m,) their parameters after the last solve, ``ctrl`` (n, 2) that
    solve's control points as solved (either orientation), ``rms`` the samples' distance to
    that curve at their closest points (either orientation: the same closest points)."""

    pts: FloatArray
    order: NDArray[np.intp]
    clockwise: bool
    degree: int
    u: FloatArray
    ctrl: FloatArray

    @property
    def n_control(self) -> int:
        """The number of control points."""
        return int(self.ctrl.shape[0])

    @cached_property
    def rms(self) -> float:
        """Root mean square distance of the samples to the solved curve (metres)."""
        from graspcore import _fit_c

        mat = np.ascontiguousarray(_piece_matrix(self.degree))
        dist = _fit_c.distances(self.ctrl, mat, self.pts, _fit_c.project(self.ctrl, mat, self.pts, self.u))
        return float(np.sqrt(np.mean(dist**2)))

    def result(self) -> FitResult:
        """The fitted contour (ContourError if it is not a valid contour) and its residuals in
        its own parametrisation, ``u`` per input point."""
        return _in_input_order(_fit_result(self.pts, self.u, self.ctrl, self.degree), self.order, self.clockwise)


def _spline_fit(points: ArrayLike, n_control: int | None, degree: int, smoothing: float, tol: float) -> _SplineFit:
    """The fit of :func:`fit_points` up to its contour (see :class:`_SplineFit`)."""
    pts = as_points(points)
    if pts.shape[0] >= 2 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    m = pts.shape[0]
    if m < degree + 2:
        raise ContourError(f"an outline needs at least {degree + 2} points, got {m}")
    size = _extent(pts)
    if not size > 0:
        raise ContourError("all points coincide")
    if not size < 1e9:
        raise ContourError(f"outline size {size:.3g} m is outside the supported range (below 1e9 m)")
    _check_offset(pts, size, "the outline")
    gaps = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    if np.any(gaps <= 1e-12 * size):
        i = int(np.argmax(gaps <= 1e-12 * size))
        raise ContourError(
            f"points {i} and {(i + 1) % m} coincide (duplicate consecutive points)",
            where=(float(pts[i, 0]), float(pts[i, 1])),
        )
    poly_area = 0.5 * float(np.sum(_cross(pts, np.roll(pts, -1, axis=0))))
    if abs(poly_area) <= 1e-10 * size * size:
        raise ContourError("outline encloses no area (collinear points)")
    # canonical order (CCW, starting at the lowest-leftmost sample) so that the fit does not
    # depend on the direction or the starting point of the list
    clockwise = poly_area < 0
    order = np.arange(m)[::-1] if clockwise else np.arange(m)
    start = int(np.lexsort((pts[order, 1], pts[order, 0]))[0])
    order = np.roll(order, -start)
    pts = np.ascontiguousarray(pts[order])
    if n_control is not None:
        if not degree + 1 <= n_control <= m:
            raise ContourError(f"n_control must be between {degree + 1} and the number of points ({m})")
        u, ctrl = _alternate(pts, int(n_control), degree, smoothing, 6, None, 0)
    else:
        u, ctrl = _search(pts, degree, smoothing, tol, size)
    return _SplineFit(pts, order, bool(clockwise), degree, u, ctrl)


def _search(pts: FloatArray, degree: int, smoothing: float, tol: float, size: float) -> tuple[FloatArray, FloatArray]:
    """The count search of :func:`fit_points` (samples in canonical order): (u, control
    points) of the chosen count's final solve."""
    m = pts.shape[0]
    best: int | None = None  # the chosen count
    last_rms = math.inf
    stalled = 0
    # robust per-coordinate noise level from second differences (σ√6 for white noise)
    second = np.roll(pts, 1, axis=0) - 2 * pts + np.roll(pts, -1, axis=0)
    noise = float(1.4826 * np.median(np.abs(second)) / math.sqrt(6.0))
    resume: tuple[FloatArray, FloatArray] | None = None
    u0 = _chord_parameters(pts)
    for count in _CANDIDATE_COUNTS:
        if count > max(m // 2, degree + 1):
            break
        try:
            rms, max_error, state = _fit_candidate(pts, count, degree, smoothing, 2, u0)
        except ContourError:
            continue
        if max_error <= tol * size:
            best, resume = count, state
            break
        # at the noise floor more control points only fit the noise: stop after two stalls
        stalled = stalled + 1 if rms > 0.9 * last_rms and rms < 3.0 * noise else 0
        if stalled >= 2:
            break
        if rms < last_rms:
            best, last_rms, resume = count, rms, state
    if best is None:
        raise ContourError("could not fit a simple closed spline to these points")
    # the final fit's first three solves are the search's (the same u from the chord
    # parameters): it continues from the search's last solve instead of repeating them
    return _alternate(pts, best, degree, smoothing, 6, resume, 2)


def _in_input_order(fit: FitResult, order: NDArray[np.intp], clockwise: bool) -> FitResult:
    """Report ``u`` per input point and whether the input ran clockwise."""
    u = np.empty_like(fit.u)
    u[order] = fit.u
    contour = replace(fit.contour, input_was_clockwise=clockwise)
    return FitResult(contour=contour, rms=fit.rms, max_error=fit.max_error, u=u)


def _basis_rows(u: FloatArray, n: int, k: int) -> tuple[NDArray[np.intp], FloatArray]:
    """Column indices (m, k+1) and weights (m, k+1) of the periodic collocation matrix."""
    x = np.mod(u, 1.0) * n
    j = np.minimum(np.floor(x).astype(np.intp), n - 1)
    t = x - j
    mat = _piece_matrix(k)
    tp = t[:, None] ** np.arange(k + 1)[None, :]
    w = tp @ mat.T  # (m, k+1)
    cols = (j[:, None] + np.arange(k + 1)[None, :]) % n
    return cols, w


_MAX_OFFSET_RATIO = 1e4


def _check_offset(pts: FloatArray, size: float, what: str) -> None:
    """Refuse a shape much farther from the origin than its size.

    Areas and orientations are computed in absolute coordinates, so their rounding error grows
    with the square of the distance: a 14 cm star 1e3 m away analyses identically, 1e4 m away
    its seeds shift, 1e5 m away some are lost, and at 1e9 m a 5 cm pentagon came out clockwise.
    """
    far = float(np.max(np.abs(pts)))
    if far > _MAX_OFFSET_RATIO * size:
        raise ContourError(
            f"{what} lies {far:.3g} m from the origin, more than {_MAX_OFFSET_RATIO:.0e} times its size "
            f"({size:.3g} m): too far for double precision; move it closer to the origin"
        )


def _extent(pts: FloatArray) -> float:
    """Bounding-box diagonal of finite points, without overflow warnings (inf if huge)."""
    with np.errstate(over="ignore", invalid="ignore"):
        span = pts.max(axis=0) - pts.min(axis=0)
        size = float(np.hypot(span[0], span[1]))
    return size if np.isfinite(size) else math.inf


def _periodic_second_difference(n: int) -> Any:
    from scipy import sparse  # only fits need it: loading a contour does not

    rng = np.arange(n)
    rows = np.concatenate([rng, rng, rng])
    cols = np.concatenate([(rng - 1) % n, rng, (rng + 1) % n])
    vals = np.concatenate([np.ones(n), -2.0 * np.ones(n), np.ones(n)])
    return sparse.csr_matrix((vals, (rows, cols)), shape=(n, n))


def _fit_result(pts: FloatArray, u: FloatArray, ctrl: FloatArray, k: int) -> FitResult:
    """The contour of a solve (ContourError if it is not valid) and the samples' residuals:
    parameters of their closest points in the contour's own parametrisation."""
    from graspcore import _fit_c

    n = ctrl.shape[0]
    contour = Contour.from_control_points(ctrl, k)
    # the contour may have been reversed: project in its own parametrisation
    u_c = -k / n - u if contour.input_was_clockwise else u
    mat = np.ascontiguousarray(_piece_matrix(k))
    own = np.ascontiguousarray(contour.control_points)
    u_c = _fit_c.project(own, mat, pts, np.ascontiguousarray(np.mod(u_c, 1.0)))
    dist = _fit_c.distances(own, mat, pts, u_c)
    return FitResult(contour=contour, rms=float(np.sqrt(np.mean(dist**2))), max_error=float(dist.max()), u=u_c)


def _fit_candidate(
    pts: FloatArray, n: int, k: int, smoothing: float, iterations: int, u0: FloatArray | None = None
) -> tuple[float, float, tuple[FloatArray, FloatArray]]:
    """A count of the search of :func:`fit_points`: the same alternation as the final fit and the
    same validity checks (:func:`_check_spline`, raising where the contour would not be
    built), but no contour: the rms and largest residual and the (u, control points) state.
    ``u0``: the chord-length parameters of ``pts`` (the same for every count), if known."""
    from graspcore import _fit_c

    u, ctrl = _alternate(pts, n, k, smoothing, iterations, None, 0, u0)
    _check_spline(ctrl, k)
    mat = np.ascontiguousarray(_piece_matrix(k))
    # the closest points do not depend on the curve's orientation: project on ctrl as solved
    u_c = _fit_c.project(ctrl, mat, pts, u)
    dist = _fit_c.distances(ctrl, mat, pts, u_c)
    return float(np.sqrt(np.mean(dist**2))), float(dist.max()), (u, ctrl)


def _check_spline(ctrl: FloatArray, k: int) -> None:
    """Raise ContourError where :meth:`Contour.from_control_points` would refuse ``ctrl``
    (n, 2): the same tests on the same dense samples (32 per segment, speeds included),
    computed in one compiled pass instead of through a contour's piece table."""
    import shapely

    from graspcore import _fit_c

    finite, size, far, gap = _fit_c.control_stats(ctrl)
    if not finite:
        raise ContourError("a control point is not a finite number")
    if not 1e-9 < size < 1e9:
        raise ContourError("contour size outside the supported range")
    if far > _MAX_OFFSET_RATIO * size:
        raise ContourError("the contour lies too far from the origin")
    if gap <= 1e-12 * size:
        raise ContourError("control points coincide")
    mat = np.ascontiguousarray(_piece_matrix(k))
    if abs(_fit_c.spline_area(ctrl, mat)) <= 1e-10 * size * size:
        raise ContourError("contour encloses no area")
    # a reversed polygon traces the same curve through the same dense samples: test ctrl as is
    dense, speed = _fit_c.dense_samples(ctrl, mat, _DENSE)
    if speed.min() <= 1e-6 * speed.mean():
        raise ContourError("contour has a cusp")
    # a closed line string is simple exactly when the ring is (GEOS: no crossing but the
    # shared end), and shapely builds it six times faster than a LinearRing of 16k points
    if not shapely.is_simple(shapely.linestrings(np.vstack([dense, dense[:1]]))):
        raise ContourError("contour crosses itself")


def _alternate(
    pts: FloatArray,
    n: int,
    k: int,
    smoothing: float,
    iterations: int,
    resume: tuple[FloatArray, FloatArray] | None,
    resume_at: int,
    u0: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The alternation of :func:`fit_points`: least squares at fixed parameters, then each
    sample's parameter moved to its closest point; returns (u, control points) of the last
    solve. The normal equations are a periodic band, solved in O(n k²)
    (:func:`graspcore._fit_c.lsq_control_points`; scipy's sparse LU where ``n < 2 k + 2``
    or the banded Cholesky meets a pivot that is not positive)."""
    from graspcore import _fit_c

    m = pts.shape[0]
    mat = np.ascontiguousarray(_piece_matrix(k))
    pts = np.ascontiguousarray(pts)
    if resume is None:
        u = _chord_parameters(pts) if u0 is None else u0
        first = 0
    else:
        u, first = resume[0], resume_at
    ridge = 1e-14 * (m * (k + 1) / n)
    ctrl = np.zeros((n, 2))
    for it in range(first, iterations + 1):
        if it == first and resume is not None:
            ctrl = resume[1]  # the resumed run's solve at these u
            if it == iterations:
                break
            u = _fit_c.project(ctrl, mat, pts, u)
            continue
        solved = _fit_c.lsq_control_points(u, pts, n, mat, ridge, smoothing * (m / n)) if n >= 2 * k + 2 else None
        ctrl = solved if solved is not None else _sparse_lsq(u, pts, n, k, smoothing, ridge)
        if not np.all(np.isfinite(ctrl)):
            raise ContourError("the points do not determine a spline with this many control points")
        if it == iterations:
            break
        u = _fit_c.project(ctrl, mat, pts, u)
    return u, ctrl


def _chord_parameters(pts: FloatArray) -> FloatArray:
    """Chord-length parameters in [0, 1) of the closed polyline ``pts`` (m, 2), the first at 0."""
    chord = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    return np.concatenate([[0.0], np.cumsum(chord)[:-1]]) / chord.sum()


def _sparse_lsq(u: FloatArray, pts: FloatArray, n: int, k: int, smoothing: float, ridge: float) -> FloatArray:
    """The normal equations of :func:`_alternate` by scipy's sparse LU (any ``n``)."""
    from scipy import sparse
    from scipy.sparse import linalg as splinalg

    m = pts.shape[0]
    regular = sparse.identity(n, format="csc") * ridge
    if smoothing != 0:  # (a zero penalty's zeros would be dropped from the sum anyway)
        d2 = _periodic_second_difference(n)
        regular = smoothing * (m / n) * (d2.T @ d2) + regular
    cols, w = _basis_rows(u, n, k)
    a_mat = sparse.csr_matrix((w.ravel(), (np.repeat(np.arange(m), k + 1), cols.ravel())), shape=(m, n))
    normal = (a_mat.T @ a_mat + regular).tocsc()
    try:
        return splinalg.splu(normal).solve(np.asarray(a_mat.T @ pts))
    except RuntimeError as exc:
        raise ContourError("the points do not determine a spline with this many control points") from exc


def refine_nearest(
    contour: Contour, points: FloatArray, u0: FloatArray, step: float, iterations: int, group: int = 0
) -> FloatArray:
    """Newton's method on |r(u) − p|² from parameters near the nearest points.

    Parameters
    ----------
    contour : the curve.
    points : (k, 2) the points p.
    u0 : (k,) start parameters (a nearby sample's).
    step : the largest step in u; the result stays within 2 ``step`` of ``u0`` (so that a
        convex corner, where the distance has a kink, is not overshot).
    iterations : at most this many steps (fewer once a step is below 1e-15).
    group : with ``group > 0`` (k a multiple of it), the rows in consecutive blocks of
        ``group`` stop together, each block exactly as if it were refined alone (the grasps'
        contact pairs of :meth:`graspcore.analysis.Analysis.on_parts` in one call); 0: all
        rows stop together.

    Returns
    -------
    (k,) the refined parameters (not reduced mod 1).

    Compiled (:mod:`graspcore._nearest_c`), the arithmetic of the numpy loop
    :func:`graspcore._reference.refine_nearest` bit for bit.
    """
    from graspcore import _nearest_c  # compiled: the numpy loop (graspcore._reference) was call overhead

    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    start = np.ascontiguousarray(u0, dtype=np.float64)
    table = np.ascontiguousarray(contour.pieces, dtype=np.float64)
    return np.asarray(_nearest_c.refine_nearest(table, pts, start, float(step), int(iterations), int(group)))


def as_points(points: ArrayLike) -> FloatArray:
    """Sampled outline points as an (m, 2) float array, or one ContourError line saying why not
    (not numbers, wrong shape, or the index of the first point that is NaN or infinite)."""
    try:
        pts = np.array(points, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ContourError("points must be an (m, 2) array of numbers") from exc
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ContourError(f"points must be an (m, 2) array, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        bad = int(np.argwhere(~np.isfinite(pts))[0, 0])
        raise ContourError(f"point {bad} is not a finite number (NaN or infinity)")
    return pts
