"""Teaching and research tools in the panel: guided tours, the morph with its
bifurcation diagram, the friction sweep and the publication figures.

One :class:`TeachingTools` per client, given the client's :class:`app.context.ClientContext`.
Callbacks only record a request and kick this object's own :class:`app.worker.LatestWorker`
lane, which applies tour steps, moves the morph, recomputes the sweep and re-renders the plots
(newest request wins). The bifurcation trace (about a second) and the μ animation run on their
own threads. Everything reaches the explorer through the session's methods (the panel follows
the session); the heavy CPU work queues on :data:`app.slots.CPU_SLOTS` with the other clients'.
"""

from __future__ import annotations

import functools
import logging
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from app import compute
from app.exports import DownloadLane, safe_stem
from app.session import MU_MAX, Snapshot, ViewOptions
from app.slots import CPU_SLOTS
from app.tours import TOURS, Tour, apply_step, tour_by_title
from app.views import plots
from app.views.plots import PanelPlot
from app.worker import LatestWorker
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.grasp import evaluate_grasp
from graspcore.morph import Blend, MorphResult, make_blend, trace_morph
from graspcore.stability import safe_interval
from graspcore.sweep import FrictionSweep, friction_sweep

if TYPE_CHECKING:
    from app.context import ClientContext

log = logging.getLogger(__name__)

NO_TOUR = "Choose a tour…"
MORPH_DEFAULT = ("wedge", "wedge_perturbed")  # the paper's fig. 9
SWEEP_STEPS = 101
PLAY_HZ = 5.0
PLAY_STEP = 0.02
PLAY_EVENT_HOLD = 8.0  # frames the play holds at a birth or merge of a region
FIGURE_GRID = 512  # S grid of the exported C-space figures
FIGURE_LABELS = {"contours": "fig. 7 contours", "curves": "fig. 11 curves", "grasp": "grasp figure",
                 "bifurcation": "bifurcation diagram", "sweep": "regions-against-μ figure"}  # fmt: skip
DIAGRAM_KEY = (
    "_S of each seed against λ: **type 1** dark grey, **2s** magenta, **2a** orange; minima solid, saddles "
    "dashed; white points births, black points deaths; the red line is the blend shown, its points the seeds there._"
)


def lambda_text(lam: float) -> str:
    """A blend parameter as a reader expects it: within [0, 1] (an event bracketed a hair outside
    an end of the blend happens at that end), six decimals at most, no trailing zeros, no "-0"."""
    text = f"{min(max(float(lam), 0.0), 1.0) + 0.0:.6f}".rstrip("0").rstrip(".")
    return text or "0"


def play_values(end: float, events: Sequence[float]) -> list[tuple[float, bool]]:
    """The μ values "Play μ" shows: 0, PLAY_STEP, ... up to ``end``, and for each region event
    (a birth or a merge at S = ``events[i]``) the first 4-decimal value above it, flagged True,
    so the play stops where the count has just changed and prints a μ inside the window."""
    steps = {round(k * PLAY_STEP, 4): False for k in range(int(end / PLAY_STEP + 1e-9) + 1)}
    for ev in events:
        above = math.ceil(ev * 1e4) / 1e4
        if above <= ev:
            above += 1e-4
        if above <= end:
            steps[round(above, 4)] = True
    return sorted(steps.items())


@dataclass
class _TourState:
    tour: Tour | None = None
    step: int = 0
    applied: tuple[str, int] | None = None  # (tour key, step) last applied


class TeachingTools:
    """The "Guided tours", "Morph", "Friction sweep" and "Figures" folders of one client.

    Parameters
    ----------
    ctx : the client's context (session, GUI, guards, lanes, grid size).
    order : where the "Guided tours" folder goes in the panel (viser's order; None: at the end).
    """

    def __init__(self, ctx: ClientContext, order: float | None = None) -> None:
        self.ctx = ctx
        gui = ctx.client.gui
        self.gui = gui
        self._lock = threading.Lock()
        self._closed = False
        self._tour = _TourState()
        self._views_before: ViewOptions | None = None  # the view toggles before the open tour
        # the tour dropdown's value as _show_tour last set it: a callback of that change (which may
        # run after a later one, on viser's threads) must not reopen a tour the user has left
        self._shown_choice = NO_TOUR
        self._choice_lock = threading.RLock()
        samples = list(ctx.samples)
        tours_order = order
        # ---------------------------------------------------------------- tours
        self.tour_folder = gui.add_folder("Guided tours", order=tours_order, expand_by_default=True)
        with self.tour_folder:
            self.tour_choice = gui.add_dropdown("Tour", (NO_TOUR, *(t.title for t in TOURS)), initial_value=NO_TOUR)
            self.tour_header = gui.add_markdown("_Lessons on the paper's figures: pick one, then **Next**._")
            self.tour_text = gui.add_markdown("")
            self.tour_back = gui.add_button("◀ Back", disabled=True)
            self.tour_next = gui.add_button("Next ▶", disabled=True)
        # ---------------------------------------------------------------- morph
        a0 = MORPH_DEFAULT[0] if MORPH_DEFAULT[0] in samples else samples[0]
        b0 = MORPH_DEFAULT[1] if MORPH_DEFAULT[1] in samples else samples[-1]
        self.morph_folder = gui.add_folder("Morph (fig. 9)", expand_by_default=False)
        with self.morph_folder:
            self.morph_from = gui.add_dropdown("From", samples, initial_value=a0)
            self.morph_to = gui.add_dropdown("To", samples, initial_value=b0)
            self.morph_note = gui.add_markdown(
                "_Control points P(λ) = (1 − λ) A + λ B. The fig. 9 wedges are preset: a type 2s seed is born._"
            )
            self.morph_lam = gui.add_slider("Blend λ", min=0.0, max=1.0, step=0.01, initial_value=0.0)
            self.morph_compute = gui.add_button("Compute bifurcation diagram")
            self.morph_progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.morph_summary = gui.add_markdown("")
            self.morph_key = gui.add_markdown(DIAGRAM_KEY, visible=False)
        self.morph_plot = PanelPlot(gui, self.morph_folder, legend=False)  # the bifurcation diagram
        # ---------------------------------------------------------------- friction sweep
        self.sweep_folder = gui.add_folder("Friction sweep", expand_by_default=False)
        with self.sweep_folder:
            self.sweep_play = gui.add_button("▶ Play μ from 0")
            self.sweep_plot = gui.add_button("Plot regions against μ")
            self.sweep_summary = gui.add_markdown(
                "_Regions of {S < μ} are born at each minimum of S: μ = 0 for type 1 seeds, μ = S for type 2._"
            )
        self.sweep_chart = PanelPlot(gui, self.sweep_folder)  # regions against μ
        # ---------------------------------------------------------------- figures
        with gui.add_folder("Figures (SVG, PDF, PNG)", expand_by_default=False):
            self.fig_format = gui.add_dropdown("File format", ("SVG", "PDF", "PNG"), initial_value="SVG")
            self.fig_contours = gui.add_button("C-space contours of S (fig. 7)", icon=viser.Icon.DOWNLOAD)
            self.fig_curves = gui.add_button("Curves and seeds (fig. 11)", icon=viser.Icon.DOWNLOAD)
            self.fig_grasp = gui.add_button("Grasp on the contour", icon=viser.Icon.DOWNLOAD)
            self.fig_bifurcation = gui.add_button("Bifurcation diagram", icon=viser.Icon.DOWNLOAD)
            self.fig_sweep = gui.add_button("Regions against μ", icon=viser.Icon.DOWNLOAD)
            self.fig_status = gui.add_markdown("")
        # state
        self._blends: dict[tuple[str, str], Blend] = {}
        self._morphs: dict[tuple[str, str], MorphResult] = {}
        self._morph_doc: int | None = None  # the session document the morph drives
        self._morph_want: float | None = None  # a blend value waiting to be shown
        self._tracing = False
        self._diagram_key: Any = None
        self._sweep: tuple[Contour, FrictionSweep] | None = None
        self._sweep_wanted = False
        self._sweep_key: Any = None
        self._playing = threading.Event()
        # presenter mode (the server sets both): the tools this tab's follow, and those following
        # these; a follower shows the presenter's diagram and sweep plot, computing neither
        self.leader: Callable[[], TeachingTools | None] = lambda: None
        self.followers: Callable[[], list[TeachingTools]] = lambda: []
        self._play_thread: threading.Thread | None = None
        self.lane = LatestWorker(
            self._step, lambda exc: ctx.report("teaching tools", exc), f"teaching-{ctx.client.client_id}"
        )
        # figures are drawn on their own lane, in the order asked, never in a callback
        self.downloads = DownloadLane(ctx, f"figures-{ctx.client.client_id}")
        self._wire()
        self._shown_mu = ctx.session.mu
        self._shown_tour: tuple[str, int] | None = None
        self._show_lock = threading.RLock()
        self._tour_version = -1  # the session version whose tour position is shown
        ctx.session.subscribe(self._on_session)
        self.lane.start()

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        self._closed = True
        self._playing.clear()
        self.lane.stop()
        self.downloads.close()

    def _wire(self) -> None:
        guard = self.ctx.guard
        self.tour_choice.on_update(guard(self._on_tour_choice))
        self.tour_next.on_click(guard(self._on_tour_next))
        self.tour_back.on_click(guard(self._on_tour_back))
        self.morph_from.on_update(guard(self._on_morph_pair))
        self.morph_to.on_update(guard(self._on_morph_pair))
        self.morph_lam.on_update(guard(self._on_morph_lam))
        self.morph_compute.on_click(guard(self._on_morph_compute))
        self.sweep_play.on_click(guard(self._on_play))
        self.sweep_plot.on_click(guard(self._on_sweep_plot))
        for button, what in (
            (self.fig_contours, "contours"),
            (self.fig_curves, "curves"),
            (self.fig_grasp, "grasp"),
            (self.fig_bifurcation, "bifurcation"),
            (self.fig_sweep, "sweep"),
        ):
            button.on_click(guard(self._figure_callback(what)))

    # ------------------------------------------------------------------ tours
    # The session holds the tour position (so that a follower tab shows the presenter's step);
    # this tab applies a step (its shape, μ, views) only when its own controls moved the tour.
    def _on_tour_choice(self, _: Any) -> None:
        with self._choice_lock:  # the value and what _show_tour last set, read as one
            value = str(self.tour_choice.value)
            if value == self._shown_choice:
                return  # the dropdown showing the session's tour (set by _show_tour), however late
        self._open_tour(tour_by_title(value), 0)

    def _on_tour_next(self, _: Any) -> None:
        self._move_tour(+1)

    def _on_tour_back(self, _: Any) -> None:
        self._move_tour(-1)

    def _move_tour(self, delta: int) -> None:
        pos = self.ctx.session.tour
        tour = None if pos is None else tour_by_title(pos[0])
        if tour is not None and pos is not None:
            self._open_tour(tour, pos[1] + delta)

    def go_to(self, title: str, step: int = 0) -> None:
        """Open a tour at a step (tests and scripts)."""
        tour = tour_by_title(title)
        if tour is None:
            raise KeyError(f"no tour {title!r}")
        self._open_tour(tour, step)

    def _open_tour(self, tour: Tour | None, step: int) -> None:
        """Show ``tour`` at ``step`` (clipped) and have the lane apply the step."""
        idx = 0 if tour is None else int(np.clip(step, 0, len(tour.steps) - 1))
        with self._lock:
            opening = tour is not None and self._tour.tour is None
            self._tour = _TourState(tour=tour, step=idx)
        session = self.ctx.session
        if opening:
            self._views_before = session.options  # the view toggles the tour's steps will change
        elif tour is None and self._views_before is not None:
            session.set_options(**asdict(self._views_before))  # leaving: the user's view comes back
            self._views_before = None
            self.ctx.set_camera("top")  # and the whole picture, if a step zoomed in
        session.set_tour(None if tour is None else tour.title, idx)  # _on_session shows it
        if tour is not None:
            self.lane.kick()
        self.ctx.refresh()

    def _show_tour(self, pos: tuple[str, int] | None) -> None:
        """The tours folder shows tour position ``pos`` (the session's)."""
        tour = None if pos is None else tour_by_title(pos[0])
        choice = NO_TOUR if tour is None else tour.title
        with self._choice_lock:
            self._shown_choice = choice
            if self.tour_choice.value != choice:
                self.tour_choice.value = choice  # its callback sees it is ours: nothing more
        if tour is None or pos is None:
            self.tour_header.content = "_Lessons on the paper's figures: pick one, then **Next**._"
            self.tour_text.content = ""
            self.tour_back.disabled = True
            self.tour_next.disabled = True
            return
        idx = int(np.clip(pos[1], 0, len(tour.steps) - 1))
        step = tour.steps[idx]
        self.tour_header.content = f"**{tour.title}** — step {idx + 1} of {len(tour.steps)}: *{step.title}*"
        self.tour_text.content = step.text
        self.tour_back.disabled = idx == 0
        self.tour_next.disabled = idx >= len(tour.steps) - 1

    def _apply_tour(self) -> None:
        with self._lock:
            tour, idx = self._tour.tour, self._tour.step
        if tour is None or self._tour.applied == (tour.key, idx):
            return
        step = tour.steps[idx]
        self._tour.applied = (tour.key, idx)
        if step.sample is not None:
            self._stop_play()
            self._morph_doc = None  # a tour's shape replaces the morph's
        apply_step(self.ctx, step)

    # ------------------------------------------------------------------ morph
    def _pair(self) -> tuple[str, str]:
        return str(self.morph_from.value), str(self.morph_to.value)

    def blend(self) -> Blend:
        """The blend of the chosen pair (the target refitted if its control-point count differs)."""
        key = self._pair()
        b = self._blends.get(key)
        if b is None:
            samples = self.ctx.samples
            b = make_blend(samples[key[0]].contour, samples[key[1]].contour)
            self._blends[key] = b
        return b

    def _on_morph_pair(self, _: Any) -> None:
        a, b = self._pair()
        samples = self.ctx.samples
        na, nb = samples[a].contour.n_control, samples[b].contour.n_control
        if na == nb:
            self.morph_note.content = f"_{a} → {b}: {na} control points each._"
        else:
            self.morph_note.content = (
                f"_{a} has {na} control points, {b} {nb}: {b} is refitted to {na} (fit_points) and aligned._"
            )
        self._morph_doc = None
        self._diagram_key = None
        self._morph_want = float(self.morph_lam.value)
        self._show_summary()
        self.lane.kick()

    def _on_morph_lam(self, _: Any) -> None:
        self._morph_want = float(self.morph_lam.value)
        self.lane.kick()

    def _apply_morph(self) -> None:
        lam = self._morph_want
        if lam is None:
            return
        self._morph_want = None
        try:
            blend = self.blend()
            contour = blend.contour(lam)
        except ContourError as exc:
            self.ctx.notify("Invalid blend", f"λ = {lam:.2f}: {exc}. The last good contour is kept.", key="morph")
            return
        a, b = self._pair()
        name = f"{a} → {b}"
        sess = self.ctx.session
        try:
            if self._morph_doc is None or sess.document != self._morph_doc:
                sess.load(contour, name)
                self._morph_doc = sess.document
            else:
                sess.replace(contour, name)
        except ContourError as exc:
            self.ctx.notify("Invalid blend", f"λ = {lam:.2f}: {exc}. The last good contour is kept.", key="morph")
            return
        self.ctx.refresh()

    def _on_morph_compute(self, _: Any) -> None:
        with self._lock:
            if self._tracing:
                return
            self._tracing = True
        self.morph_compute.disabled = True
        self.morph_progress.value = 0.0
        self.morph_progress.visible = True
        threading.Thread(target=self._trace, name=f"morph-{self.ctx.client.client_id}", daemon=True).start()

    def _trace(self) -> None:
        key = self._pair()
        try:
            blend = self.blend()
            last = [0.0]

            def progress(frac: float, msg: str) -> None:
                # hand the CPU to waiting clients between chunks of the trace
                CPU_SLOTS.release()
                CPU_SLOTS.acquire()
                now = time.monotonic()
                if now - last[0] > 0.2 or frac >= 1.0:
                    last[0] = now
                    self.morph_progress.value = float(np.clip(100 * frac, 0, 100))

            with CPU_SLOTS:
                res = trace_morph(blend, progress=progress, cancelled=lambda: self._closed)
            self._morphs[key] = res
            self._diagram_key = None
            self._show_summary()
            self.lane.kick()
        except Exception as exc:
            self.ctx.report("bifurcation diagram", exc)
        finally:
            with self._lock:
                self._tracing = False
            self.morph_compute.disabled = False
            self.morph_progress.visible = False

    def morph_result(self) -> MorphResult | None:
        """The traced morph of the chosen pair, if computed."""
        return self._morphs.get(self._pair())

    def _show_summary(self) -> None:
        res = self.morph_result()
        if res is None:
            self.morph_summary.content = ""
            return
        seeds = [ev for ev in res.events if any(k != "regular" for k in ev.kinds)]
        lines = [
            f"{len(res.branches)} branches, {len(seeds)} events of seeds "
            f"({len(res.events)} with regular points), {res.timings.get('total', 0):.0f} ms"
        ]
        for ev in seeds[:8]:
            kinds = " and ".join(ev.above if ev.type == "birth" else ev.below) or "/".join(ev.kinds)
            how = "from a continuum" if ev.mechanism == "degenerate" else "at a fold"
            lines.append(
                f"- **{ev.type}** of a type {ev.seed_type} {kinds}, {how}: λ = {lambda_text(ev.lam)}, "
                f"S = {ev.friction:.4f}"
            )
        if len(seeds) > 8:
            lines.append(f"- … and {len(seeds) - 8} more")
        self.morph_summary.content = "\n".join(lines)

    def _draw_diagram(self) -> None:
        res = self.morph_result()
        if res is None:
            return
        lam = float(self.morph_lam.value)
        key = (id(res), round(lam, 4))
        if key == self._diagram_key:
            return
        self._diagram_key = key
        with CPU_SLOTS:
            chart = plots.bifurcation_chart(res, lam)
        self.morph_key.visible = True
        self.morph_plot.show(chart)
        self._kick_followers()

    # ------------------------------------------------------------------ friction sweep
    def _on_sweep_plot(self, _: Any) -> None:
        self._sweep_wanted = True
        self.lane.kick()

    def _on_session(self, snap: Snapshot) -> None:
        """The tours folder follows the session's tour position; a new μ re-marks the sweep plot."""
        with self._show_lock:  # observers run on the thread of each change: one at a time, newest wins
            if snap.version >= self._tour_version and snap.tour != self._shown_tour:
                self._tour_version = snap.version
                self._shown_tour = snap.tour
                self._show_tour(snap.tour)
        if snap.mu != self._shown_mu:
            self._shown_mu = snap.mu
            if self._sweep_wanted:
                self.lane.kick()

    def _on_play(self, _: Any) -> None:
        if self._playing.is_set():
            self._stop_play()
            return
        self._sweep_wanted = True
        self.lane.kick()
        self._playing.set()
        self.sweep_play.label = "■ Stop"
        self._play_thread = threading.Thread(target=self._play, name=f"sweep-{self.ctx.client.client_id}", daemon=True)
        self._play_thread.start()

    def _stop_play(self) -> None:
        self._playing.clear()
        self.sweep_play.label = "▶ Play μ from 0"

    def _play(self) -> None:
        """Animate the μ slider from 0 at PLAY_HZ up to the slider's maximum, stopping just above
        every birth and merge of the regions (held PLAY_EVENT_HOLD); at the end μ goes back to
        where the user had it (Stop leaves it where the play was)."""
        end = self._play_end()
        before = self.ctx.session.snapshot().mu
        finished = False
        try:
            for mu, event in play_values(end, self._play_events()):
                if not self._playing.is_set() or self._closed:
                    break
                self.ctx.session.set_mu(mu)
                self.ctx.refresh()
                time.sleep((PLAY_EVENT_HOLD if event else 1.0) / PLAY_HZ)
            finished = self._playing.is_set() and not self._closed
        finally:
            if self._playing.is_set():
                self._stop_play()
        if finished:
            self.ctx.session.set_mu(before)
            self.ctx.refresh()

    def _play_events(self) -> list[float]:
        """The exact S of every birth and merge of the current contour's regions (runs on the
        play's thread: the analysis and its merge tree are cached per contour)."""
        res = compute.full(self.ctx.session.snapshot().contour, self.ctx.grid)
        tree = compute.merge_tree(res)
        if tree is None:
            return []
        return [float(x) for x in (*tree.births, *tree.merges) if np.isfinite(x) and x > 0]

    def _play_end(self) -> float:
        """The play runs over the whole slider, like the sweep's plot."""
        return float(MU_MAX)

    def sweep_result(self) -> FrictionSweep | None:
        """The sweep of the current contour, if computed."""
        sw = self._sweep
        return None if sw is None or sw[0] is not self.ctx.session.contour else sw[1]

    def _update_sweep(self) -> None:
        if not self._sweep_wanted:
            return
        snap = self.ctx.session.snapshot()
        if self._sweep is None or self._sweep[0] is not snap.contour:
            res = compute.full(snap.contour, self.ctx.grid)
            with CPU_SLOTS:
                sw = friction_sweep(
                    res.cspace,
                    res.seeds,
                    mu_max=MU_MAX,
                    steps=SWEEP_STEPS,
                    tree=compute.merge_tree(res),
                )
            self._sweep = (snap.contour, sw)
            self._sweep_key = None
            self._show_sweep_summary(sw)
        sw = self._sweep[1]
        key = (id(sw), round(snap.mu, 4))
        if key == self._sweep_key:
            return
        self._sweep_key = key
        self.sweep_chart.show(plots.sweep_chart(sw, snap.mu))
        self._kick_followers()

    def _show_sweep_summary(self, sw: FrictionSweep) -> None:
        n1 = sum(1 for t in sw.birth_types if t == "1")
        parts = [f"{n1} at μ = 0 (type 1)"] if n1 else []
        parts += [f"μ = {b:.4f} (type {t})" for b, t in zip(sw.births, sw.birth_types, strict=True) if t != "1"]
        merges = ", ".join(f"{s:.4f}" for s in sw.merges[:8]) + (" …" if sw.merges.size > 8 else "")
        self.sweep_summary.content = (
            "Regions are born at: "
            + (", ".join(parts) if parts else "—")
            + "."
            + (f" Two regions join at μ = {merges}." if sw.merges.size else "")
        )

    # ------------------------------------------------------------------ the lane
    def _step(self, refine: bool) -> bool:
        """Apply the newest tour step and morph value, then refresh the plots."""
        if self._closed:
            return False
        self._apply_tour()
        self._apply_morph()
        leader = self.leader()
        if leader is not None:
            self._follow(leader)
        else:
            self._draw_diagram()
            self._update_sweep()
        return False

    # ------------------------------------------------------------------ presenter mode
    def _kick_followers(self) -> None:
        for f in self.followers():
            f.lane.kick()

    def _follow(self, leader: TeachingTools) -> None:
        """Show the presenter's bifurcation diagram and sweep plot with their summaries (this
        lane; the charts are the presenter's, sent as they are)."""
        for mine, theirs in ((self.morph_plot, leader.morph_plot), (self.sweep_chart, leader.sweep_chart)):
            chart = theirs.chart
            if chart is not None and chart is not mine.chart:
                mine.show(chart)
        if leader.morph_key.visible and not self.morph_key.visible:
            self.morph_key.visible = True
        for mine_md, theirs_md in (
            (self.morph_summary, leader.morph_summary),
            (self.sweep_summary, leader.sweep_summary),
        ):
            if mine_md.content != theirs_md.content:
                mine_md.content = theirs_md.content
        sweep = leader._sweep
        if sweep is not None and sweep[0] is self.ctx.session.contour:
            self._sweep = sweep  # the sweep figure exports the mirrored plot
            self._sweep_key = None

    def wait_idle(self, timeout: float = 20.0) -> bool:
        """Block until the lane is idle (tests)."""
        return self.lane.wait_idle(timeout)

    # ------------------------------------------------------------------ figures
    def _figure_callback(self, what: str) -> Any:
        def cb(_: Any) -> None:
            fmt = str(self.fig_format.value).lower()
            label = f"the {FIGURE_LABELS.get(what, what)} ({fmt.upper()})"
            self.downloads.request(label, functools.partial(self.figure, what, fmt), self.fig_status)

        cb.__name__ = f"figure_{what}"
        return cb

    def figure(self, what: str, fmt: str = "png") -> tuple[str, bytes]:
        """File name and bytes of a figure drawn by matplotlib (graspcore.figures): "contours"
        (fig. 7), "curves" (fig. 11, in colour with the colour bar and the legend), "grasp",
        "bifurcation" or "sweep"; ``fmt`` "svg", "pdf" or "png"."""
        from graspcore import figures as pub

        snap = self.ctx.session.snapshot()
        stem = safe_stem(snap.name)
        fig: Any = None
        name = ""
        if what in ("contours", "curves"):
            res = compute.full(snap.contour, self.ctx.grid)
            fine = compute.heat(snap.contour, max(FIGURE_GRID, self.ctx.grid))
            if what == "contours":
                fig = pub.contours_figure(res, fine.friction, title=f"{snap.name}: contours of S")
                name = f"{stem}-fig7-contours"
            else:
                fig = pub.curves_figure(res, snap.mu, fine.friction, title=f"{snap.name}: curves and seeds")
                name = f"{stem}-fig11-curves"
        elif what == "grasp":
            res = compute.full(snap.contour, self.ctx.grid)
            sel = snap.selection
            grasp, interval = None, None
            if sel is not None:
                grasp = evaluate_grasp(snap.contour, sel.u[0], sel.u[1])
                interval = safe_interval(snap.contour, sel.u[0], sel.u[1], compute.MU_STATIC)
            fig = pub.grasp_figure(snap.contour, grasp, snap.mu, res.seeds, interval, title=snap.name)
            name = f"{stem}-grasp"
        elif what == "bifurcation":
            src = self.leader() or self  # a follower exports the presenter's diagram
            morph = src.morph_result()
            if morph is None:
                raise LookupError("Compute the bifurcation diagram first (Morph → Compute bifurcation diagram).")
            a, b = src._pair()
            fig = pub.bifurcation_figure(morph, float(src.morph_lam.value), title=f"{a} → {b}")
            name = f"{safe_stem(a)}-{safe_stem(b)}-bifurcation"
        elif what == "sweep":
            res = compute.full(snap.contour, self.ctx.grid)
            sw = self.sweep_result() or friction_sweep(
                res.cspace, res.seeds, steps=SWEEP_STEPS, tree=compute.merge_tree(res)
            )
            fig = pub.sweep_figure(sw, snap.mu, title=f"{snap.name}: regions of S < μ")
            name = f"{stem}-sweep"
        if fig is not None:
            with CPU_SLOTS:
                return f"{name}.{fmt}", pub.to_bytes(fig, fmt)
        raise ValueError(f"unknown figure {what!r}")
