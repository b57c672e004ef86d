"""Export files: contour JSON/SVG, analysis JSON, seeds CSV and the paper-style C-space PNG; and
the lane that prepares every download (these and the teaching tools' figures) off the callbacks.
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
