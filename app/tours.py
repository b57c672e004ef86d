"""Guided tours: built-in lessons that walk through the paper's figures in the explorer.

A :class:`Tour` is a list of :class:`TourStep` records (plain data: markdown text, the sample
to show, μ, the grasp to select, the view toggles, the gripper and the camera).
:func:`apply_step` drives a client through its context (:class:`app.context.ClientContext`):
it changes the session only through the session's methods, and the panel follows the change
like any other, so a tour never bypasses the app's state or its worker lanes.
:func:`expected_nodes` names the scene nodes a step must produce (the end-to-end test checks
them in the browser).

Numbers quoted in the texts are those of the built-in samples (``samples/README.md``).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from app import compute
from app.session import GRIPPERS, Selection
from app.three import RECTANGLE, tour_shapes

if TYPE_CHECKING:
    from app.context import ClientContext

log = logging.getLogger(__name__)

VIEW_KEYS = ("curves", "seeds", "hull", "control_polygon", "landscape", "torus")
# What every step shows unless it says otherwise: a clean diagram without the control polygon.
DEFAULT_VIEWS: Mapping[str, bool] = MappingProxyType(
    {"curves": False, "seeds": True, "hull": False, "control_polygon": False, "landscape": False, "torus": False}
)


@dataclass(frozen=True)
class Pick:
    """Which grasp a step selects.

    Either explicit spline parameters ``u`` (a grasp that is not a seed), or the ``index``-th
    seed, most stable first, among those matching the filters.
    """

    type: str | None = None
    kind: str | None = "min"
    stability: str | None = None
    on_hull: bool | None = None
    index: int = 0
    u: tuple[float, float] | None = None


@dataclass(frozen=True)
class TourStep:
    """One step of a tour.

    Attributes
    ----------
    title : shown as the step's heading.
    text : markdown explanation.
    sample : built-in sample to load (None keeps the current shape).
    mu : friction coefficient to set (None keeps it).
    pick : the grasp to select (None clears the selection).
    views : view toggles (keys of :data:`VIEW_KEYS`) over :data:`DEFAULT_VIEWS`.
    gripper : "fingers", "plates" or "thumb_pair" (the C-space shows μ*, :mod:`app.three`).
    spacing : the thumb and pair's spacing d to set (arc length, metres; None keeps it).
    camera : "top" (the table and the C-space square) or "3d" (the landscape and the torus).
    zoom : with a selection and the top camera, the C-space view zooms to a window of half side
        ``zoom`` (a fraction of L) around the selected grasp, drawn from its own exact S patch
        (so an event smaller than a grid pixel shows); None shows the whole picture.
    """

    title: str
    text: str
    sample: str | None = None
    mu: float | None = None
    pick: Pick | None = None
    views: Mapping[str, bool] = field(default_factory=dict)
    gripper: str = "fingers"
    camera: str = "top"
    zoom: float | None = None
    spacing: float | None = None

    def shown_text(self, live: bool = True) -> str:
        """The text as a reader sees it: with a note on the zoom when the step zooms (``live``:
        in the app, where the Top view button shows the whole square again)."""
        if self.zoom is None:
            return self.text
        note = f"_C-space zoomed to the selected seed (±{self.zoom:g} L)"
        return self.text + "\n\n" + note + ("; **Top view** shows the whole square._" if live else "._")

    def view_state(self) -> dict[str, bool]:
        """The full view toggles of this step."""
        out = dict(DEFAULT_VIEWS)
        out.update(self.views)
        return out


@dataclass(frozen=True)
class Tour:
    """A named sequence of steps."""

    key: str
    title: str
    steps: tuple[TourStep, ...]


_CURVES = {"curves": True}


def _rect_u(x_thumb: float, x_pair: float) -> tuple[float, float]:
    """Spline parameters of a grasp on the tour's rectangle (app.three.rectangle: 80 × 40 mm,
    four straight pieces, u uniform on each): finger 1 / the thumb at x on the bottom face, finger 2
    / the pair's centre at x on the top face (metres)."""
    return (0.25 * x_thumb / 0.08, 0.5 + 0.25 * (0.08 - x_pair) / 0.08)


# Brady's question (issue 28): the thumb at 42 mm and 50 mm, the pair centred at 40 mm, H = 40 mm
THREE_BAND = _rect_u(0.042, 0.040)
THREE_OFF = _rect_u(0.050, 0.040)
# fig. 9: the region born at the 2s seed at μ = 0.523 is a thin needle about ±0.0056 L long
# (sub-pixel wide on the whole view's grid); a window of ±0.01 L shows it across half the view
FIG9_ZOOM = 0.01

TOURS: tuple[Tour, ...] = (
    Tour(
        "force_closure",
        "Force closure (fig. 5)",
        (
            TourStep(
                "A two-finger grasp",
                "Two fingers touch the contour at arc lengths *s₁* and *s₂*. Each finger pushes along the "
                "chord joining them, and **α₁, α₂** are the angles between the chord and the inward normals. "
                "The green or orange wedges on the table are the **friction cones**, of half-angle atan μ.\n\n"
                "This grasp has α₁ ≈ −3°, α₂ ≈ +21°: finger 2 pushes well off its normal.",
                sample="ellipse",
                mu=0.3,
                pick=Pick(u=(0.02, 0.55)),
            ),
            TourStep(
                "Nguyen's test fails at μ = 0.3",
                "The grasp is in force closure iff **|tan α₁| < μ and |tan α₂| < μ** (eq. 1): the chord "
                "must lie inside both cones. Here tan 21° ≈ 0.38 > 0.3, so finger 2's cone misses the chord "
                "and the readout says *does not hold*. The number it needs is the **friction function** "
                "S = max(|tan α₁|, |tan α₂|) = 0.380.",
                mu=0.3,
                pick=Pick(u=(0.02, 0.55)),
            ),
            TourStep(
                "… and passes at μ = 0.45",
                "With μ = 0.45 > S both cones contain the chord: the grasp holds. In the C-space square the "
                "red cross-hair is this grasp; it now lies inside the white-tinted region {S < μ}.",
                mu=0.45,
                pick=Pick(u=(0.02, 0.55)),
            ),
            TourStep(
                "A grasp that needs no friction",
                "Across the minor axis the chord is normal to the contour at both ends: α₁ = α₂ = 0, so "
                "S = 0 and the grasp holds for any μ > 0, even μ = 0.05. Such grasps are the **type 1 seeds**.",
                mu=0.05,
                pick=Pick(type="1", stability="conditional"),
            ),
        ),
    ),
    Tour(
        "regions",
        "C-space regions (fig. 6)",
        (
            TourStep(
                "C-space",
                "Every grasp is a point (*s₁*, *s₂*) of the square on the right: finger 1 along x, finger 2 "
                "along y. The square is a **torus** (s = 0 and s = L are the same point; red seams) and "
                "symmetric about the diagonal s₁ = s₂ (swapping the fingers gives the same grasp).\n\n"
                "This outline (after the paper's fig. 6a) has four type 1 seeds and one type 2a seed.",
                sample="fig6_blob",
                mu=0.0,
            ),
            TourStep(
                "Regions at small μ",
                "At μ = 0.1 the force-closure grasps {S < μ} form **4 regions**, one around each type 1 "
                "seed (white tint, white outline): thin parallelograms, narrowest where the grasp map "
                "stretches most (large det J).",
                mu=0.1,
            ),
            TourStep(
                "A region born at μ = 0.200",
                "The type 1 regions joined in pairs at μ = 0.108, so two were left; between μ = 0.200 and "
                "0.212 there are **3 regions**: one more, around the vertical chord (selected), the **type 2a "
                "seed**, S = 0.2000. Its region appears only once μ exceeds 0.2 — it is not grown from any "
                "zero-friction grasp — and it joins another at the saddle S = 0.212.",
                mu=0.205,
                pick=Pick(type="2a"),
                zoom=0.08,
            ),
            TourStep(
                "Regions at μ = 1/3",
                "At the paper's μ = 1/3 the regions have grown and merged into **2 regions**: regions join "
                "where μ passes a **saddle** of S (diamonds; the 2s saddles at S = 0.108 join the type 1 "
                "regions in pairs, the 2a saddle at 0.212 takes in the type 2a seed's). Each region holds at "
                "least one seed. The panel's count is exact: births and merges at the S of the seeds.",
                mu=1 / 3,
            ),
        ),
    ),
    Tour(
        "friction_function",
        "The friction function (fig. 7)",
        (
            TourStep(
                "The C-space diagram",
                "Rather than fix μ, colour every grasp by the friction it needs, S(s₁, s₂). The heat map is "
                "that **C-space diagram**; the faint lines are its contours at S = 0.05, 0.1, 0.2, … "
                "(export it as a black-and-white contour plot from *Figures*). Grey: infeasible grasps (a "
                "finger would pull).",
                sample="fig6_blob",
                mu=0.0,
            ),
            TourStep(
                "Regions are sublevel sets",
                "The region of fig. 6 for any μ is just {S < μ}: slide μ and the tinted set floods the "
                "diagram from its lowest points. Its minima — the **seed grasps** — organise the whole "
                "picture.",
                mu=0.25,
            ),
            TourStep(
                "S as a landscape",
                "The same function as a height field and wrapped on the torus (below the main views). The "
                "seeds sit at the bottoms of its valleys; type 1 valleys reach S = 0.",
                mu=0.25,
                views={"landscape": True, "torus": True},
                camera="3d",
            ),
        ),
    ),
    Tour(
        "type1",
        "Type 1 seeds and the convex hull (fig. 8)",
        (
            TourStep(
                "A convex contour has two or more",
                "Close a caliper on a convex object and turn it: the opening has a maximum and a minimum, and "
                "at each the chord is normal at both ends — a **type 1 seed**. The ellipse has exactly two: "
                "across the minor axis (selected) …",
                sample="ellipse",
                mu=0.05,
                pick=Pick(type="1", stability="conditional"),
                views={"hull": True},
            ),
            TourStep(
                "… and across the major axis",
                "… and across the major axis (the caliper maximum). Both are large pale grey discs in C-space, each "
                "drawn twice (the mirror image across the diagonal is the same grasp with the fingers "
                "swapped).",
                mu=0.05,
                pick=Pick(type="1", stability="unstable"),
                views={"hull": True},
            ),
            TourStep(
                "A non-convex contour",
                "The kidney's upper side is concave. The blue line is its **convex hull**. The caliper "
                "argument on the hull still gives a type 1 seed with both fingers on the contour (selected: "
                "the longest one, both fingers on the hull).",
                sample="kidney",
                mu=0.05,
                pick=Pick(type="1", on_hull=True),
                views={"hull": True},
            ),
            TourStep(
                "Reachable by a parallel jaw",
                "A seed on the hull can be taken by a **parallel-jaw gripper**, whose plates touch only the "
                "hull. With plates, C-space shrinks to the anti-symmetry set (the jaw angle θ): the seeds "
                "inside the hull disappear from the diagram.",
                mu=0.05,
                pick=Pick(type="1", on_hull=True),
                views={"hull": True, "curves": True},
                gripper="plates",
            ),
        ),
    ),
    Tour(
        "type2",
        "Type 2 seeds (fig. 9)",
        (
            TourStep(
                "A wedge: a continuum",
                "A 60° wedge with straight sides. Every mirror-symmetric pair of fingers on the two sides "
                "needs the same friction, tan 30° = 0.577: the minimum-friction grasps form a **line** in "
                "C-space, not an isolated point. That is not generic.",
                sample="wedge",
                mu=0.6,
                pick=Pick(type="2s"),
                views=_CURVES,
            ),
            TourStep(
                "Perturb it: a type 2 seed",
                "Dent the sides slightly: the line breaks up and one **isolated minimum** is left (selected), "
                "with both fingers at inflections: a **type 2s seed**, S = 0.5218. At μ = 0.523, just above it, "
                "a new region has appeared there: **3 regions**. It is small, and short-lived as a count: at "
                "μ = 0.5250 two of the other regions merge.",
                sample="wedge_perturbed",
                mu=0.523,
                pick=Pick(type="2s"),
                views=_CURVES,
                zoom=FIG9_ZOOM,
            ),
            TourStep(
                "No region below its S",
                "At μ = 0.5, below its S, there is no region at this grasp at all: **2 regions**. Increasing "
                "friction created a region "
                "out of nothing: C-space structure is **not** all present at zero friction. (*Morph* traces "
                "this birth along a blend of the two wedges; *Friction sweep* plots the region count.)",
                mu=0.5,
                pick=Pick(type="2s"),
                views=_CURVES,
                zoom=FIG9_ZOOM,
            ),
        ),
    ),
    Tour(
        "symmetry",
        "Symmetry sets (figs. 10 and 11)",
        (
            TourStep(
                "Mirror and rotational symmetry",
                "Two curve sets organise C-space: the **symmetry set** α₁ = α₂ (short white dashes; mirror "
                "pairs, fig. 10b) and the **anti-symmetry set** α₁ = −α₂ (long orange dashes; rotational "
                "pairs, fig. 10a, parallel tangents). Selected: a mirror pair of the ellipse, α₁ = α₂ = 37°.",
                sample="ellipse",
                mu=0.3,
                pick=Pick(u=(0.1, 0.9)),
                views=_CURVES,
            ),
            TourStep(
                "Type 1 seeds",
                "Where the two sets cross, α₁ = α₂ and α₁ = −α₂, so α₁ = α₂ = 0: the **type 1 seeds** are "
                "exactly the intersections of the symmetry and anti-symmetry sets (large discs).",
                mu=0.3,
                pick=Pick(type="1"),
                views=_CURVES,
            ),
            TourStep(
                "Type 2a points of the ellipse",
                "The anti-symmetry set of the ellipse is the chords through its centre; along it S rises to "
                "(a² − b²)/2ab = 0.417 at ±45°. Those are **type 2a** points (small diamonds: saddles) where "
                "the anti-symmetry set meets the critical set (solid). The ellipse has no type 2s points.",
                mu=0.45,
                pick=Pick(type="2a", kind="saddle"),
                views=_CURVES,
            ),
        ),
    ),
    Tour(
        "critical",
        "The critical set (fig. 12)",
        (
            TourStep(
                "The osculating-circle test",
                "The third set is the **critical set** of the grasp map (s₁, s₂) → (α₁, α₂), solid black: "
                "det J = 0. Geometrically: the chord is orthogonal to the line joining the centres of the "
                "**osculating circles** at the fingers (drawn in purple on the table). Selected: a type 2a "
                "saddle of the ellipse, which lies on it.",
                sample="ellipse",
                mu=0.45,
                pick=Pick(type="2a", kind="saddle"),
                views=_CURVES,
            ),
            TourStep(
                "Type 2 points are intersections",
                "Type 2s points lie on symmetry ∩ critical, type 2a on anti-symmetry ∩ critical — necessary, "
                "not sufficient. This outline has a type 2a **minimum** on the vertical chord (selected, "
                "S = 0.200) and saddles next to it.",
                sample="fig6_blob",
                mu=0.25,
                pick=Pick(type="2a"),
                views=_CURVES,
            ),
            TourStep(
                "Both fingers at inflections",
                "On the dented wedge the type 2s seed has both fingers at inflections: κ₁ = κ₂ = 0, the "
                "osculating circles become straight lines, and the critical condition (multiplied through "
                "by κ₁κ₂, as graspcore evaluates it) holds trivially.",
                sample="wedge_perturbed",
                mu=0.55,
                pick=Pick(type="2s"),
                views=_CURVES,
            ),
        ),
    ),
    Tour(
        "stability",
        "Static vs dynamic stability (fig. 13)",
        (
            TourStep(
                "Static stability",
                "**Static**: how far can a finger slide before the grasp needs more than μ = 0.05? The "
                "rectangles beside the fingers (and the yellow box around the cross-hair in C-space) are the "
                "safe ranges, as in figs. 3 and 4, **drawn enlarged**: the true ranges, a millimetre or two "
                "(the readout), would be thinner than a pixel. Selected: the screwdriver's most stable seed, "
                "across the handle.",
                sample="screwdriver",
                mu=0.05,
                pick=Pick(type="1", index=0),
            ),
            TourStep(
                "Dynamic stability",
                "**Dynamic**: join the fingers by a spring; the grasp is stable, conditionally stable or "
                "unstable as the spring energy is a minimum, saddle or maximum. This seed is dynamically "
                "*stable* (see the readout) — yet its static safe range is about half the previous one's. "
                "The two senses disagree, as in fig. 13.",
                mu=0.05,
                pick=Pick(type="1", stability="stable"),
            ),
            TourStep(
                "Unstable along the handle",
                "The longitudinal grasp is feasible but dynamically *unstable*, with the shortest safe "
                "ranges of all. Both measures depend on the chord and the osculating-circle centres; the "
                "critical set is where the dynamic class changes.",
                mu=0.05,
                pick=Pick(type="1", stability="unstable"),
            ),
        ),
    ),
    Tour(
        "three_fingers",
        "Three fingers: Brady's question",
        (
            TourStep(
                "Two fingers on a rectangle",
                "In the discussion printed with the paper Brady asks how the theory extends to three fingers, "
                '"two fingers symmetrically opposing a thumb". Start with two: on this 80 × 40 mm rectangle a '
                "finger at x = a on the bottom face and one at x = b on the top face push along the chord, "
                "tilted by |a − b| over the height H = 40 mm, so **S = |a − b| / H**. Selected: a = b = 40 mm, "
                "S = 0, a type 1 family of grasps across the height.",
                sample=RECTANGLE,
                mu=0.15,
                pick=Pick(u=_rect_u(0.040, 0.040)),
            ),
            TourStep(
                "A thumb and a pair",
                "Gripper → **Thumb and pair**: a thumb at s₁ and a pair of fingers centred at s₂, at s₂ ± d/2. "
                "The C-space is the same square, but it now shows **μ∗**, the least friction that closes the "
                "grasp (the three friction cones in force closure). At spacing d = 0 the pair is one finger "
                "and μ∗ = S: the picture of two fingers.",
                mu=0.15,
                pick=Pick(u=_rect_u(0.040, 0.040)),
                gripper="thumb_pair",
                spacing=0.0,
            ),
            TourStep(
                "A band that needs no friction",
                "Spread the pair to d = 10 mm. A thumb at a against fingers at b ± d/2 balances like a lever "
                "whenever a lies between them, **|a − b| < d/2**: the three forces are in equilibrium without "
                "friction and μ∗ = 0. In C-space that is a **band** (pink), not a line: Blake's answer, "
                '"two fingers and an opposing thumb can be arranged to resist certain combinations of forces '
                'even in the absence of friction". Selected: a = 42 mm, b = 40 mm.',
                mu=0.05,
                pick=Pick(u=THREE_BAND),
                gripper="thumb_pair",
                spacing=0.01,
            ),
            TourStep(
                "Off the band",
                "Move the thumb to a = 50 mm. Outside the band the grasp needs friction again, but less than "
                "with one finger: **μ∗ = (|a − b| − d/2) / H = 0.125**, where two fingers need S = 0.25. At "
                "μ = 0.15 this grasp holds with the pair (green cones) and would slip with two fingers.",
                mu=0.15,
                pick=Pick(u=THREE_OFF),
                gripper="thumb_pair",
                spacing=0.01,
            ),
            TourStep(
                "Widening the pair",
                "At d = 30 mm the band |a − b| < 15 mm is three times as wide, and the same grasp (a = 50 mm, "
                "b = 40 mm) is now in frictionless equilibrium: μ∗ = 0. Move the **Pair spacing** slider to "
                "watch the pink bands widen.",
                mu=0.05,
                pick=Pick(u=THREE_OFF),
                gripper="thumb_pair",
                spacing=0.03,
            ),
            TourStep(
                "Which two-finger seeds the pair improves",
                "On the ellipse the two-finger type 1 seeds are isolated points (the axes). With a pair "
                "(d = 20 mm) each axis grasp, taken both ways round, becomes a **curve** of frictionless "
                "equilibrium: the three normal lines meet in one point all along it. The seed table lists "
                "**4 curves**, each most stable at its axis grasp (selected: the thumb at one end of the "
                "major axis, the pair at the other), where the smallest finger share min λᵢ/Σλ is 0.258.",
                sample="ellipse",
                mu=0.05,
                pick=Pick(u=(0.5, 0.0)),
                gripper="thumb_pair",
                spacing=0.02,
            ),
        ),
    ),
)


def tour_by_title(title: str) -> Tour | None:
    return next((t for t in TOURS if t.title == title), None)


def resolve_pick(pick: Pick, seeds: Sequence[Any]) -> Any | None:
    """The seed a pick names (None if no seed matches, or if the pick is explicit ``u``)."""
    if pick.u is not None:
        return None
    found = [
        sd
        for sd in sorted(seeds, key=lambda s: s.rank)
        if (pick.type is None or sd.type == pick.type)
        and (pick.kind is None or sd.kind == pick.kind)
        and (pick.stability is None or sd.stability == pick.stability)
        and (pick.on_hull is None or bool(sd.on_hull) == pick.on_hull)
    ]
    return found[pick.index] if 0 <= pick.index < len(found) else None


def selection_for(pick: Pick | None, seeds: Sequence[Any]) -> Selection | None:
    """The session selection of a pick on a list of seeds."""
    if pick is None:
        return None
    if pick.u is not None:
        return Selection(u=(float(pick.u[0]), float(pick.u[1])), source="cspace")
    sd = resolve_pick(pick, seeds)
    if sd is None:
        return None
    return Selection(u=(float(sd.grasp.u[0]), float(sd.grasp.u[1])), source="seed", seed_rank=int(sd.rank))


def expected_nodes(step: TourStep) -> tuple[str, ...]:
    """Scene nodes a step must produce (existence; the end-to-end test looks for them)."""
    v = step.view_state()
    nodes = ["/cspace/heat", "/contour/curve"]
    if step.gripper == "thumb_pair":  # the μ* map's own marks (app.views.three_view)
        nodes += ["/cspace/three/zero"] + (["/cspace/three/families"] if v["seeds"] else [])
        if step.pick is not None:
            nodes += ["/cspace/sel/cross", "/grasp/three/cones"]
        return tuple(nodes)
    if v["curves"]:
        nodes += ["/cspace/curves/anti_symmetry"]
        if step.gripper != "plates":
            nodes += ["/cspace/curves/symmetry", "/cspace/curves/critical"]
    if v["seeds"]:
        nodes.append("/cspace/seeds/min" if step.pick is None or step.pick.kind != "saddle" else "/cspace/seeds/saddle")
    if v["hull"]:
        nodes.append("/contour/hull")
    if step.pick is not None:
        nodes += ["/cspace/sel/cross", "/grasp/sel/chord"]
    if v["landscape"]:
        nodes.append("/landscape/band0")
    if v["torus"]:
        nodes.append("/torus/band0")
    return tuple(nodes)


def apply_step(ctx: ClientContext, step: TourStep) -> Selection | None:
    """Drive a client to a tour step: shape, μ, views, gripper, camera and selection.

    Blocking (the selection needs the analysis of the shape): call it from a thread, not the
    event loop. Returns the selection made.
    """
    session = ctx.session
    if step.sample is not None:
        sample = ctx.samples.get(step.sample)
        contour = sample.contour if sample is not None else tour_shapes().get(step.sample)
        if contour is None:
            raise KeyError(f"the tour needs the sample {step.sample!r}")
        if session.name != step.sample or session.contour is not contour:
            session.load(contour, step.sample, auto_select=False)  # the step chooses the selection
    if step.mu is not None:
        session.set_mu(step.mu)
    session.set_options(**step.view_state())
    if step.spacing is not None:
        session.set_spacing(step.spacing)
    session.set_gripper(GRIPPERS[GRIPPERS.index(step.gripper)] if step.gripper in GRIPPERS else "fingers")  # type: ignore[arg-type]
    sel: Selection | None = None
    if step.pick is not None:
        snap = session.snapshot()
        seeds = () if step.pick.u is not None else compute.full(snap.contour, ctx.grid).seeds
        sel = selection_for(step.pick, seeds)
        if sel is None:
            log.warning("tour step %r: no grasp matches %s", step.title, step.pick)
    session.select(sel)
    zoom = step.zoom if sel is not None and step.camera != "3d" else None
    ctx.set_camera("3d" if step.camera == "3d" else "top", zoom=zoom)
    ctx.refresh()
    ctx.request_analysis()
    return sel
