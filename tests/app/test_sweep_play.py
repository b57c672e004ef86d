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
    return fake, seen


def test_play_reaches_the_slider_max_and_restores_mu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(teaching, "PLAY_HZ", 1e6)
    fake, seen = _fake(0.37)
    TeachingTools._play(fake)
    assert seen[0] == 0.0 and max(seen) == pytest.approx(MU_MAX)  # the whole slider, not 1.0
    assert MU_MAX == 1.5
    assert fake.ctx.session.snapshot().mu == 0.37  # where the user had it
    assert not fake._playing.is_set()
