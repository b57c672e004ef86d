"""Shared fixtures: analytic shapes as fitted splines."""

from __future__ import annotations

import faulthandler
import os

import numpy as np
import pytest

from graspcore.contour import Contour, fit_points

ELLIPSE_A = 0.06
ELLIPSE_B = 0.04


def ellipse_contour(a: float = ELLIPSE_A, b: float = ELLIPSE_B, n_control: int = 128) -> Contour:
    """A uniform-B-spline ellipse x = a cos t, y = b sin t, symmetric about both axes."""
    t = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    return fit_points(np.c_[a * np.cos(t), b * np.sin(t)], n_control=n_control).contour


def star_contour(seed: int, n: int = 14, amplitude: float = 0.2) -> Contour:
    """A random smooth star-shaped contour (radii with low-frequency noise)."""
    rng = np.random.default_rng(seed)
    ang = 2 * np.pi * np.arange(n) / n
    radius = 0.05 * (1 + amplitude * sum(rng.normal() * np.cos(k * ang + rng.uniform(0, 6)) / k for k in (2, 3, 4)))
    return Contour.from_control_points(np.c_[radius * np.cos(ang), radius * np.sin(ang)])


@pytest.fixture(scope="session")
def ellipse() -> Contour:
    return ellipse_contour()


def pytest_unconfigure(config: pytest.Config) -> None:
    """Nothing may keep the interpreter from exiting once the run is over: a CI run once sat
    90 minutes after every test had passed (a thread of concurrent.futures blocked in recv).
    Past 120 s, every thread's stack is printed and the run exits with status 1."""
    faulthandler.dump_traceback_later(120, exit=True)


# Seconds each browser test file took (set-up and calls) in a CI run; a file not listed counts as
# _BROWSER_DEFAULT_SECONDS. Only the balance of the shards depends on them.
_BROWSER_SECONDS = {
    "test_explorer.py": 315,
    "test_editing.py": 194,
    "test_capture.py": 160,
    "test_label_overlap.py": 136,
    "test_static.py": 112,
    "test_layout.py": 61,
    "test_arm.py": 54,
    "test_physics.py": 50,
    "test_tours.py": 39,
    "test_scene.py": 38,
    "test_certify.py": 38,
    "test_polygon.py": 17,
    "test_exports.py": 16,
}
_BROWSER_DEFAULT_SECONDS = 30


def browser_shards(files: list[str], n: int) -> dict[str, int]:
    """Each browser test file's shard (0 .. n-1): longest first, each to the least loaded shard."""
    load = [0] * n
    out: dict[str, int] = {}
    for name in sorted(files, key=lambda f: (-_BROWSER_SECONDS.get(f, _BROWSER_DEFAULT_SECONDS), f)):
        k = min(range(n), key=lambda j: (load[j], j))
        out[name] = k
        load[k] += _BROWSER_SECONDS.get(name, _BROWSER_DEFAULT_SECONDS)
    return out


# The browser test files scripts/test runs in a second process once the non-browser tests are
# done (GRASP_BROWSER_LATE=1), the rest (=0) beside them: about 4.5 of 14.5 min in a CI run.
LATE_BROWSER_FILES = frozenset({"test_label_overlap.py", "test_static.py"})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """With GRASP_BROWSER_SHARD=i/n (scripts/test), keep only the browser test files of shard i,
    so that n processes, each with its own server and Chromium, share the browser tests; with
    GRASP_BROWSER_LATE=1 only the files of :data:`LATE_BROWSER_FILES`, with 0 all the others."""
    browser = [item for item in items if item.get_closest_marker("browser")]
    late = os.environ.get("GRASP_BROWSER_LATE")
    spec = os.environ.get("GRASP_BROWSER_SHARD")
    if late in ("0", "1"):
        drop = [item for item in browser if (item.path.name in LATE_BROWSER_FILES) != (late == "1")]
    elif spec:
        i, n = (int(v) for v in spec.split("/"))
        shard = browser_shards(sorted({item.path.name for item in browser}), n)
        drop = [item for item in browser if shard[item.path.name] != i]
    else:
        return
    if drop:
        config.hook.pytest_deselected(items=drop)
        gone = set(map(id, drop))
        items[:] = [item for item in items if id(item) not in gone]
