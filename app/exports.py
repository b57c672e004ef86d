"""Export files: contour JSON/SVG, analysis JSON, seeds CSV and the paper-style C-space PNG; and
the lane that prepares every download (these and the teaching tools' figures) off the callbacks.

With the thumb-and-pair gripper the analysis exports are of its μ* map instead
(:func:`three_export_file`): the map's seeds as the table lists them, each grasp as
``graspcore three --grasp`` gives it, and the μ* map as the PNG.
"""

from __future__ import annotations

import csv
import io
import json
import threading
from collections import deque
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from app import compute
from app.slots import CPU_SLOTS
from app.worker import LatestWorker
from graspcore.contour import Contour
from graspcore.formats import contour_to_json, contour_to_svg

if TYPE_CHECKING:
    from app.context import ClientContext

EXPORTS = ("json", "svg", "analysis", "seeds", "png")
MAX_WAITING = 8  # downloads queued per tab; more clicks are refused until these are sent


class DownloadLane:
    """One thread per tab that prepares downloads in the order asked and sends each as a plain
    file download (the browser saves it where it saves downloads).

    A callback only calls :meth:`request` with a function that makes the file: the analysis,
    the figure and its encoding run on this lane's thread. A status line tells what is being
    prepared and what was sent. The thread starts on the first request. The analyses run in
    the helper process; the drawing queues on :data:`app.slots.CPU_SLOTS` where it is made.

    Parameters
    ----------
    ctx : the tab's context (its client, notices and failure reports).
    name : the thread's name.
    """

    def __init__(self, ctx: ClientContext, name: str = "downloads") -> None:
        self.ctx = ctx
        self._jobs: deque[tuple[str, Callable[[], tuple[str, bytes]], Any]] = deque()
        self._lock = threading.Lock()
        self._closed = False
        self.sent: list[tuple[str, int]] = []  # (file name, bytes) of each download sent
        self.worker = LatestWorker(self._step, lambda exc: ctx.report("download", exc), name)

    def request(self, label: str, make: Callable[[], tuple[str, bytes]], status: Any = None) -> bool:
        """Queue a download: ``make()`` returns its file name and bytes (on the lane's thread).

        ``label`` names it in the status line ``status`` (a markdown handle, optional). A
        ``LookupError`` from ``make`` (nothing to export yet) becomes a short notice. Returns
        False, and queues nothing, if the tab is closed or ``MAX_WAITING`` are already waiting.
        """
        with self._lock:
            if self._closed:
                return False
            full = len(self._jobs) >= MAX_WAITING
            if not full:
                self._jobs.append((label, make, status))
            waiting = len(self._jobs)
        if full:
            self.ctx.notify("Downloads waiting", "Wait for the files being prepared.", color="yellow", key="dl-full")
            return False
        _status(status, f"_Preparing {label}…_" + (f" ({waiting - 1} before it)" if waiting > 1 else ""))
        self.worker.kick()
        return True

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._jobs.clear()
        self.worker.stop()

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Block until every queued download was sent (tests)."""
        return self.worker.wait_idle(timeout)

    def _step(self, refine: bool) -> bool:
        while True:
            with self._lock:
                if self._closed or not self._jobs:
                    return False
                label, make, status = self._jobs.popleft()
            _status(status, f"_Preparing {label}…_")
            try:
                name, data = make()
            except LookupError as exc:  # nothing to export yet
                _status(status, "")
                self.ctx.notify("Nothing to export yet", str(exc).strip("'\""), color="yellow", key=f"dl-{label}")
                continue
            except Exception as exc:
                _status(status, f"_Could not prepare {label}._")
                self.ctx.report(f"download of {label}", exc)
                continue
            self.ctx.client.send_file_download(name, data, save_immediately=True)
            self.sent.append((name, len(data)))
            _status(status, f"_Sent **{name}** ({_size(len(data))}) to your browser's downloads._")


def _status(handle: Any, text: str) -> None:
    if handle is not None and handle.content != text:
        handle.content = text


def _size(n: int) -> str:
    return f"{n} bytes" if n < 1024 else f"{n / 1024:.0f} kB" if n < 1024**2 else f"{n / 1024**2:.1f} MB"


def export_file(
    what: str, contour: Contour, name: str, grid: int, mu: float, settings: dict[str, Any] | None = None
) -> tuple[str, bytes]:
    """File name and bytes of one export.

    Parameters
    ----------
    what : one of :data:`EXPORTS`.
    contour, name : the contour and its display name (the file stem comes from it).
    grid : C-space grid of the analysis exports.
    mu : friction for the shaded region of the PNG, and the μ of the analysis JSON (with the
        exact number of regions there).
    settings : what the analysis JSON records besides (the gripper and its sizes).
    """
    stem = safe_stem(name)
    if what == "json":  # the canonical form exactly, so that it imports again
        return f"{stem}.json", (contour_to_json(contour) + "\n").encode()
    if what == "svg":
        return f"{stem}.svg", contour_to_svg(contour).encode()
    res = compute.full(contour, grid)
    if what == "analysis":
        d: dict[str, Any] = {"name": name}
        d.update(res.analysis.to_dict(mu=mu) if res.analysis is not None else {"contour": contour.to_dict()})
        d["mu"] = float(mu)
        if settings:
            d["settings"] = settings
        text = json.dumps(_finite(d), indent=2, allow_nan=False, default=_json_default)
        return f"{stem}-analysis.json", (text + "\n").encode()
    if what == "seeds":
        return f"{stem}-seeds.csv", seeds_csv(res.seeds).encode()
    if what == "png":  # S in colour with its colour bar, the curve sets, the seeds and the legend
        from graspcore import figures

        fig = figures.curves_figure(res, mu, title=name)
        with CPU_SLOTS:  # queue with the other clients' passes
            return f"{stem}-cspace.png", figures.to_bytes(fig, "png")
    raise ValueError(f"unknown export {what!r}")


THREE_EXPORTS = ("analysis", "seeds", "png")  # the exports that differ for the thumb and pair


def three_export_file(
    what: str, contour: Contour, name: str, grid: int, mu: float, spacing: float, settings: dict[str, Any] | None = None
) -> tuple[str, bytes]:
    """File name and bytes of a thumb-and-pair analysis export (one of :data:`THREE_EXPORTS`).

    The μ* map is computed on ``grid`` and its seeds on the seed table's grid
    (``min(compute.THREE_SEED_GRID, grid)``), as the panel shows them; ``spacing`` is the pair
    spacing d used (:func:`app.three.spacing_used`). The JSON holds the fractions of the grid
    with μ* < μ, μ* = 0 and no closing μ, the seeds (families most stable first, then minima)
    each with its grasp as ``graspcore three --grasp`` writes it (thumb first, outward normals,
    ``"mu_star": null`` where no μ closes), the μ* = 0 curve points and the contour.
    """
    from app import three
    from graspcore.three_cli import grasp_dict as one_grasp

    stem = safe_stem(name) + "-thumb-pair"
    tm = compute.three_heat(contour, spacing, grid)

    def grasp_dict(s1: float, s2: float) -> dict[str, Any]:
        return one_grasp(contour, s1, s2, spacing, mu)

    found = compute.three_found(contour, spacing, min(compute.THREE_SEED_GRID, grid))
    if what == "analysis":
        m = np.asarray(tm.mu_star)
        d: dict[str, Any] = {
            "name": name,
            "gripper": "thumb_pair",
            "map": "mu_star: the least friction that closes the grasp (thumb at s1, the pair at s2 -/+ d/2)",
            "spacing": float(spacing),
            "perimeter": float(contour.perimeter),
            "mu": float(mu),
            "grid": int(tm.n),
            "closed_fraction": float(np.mean(m < mu)),
            "zero_fraction": float(np.mean(m == 0.0)),
            "no_closure_fraction": float(np.mean(np.isinf(m))),
            "seed_grid": int(found.grid),
            "seeds": [
                {"rank": i + 1, "kind": sd.kind, "margin": sd.margin, "size": sd.size, **grasp_dict(*sd.s)}
                for i, sd in enumerate(found.seeds)
            ],
            "seed_error": found.error or None,
            "zero_curve_points": np.asarray(found.zero).tolist(),
            "contour": contour.to_dict(),
        }
        if settings:
            d["settings"] = settings
        text = json.dumps(_finite(d), indent=2, allow_nan=False, default=_json_default)
        return f"{stem}-analysis.json", (text + "\n").encode()
    if what == "seeds":
        return f"{stem}-seeds.csv", three_seeds_csv(contour, found.seeds, spacing).encode()
    if what == "png":
        from graspcore import figures

        fig = three.mu_star_figure(contour, tm, found, mu, title=name)
        with CPU_SLOTS:  # queue with the other clients' passes
            return f"{stem}-cspace.png", figures.to_bytes(fig, "png")
    raise ValueError(f"unknown thumb-and-pair export {what!r}")


THREE_SEED_COLUMNS = (
    "rank",
    "kind",
    "mu_star",
    "share",
    "size",
    "s1",
    "s2",
    "s_a",
    "s_b",
    "thumb_x",
    "thumb_y",
    "a_x",
    "a_y",
    "b_x",
    "b_y",
)


def three_seeds_csv(contour: Contour, seeds: Iterable[Any], spacing: float) -> str:
    """The thumb-and-pair seeds as CSV in the table's order: μ* (empty where no μ closes), the
    equilibrium share of a μ* = 0 family (empty for minima), the arc lengths of the thumb (s1),
    the pair's centre (s2) and its fingers A = s2 − d/2, B = s2 + d/2, and the three contacts."""
    from graspcore.three import thumb_pair_contacts

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(THREE_SEED_COLUMNS)
    L = contour.perimeter
    for i, sd in enumerate(seeds):
        p, _ = thumb_pair_contacts(contour, np.array([sd.s[0]]), np.array([sd.s[1]]), spacing)
        family = sd.kind in ("band", "curve")
        sa, sb = (sd.s[1] - 0.5 * spacing) % L, (sd.s[1] + 0.5 * spacing) % L
        w.writerow(
            [i + 1, sd.kind, _num(sd.mu_star), _num(sd.margin) if family else "", sd.size, _num(sd.s[0]),
             _num(sd.s[1]), _num(sa), _num(sb), *(_num(x) for x in p[0].ravel())]
        )  # fmt: skip
    return buf.getvalue()


SEED_COLUMNS = (
    "rank",
    "type",
    "kind",
    "S",
    "stability",
    "on_hull",
    "s1",
    "s2",
    "u1",
    "u2",
    "alpha1_deg",
    "alpha2_deg",
    "det_j",
    "safe_lo1",
    "safe_hi1",
    "safe_lo2",
    "safe_hi2",
)


def seeds_csv(seeds: Iterable[Any]) -> str:
    """All seeds as CSV, one row per seed, most stable first (rank 1 first)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SEED_COLUMNS)
    for sd in sorted(seeds, key=lambda x: x.rank):
        g = sd.grasp
        iv = np.asarray(sd.safe_interval, dtype=np.float64).ravel()
        w.writerow(
            [
                sd.rank + 1,
                sd.type,
                sd.kind,
                _num(g.friction),
                sd.stability or "",
                int(bool(sd.on_hull)),
                _num(g.s[0]),
                _num(g.s[1]),
                _num(g.u[0]),
                _num(g.u[1]),
                _num(g.alpha_deg[0]),
                _num(g.alpha_deg[1]),
                _num(g.det_j),
                *(_num(x) for x in iv),
            ]
        )
    return buf.getvalue()


def safe_stem(name: str) -> str:
    """A file-name stem from a display name."""
    base = name.rsplit(".", 1)[0] if "." in name else name
    stem = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in base).strip("_")
    return stem or "contour"


def _num(x: float) -> str:
    return f"{float(x):.9g}" if np.isfinite(x) else ""


def _finite(x: Any) -> Any:
    """Replace non-finite floats by None (strict JSON)."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return _finite(x.tolist())
    return x


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"cannot serialise {type(x).__name__}")
