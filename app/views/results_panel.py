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

from app.context import ClientContext
from app.session import GRIPPERS
from graspcore.batch.report import open_results, row_label
from graspcore.batch.rows import read_part

MAX_LISTED = 30
HELP = "_A folder written by `graspcore batch` (its `part-*.parquet` files)._"


class ResultsPanel:
    """Widgets and callbacks of the "Open results" folder.

    Parameters
    ----------
    ctx : the client's context (session, client, guards, lanes).
    """

    def __init__(self, ctx: ClientContext) -> None:
        self.ctx = ctx
        gui = ctx.client.gui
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
        a = ctx.guard_async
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
                b.on_click(self.ctx.guard_async(self._loader(design, row)))
                self._buttons.append(b)

    def _loader(self, design: str, row: dict[str, Any]) -> Any:
        async def load(_: Any) -> None:
            await self.load_part(design, row)

        return load

    async def load_part(self, design: str, row: dict[str, Any]) -> None:
        """Load ``row``'s part with ``design``'s gripper set."""
        try:
            contour, _ = await asyncio.to_thread(read_part, row["part"])
            self.ctx.session.load(contour, os.path.basename(row["part"]))
        except Exception as exc:
            self.status.content = f"**Could not load** {row['part']}: {' '.join(str(exc).split())}"
            return
        self.apply_design(design)
        self.status.content = f"{row_label(row)} — design **{design}**"
        self.ctx.session.note_input()
        self.ctx.refresh()

    def apply_design(self, design: str) -> None:
        """Set the explorer's gripper to ``design``: finger type and μ in the panel, sizes and
        opening in the arm cell (its sliders fire the usual callbacks)."""
        spec = self.specs.get(design)
        rows = self.rows.get(design, [])
        finger = spec.gripper.finger if spec is not None else (rows[0]["finger"] if rows else "thin")
        mu = spec.mu if spec is not None else (rows[0]["mu"] if rows else None)
        # the panel and the arm cell follow the session's change
        self.ctx.session.set_gripper(GRIPPERS[0] if finger == "thin" else GRIPPERS[1])
        if mu is not None:
            self.ctx.session.set_mu(float(mu))
        if spec is not None:
            g = spec.gripper
            self.ctx.session.set_gripper_sizes(
                radius=g.radius, plate_width=g.plate_width, max_opening=g.max_opening, stroke=g.stroke
            )
