"""Gripper design specs for the catalogue run: one JSON file per design, named by its stem.

A spec is ``{"finger": "thin" | "plates", "radius": m, "plate_width": m, "max_opening": m,
"stroke": m, "clearance": m, "mu": MU, "force": N, "sigma_s": m, "sigma_mu": S}``. ``finger``
and ``mu`` are required; a missing length takes the :class:`~graspcore.gripper.GripperModel`
default, a missing force 10 N, a missing placement error ``sigma_s`` (per finger, along the
outline) and friction uncertainty ``sigma_mu`` (of p_hold, :func:`graspcore.quality.p_hold`)
the library's defaults (1 mm, 0.01). Unknown keys are refused (a typo must not silently fall
back to a default). ``{"finger": "thumb_pair", "spacing": m, "mu": MU}`` is a thumb against a
pair of fingers ``spacing`` apart (arc length; :mod:`graspcore.three`), judged by μ*.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from typing import Any

from graspcore.errors import ContourError
from graspcore.gripper import FINGER_KINDS, GripperModel
from graspcore.quality import SIGMA_MU, SIGMA_S

DEFAULT_FORCE = 10.0
_LENGTHS = ("radius", "plate_width", "plate_thickness", "max_opening", "stroke", "clearance")
_NOISE = ("sigma_s", "sigma_mu")
_KEYS = ("finger", "mu", "force", "spacing", *_LENGTHS, *_NOISE)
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
    """

    name: str
    gripper: GripperModel
    mu: float
    force: float
    sha256: str
    spacing: float | None = None
    sigma_s: float = SIGMA_S
    sigma_mu: float = SIGMA_MU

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
        return out

    def _hashed(self) -> dict[str, Any]:
        """:meth:`to_dict` without noise at its defaults: specs written before σ existed keep
        their hash (their stored rows stay theirs), and spelling a default out changes nothing."""
        out = self.to_dict()
        if (self.sigma_s, self.sigma_mu) == (SIGMA_S, SIGMA_MU):
            del out["sigma_s"], out["sigma_mu"]
        return out


def spec_from_dict(name: str, doc: object, where: str = "gripper spec") -> DesignSpec:
    """Validate a parsed spec; raises :class:`SpecError` with one line naming ``where``."""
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
    extra = {"spacing": spacing, "sigma_s": sigma_s, "sigma_mu": sigma_mu}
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
    return spec_from_dict(stem, doc, where=name)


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
