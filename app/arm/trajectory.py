"""Rest-to-rest minimum-jerk joint trajectories.

Each segment moves every joint from ``q0`` to ``q1`` along the minimum-jerk profile
s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (τ = (t − t0)/T): position, velocity and acceleration are continuous,
and velocity and acceleration vanish at both ends, so a chain of segments is C² everywhere.
s is monotone on [0, 1], so every joint stays between its end values: segments whose ends are
within the joint limits stay within them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray


def min_jerk(tau: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Minimum-jerk profile and its first two derivatives in τ, τ clipped to [0, 1]."""
    t = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    t2 = t * t
    s = t2 * t * (10.0 - 15.0 * t + 6.0 * t2)
    ds = 30.0 * t2 * (1.0 - t) ** 2
    dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    return s, ds, dds


@dataclass(frozen=True, eq=False)
class Segment:
    """One rest-to-rest move.

    Attributes
    ----------
    name : phase name ("transfer", "descend", "close", "lift", "hold").
    t0, t1 : start and end times (s).
    q0, q1 : (m,) joint values at the ends.
    """

    name: str
    t0: float
    t1: float
    q0: FloatArray
    q1: FloatArray

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    def at(self, t: ArrayLike) -> FloatArray:
        """Joints at times ``t`` (k,) -> (k, m) (clamped to the segment)."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if self.duration <= 0:
            return np.tile(self.q1, (tt.size, 1))
        s, _, _ = min_jerk((tt - self.t0) / self.duration)
        out = self.q0[None, :] + s[:, None] * (self.q1 - self.q0)[None, :]
        # land exactly on the end value (no round-off in q0 + (q1 - q0))
        out[tt >= self.t1] = self.q1
        return out

    def velocity(self, t: ArrayLike) -> FloatArray:
        """Joint velocities at times ``t`` (k,) -> (k, m)."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if self.duration <= 0:
            return np.zeros((tt.size, self.q0.size))
        _, ds, _ = min_jerk((tt - self.t0) / self.duration)
        return ds[:, None] * ((self.q1 - self.q0) / self.duration)[None, :]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Consecutive segments (each starting where the previous one ended)."""

    segments: tuple[Segment, ...]

    @classmethod
    def chain(cls, start: ArrayLike, moves: Sequence[tuple[str, ArrayLike, float]]) -> Trajectory:
        """Segments from ``start`` through ``(name, target, duration)`` moves."""
        q = np.asarray(start, dtype=np.float64).copy()
        t = 0.0
        segs = []
        for name, target, duration in moves:
            q1 = np.asarray(target, dtype=np.float64).copy()
            segs.append(Segment(name, t, t + float(duration), q, q1))
            q, t = q1, t + float(duration)
        return cls(tuple(segs))

    @property
    def duration(self) -> float:
        return self.segments[-1].t1 if self.segments else 0.0

    def segment(self, name: str) -> Segment:
        """The first segment called ``name``."""
        return next(s for s in self.segments if s.name == name)

    def at(self, t: ArrayLike) -> FloatArray:
        """Joints at times ``t`` (k,) -> (k, m), clamped to [0, duration]."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        ends = np.array([s.t1 for s in self.segments])
        idx = np.minimum(np.searchsorted(ends, tt, side="left"), len(self.segments) - 1)
        out = np.empty((tt.size, self.segments[0].q0.size))
        for k in np.unique(idx):
            sel = idx == k
            out[sel] = self.segments[int(k)].at(tt[sel])
        return out

    def sample_times(self, rate: float) -> tuple[FloatArray, dict[str, tuple[int, int]]]:
        """Sample times at about ``rate`` Hz, uniform within each segment and including every
        segment's ends exactly; also ``{name: (first index, last index)}`` per segment."""
        times = [np.array([0.0])]
        spans: dict[str, tuple[int, int]] = {}
        count = 1
        for s in self.segments:
            k = max(1, math.ceil(s.duration * rate - 1e-9))
            t = s.t0 + s.duration * np.arange(1, k + 1) / k
            t[-1] = s.t1
            spans.setdefault(s.name, (count - 1, count + k - 1))
            times.append(t)
            count += k
        return np.concatenate(times), spans
