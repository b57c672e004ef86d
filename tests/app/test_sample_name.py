"""After a drawing, an import or a capture the app stops naming the old sample."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from app.controller import CUSTOM_SAMPLE, ClientApp
from app.samples import builtin_ellipse
from app.session import Session


def test_a_drawing_is_called_a_drawing_and_undo_brings_the_name_back() -> None:
    s = Session(builtin_ellipse(), "ellipse")
    t = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    for p in np.c_[0.05 * np.cos(t), 0.03 * np.sin(t)]:
        s.draw_add(p)
    s.draw_finish()
    assert s.snapshot().name == "drawing"
    assert s.undo() and s.snapshot().name == "ellipse"


class _Dropdown:
    def __init__(self, options: tuple[str, ...], value: str) -> None:
        self.options, self.value = options, value


def _fake(name: str) -> Any:
    box = _Dropdown(("ellipse", "kidney"), "ellipse")
    return SimpleNamespace(
        session=SimpleNamespace(name=name),
        panel=SimpleNamespace(sample=box),
        app=SimpleNamespace(samples={"ellipse": 1, "kidney": 2}),
    )


def test_sample_dropdown_follows_the_shape() -> None:
    fake = _fake("photo.png")  # an import or a capture
    ClientApp._sync_sample_dropdown(fake)
    assert fake.panel.sample.value == CUSTOM_SAMPLE and fake.panel.sample.options[-1] == CUSTOM_SAMPLE
    fake.session.name = "kidney"
    ClientApp._sync_sample_dropdown(fake)
    assert fake.panel.sample.value == "kidney"
