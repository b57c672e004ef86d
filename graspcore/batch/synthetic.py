"""A synthetic part catalogue for tests, benchmarks and demos: random smooth outlines.

Each part is a uniform cubic B-spline on a random star-shaped control polygon (radii with
low-frequency noise, so the outline is smooth, simple and sometimes non-convex), 3–9 cm
across, written in one of the contour formats.
"""

from __future__ import annotations

import math
import os

import numpy as np

from graspcore.contour import Contour

FORMATS = ("json", "svg", "csv", "npy")


def random_control_polygon(rng: np.random.Generator) -> np.ndarray:
    """A random smooth star-shaped control polygon, shape (m, 2), m in 10..24, metres."""
    m = int(rng.integers(10, 25))
    ang = 2 * np.pi * (np.arange(m) + rng.uniform(-0.15, 0.15, m)) / m
    size = rng.uniform(0.015, 0.045)
    stretch = rng.uniform(0.5, 1.0)
    amp = rng.uniform(0.05, 0.25)
    wobble = sum(rng.normal() * np.cos(k * ang + rng.uniform(0, 2 * math.pi)) / k for k in (2, 3, 4))
    radius = size * (1 + amp * wobble)
    pts = np.c_[radius * np.cos(ang), stretch * radius * np.sin(ang)]
    rot = rng.uniform(0, 2 * math.pi)
    c, s = math.cos(rot), math.sin(rot)
    return pts @ np.array([[c, s], [-s, c]])


def random_contour(rng: np.random.Generator) -> Contour:
    """A valid random part (control polygons the contour rejects are drawn again)."""
    from graspcore.errors import ContourError

    while True:
        try:
            return Contour.from_control_points(random_control_polygon(rng))
        except ContourError:
            continue


def write_part(contour: Contour, path_stem: str, fmt: str) -> str:
    """Write ``contour`` as ``path_stem.<fmt>``; returns the path."""
    from graspcore.formats import contour_to_json, contour_to_svg, points_to_csv

    path = f"{path_stem}.{fmt}"
    if fmt == "json":
        text = contour_to_json(contour)
    elif fmt == "svg":
        text = contour_to_svg(contour)
    elif fmt == "csv":
        text = points_to_csv(np.asarray(contour.dense_points)[::4])
    elif fmt == "npy":
        np.save(path, np.asarray(contour.dense_points)[::4])
        return path
    else:
        raise ValueError(f"unknown format {fmt!r}")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path


def write_catalogue(folder: str, n: int, seed: int = 0, formats: tuple[str, ...] = FORMATS) -> list[str]:
    """Write ``n`` random parts into ``folder`` (formats in turn); returns their paths."""
    os.makedirs(folder, exist_ok=True)
    rng = np.random.default_rng(seed)
    return [
        write_part(random_contour(rng), os.path.join(folder, f"part{i:05d}"), formats[i % len(formats)])
        for i in range(n)
    ]


def write_cheap_catalogue(folder: str, n: int, seed: int = 0) -> int:
    """Write ``n`` random parts as JSON B-spline files fast (for benchmarks of 10⁵ parts).

    The control polygons are those of :func:`random_control_polygon`, written without building
    the contour (a few that the reader refuses become error rows, as in any catalogue); files
    go in sub-folders of 1000. Returns the total bytes written.
    """
    rng = np.random.default_rng(seed)
    total = 0
    for i in range(n):
        sub = os.path.join(folder, f"{i // 1000:04d}")
        if i % 1000 == 0:
            os.makedirs(sub, exist_ok=True)
        pts = random_control_polygon(rng)
        cps = ", ".join(f"[{x:.7f}, {y:.7f}]" for x, y in pts)
        text = f'{{"kind": "bspline", "degree": 3, "control_points": [{cps}]}}'
        with open(os.path.join(sub, f"p{i:06d}.json"), "w", encoding="utf-8") as fh:
            total += fh.write(text)
    return total
