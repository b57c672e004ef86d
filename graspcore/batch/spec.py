"""Gripper design specs for the catalogue run: one JSON file per design, named by its stem.

A spec is ``{"finger": "thin" | "plates", "radius": m, "plate_width": m, "max_opening": m,
"stroke": m, "clearance": m, "mu": MU, "force": N, "sigma_s": m, "sigma_mu": S}``. ``finger``
and ``mu`` are required; a missing length takes the :class:`~graspcore.gripper.GripperModel`
default, a missing force 10 N, a missing placement error ``sigma_s`` (per finger, along the
outline) and friction uncertainty ``sigma_mu`` (of p_hold, :func:`graspcore.quality.p_hold`)
the library's defaults (1 mm, 0.01). Unknown keys are refused (a typo must not silently fall
back to a default). ``{"finger": "thumb_pair", "spacing": m, "mu": MU}`` is a thumb against a
pair of fingers ``spacing`` apart (arc length; :mod:`graspcore.three`), judged by μ*.

**A design among other objects.** ``"scene"`` (a scene file, relative to the spec's folder, or
a scene inline: :mod:`graspcore.scene`) puts every part on that table, either at ``"pose":
[x, y, deg]`` with ``"height": m`` (the part's own coordinates rotated by deg about its origin,
then shifted, as a scene object's), or in place of scene object ``"object": K`` (counting from
1, as ``graspcore capture --object`` does; its pose and height, or ``"height"`` if given). The
rows then count a seed as reachable only when the design reaches it and its fingers are free
of the other objects (:func:`graspcore.scene.clutter_reach`). A scene's objects (their
contours' canonical JSON, poses, heights and names) and the part's place are hashed with the
design, so moving a neighbour redoes its rows.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from graspcore.errors import ContourError
from graspcore.gripper import FINGER_KINDS, GripperModel
from graspcore.quality import SIGMA_MU, SIGMA_S

if TYPE_CHECKING:
    from graspcore.contour import Contour
    from graspcore.scene import Scene

DEFAULT_FORCE = 10.0
_LENGTHS = ("radius", "plate_width", "plate_thickness", "max_opening", "stroke", "clearance")
_NOISE = ("sigma_s", "sigma_mu")
_SCENE_KEYS = ("scene", "pose", "height", "object")
_KEYS = ("finger", "mu", "force", "spacing", *_LENGTHS, *_NOISE, *_SCENE_KEYS)
THUMB_PAIR = "thumb_pair"  # three fingers: a thumb against a pair (graspcore.three)
_MAX_SPEC_BYTES = 64 * 1024


class SpecError(ContourError):
    """A gripper spec file cannot be used (one line, naming the file)."""


@dataclass(frozen=True)
class DesignSpec:
    """One gripper design of the run.

    Attributes
    ----------
    name : the design's name (the spec file's stem).
    gripper : finger model and opening range.
    mu : friction coefficient between the fingers and the parts.
    force : grip force (N), for the simulation.
    sha256 : hash of the normalised spec (name excluded): a changed design is a new design.
    spacing : the pair's spacing (m of arc length) of a thumb-and-pair design, else None.
    sigma_s, sigma_mu : the placement error (m) and friction uncertainty of the design's p_hold.
    scene : the other objects on the table (None: the part alone); see the module docstring.
    pose : (x, y, deg) where the part stands in ``scene`` (None when it replaces an object).
    height : the part's height (m) in ``scene`` (None: the replaced object's).
    replaces : index (from 0) of the scene object the part replaces, or None.
    """

    name: str
    gripper: GripperModel
    mu: float
    force: float
    sha256: str
    spacing: float | None = None
    sigma_s: float = SIGMA_S
    sigma_mu: float = SIGMA_MU
    scene: Scene | None = None
    pose: tuple[float, float, float] | None = None
    height: float | None = None
    replaces: int | None = None

    def scene_with(self, part: Contour) -> tuple[Scene, int]:
        """The design's scene with ``part`` on it, and the part's index (from 0) there.

        Raises
        ------
        ContourError
            If the design has no scene.
        """
        from graspcore.scene import Scene, SceneObject

        if self.scene is None:
            raise ContourError(f"design {self.name!r} has no scene")
        objs = list(self.scene.objects)
        if self.replaces is not None:
            old = objs[self.replaces]
            h = old.height if self.height is None else self.height
            objs[self.replaces] = SceneObject(part, old.pose, h, "part")
            return Scene(tuple(objs)), self.replaces
        assert self.pose is not None and self.height is not None  # spec_from_dict's rule
        objs.append(SceneObject(part, self.pose, self.height, "part"))
        return Scene(tuple(objs)), len(objs) - 1

    @property
    def finger(self) -> str:
        """The design's finger kind: the gripper's, or "thumb_pair"."""
        return THUMB_PAIR if self.spacing is not None else self.gripper.finger

    def to_dict(self) -> dict[str, Any]:
        g = self.gripper
        out: dict[str, Any] = {"finger": self.finger, "mu": self.mu, "force": self.force}
        out.update({k: float(getattr(g, k)) for k in _LENGTHS})
        if self.spacing is not None:
            out["spacing"] = self.spacing
        out.update(sigma_s=self.sigma_s, sigma_mu=self.sigma_mu)
        out.update(self._placed(inline=True))
        return out

    def _placed(self, inline: bool) -> dict[str, Any]:
        """The scene keys: the scene inline (``inline``), or each object's contour by the
        SHA-256 of its canonical JSON (the hash: the same objects however the file gave them)."""
        if self.scene is None:
            return {}
        from graspcore.formats import contour_to_json

        objs = []
        for o in self.scene.objects:
            text = contour_to_json(o.contour)
            contour: Any = json.loads(text) if inline else hashlib.sha256(text.encode()).hexdigest()
            objs.append({"contour": contour, "pose": [float(v) for v in o.pose], "height": o.height, "name": o.name})
        out: dict[str, Any] = {"scene": {"objects": objs}}
        if self.pose is not None:
            out["pose"] = [float(v) for v in self.pose]
        if self.height is not None:
            out["height"] = self.height
        if self.replaces is not None:
            out["object"] = self.replaces + 1
        return out

    def _hashed(self) -> dict[str, Any]:
        """:meth:`to_dict` without noise at its defaults: specs written before σ existed keep
        their hash (their stored rows stay theirs), and spelling a default out changes nothing;
        a scene's contours by their hash."""
        out = self.to_dict()
        if (self.sigma_s, self.sigma_mu) == (SIGMA_S, SIGMA_MU):
            del out["sigma_s"], out["sigma_mu"]
        out.update(self._placed(inline=False))
        return out


def _scene_of(doc: dict[str, Any], where: str, base: str | None) -> dict[str, Any]:
    """The scene fields of a spec (``scene``, ``pose``, ``height``, ``replaces``), validated."""
    from graspcore.scene import load_scene, parse_scene

    placed = [k for k in ("pose", "height", "object") if k in doc]
    if "scene" not in doc:
        if placed:
            raise SpecError(f"{where}: {placed[0]!r} places the part in a scene: give the 'scene' too")
        return {}
    src = doc["scene"]
    try:
        if isinstance(src, str):
            path = src if os.path.isabs(src) or base is None else os.path.join(base, src)
            scene = load_scene(path)
        elif isinstance(src, dict):
            scene = parse_scene(src, base)
        else:
            raise ContourError("must be a scene file's name or a scene object")
    except ContourError as exc:
        raise SpecError(f"{where}: 'scene': {' '.join(str(exc).split())}") from None
    except OSError as exc:
        raise SpecError(f"{where}: cannot read the scene {src!r}: {exc.strerror or exc}") from None
    if ("pose" in doc) == ("object" in doc):
        raise SpecError(
            f"{where}: a design with a scene needs either 'pose' (where the part stands, [x, y, deg], with its "
            "'height') or 'object' (the scene object K it replaces, from 1)"
        )
    height = doc.get("height")
    if height is not None:
        if isinstance(height, bool) or not isinstance(height, (int, float)) or not 0 < height < 10:
            raise SpecError(f"{where}: 'height' must be the part's height in metres (0 to 10), got {height!r}")
        height = float(height)
    out: dict[str, Any] = {"scene": scene, "height": height}
    if "object" in doc:
        k = doc["object"]
        if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= len(scene):
            raise SpecError(f"{where}: 'object' must be a scene object's number, 1 to {len(scene)}, got {k!r}")
        out["replaces"] = k - 1
        return out
    pose = doc["pose"]
    ok = isinstance(pose, list) and len(pose) == 3
    if not ok or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in pose):
        raise SpecError(f"{where}: 'pose' must be [x, y, deg] (finite numbers), got {pose!r}")
    if height is None:
        raise SpecError(f"{where}: a part placed at 'pose' needs its 'height' (m)")
    out["pose"] = (float(pose[0]), float(pose[1]), float(pose[2]))
    return out


def spec_from_dict(name: str, doc: object, where: str = "gripper spec", base: str | None = None) -> DesignSpec:
    """Validate a parsed spec; raises :class:`SpecError` with one line naming ``where``.

    ``base`` is the folder a ``"scene"`` file (and the scene's contour files) are read from
    (default: the working folder)."""
    if not isinstance(doc, dict):
        raise SpecError(f"{where}: a gripper spec must be a JSON object")
    unknown = sorted(set(doc) - set(_KEYS))
    if unknown:
        raise SpecError(f"{where}: unknown key {unknown[0]!r} (expected some of {', '.join(_KEYS)})")
    for key in ("finger", "mu"):
        if key not in doc:
            raise SpecError(f"{where}: {key!r} is required")
    finger = doc["finger"]
    kinds = (*FINGER_KINDS, THUMB_PAIR)
    if finger not in kinds:
        raise SpecError(f"{where}: 'finger' must be one of {', '.join(repr(f) for f in kinds)}, got {finger!r}")
    if (finger == THUMB_PAIR) != ("spacing" in doc):
        raise SpecError(f"{where}: 'spacing' is required for the thumb_pair finger, and only for it")
    nums: dict[str, float] = {}
    placed = _scene_of(doc, where, base)
    if placed and finger == THUMB_PAIR:
        raise SpecError(f"{where}: a thumb_pair design cannot have a scene (its reach in clutter is not modelled)")
    for key in ("mu", "force", "spacing", *_LENGTHS, *_NOISE):
        if key not in doc:
            continue
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SpecError(f"{where}: {key!r} must be a finite number, got {v!r}")
        nums[key] = float(v)
    mu = nums.pop("mu")
    if not 0 < mu < 100:
        raise SpecError(f"{where}: 'mu' must be a positive friction coefficient below 100, got {mu!r}")
    force = nums.pop("force", DEFAULT_FORCE)
    if not force > 0:
        raise SpecError(f"{where}: 'force' must be a positive force in newtons, got {force!r}")
    spacing = nums.pop("spacing", None)
    if spacing is not None and not spacing > 0:
        raise SpecError(f"{where}: 'spacing' must be a positive arc length in metres, got {spacing!r}")
    sigma_s, sigma_mu = nums.pop("sigma_s", SIGMA_S), nums.pop("sigma_mu", SIGMA_MU)
    if not (sigma_s >= 0 and sigma_mu >= 0):
        raise SpecError(f"{where}: 'sigma_s' and 'sigma_mu' must be >= 0, got {sigma_s!r} and {sigma_mu!r}")
    try:  # a thumb and pair has thin finger tips
        gripper = GripperModel(finger="thin" if finger == THUMB_PAIR else finger, **nums)
    except (TypeError, ValueError) as exc:
        raise SpecError(f"{where}: {exc}") from exc
    extra = {"spacing": spacing, "sigma_s": sigma_s, "sigma_mu": sigma_mu, **placed}
    spec = DesignSpec(name=name, gripper=gripper, mu=mu, force=force, sha256="", **extra)
    digest = hashlib.sha256(json.dumps(spec._hashed(), sort_keys=True).encode()).hexdigest()
    return DesignSpec(name=name, gripper=gripper, mu=mu, force=force, sha256=digest, **extra)


def load_spec(path: str | os.PathLike[str]) -> DesignSpec:
    """Read and validate a gripper spec file; the design is named after the file's stem."""
    name = os.fspath(path)
    stem = os.path.splitext(os.path.basename(name))[0]
    try:
        with open(name, "rb") as fh:
            data = fh.read(_MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"cannot read gripper spec {name}: {exc.strerror or exc}") from exc
    if len(data) > _MAX_SPEC_BYTES:
        raise SpecError(f"{name}: too large for a gripper spec")
    try:
        doc = json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SpecError(f"{name}: not valid JSON ({' '.join(str(exc).split())})") from exc
    return spec_from_dict(stem, doc, where=name, base=os.path.dirname(os.path.abspath(name)))


def load_specs(paths: list[str]) -> tuple[DesignSpec, ...]:
    """Every spec; two designs may not share a name (it keys the rows)."""
    specs = tuple(load_spec(p) for p in paths)
    seen: dict[str, str] = {}
    for p, s in zip(paths, specs, strict=True):
        if s.name in seen:
            raise SpecError(f"two gripper specs are both named {s.name!r} ({seen[s.name]} and {p}): rename one")
        seen[s.name] = p
    if not specs:
        raise SpecError("give at least one --gripper spec")
    return specs
