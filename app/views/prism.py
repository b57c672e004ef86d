"""A contour's prism (its outline extruded to a height) as a triangle mesh, for the arm cell's
objects: the part and its neighbours on the table."""

from __future__ import annotations

from typing import Any

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour


def prism_mesh(contour: Contour, origin: FloatArray, height: float, max_points: int = 360) -> tuple[FloatArray, Any]:
    """The object as a prism: vertices (m, 3) and faces (k, 3) in its own frame (origin at
    ``origin``, underside at z = 0)."""
    import shapely

    pts = np.asarray(contour.dense_points) - origin
    step = max(1, pts.shape[0] // max_points)
    ring = pts[::step]
    poly = shapely.Polygon(ring)
    if hasattr(shapely, "constrained_delaunay_triangles"):  # shapely >= 2.1
        tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
    else:  # Delaunay of the outline's points, keeping the triangles inside it
        every = shapely.get_parts(shapely.delaunay_triangles(shapely.MultiPoint(ring)))
        tris = every[shapely.contains(poly, shapely.centroid(every))]
    top = np.array([np.asarray(t.exterior.coords)[:3] for t in tris]).reshape(-1, 3, 2)
    e1, e2 = top[:, 1] - top[:, 0], top[:, 2] - top[:, 0]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    top[area < 0] = top[area < 0][:, ::-1]
    k = top.shape[0]
    v_top = np.concatenate([top.reshape(-1, 2), np.full((3 * k, 1), height)], axis=1)
    v_bot = np.concatenate([top[:, ::-1].reshape(-1, 2), np.zeros((3 * k, 1))], axis=1)
    a = ring
    b = np.roll(ring, -1, axis=0)
    m = a.shape[0]
    quad = np.stack(
        [
            np.c_[a, np.zeros(m)],
            np.c_[b, np.zeros(m)],
            np.c_[b, np.full(m, height)],
            np.c_[a, np.zeros(m)],
            np.c_[b, np.full(m, height)],
            np.c_[a, np.full(m, height)],
        ],
        axis=1,
    ).reshape(-1, 3)
    verts = np.concatenate([v_top, v_bot, quad])
    faces = np.arange(verts.shape[0], dtype=np.int32).reshape(-1, 3)
    return verts, faces
