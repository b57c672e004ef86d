"""The "Open results" folder: worst parts first per design, a click loads the part with that
design's gripper (fake GUI handles; the batch rows are written directly, no cluster)."""

from __future__ import annotations

import asyncio
import contextlib
from pathlib import Path
from typing import Any

import pytest

from app.session import Session
from app.views.results_panel import ResultsPanel
from graspcore.batch.rows import part_rows
from graspcore.batch.run import Settings
from graspcore.batch.spec import load_spec
from graspcore.batch.store import write_designs, write_rows
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


class _Handle:
    def __init__(self, value: Any = None, **kw: Any) -> None:
        self.value, self.content, self.options, self.disabled, self.label = value, "", (), False, None
        self.__dict__.update(kw)
        self.clicks: list[Any] = []
        self.removed = False

    def on_click(self, fn: Any) -> None:
        self.clicks.append(fn)

    def on_update(self, fn: Any) -> None:
        self.clicks.append(fn)

    def remove(self) -> None:
        self.removed = True


class _Gui:
    def __init__(self) -> None:
        self.buttons: list[_Handle] = []

    def add_folder(self, *_: Any, **__: Any) -> Any:
        return contextlib.nullcontext()

    def add_markdown(self, content: str) -> _Handle:
        return _Handle(content=content)

    def add_text(self, label: str, initial_value: str) -> _Handle:
        return _Handle(initial_value)

    def add_dropdown(self, label: str, options: Any, disabled: bool = False) -> _Handle:
        return _Handle(options[0], options=options, disabled=disabled)

    def add_button(self, label: str, **kw: Any) -> _Handle:
        b = _Handle(label=label, disabled=kw.get("disabled", False))
        self.buttons.append(b)
        return b


class _Client:
    def __init__(self) -> None:
        self.gui = _Gui()


class _Ctx:
    """The narrow client context the panel gets: a real session, the client, guards, lanes."""

    def __init__(self, client: Any) -> None:
        self.session = Session(load_contour(SAMPLES / "ellipse.json"), "ellipse")
        self.client = client
        self.inputs = 0

    def guard_async(self, fn: Any) -> Any:
        return fn

    def refresh(self) -> None:
        self.inputs += 1


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> str:
    out = str(tmp_path_factory.mktemp("results"))
    designs = (load_spec(SAMPLES / "grippers" / "thin_4mm.json"), load_spec(SAMPLES / "grippers" / "plates_30mm.json"))
    write_designs(out, designs)
    rows = []
    for name in ("ellipse.json", "wedge_perturbed.json", "kidney.json", "missing.json"):
        p = str(SAMPLES / name)
        rows += part_rows(p, p, designs, Settings().sha256, 128)
    write_rows(out, "k", rows)
    return out


def test_open_lists_worst_first_and_a_click_loads_with_the_design(results: str) -> None:
    host = _Ctx(_Client())
    panel = ResultsPanel(host)  # type: ignore[arg-type]
    panel.path.value = results
    asyncio.run(panel._on_open(None))
    assert panel.design.options == ("plates_30mm", "thin_4mm") and not panel.design.disabled
    assert "4 parts, 2 designs" in panel.status.content
    shown = [b for b in panel._buttons if not b.removed]
    labels = [b.label for b in shown]
    # plates: wedge_perturbed has no reachable seed, so it leads; the missing file's error row is last
    assert labels[0] == "wedge_perturbed.json: no reachable seed" and labels[-1] == "missing.json: error"
    assert all("holds at μ, safe" in lab for lab in labels[1:-1])
    assert shown[-1].disabled
    asyncio.run(shown[0].clicks[0](None))
    snap = host.session.snapshot()
    assert snap.name == "wedge_perturbed.json" and snap.gripper == "plates" and snap.mu == pytest.approx(0.5)
    g = host.session.gripper_model()
    assert g.plate_width == pytest.approx(0.030) and g.max_opening == pytest.approx(0.100)
    assert host.inputs == 1
    # the other design: thin fingers, its own μ
    panel.design.value = "thin_4mm"
    asyncio.run(panel._on_design(None))
    shown = [b for b in panel._buttons if not b.removed]
    asyncio.run(shown[0].clicks[0](None))
    snap = host.session.snapshot()
    assert snap.gripper == "fingers" and snap.mu == pytest.approx(0.3)
    assert host.session.gripper_model().radius == pytest.approx(0.004)


def test_open_a_folder_without_results(tmp_path: Path) -> None:
    host = _Ctx(_Client())
    panel = ResultsPanel(host)  # type: ignore[arg-type]
    panel.path.value = str(tmp_path)
    asyncio.run(panel._on_open(None))
    assert "Could not open" in panel.status.content and "holds no batch results" in panel.status.content
    assert panel.design.disabled
