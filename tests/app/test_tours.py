"""Guided tours (app.tours): the data, the grasps they pick, the numbers they quote, and a step
driven through a stand-in client."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from app.samples import Sample, load_samples
from app.session import Selection, Session, Snapshot
from app.three import tour_shapes
from app.tours import DEFAULT_VIEWS, TOURS, VIEW_KEYS, Pick, apply_step, expected_nodes, resolve_pick, selection_for
from app.views.panel import GRIPPER_LABELS
from graspcore.analysis import Analysis, analyze
from graspcore.grasp import evaluate_grasp

SAMPLES = {**load_samples(), **{n: Sample(n, c) for n, c in tour_shapes().items()}}  # and the tours' own shapes
STEPS = [(tour, i, step) for tour in TOURS for i, step in enumerate(tour.steps)]
TOPICS = ("fig. 5", "fig. 6", "fig. 7", "fig. 8", "fig. 9", "figs. 10 and 11", "fig. 12", "fig. 13")


@pytest.fixture(scope="module")
def analyses() -> dict[str, Analysis]:
    names = {step.sample for _, _, step in STEPS if step.sample is not None}
    return {name: analyze(SAMPLES[name].contour, grid=128) for name in names}


def sample_of(tour_index: int, step_index: int) -> str:
    """The sample a step shows (the last one loaded by it or an earlier step of its tour)."""
    steps = TOURS[tour_index].steps
    for st in reversed(steps[: step_index + 1]):
        if st.sample is not None:
            return st.sample
    raise AssertionError("the first step of a tour must load a sample")


def test_tours_cover_the_paper_figures() -> None:
    titles = [t.title for t in TOURS]
    assert len(set(titles)) == len(titles) and len({t.key for t in TOURS}) == len(TOURS)
    for topic in TOPICS:
        assert any(topic in t for t in titles), topic


@pytest.mark.parametrize(("tour", "i", "step"), STEPS, ids=[f"{t.key}-{i}" for t, i, _ in STEPS])
def test_step_data_is_valid(tour: Any, i: int, step: Any) -> None:
    assert step.title and len(step.text) > 60
    assert set(step.views) <= set(VIEW_KEYS)
    assert set(step.view_state()) == set(VIEW_KEYS) == set(DEFAULT_VIEWS)
    assert step.sample is None or step.sample in SAMPLES
    assert step.gripper in GRIPPER_LABELS and step.camera in ("top", "3d")
    assert step.mu is None or 0.0 <= step.mu <= 1.5
    if i == 0:
        assert step.sample is not None and step.mu is not None  # a tour starts from a known state
    nodes = expected_nodes(step)
    assert "/cspace/heat" in nodes and len(set(nodes)) == len(nodes)


@pytest.mark.parametrize("k", range(len(STEPS)), ids=[f"{t.key}-{i}" for t, i, _ in STEPS])
def test_every_pick_resolves(k: int, analyses: dict[str, Analysis]) -> None:
    tour, i, step = STEPS[k]
    if step.pick is None:
        return
    name = sample_of(TOURS.index(tour), i)
    a = analyses.get(name) or analyze(SAMPLES[name].contour, grid=128)
    sel = selection_for(step.pick, a.seeds)
    assert sel is not None, (tour.title, step.title)
    g = evaluate_grasp(SAMPLES[name].contour, *sel.u)
    assert g.feasible
    if step.pick.u is None:
        sd = resolve_pick(step.pick, a.seeds)
        assert sd is not None and sel.seed_rank == sd.rank
        for attr in ("type", "kind", "stability"):
            want = getattr(step.pick, attr)
            assert want is None or getattr(sd, attr) == want


def _pick(pick: Pick, seeds: Any) -> Any:
    sd = resolve_pick(pick, seeds)
    assert sd is not None, pick
    return sd


def test_quoted_numbers(analyses: dict[str, Analysis]) -> None:
    ell = SAMPLES["ellipse"].contour
    g = evaluate_grasp(ell, 0.02, 0.55)  # fig. 5 tour
    assert g.friction == pytest.approx(0.380, abs=1e-3)
    assert g.alpha_deg[0] == pytest.approx(-3, abs=0.5) and g.alpha_deg[1] == pytest.approx(21, abs=0.5)
    assert 0.3 < g.friction < 0.45
    m = evaluate_grasp(ell, 0.1, 0.9)  # a mirror pair: α1 = α2 = 37°
    assert m.alpha_deg[0] == pytest.approx(m.alpha_deg[1], abs=1e-6) and m.alpha_deg[0] == pytest.approx(37, abs=0.5)
    saddles = [sd for sd in analyses["ellipse"].seeds if sd.type == "2a"]
    assert saddles and all(sd.grasp.friction == pytest.approx(0.4167, abs=1e-3) for sd in saddles)
    assert not [sd for sd in analyses["ellipse"].seeds if sd.type == "2s"]
    blob = analyses["fig6_blob"].seeds
    assert _pick(Pick(type="2a"), blob).grasp.friction == pytest.approx(0.2000, abs=1e-4)
    assert min(sd.grasp.friction for sd in blob if sd.type == "2s" and sd.kind == "saddle") == pytest.approx(
        0.108, abs=1e-3
    )
    assert min(sd.grasp.friction for sd in blob if sd.type == "2a" and sd.kind == "saddle") == pytest.approx(
        0.212, abs=1e-3
    )
    assert sum(1 for sd in blob if sd.type == "1") == 4
    wedge = _pick(Pick(type="2s"), analyses["wedge"].seeds)
    assert not wedge.isolated and wedge.grasp.friction == pytest.approx(np.tan(np.radians(30)), abs=1e-6)
    dented = _pick(Pick(type="2s"), analyses["wedge_perturbed"].seeds)
    assert dented.isolated and dented.grasp.friction == pytest.approx(0.5218, abs=1e-4)
    assert all(abs(k) < 1.0 for k in dented.grasp.kappa)  # both fingers at inflections
    kidney = analyses["kidney"].seeds
    hull = _pick(Pick(type="1", on_hull=True), kidney)
    assert hull.grasp.length == max(sd.grasp.length for sd in kidney if sd.type == "1")
    screw = analyses["screwdriver"].seeds
    top, stable = _pick(Pick(type="1"), screw), _pick(Pick(type="1", stability="stable"), screw)
    assert top.stability == "conditional" and 0.35 < stable.safe_range.min() / top.safe_range.min() < 0.65
    unstable = _pick(Pick(type="1", stability="unstable"), screw)
    assert unstable.safe_range.min() == min(sd.safe_range.min() for sd in screw if sd.type == "1")


# ---------------------------------------------------------------------------- apply_step
@dataclass
class _Context:
    """A :class:`app.context.ClientContext` with just what a tour step uses, recording the calls."""

    session: Session
    samples: dict[str, Any]
    grid: int = 128
    cameras: list[str] = field(default_factory=list)
    zooms: list[float | None] = field(default_factory=list)
    refreshes: int = 0
    analyses: int = 0

    def refresh(self) -> None:
        self.refreshes += 1

    def request_analysis(self) -> None:
        self.analyses += 1

    def set_camera(self, which: str, *, zoom: float | None = None) -> None:
        self.cameras.append(which)
        self.zooms.append(zoom)


def test_apply_step_drives_the_session_through_every_tour() -> None:
    session = Session(SAMPLES["ellipse"].contour, "ellipse")
    emitted: list[Snapshot] = []
    session.subscribe(emitted.append)  # what the panel follows
    ctx = _Context(session=session, samples=SAMPLES)
    for tour in TOURS:
        for i, step in enumerate(tour.steps):
            doc = session.document
            sel = apply_step(ctx, step)  # type: ignore[arg-type]
            snap = session.snapshot()
            assert snap.name == sample_of(TOURS.index(tour), i)
            if step.mu is not None:
                assert snap.mu == pytest.approx(step.mu)
            assert snap.options.__dict__ == step.view_state()
            assert snap.gripper == step.gripper
            assert snap.selection == sel and (sel is not None) == (step.pick is not None)
            assert ctx.cameras[-1] == step.camera
            assert ctx.zooms[-1] == (step.zoom if sel is not None else None)
            assert emitted[-1].version == snap.version and emitted[-1].mu == snap.mu
            if snap.document != doc:  # a new shape: the tour's selection, not the top seed
                assert not session.auto_select(snap.document, Selection(u=(0.1, 0.2), source="seed"))
    assert ctx.refreshes > 0 and ctx.analyses > 0


def test_apply_step_keeps_an_unchanged_sample() -> None:
    session = Session(SAMPLES["ellipse"].contour, "ellipse")
    ctx = _Context(session=session, samples=SAMPLES)
    doc = session.document
    apply_step(ctx, TOURS[0].steps[0])  # type: ignore[arg-type]
    assert session.document == doc and not session.can_undo


def _mu_of(tour_index: int, step_index: int) -> float | None:
    for st in reversed(TOURS[tour_index].steps[: step_index + 1]):
        if st.mu is not None:
            return st.mu
    return None


@pytest.mark.parametrize("k", range(len(STEPS)), ids=[f"{t.key}-{i}" for t, i, _ in STEPS])
def test_region_counts_quoted_are_the_exact_count(analyses: dict[str, Analysis], k: int) -> None:
    """A step that says "**N regions**" shows exactly N distinct regions at its μ (merge tree)."""
    import re

    tour, i, step = STEPS[k]
    ti = TOURS.index(tour)
    quoted = re.findall(r"\*\*(\d+) regions?\*\*", step.text)
    if not quoted:
        return
    mu = _mu_of(ti, i)
    assert mu is not None
    a = analyses.get(sample_of(ti, i)) or analyze(SAMPLES[sample_of(ti, i)].contour, grid=128)
    assert [int(q) for q in quoted] == [a.regions(mu)] * len(quoted)


def test_fig6_tour_quotes_counts() -> None:
    tour = next(t for t in TOURS if t.key == "regions")
    assert sum(bool(__import__("re").search(r"\*\*\d+ regions\*\*", st.text)) for st in tour.steps) == 3
