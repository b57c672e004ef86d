"""Lessons: the explorer's guided tours and animations as recordings that play without a server.

A :class:`Lesson` is a key, a title, a one-line description and a script that records it on a
:class:`app.export_static.studio.Studio` (a headless viser scene with a clock). The default
lessons are

- every guided tour of :mod:`app.tours`, its steps in sequence (the shape, the heat map, the
  curve sets, the seeds, the selected grasp, the step's text and the camera), each step held
  for its reading time;
- the fig. 9 morph: λ from 0 to 1, the seeds traced along the blend, the bifurcation diagram;
- the friction sweep: μ rising from 0, regions born at the minima of S;
- the arm reaching and lifting a grasp that holds, then one that slips, in real time.

:func:`sample_lesson` makes the lesson of one chosen analysis (a sample, a grasp, μ) and its
arm animation. Each script returns a :class:`Poster`, the picture its thumbnail is drawn from.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app import figures, render
from app.arm.planner import ArmPlan, plan_reach, plan_summary
from app.export_static.arm import ArmCell, ArmMotion, arm_camera
from app.export_static.explorer import READOUT_BOTTOM, Analyses, ExplorerScene, Frame, seed_at
from app.export_static.studio import Camera, Studio, plain_text, reading_time
from app.samples import Sample
from app.tours import TOURS, Tour, TourStep, selection_for
from app.views import layout
from app.views.layout import TableFrame
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.gripper import GripperModel
from graspcore.morph import make_blend, trace_morph
from graspcore.sweep import friction_sweep

MORPH_PAIR = ("wedge", "wedge_perturbed")  # the paper's fig. 9
MORPH_FRAMES = 51  # λ = 0, 0.02, ..., 1
MORPH_FPS = 4.0  # slow enough to follow one seed across the square
SWEEP_SAMPLE = "fig6_blob"  # four type 1 seeds and a type 2a minimum at S = 0.200
SWEEP_MU = (0.0, 0.5, 0.0125)  # first, last, step
SWEEP_FPS = 4.0
ARM_SAMPLE = "ellipse"
ARM_MU = 0.3
SLIP_MARGIN = 1.15  # the slipping grasp needs at least this many times the friction there is
PLOT_WIDTH = 1.25  # world width of the plots beside the C-space square
PLOT_X = 1.62  # their left edge

# Lesson descriptions of the tours (one line each, for the index page).
TOUR_DESCRIPTIONS: Mapping[str, str] = {
    "force_closure": "Nguyen's test: a grasp holds when the chord lies inside both friction cones.",
    "regions": "Every grasp is a point of a square torus; force-closure regions grow with μ.",
    "friction_function": "Colour every grasp by the friction it needs: the C-space diagram and its valleys.",
    "type1": "Calipers on a convex hull: the type 1 seeds and what a parallel jaw can reach.",
    "type2": "A wedge's continuum of minima breaks up into one isolated type 2 seed.",
    "symmetry": "The symmetry and anti-symmetry sets, and the seeds where they cross.",
    "critical": "The critical set and the osculating-circle test; type 2 points lie on it.",
    "stability": "Static and dynamic stability of the same seeds disagree (fig. 13).",
    "three_fingers": "Brady's question: a thumb against a pair, and the grasps that need no friction at all.",
}


@dataclass(frozen=True)
class Poster:
    """What a lesson's thumbnail shows: the heat map of its first scene, the object's outline
    (object coordinates), the selected grasp's finger points (2, 2) or None, seeds as (s1/L,
    s2/L, type), and a word for the kind of lesson."""

    heat: NDArray[np.uint8]
    outline: FloatArray
    fingers: FloatArray | None = None
    seeds: tuple[tuple[float, float, str], ...] = ()
    badge: str = ""


@dataclass
class Context:
    """What a lesson script records with: the studio, the analyses, the samples and the grid."""

    studio: Studio
    analyses: Analyses
    samples: Mapping[str, Sample]
    grid: int
    motion: ArmMotion | None = None  # None: the default arm motion (app.export_static.arm)

    def explorer(self) -> ExplorerScene:
        return ExplorerScene(self.studio.scene, self.analyses, self.grid)

    def sample(self, name: str) -> Sample:
        from app.three import tour_shapes

        found = self.samples.get(name)
        if found is None and name in tour_shapes():  # a shape built for a tour (no sample file)
            return Sample(name, tour_shapes()[name])
        if found is None:
            raise KeyError(f"the lesson needs the sample {name!r}")
        return found


@dataclass(frozen=True)
class Lesson:
    """A recordable lesson (see the module docstring)."""

    key: str
    title: str
    description: str
    record: Callable[[Context], Poster] = field(repr=False, compare=False)
    needs: tuple[str, ...] = ()  # the built-in samples it shows


# ---------------------------------------------------------------------- cameras
def explorer_camera() -> Camera:
    """The table and the C-space square from above, the readout and the caption below them."""
    lo, hi = layout.CONTENT_BOX
    return Camera.top((lo[0], min(lo[1], READOUT_BOTTOM)), hi)


def explorer_plot_camera() -> Camera:
    """The table, the C-space square and a plot right of it."""
    lo, hi = layout.CONTENT_BOX
    return Camera.top((lo[0], min(lo[1], READOUT_BOTTOM)), (PLOT_X + PLOT_WIDTH, hi[1]))


def zoom_camera(s: FloatArray, perimeter: float, zoom: float) -> Camera:
    """The C-space window of half side ``zoom`` (a fraction of L) around the grasp ``s``, as the
    live app's zoomed tour steps show it."""
    centre, half = layout.zoom_window(s, perimeter, zoom)
    c = (float(centre[0]), float(centre[1]))
    return Camera.top((c[0] - half, c[1] - half), (c[0] + half, c[1] + half), margin=0.1 * half)


def surfaces_camera() -> Camera:
    """The S landscape and the torus (the live app's "3D" view)."""
    mid = 0.5 * (layout.LANDSCAPE_CENTRE + layout.TORUS_CENTRE)
    return Camera.oblique((float(mid[0]), float(mid[1]), 0.1), (0.0, -3.2, 3.0), (0.0, 0.0, 1.0))


def _event_kinds(ev: Any) -> str:
    return "/".join(ev.above if ev.type == "birth" else ev.below) or "seed"


def _upright(img: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """A figure (row 0 at the top) as a scene image, whose row 0 is drawn at −y."""
    return np.ascontiguousarray(img[::-1])


def _side_plot(st: Studio, name: str, rgb: NDArray[np.uint8], aspect: float) -> Any:
    """A figure as a scene image ``PLOT_WIDTH`` wide (``aspect`` = height / width) beside the
    C-space, top-aligned with it."""
    height = PLOT_WIDTH * aspect
    top = float(layout.CSPACE_ORIGIN[1] + layout.CSPACE_SIZE)
    return st.scene.add_image(
        name,
        _upright(rgb),
        PLOT_WIDTH,
        height,
        format="jpeg",
        jpeg_quality=render.JPEG_QUALITY,
        position=(PLOT_X + PLOT_WIDTH / 2, top - height / 2, 0.0),
    )


# ---------------------------------------------------------------------- posters
def _poster(ex: ExplorerScene, f: Frame, badge: str = "") -> Poster:
    from app import compute

    if f.gripper == "thumb_pair":  # the μ* map of the thumb and pair (app.three)
        from app import three

        tmap = compute.three_heat(f.contour, three.spacing_used(f.contour, f.spacing), ex.heat_grid)
        heat = three.mu_star_rgb(tmap.mu_star, f.mu)
    else:
        heat = render.heat_rgb(compute.heat(f.contour, ex.heat_grid).friction, f.mu)
    L = f.contour.perimeter
    seeds: Sequence[Any] = f.seeds if f.seeds is not None else (() if ex.result is None else ex.result.seeds)
    marks = tuple(
        (float(sd.grasp.s[0]) / L, float(sd.grasp.s[1]) / L, str(sd.type)) for sd in seeds if sd.kind != "regular"
    )
    fingers = None if ex.grasp is None else np.asarray(ex.grasp.points, dtype=np.float64)
    return Poster(heat, np.asarray(f.contour.dense_points, dtype=np.float64), fingers, marks, badge)


# ---------------------------------------------------------------------- tours
@dataclass
class _TourState:
    contour: Contour | None = None
    name: str = ""
    table: TableFrame | None = None
    mu: float = 0.3
    spacing: float = 0.0  # the thumb and pair's spacing (a step sets it, the next ones keep it)


def _step_frame(ctx: Context, st: _TourState, step: TourStep) -> Frame:
    if step.sample is not None:
        sample = ctx.sample(step.sample)
        if st.contour is not sample.contour:
            st.contour, st.name, st.table = sample.contour, sample.name, TableFrame.fit(sample.contour)
    if step.mu is not None:
        st.mu = float(step.mu)
    if step.spacing is not None:
        st.spacing = float(step.spacing)
    if st.contour is None or st.table is None:
        raise ValueError("a tour must start with a sample")
    res = ctx.analyses(st.contour)
    sel = selection_for(step.pick, res.seeds)
    zoom = step.zoom if sel is not None and step.camera != "3d" else None
    u = None if sel is None else sel.u
    views = step.view_state()
    return Frame(st.contour, st.name, st.table, st.mu, u, views, step.gripper, zoom=zoom, spacing=st.spacing)


def record_tour(ctx: Context, tour: Tour, on_step: Callable[[int], None] | None = None) -> Poster:
    """Every step of a tour in sequence, each held for its reading time (``on_step(i)`` is called
    once step ``i`` is drawn: the tests look at each step in a browser)."""
    ex = ctx.explorer()
    st = _TourState()
    poster: Poster | None = None
    n = len(tour.steps)
    for i, step in enumerate(tour.steps):
        f = _step_frame(ctx, st, step)
        ex.show(f)
        cam = surfaces_camera() if step.camera == "3d" else explorer_camera()
        if f.zoom is not None and ex.grasp is not None:
            cam = zoom_camera(np.asarray(ex.grasp.s, dtype=np.float64), f.contour.perimeter, f.zoom)
        ex.workspace.labels.visible = step.camera != "3d"  # as the live app: edge-on in 3D
        ctx.studio.set_camera(cam)
        ctx.studio.read(f"{tour.title} — step {i + 1} of {n}: {step.title}", step.shown_text(live=False), extra=1.0)
        if on_step is not None:
            on_step(i)
        if i == n // 2:  # the middle step: tours that open on the same picture get different thumbnails
            fig = re.search(r"\((figs?\. [^)]*)\)", tour.title)
            poster = _poster(ex, f, fig.group(1) if fig else "tour")
    assert poster is not None
    return poster


def tour_lesson(tour: Tour) -> Lesson:
    first = plain_text(tour.steps[0].text).split(". ")[0].rstrip(".") + "."
    from app.three import tour_shapes

    built = tour_shapes()  # shapes the tours build need no sample file
    needs = tuple(dict.fromkeys(st.sample for st in tour.steps if st.sample is not None and st.sample not in built))
    return Lesson(
        tour.key, tour.title, TOUR_DESCRIPTIONS.get(tour.key, first), lambda ctx, t=tour: record_tour(ctx, t), needs
    )


# ---------------------------------------------------------------------- morph
def record_morph(ctx: Context) -> Poster:
    """The fig. 9 blend of the straight wedge into the dented one: λ from 0 to 1 with the seeds
    traced along it and the bifurcation diagram's λ line moving."""
    st = ctx.studio
    a, b = ctx.sample(MORPH_PAIR[0]), ctx.sample(MORPH_PAIR[1])
    blend = make_blend(a.contour, b.contour)
    trace = trace_morph(blend)
    table = TableFrame.fit(blend.contour(0.0))
    ex = ctx.explorer()
    name = f"{a.name} → {b.name}"
    diagram = _side_plot(st, "/morph/diagram", figures.bifurcation_rgb(trace, 0.0, scale=1.5), 220 / 320)
    st.set_camera(explorer_plot_camera())
    seeds_ev = [ev for ev in trace.events if any(k != "regular" for k in ev.kinds)]

    def frame(lam: float) -> Frame | None:
        try:
            contour = blend.contour(lam)
        except ContourError:
            return None
        seeds = [
            seed_at(u, contour, br.type, k, rank=i)
            for i, (br, u, _, k) in enumerate(trace.seeds_at(lam))
            if k != "regular" and br.type
        ]
        return Frame(contour, name, table, 0.6, None, {"seeds": True}, seeds=seeds, seeds_key=lam, analysed=False)

    f0 = frame(0.0)
    assert f0 is not None
    ex.show(f0)
    poster = _poster(ex, f0, "morph")
    st.read(
        "The fig. 9 morph: a seed born from a continuum",
        "The control points blend as P(λ) = (1 − λ) A + λ B, from the straight-sided 60° wedge (λ = 0) to the "
        "dented one (λ = 1). The C-space square shows S at μ = 0.6 and the seeds, followed along the blend by "
        "continuation; the diagram on the right plots S of every seed against λ.",
    )
    events = "; ".join(
        f"{ev.type.capitalize()} of a type {ev.seed_type} {_event_kinds(ev)} "
        f"at λ = {round(ev.lam, 4) + 0.0:.4f}, S = {ev.friction:.4f}"
        for ev in seeds_ev[:3]
    )
    head = "λ from 0 to 1: watch the seeds move"
    body = (
        "On the straight wedge every mirror pair on the sides needs tan 30° = 0.577: a line of minima, not a "
        "point. As soon as λ > 0 the line breaks up and isolated seeds are left. " + (events + "." if events else "")
    )
    st.caption(head, body)
    need = reading_time(head, body)  # the blend plays while this text is up; it stays until read
    played = 0.0
    shown_lam = 0.0
    for lam in np.linspace(0.0, 1.0, MORPH_FRAMES):
        f = frame(float(lam))
        if f is None:
            continue
        st.sleep(1.0 / MORPH_FPS)
        played += 1.0 / MORPH_FPS
        ex.show(f)
        diagram.image = _upright(figures.bifurcation_rgb(trace, float(lam), scale=1.5))
        st.progress(played / need)
        shown_lam = float(lam)
    if played < need:
        st.hold(need - played, start=played / need)
    st.hold(1.5, start=1.0)
    st.read(
        f"λ = {shown_lam:.2f}: the dented wedge",
        "One isolated minimum is left, with both fingers at inflections: a type 2s seed. Its region of {S < μ} "
        "appears only once μ exceeds its S: friction creates C-space structure that is not present at μ = 0.",
    )
    return poster


# ---------------------------------------------------------------------- friction sweep
def record_sweep(ctx: Context) -> Poster:
    """μ rising from 0: the heat map's region tint floods up from the minima of S, with the
    region count plotted beside it and a pause at every birth of a region."""
    st = ctx.studio
    sample = ctx.sample(SWEEP_SAMPLE)
    contour = sample.contour
    table = TableFrame.fit(contour)
    res = ctx.analyses(contour)
    lo, hi, step = SWEEP_MU
    mus = np.round(np.arange(lo, hi + 0.5 * step, step), 6)
    sw = friction_sweep(res.cspace, res.seeds, mu=np.linspace(0.0, hi, 201))
    ex = ctx.explorer()
    plot = _side_plot(st, "/sweep/plot", figures.sweep_rgb(sw, 0.0, scale=1.5), 200 / 320)

    def frame(mu: float) -> Frame:
        return Frame(contour, sample.name, table, mu, None, {"seeds": True})

    ex.show(frame(0.0))
    poster = _poster(ex, frame(0.25), "sweep")
    st.set_camera(explorer_plot_camera())
    n1 = sum(1 for t in sw.birth_types if t == "1")
    st.read(
        f"The friction sweep: {sample.name}, μ from 0 to {hi:g}",
        "The region of force-closure grasps at μ is {S < μ}, tinted white on the heat map. As μ grows it floods "
        f"the diagram from the minima of S: {n1} regions start at μ = 0 around the type 1 seeds (S = 0); a type 2 "
        "minimum starts a new region only when μ passes its S. The plot counts the regions holding a seed.",
    )
    births = [(float(b), t) for b, t in zip(sw.births, sw.birth_types, strict=True) if t != "1"]
    pending = sorted(births)
    for mu in mus:
        st.sleep(1.0 / SWEEP_FPS)
        ex.show(frame(float(mu)))
        plot.image = _upright(figures.sweep_rgb(sw, float(mu), scale=1.5))
        regions = sw.seeded[int(np.searchsorted(sw.mu, mu, side="right")) - 1] if sw.mu.size else 0
        st.caption(f"μ = {mu:.3f}: {regions} region{'s' if regions != 1 else ''} holding a seed")
        st.progress(float(mu) / hi)  # the bar shows how far the sweep has gone
        while pending and pending[0][0] < mu:
            b, t = pending.pop(0)
            st.read(
                f"μ = {mu:.3f} has passed S = {b:.4f}: a region is born",
                f"A type {t} minimum of S sits at S = {b:.4f}. Below that value no force-closure region exists "
                "there at all; just above it a thin new region appears around the seed. It is not grown from any "
                "zero-friction grasp.",
            )
    st.read(
        f"μ = {hi:g}",
        "Regions merge where μ passes a saddle of S (diamonds), so the count can also fall. Each region still "
        "contains at least one seed: a few distinct grasps organise the whole picture.",
    )
    return poster


# ---------------------------------------------------------------------- the arm
def _play_grasp(
    ctx: Context, ex: ExplorerScene, f: Frame, cell: ArmCell, plan: ArmPlan, intro: tuple[str, str]
) -> None:
    st = ctx.studio
    ex.show(f)
    st.set_camera(explorer_camera())
    st.read(*intro)
    cell.home()
    cell.show_object(plan)
    st.set_camera(arm_camera())
    summary = plain_text(plan_summary(plan))
    if not plan.reachable or plan.trajectory is None:
        st.read("The arm cannot take this grasp", summary)
        return
    header = f"The arm reaches and lifts it in real time ({plan.duration:.1f} s)"
    st.read(header, summary)
    st.caption(header, summary)
    cell.play(plan, ctx.motion)
    st.hold(2.0)


def _grasp_intro(name: str, g: Grasp, mu: float, what: str) -> tuple[str, str]:
    holds = g.feasible and g.friction < mu
    verdict = (
        f"S = {g.friction:.3f} < μ = {mu:.2f}: it is in force closure, so the object should come up with the fingers."
        if holds
        else f"S = {g.friction:.3f} ≥ μ = {mu:.2f}: it is not in force closure, so the object will slip out."
    )
    return (
        f"{name}: {what}",
        f"The fingers touch the contour at s₁ = {g.s[0] * 1e3:.1f} mm and s₂ = {g.s[1] * 1e3:.1f} mm "
        f"(the red cross-hair in C-space), α₁ = {g.alpha_deg[0]:+.1f}°, α₂ = {g.alpha_deg[1]:+.1f}°. {verdict}",
    )


def record_arm(ctx: Context) -> Poster:
    """The SCARA arm takes the most stable seed that it can reach and that holds, lifts it;
    then takes a grasp that needs more friction than there is, and the object slips out."""
    sample = ctx.sample(ARM_SAMPLE)
    contour = sample.contour
    table = TableFrame.fit(contour)
    res = ctx.analyses(contour)
    gripper = GripperModel()
    ex = ctx.explorer()
    cell = ArmCell(ctx.studio, gripper)
    chosen = None
    for sd in sorted((s for s in res.seeds if s.kind == "min"), key=lambda s: s.rank):
        plan = plan_reach(contour, sd.grasp, gripper, mu=ARM_MU)
        if plan.reachable and plan.holds:
            chosen = (sd, plan)
            break
    poster: Poster | None = None
    if chosen is not None:
        sd, plan = chosen
        f = Frame(contour, sample.name, table, ARM_MU, (float(sd.grasp.u[0]), float(sd.grasp.u[1])))
        what = f"seed #{sd.rank + 1} (type {sd.type}), the most stable one the arm can take"
        _play_grasp(ctx, ex, f, cell, plan, _grasp_intro(sample.name, sd.grasp, ARM_MU, what))
        poster = _poster(ex, f, "arm")
    found = slipping_grasp(contour, gripper, ARM_MU)
    if found is not None:
        g, slip = found
        u = (float(g.u[0]), float(g.u[1]))
        f = Frame(contour, sample.name, table, ARM_MU, u)
        _play_grasp(ctx, ex, f, cell, slip, _grasp_intro(sample.name, g, ARM_MU, "a grasp that needs more friction"))
        poster = poster or _poster(ex, f, "arm")
    if poster is None:
        raise ValueError(f"the arm can take no grasp of {sample.name}")
    return poster


def slipping_grasp(contour: Contour, gripper: GripperModel, mu: float, n: int = 24) -> tuple[Grasp, ArmPlan] | None:
    """A grasp the arm can reach that is not in force closure at μ: the one needing the least
    friction above :data:`SLIP_MARGIN` μ among an n × n grid of finger pairs (None if none)."""
    best: tuple[float, Grasp] | None = None
    u = np.arange(n) / n
    for i in range(n):
        for j in range(i + 1, n):
            g = evaluate_grasp(contour, float(u[i]), float(u[j]))
            if not g.feasible or g.friction < SLIP_MARGIN * mu or (best is not None and g.friction >= best[0]):
                continue
            if plan_reach(contour, g, gripper, mu=mu).reachable:
                best = (float(g.friction), g)
    if best is None:
        return None
    return best[1], plan_reach(contour, best[1], gripper, mu=mu)


# ---------------------------------------------------------------------- one chosen analysis
def sample_lesson(sample: Sample, s: tuple[float, float], mu: float, key: str | None = None) -> Lesson:
    """The lesson of one analysis: the sample at μ with the grasp at arc lengths ``s`` (m)
    selected, the curve sets and the seeds, then the arm taking that grasp."""
    from app.exports import safe_stem

    def record(ctx: Context) -> Poster:
        contour = sample.contour
        table = TableFrame.fit(contour)
        u = contour.u_of_s(np.asarray(s, dtype=np.float64))
        g = evaluate_grasp(contour, float(u[0]), float(u[1]))
        res = ctx.analyses(contour)
        ex = ctx.explorer()
        f = Frame(contour, sample.name, table, mu, (float(u[0]), float(u[1])), {"curves": True, "seeds": True})
        ex.show(f)
        poster = _poster(ex, f, "analysis")
        ctx.studio.set_camera(explorer_camera())
        minima = [sd for sd in res.seeds if sd.kind == "min"]
        hold = [sd for sd in minima if sd.grasp.friction < mu]
        ctx.studio.read(
            f"{sample.name} at μ = {mu:g}",
            f"The heat map is S, the friction each grasp needs; white tint: the grasps that hold at μ = {mu:g}. "
            f"Dashed and solid lines: the symmetry, anti-symmetry and critical sets. {len(minima)} seed grasps "
            f"(discs and diamonds), {len(hold)} of them hold at this μ.",
        )
        cell = ArmCell(ctx.studio, GripperModel())
        plan = plan_reach(contour, g, GripperModel(), mu=mu)
        _play_grasp(ctx, ex, f, cell, plan, _grasp_intro(sample.name, g, mu, "the chosen grasp"))
        return poster

    stem = key or f"{safe_stem(sample.name)}-{s[0] * 1e3:.0f}-{s[1] * 1e3:.0f}"
    title = f"{sample.name}: grasp at s = ({s[0] * 1e3:.1f}, {s[1] * 1e3:.1f}) mm, μ = {mu:g}"
    return Lesson(stem, title, "One analysis and the arm taking its grasp.", record)


# ---------------------------------------------------------------------- the registry
def default_lessons() -> tuple[Lesson, ...]:
    """Every default lesson, in the order of the index page."""
    return (
        *(tour_lesson(t) for t in TOURS),
        Lesson(
            "morph",
            "The fig. 9 morph",
            "A straight wedge blends into a dented one: λ from 0 to 1, seeds moving, a type 2s seed left alone.",
            record_morph,
            MORPH_PAIR,
        ),
        Lesson(
            "sweep",
            "The friction sweep",
            "μ rises from 0: force-closure regions grow from the minima of S and a new one is born at a type 2 seed.",
            record_sweep,
            (SWEEP_SAMPLE,),
        ),
        Lesson(
            "arm",
            "The arm reaches and lifts",
            "The SCARA arm takes a seed grasp that holds and lifts it in real time; a grasp short of friction slips.",
            record_arm,
            (ARM_SAMPLE,),
        ),
    )


def lesson_by_key(key: str) -> Lesson | None:
    return next((les for les in default_lessons() if les.key == key), None)
