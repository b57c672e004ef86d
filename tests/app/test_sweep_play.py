"""The sweep's "Play μ from 0": over the whole slider, and μ back where the user had it."""

from __future__ import annotations

import threading
from types import SimpleNamespace
from typing import Any

import pytest

from app import teaching
from app.teaching import TeachingTools


def _fake(mu: float, top: float) -> Any:
    seen: list[float] = []

    class Slider:
        max = top

        def __init__(self) -> None:
            self._v = mu

        @property
        def value(self) -> float:
            return self._v

        @value.setter
        def value(self, v: float) -> None:
            self._v = v
            seen.append(v)

    fake: Any = SimpleNamespace(capp=SimpleNamespace(panel=SimpleNamespace(mu=Slider())), _closed=False)
    fake._playing = threading.Event()
    fake._playing.set()
    fake._stop_play = fake._playing.clear
    fake._play_end = lambda: TeachingTools._play_end(fake)
    return fake, seen


def test_play_reaches_the_slider_max_and_restores_mu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(teaching, "PLAY_HZ", 1e6)
    fake, seen = _fake(0.37, 1.5)
    TeachingTools._play(fake)
    assert seen[0] == 0.0 and max(seen) == pytest.approx(1.5)  # the whole slider, not 1.0
    assert fake.capp.panel.mu.value == 0.37  # where the user had it
    assert not fake._playing.is_set()
