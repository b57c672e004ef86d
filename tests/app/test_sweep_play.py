"""The sweep's "Play μ from 0": over the whole slider, and μ back where the user had it."""

from __future__ import annotations

import threading
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from app import teaching
from app.session import MU_MAX, Session
from app.teaching import TeachingTools
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _fake(mu: float) -> Any:
    session = Session(load_contour(SAMPLES / "ellipse.json"), "ellipse")
    session.set_mu(mu)
    seen: list[float] = []
    session.subscribe(lambda snap: seen.append(snap.mu))
    fake: Any = SimpleNamespace(ctx=SimpleNamespace(session=session, refresh=lambda: None), _closed=False)
    fake._playing = threading.Event()
    fake._playing.set()
    fake._stop_play = fake._playing.clear
    fake._play_end = lambda: TeachingTools._play_end(fake)
    fake._play_events = lambda: [0.3, 0.52176422]
    return fake, seen


def test_play_reaches_the_slider_max_and_restores_mu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(teaching, "PLAY_HZ", 1e6)
    fake, seen = _fake(0.37)
    TeachingTools._play(fake)
    assert seen[0] == 0.0 and max(seen) == pytest.approx(MU_MAX)  # the whole slider, not 1.0
    assert MU_MAX == 1.5
    assert fake.ctx.session.snapshot().mu == 0.37  # where the user had it
    assert not fake._playing.is_set()


def test_play_stops_just_above_every_region_event(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(teaching, "PLAY_HZ", 1e6)
    fake, seen = _fake(0.37)
    TeachingTools._play(fake)
    # fig. 9's birth at S = 0.52176 is shown at 0.5218, inside its window [0.52176, 0.52495)
    assert 0.5218 in seen and 0.3001 in seen and seen == [*sorted(seen[:-1]), 0.37]
    values = teaching.play_values(1.5, [0.52176422, 0.52495176, 2.0])
    flagged = [mu for mu, event in values if event]
    assert flagged == [0.5218, 0.525]  # the merge at 0.52495 and nothing past the slider
    assert values[0] == (0.0, False) and values[-1] == (1.5, False)


def test_play_events_are_the_merge_trees_births_and_merges() -> None:
    wedge = load_contour(SAMPLES / "wedge_perturbed.json")
    fake: Any = SimpleNamespace(ctx=SimpleNamespace(session=Session(wedge, "wedge_perturbed"), grid=128))
    events = TeachingTools._play_events(fake)
    assert any(abs(e - 0.52176) < 1e-4 for e in events) and any(abs(e - 0.52495) < 1e-4 for e in events)
