"""The "Open results" folder: browse a ``graspcore batch`` results folder, worst parts first.

Pick a design; the list shows its parts worst first (no reachable seed, then the most
friction needed). Clicking a part loads it into the explorer with that design's gripper: the
finger type, μ, and the finger sizes and opening of the arm cell. Reading the folder and the
part runs in a thread, never in the viser callback itself.
"""

from __future__ import annotations

import asyncio
import os
from typing import Any, cast

import viser

from app.session import GRIPPERS
from app.views.panel import GRIPPER_LABELS
from graspcore.batch.report import open_results, row_label
from graspcore.batch.rows import read_part

MAX_LISTED = 30
HELP = "_A folder written by `graspcore batch` (its `part-*.parquet` files)._"


class ResultsPanel:
    """Widgets and callbacks of the "Open results" folder.

    Parameters
    ----------
    host : the client's controller (session, panel, arm view, notices, guards).
    client : the viser client.
    """

    def __init__(self, host: Any, client: viser.ClientHandle) -> None:
        self.host = host
        gui = client.gui
        self._gui = gui
        self.rows: dict[str, list[dict[str, Any]]] = {}
        self.specs: dict[str, Any] = {}
        self._buttons: list[Any] = []
        self._shown = None
        with gui.add_folder("Open results", expand_by_default=False):
            gui.add_markdown(HELP)
            self.path = gui.add_text("Results folder", initial_value="results")
            self.open = gui.add_button("Open results", icon=viser.Icon.FOLDER_OPEN)
            # typed str, not the literal "(none)": the options become the design names
            self.design = cast("viser.GuiDropdownHandle[str]", gui.add_dropdown("Design", ("(none)",), disabled=True))
            self.status = gui.add_markdown("")
            self.list_folder = gui.add_folder("Parts, worst first")
        a = host._guard_async
        self.open.on_click(a(self._on_open))
        self.design.on_update(a(self._on_design))

    async def _on_open(self, _: Any) -> None:
        folder = os.path.expanduser(str(self.path.value).strip())
        try:
            self.rows, self.specs = await asyncio.to_thread(open_results, folder)
        except Exception as exc:
            self.status.content = f"**Could not open** {folder}: {' '.join(str(exc).split())}"
            return
        names = tuple(self.rows)
        n = len({r["part"] for rows in self.rows.values() for r in rows})
        self.status.content = f"{n} parts, {len(names)} designs."
        self.design.options = names
        self.design.disabled = False
        self._shown = None
        self.design.value = names[0]
        self._show(names[0])

    async def _on_design(self, _: Any) -> None:
        if str(self.design.value) != self._shown:
            self._show(str(self.design.value))

    def _show(self, design: str) -> None:
        self._shown: str | None = design
        for b in self._buttons:
            b.remove()
        self._buttons = []
        rows = self.rows.get(design, [])[:MAX_LISTED]
        with self.list_folder:
            for row in rows:
                b = self._gui.add_button(row_label(row), disabled=row.get("error") is not None)
                b.on_click(self.host._guard_async(self._loader(design, row)))
                self._buttons.append(b)

    def _loader(self, design: str, row: dict[str, Any]) -> Any:
        async def load(_: Any) -> None:
            await self.load_part(design, row)

        return load

    async def load_part(self, design: str, row: dict[str, Any]) -> None:
        """Load ``row``'s part with ``design``'s gripper set."""
        try:
            contour, _ = await asyncio.to_thread(read_part, row["part"])
            self.host.session.load(contour, os.path.basename(row["part"]))
        except Exception as exc:
            self.status.content = f"**Could not load** {row['part']}: {' '.join(str(exc).split())}"
            return
        self.apply_design(design)
        self.status.content = f"{row_label(row)} — design **{design}**"
        self.host._input()

    def apply_design(self, design: str) -> None:
        """Set the explorer's gripper to ``design``: finger type and μ in the panel, sizes and
        opening in the arm cell (its sliders fire the usual callbacks)."""
        spec = self.specs.get(design)
        rows = self.rows.get(design, [])
        finger = spec.gripper.finger if spec is not None else (rows[0]["finger"] if rows else "thin")
        mu = spec.mu if spec is not None else (rows[0]["mu"] if rows else None)
        panel = self.host.panel
        label = GRIPPER_LABELS[GRIPPERS[0] if finger == "thin" else GRIPPERS[1]]
        self.host.session.set_gripper(GRIPPERS[0] if finger == "thin" else GRIPPERS[1])
        panel.gripper.value = label
        if mu is not None:
            self.host.session.set_mu(float(mu))
            panel.mu.value = float(mu)
        arm = getattr(self.host, "arm", None)
        if spec is not None and arm is not None:
            g = spec.gripper
            arm.radius.value = g.radius * 1e3
            arm.plate_width.value = g.plate_width * 1e3
            arm.opening.value = g.max_opening * 1e3
            arm.stroke.value = g.stroke * 1e3
