"""Jerk-limited, time-optimal timing of joint-space polylines (ruckig).

Each straight segment of a path is one rest-to-rest ruckig motion with phase synchronisation:
every joint reaches its target at the same time along the same profile, so the arm stays on
the straight segment in joint space that the planner checked, and velocity, acceleration and
jerk stay within the limits of :data:`LIMITS` (scaled by ``speed``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray

# per joint (shoulder, elbow, quill, wrist, finger_1, finger_2): velocity, acceleration, jerk
LIMITS = np.array(
    [
        [1.5, 3.0, 20.0],
        [1.5, 3.0, 20.0],
        [0.25, 1.0, 10.0],
        [3.0, 6.0, 40.0],
        [0.05, 0.3, 3.0],
        [0.05, 0.3, 3.0],
    ]
)


@dataclass(frozen=True, eq=False)
class TimedSegment:
    """One rest-to-rest straight move from ``q0`` to ``q1`` in ``[t0, t1]`` (profile by ruckig)."""

    name: str
    t0: float
    t1: float
    q0: FloatArray
    q1: FloatArray
    _profile: object  # the ruckig Trajectory (None for a move of zero length)

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    def at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration (k, m) at times ``t`` (k,), clamped."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        m = self.q0.size
        pos = np.tile(self.q1, (tt.size, 1))
        vel = np.zeros((tt.size, m))
        acc = np.zeros((tt.size, m))
        if self._profile is None:
            return pos, vel, acc
        for i, ti in enumerate(tt):
            local = min(max(ti - self.t0, 0.0), self.duration)
            p, v, a = self._profile.at_time(local)  # type: ignore[attr-defined]
            pos[i], vel[i], acc[i] = p, v, a
        pos[tt >= self.t1] = self.q1
        return pos, vel, acc


def time_segment(name: str, t0: float, q0: ArrayLike, q1: ArrayLike, speed: float = 1.0) -> TimedSegment:
    """Time the straight move ``q0 → q1`` (6 joints) from rest to rest, starting at ``t0``."""
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

    a = np.asarray(q0, dtype=np.float64).copy()
    b = np.asarray(q1, dtype=np.float64).copy()
    if np.allclose(a, b, rtol=0.0, atol=1e-12):
        return TimedSegment(name, t0, t0, a, b, None)
    n = a.size
    inp = InputParameter(n)
    inp.current_position = a.tolist()
    inp.target_position = b.tolist()
    lim = LIMITS[:n]
    inp.max_velocity = (speed * lim[:, 0]).tolist()
    inp.max_acceleration = (speed**2 * lim[:, 1]).tolist()
    inp.max_jerk = (speed**3 * lim[:, 2]).tolist()
    inp.synchronization = Synchronization.Phase
    traj = Trajectory(n)
    result = Ruckig(n).calculate(inp, traj)
    if result != Result.Working:
        raise RuntimeError(f"ruckig could not time the move {name!r}: {result}")
    return TimedSegment(name, t0, t0 + float(traj.duration), a, b, traj)


@dataclass(frozen=True, eq=False)
class TimedPath:
    """Consecutive timed segments, each starting where the previous one ended."""

    segments: tuple[TimedSegment, ...]

    @classmethod
    def chain(cls, start: ArrayLike, moves: Sequence[tuple[str, ArrayLike]], speed: float = 1.0) -> TimedPath:
        """Segments from ``start`` through ``(phase name, target)`` moves."""
        q = np.asarray(start, dtype=np.float64)
        t = 0.0
        segs: list[TimedSegment] = []
        for name, target in moves:
            seg = time_segment(name, t, q, target, speed)
            segs.append(seg)
            q, t = seg.q1, seg.t1
        return cls(tuple(segs))

    @property
    def duration(self) -> float:
        return self.segments[-1].t1 if self.segments else 0.0

    def phases(self) -> list[tuple[str, float, float]]:
        """(name, start, end) of each phase (consecutive segments of one name merged)."""
        out: list[tuple[str, float, float]] = []
        for s in self.segments:
            if out and out[-1][0] == s.name:
                out[-1] = (s.name, out[-1][1], s.t1)
            else:
                out.append((s.name, s.t0, s.t1))
        return out

    def at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration (k, m) at times ``t`` (k,)."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        ends = np.array([s.t1 for s in self.segments])
        idx = np.minimum(np.searchsorted(ends, tt, side="left"), len(self.segments) - 1)
        m = self.segments[0].q0.size
        out = [np.empty((tt.size, m)) for _ in range(3)]
        for k in np.unique(idx):
            sel = idx == k
            for o, v in zip(out, self.segments[int(k)].at(tt[sel]), strict=True):
                o[sel] = v
        return out[0], out[1], out[2]

    def sample_times(self, rate: float) -> FloatArray:
        """Times at about ``rate`` Hz, uniform within each segment, every segment's end included."""
        times = [np.array([0.0])]
        for s in self.segments:
            if s.duration <= 0:
                continue
            k = max(1, int(np.ceil(s.duration * rate - 1e-9)))
            t = s.t0 + s.duration * np.arange(1, k + 1) / k
            t[-1] = s.t1
            times.append(t)
        return np.concatenate(times)
