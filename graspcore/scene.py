"""A table of objects: the part to grasp and its neighbours, and whether a grasp is free of them.

A scene is a JSON file::

    {"objects": [{"contour": FILE or an inline contour, "pose": [x, y, deg], "height": h,
                  "name": "mug"}, ...]}

``contour`` is a file path (relative to the scene file) or a contour's JSON object inline, in the
formats :func:`graspcore.formats.parse_contour` reads. ``pose`` places the outline's own
coordinates on the table: rotate by ``deg`` about the outline's origin, then shift by (x, y),
in the table frame, whose origin is the arm's base axis (metres). ``height`` is the object's
height above the table (a prism of its outline). ``name`` is optional (default: the file's stem,
or "object K", K counting from 1).

**Reach in clutter** (:func:`clutter_reach`, docs/MATH.md "Reach in clutter"): a grasp on object
K is blocked when a finger's approach (straight down at the open position, the jaw width plus the
gripper's clearance) or its closing sweep (from open to contact) meets another object taller than
the finger's lowest point. Both tests are exact on the objects' footprints, which are polygons
of the outlines' dense points: the approach and sweep regions of a thin finger are a disc and a
stadium (the swept disc), so the test is the footprint's distance to a point or a segment
against ρ; a plate's are rectangles (its slab at the open position and the slab swept to
contact).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.grasp import Grasp
from graspcore.gripper import GripperModel, JawPlacement, placement

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

__all__ = [
    "ClutterReach",
    "Scene",
    "SceneObject",
    "clutter_reach",
    "footprint_clearance",
    "load_scene",
    "parse_scene",
    "save_scene",
    "scene_json",
]

MAX_OBJECTS = 200
# the fingertips reach this far below the contact height, which is the grasped object's
# mid-height (the arm's tip_up)
FINGER_BELOW_CONTACT = 0.005
TOUCH_TOL = 1e-9  # m: a footprint this close counts as touching, not as a collision


@dataclass(frozen=True, eq=False)
class SceneObject:
    """One object on the table.

    Attributes
    ----------
    contour : its outline, in its own coordinates (metres).
    pose : (x, y, deg): rotate the outline by ``deg`` about its origin, then shift by (x, y).
    height : its height above the table (m).
    name : what messages call it.
    source : the contour file as the scene gave it (None for an inline contour).
    inline : the inline contour's JSON object (None for a file).
    """

    contour: Contour
    pose: tuple[float, float, float]
    height: float
    name: str
    source: str | None = None
    inline: Any = None

    @property
    def rotation(self) -> FloatArray:
        """(2, 2) rotation of the outline's coordinates into the table frame."""
        a = math.radians(self.pose[2])
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s], [s, c]])

    def to_table(self, points: ArrayLike) -> FloatArray:
        """Outline-frame points (k, 2) in the table frame (k, 2)."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return p @ self.rotation.T + np.array(self.pose[:2])

    def outline(self) -> FloatArray:
        """The outline's dense points in the table frame, (m, 2)."""
        return self.to_table(self.contour.dense_points)

    def footprint(self) -> BaseGeometry:
        """The object's footprint on the table, a shapely polygon."""
        from shapely.geometry import Polygon

        return Polygon(self.outline())


@dataclass(frozen=True, eq=False)
class Scene:
    """Objects on a table (see the module docstring)."""

    objects: tuple[SceneObject, ...]

    def __len__(self) -> int:
        return len(self.objects)

    def obstacles(self, index: int) -> list[int]:
        """Indices (from 0) of every object but ``index``."""
        return [j for j in range(len(self.objects)) if j != index]

    def moved(self, index: int, pose: tuple[float, float, float]) -> Scene:
        """This scene with object ``index`` (from 0) at ``pose``."""
        objs = list(self.objects)
        o = objs[index]
        objs[index] = SceneObject(o.contour, pose, o.height, o.name, o.source, o.inline)
        return Scene(tuple(objs))


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise ContourError(f"{what} must be a finite number, got {v!r}")
    return float(v)


def parse_scene(data: Any, base: str | os.PathLike[str] | None = None) -> Scene:
    """A :class:`Scene` from the decoded JSON of a scene file.

    Parameters
    ----------
    data : the decoded JSON (``{"objects": [...]}``).
    base : folder that relative contour paths are read from (default: the working folder).

    Raises
    ------
    ContourError
        On a malformed scene, with one line saying which object and what is wrong.
    """
    from graspcore.formats import load_contour, parse_contour

    if not isinstance(data, dict) or not isinstance(data.get("objects"), list):
        raise ContourError('a scene is a JSON object {"objects": [...]}')
    items = data["objects"]
    if not items:
        raise ContourError("the scene has no objects")
    if len(items) > MAX_OBJECTS:
        raise ContourError(f"the scene has {len(items)} objects, more than {MAX_OBJECTS}")
    folder = Path(base) if base is not None else Path.cwd()
    objs: list[SceneObject] = []
    for k, item in enumerate(items, start=1):
        where = f"scene object {k}"
        if not isinstance(item, dict) or "contour" not in item:
            raise ContourError(f'{where}: needs a "contour" (a file or an inline contour)')
        pose = item.get("pose", [0.0, 0.0, 0.0])
        if not isinstance(pose, list) or len(pose) != 3:
            raise ContourError(f'{where}: "pose" must be [x, y, deg]')
        x, y, deg = (_number(v, f"{where}: pose") for v in pose)
        height = _number(item.get("height"), f"{where}: height")
        if not 0 < height < 10:
            raise ContourError(f"{where}: height must be between 0 and 10 m, got {height:g}")
        src = item["contour"]
        try:
            if isinstance(src, str):
                path = Path(src) if Path(src).is_absolute() else folder / src
                contour = load_contour(path)
                default_name, source, inline = Path(src).stem, src, None
            elif isinstance(src, dict | list):
                contour = parse_contour(json.dumps(src).encode(), f"object{k}.json")
                default_name, source, inline = f"object {k}", None, src
            else:
                raise ContourError('"contour" must be a file name or a contour object')
        except ContourError as exc:
            raise ContourError(f"{where}: {exc}") from None
        except OSError as exc:
            raise ContourError(f"{where}: cannot read {src!r}: {exc.strerror or exc}") from None
        name = item.get("name", default_name)
        if not isinstance(name, str) or not name.strip():
            raise ContourError(f'{where}: "name" must be a non-empty string')
        objs.append(SceneObject(contour, (x, y, deg), height, name.strip(), source, inline))
    return Scene(tuple(objs))


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read a scene file (contour paths relative to its folder); ContourError on bad input."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ContourError(f"{p.name}: a scene is a UTF-8 JSON file") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ContourError(f"{p.name}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    return parse_scene(data, p.parent)


def scene_json(scene: Scene) -> dict[str, Any]:
    """The scene as the JSON a scene file holds (file contours by their path as given)."""
    out = []
    for o in scene.objects:
        out.append(
            {
                "contour": o.source if o.source is not None else o.inline,
                "pose": [float(v) for v in o.pose],
                "height": float(o.height),
                "name": o.name,
            }
        )
    return {"objects": out}


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` as a scene file (file contours keep the path they were read with)."""
    Path(path).write_text(json.dumps(scene_json(scene), indent=1), encoding="utf-8")


# ---------------------------------------------------------------------- reach in clutter
@dataclass(frozen=True)
class ClutterReach:
    """Whether a grasp's fingers are free of the other objects.

    Attributes
    ----------
    blocked : a finger's approach or closing sweep meets another object.
    reason : why (empty if free), e.g. "finger 2 would hit the mug on its way down".
    finger : the blocked finger (1 or 2), 0 if free.
    obstacle : index (from 0) of the object it would hit, -1 if free.
    phase : "approach" or "close" ("" if free).
    clearance : (2,) smallest horizontal distance (m) of each finger's approach and sweep
        regions from the objects that reach above the fingertips (+inf if none does);
        negative: overlap.
    """

    blocked: bool
    reason: str
    finger: int
    obstacle: int
    phase: str
    clearance: tuple[float, float]


def _finger_regions(pl: JawPlacement, gripper: GripperModel) -> list[tuple[BaseGeometry, BaseGeometry]]:
    """Per finger, the (approach, sweep) regions in the outline's frame (shapely geometries):
    thin fingers as their axis point / segment (buffered by ρ in the distance test), plates as
    their slab polygons."""
    from shapely.geometry import LineString, MultiPoint, Point, Polygon

    e = np.asarray(pl.axis, dtype=np.float64)
    perp = np.array([-e[1], e[0]])
    back = 0.5 * gripper.clearance
    out: list[tuple[BaseGeometry, BaseGeometry]] = []
    for i, sign in enumerate((-1.0, 1.0)):
        if gripper.thin:
            c = np.asarray(pl.finger_centres[i], dtype=np.float64)
            o = c + sign * back * e
            out.append((Point(o), LineString([o, c])))
        else:
            face = np.asarray(pl.faces[i], dtype=np.float64)
            half = 0.5 * gripper.plate_width * perp
            t = sign * gripper.plate_thickness * e
            o = face + sign * back * e

            open_slab = [o - half, o + half, o + half + t, o - half + t]
            contact_slab = [face - half, face + half, face + half + t, face - half + t]
            out.append((Polygon(open_slab), MultiPoint(open_slab + contact_slab).convex_hull))
    return out


def clutter_reach(scene: Scene, index: int, grasp: Grasp, gripper: GripperModel) -> ClutterReach:
    """Whether the grasp ``grasp`` on object ``index`` (from 0) is free of the scene's other
    objects (see the module docstring).

    The fingers come down to the grasped object's mid-height (where they touch it) and reach
    :data:`FINGER_BELOW_CONTACT` below it; objects lower than that never meet them.
    """
    from shapely.affinity import affine_transform

    if not 0 <= index < len(scene):
        raise ContourError(f"object {index + 1} is not in the scene ({len(scene)} objects)")
    obj = scene.objects[index]
    pl = placement(obj.contour, grasp, gripper)
    regions = _finger_regions(pl, gripper)
    r = obj.rotation
    mat = [r[0, 0], r[0, 1], r[1, 0], r[1, 1], obj.pose[0], obj.pose[1]]
    bottom = max(0.0, 0.5 * obj.height - FINGER_BELOW_CONTACT)
    pad = gripper.radius if gripper.thin else 0.0
    clear = [math.inf, math.inf]
    hit: tuple[int, int, str] | None = None  # (finger, obstacle, phase)
    best = math.inf
    for j in scene.obstacles(index):
        other = scene.objects[j]
        if other.height <= bottom:
            continue
        fp = other.footprint()
        for i, (approach, sweep) in enumerate(regions):
            for phase, geom in (("approach", approach), ("close", sweep)):
                d = float(footprint_clearance(fp, affine_transform(geom, mat), pad)[0])
                clear[i] = min(clear[i], d)
                if d < -TOUCH_TOL and d < best:
                    best, hit = d, (i + 1, j, phase)
    if hit is None:
        return ClutterReach(False, "", 0, -1, "", (clear[0], clear[1]))
    finger, j, phase = hit
    how = "on its way down" if phase == "approach" else "while closing"
    reason = f"finger {finger} would hit the {scene.objects[j].name} {how}"
    return ClutterReach(True, reason, finger, j, phase, (clear[0], clear[1]))


def footprint_clearance(footprint: BaseGeometry, geoms: Any, pad: float) -> FloatArray:
    """Signed horizontal clearance (m) from a footprint of shapes grown by ``pad``.

    Parameters
    ----------
    footprint : a shapely polygon.
    geoms : a shapely geometry or an array (k,) of them (points, segments, polygons).
    pad : how far each shape is grown (a disc finger's radius about its axis; 0 for polygons).

    Returns
    -------
    (k,) the distance less ``pad`` (negative: they overlap); where a polygon (``pad`` 0) overlaps
    the footprint, minus the square root of the overlap's area, so that deeper is more negative.
    """
    import shapely

    g = geoms if isinstance(geoms, np.ndarray) else np.array([geoms], dtype=object)
    d = np.asarray(shapely.distance(footprint, g), dtype=np.float64) - pad
    if pad == 0.0:
        inside = d <= 0.0
        if inside.any():
            d[inside] = -np.sqrt(shapely.area(shapely.intersection(footprint, g[inside])))
    return d


def footprints(scene: Scene, indices: Sequence[int] | None = None) -> list[BaseGeometry]:
    """The footprints (shapely polygons) of the objects ``indices`` (default: all)."""
    idx = range(len(scene)) if indices is None else indices
    return [scene.objects[j].footprint() for j in idx]
