"""Polishing seeds at singular roots, where one combination of the equations has a critical
point (MATH.md, "Seeds and other extrema of S", "Singular roots").

At a 2s root on the mirror line of a mirror-symmetric contour two branches of the symmetric
set cross, so the gradient of the symmetric field f1 vanishes there and the 2-D Jacobian is
singular. Newton on (f1, f2) then converges only linearly (the error halves per step) and its
residual test stops it early: |f1| falls with the square of the distance, so a point 1e-6 of
the perimeter off the root already passes it. The remedy used here is generic: with w the
left singular vector of J for σ_min, the root x* is a critical point of φ = wᵀF (∇φ = wᵀJ = 0
there when a row of J vanishes, as at a crossing), and a non-degenerate one (two branches
crossing transversally), so Newton on ∇φ = 0 converges quadratically, and its fixed point
is fixed by the gradient (known to rounding) rather than by |f1| (known only to its square).
A polished point is kept only when it satisfies the system at least as well as the start and
stays within the start's convergence radius; else (a fold, where no row vanishes and ∇φ = 0
is no root) the start is kept.

The fields are the polynomial forms of :mod:`graspcore.certify.systems` in u, with first
derivatives by forward-mode duals on the contour's own jets (no difference step); the
Hessian of φ is a central difference of the exact gradient.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from graspcore._types import FloatArray
from graspcore.certify.systems import system
from graspcore.contour import Contour

ITERATIONS = 30
STEP_TOL = 1e-15  # in u: a step this small ends the polish (a few ulps of u)
HESS_STEP = 1e-7  # in u: the central difference of the exact gradient
RADIUS = 1e-4  # in u: a polished point farther than this from its start is not its root


def _jets(contour: Contour, u: FloatArray, first: bool) -> list[Any]:
    """r, r', r'' of one finger at the points ``u`` (m,) as duals of arrays, derivatives in u
    from r''' (:func:`graspcore.certify.balls.dual_jets`: its duals take arrays as well as
    balls)."""
    from graspcore.certify.balls import dual_jets  # flint: only once a mirror line is there

    d = contour.derivatives(np.mod(u, 1.0), order=3)
    jets: list[Any] = [(d[o][:, 0], d[o][:, 1]) for o in range(4)]  # arrays where balls are typed
    return dual_jets(jets, first)


def _fields(contour: Contour, typ: str, u1: FloatArray, u2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """F (m, 2) and J (m, 2, 2) at the points (u1, u2), each (m,)."""
    f = system(typ, _jets(contour, u1, True), _jets(contour, u2, False))
    zero = np.zeros(u1.shape)  # a partial known to vanish is None in the duals
    values = np.stack([f[0].v, f[1].v], axis=-1)
    jac = np.stack([np.stack([zero if x is None else x for x in (g.a, g.b)], axis=-1) for g in f], axis=-2)
    return values, jac


def system_and_jacobian(contour: Contour, typ: str, u1: float, u2: float) -> tuple[FloatArray, FloatArray]:
    """The polynomial fields F (2,) of seed system ``typ`` at (u1, u2) and their exact
    Jacobian J (2, 2) in (u1, u2) (rows: fields)."""
    values, jac = _fields(contour, typ, np.array([u1]), np.array([u2]))
    return values[0], jac[0]


def rows_by_gradient(contour: Contour, typ: str, u1: float, u2: float) -> tuple[int, int]:
    """The two fields, the one with the smaller gradient first (the one that vanishes)."""
    _, jac = system_and_jacobian(contour, typ, u1, u2)
    return (0, 1) if float(np.hypot(*jac[0])) <= float(np.hypot(*jac[1])) else (1, 0)


_STENCIL = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]) * HESS_STEP


def polish(contour: Contour, typ: str, u1: float, u2: float, row: int) -> tuple[float, float] | None:
    """Newton on ∇f_row = 0 from (u1, u2); the point, or None when it did not converge within
    :data:`RADIUS` of the start."""
    x0 = np.array([u1, u2], dtype=np.float64)
    x = x0.copy()
    for _ in range(ITERATIONS):
        pts = x + _STENCIL  # the point and its four neighbours, in one evaluation
        grads = _fields(contour, typ, pts[:, 0], pts[:, 1])[1][:, row, :]
        g = grads[0]
        hess = np.stack([grads[1] - grads[2], grads[3] - grads[4]], axis=1) / (2 * HESS_STEP)
        try:
            step = np.linalg.solve(0.5 * (hess + hess.T), -g)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(step)):
            return None
        x = x + step
        if np.max(np.abs(x - x0)) > RADIUS:
            return None
        if np.max(np.abs(step)) < STEP_TOL:
            return float(x[0]), float(x[1])
    return None


LINE_REACH = 1e-4  # spans: a seed this close to a mirror line is looked for on it
LINE_BRACKET = 1e-10  # spans: the first half-width searched along the line for a sign change
LINE_TOL = 1e-14  # spans: the sign change is bisected to this


class MirrorLine:
    """The 2s roots on the exact mirror lines g1 + g2 = c (mod n) of a B-spline, found in 1-D.

    On such a line f1 vanishes identically and the roots of the 2s system are the zeros of the
    critical polynomial G along it (MATH.md, "Certified seeds", mirror lemmas). G is only C0
    across the knots and its float value near a root is lost in rounding on the wedge
    (|G| ~ 1e-29 at 4e-7 spans), so its sign is read in ball arithmetic (python-flint's arb,
    200 bits) and the sign change nearest to the seed is bisected: a bracket whose ends have
    proven opposite signs holds a zero, i.e. a root of the 2s system.
    """

    def __init__(self, contour: Contour, lines: list[float]) -> None:
        from flint import ctx

        from graspcore.certify.balls import SplineBalls

        assert contour.control_points is not None
        self.n = contour.n_control
        self.lines = lines
        self._ctx = ctx
        self.balls = SplineBalls(np.asarray(contour.control_points).tolist(), contour.degree)

    def _sign(self, p: float, c: float) -> int:
        """The sign of G at (p, c - p) (0: the ball holds 0)."""
        q = c - p
        _, crit = system("2s", self.balls.jets(p % self.n, p % self.n, 3), self.balls.jets(q % self.n, q % self.n, 3))
        if crit > 0:
            return 1
        return -1 if crit < 0 else 0

    def root_near(self, u1: float, u2: float) -> tuple[float, float] | None:
        """The zero of G along a mirror line nearest to the seed (u1, u2) (within
        :data:`LINE_REACH` spans of the line and of the seed), as (u1, u2); None if none."""
        g1, g2 = u1 * self.n, u2 * self.n
        for c in self.lines:
            off = (g1 + g2 - c + 0.5 * self.n) % self.n - 0.5 * self.n
            if abs(off) > LINE_REACH:
                continue
            old = self._ctx.prec
            self._ctx.prec = 200
            try:
                p = self._bisect(g1 - 0.5 * off, c)
            finally:
                self._ctx.prec = old
            if p is None:
                continue
            q = c - p
            q = q + self.n * round((g2 - q) / self.n)  # the seed's own sheet of the torus
            return p / self.n, q / self.n
        return None

    def _bisect(self, p0: float, c: float) -> float | None:
        s0 = self._sign(p0, c)
        if s0 == 0:
            return p0
        h = LINE_BRACKET
        while h <= LINE_REACH:
            for side in (1.0, -1.0):
                s = self._sign(p0 + side * h, c)
                if s == 0:
                    return p0 + side * h
                if s != s0:
                    a, b = p0, p0 + side * h  # s0 at a, the other sign at b
                    while abs(b - a) > LINE_TOL:
                        m = 0.5 * (a + b)
                        sm = self._sign(m, c)
                        if sm == 0:
                            return m
                        a, b = (m, b) if sm == s0 else (a, m)
                    return 0.5 * (a + b)
            h *= 2.0
        return None
