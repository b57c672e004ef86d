"""The "Certify" button: a proof that the seed list is complete (issue 27; MATH.md, "Certified seeds").

:class:`CertifyLane` belongs to one client. Its button certifies the latest fine analysis
(:func:`graspcore.certify.certify` on the analysed contour and its seeds), one seed system at a
time, in a helper process of its own: the branch and prune is seconds of pure Python, which in
the server's interpreter would compete with the event loop for the lock, and a process can be
stopped at once when the contour changes (the run is superseded) or the tab closes. Between
systems the panel shows the progress (systems done, their leaves); at the end a status line says
plainly whether the seed list is proven complete, the seed table marks the certified seeds with
✓ (:meth:`CertifyLane.mark`), and the C-space outlines the unknown boxes (cyan;
:func:`unknown_box_segments`). A contour the library refuses gets one notice.

A morph's λ slider changes the contour like any edit, so it clears the certificate; the
certificate is not recomputed per λ (seconds each), the button certifies the blend shown.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Sequence
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np

from app.helper import Helper, HelperDiedError
from app.views import _nodes as nd
from app.views.layout import Z_SELECTION, enlarged_span, s_to_cspace
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError

if TYPE_CHECKING:
    from graspcore.certify import Certificate

log = logging.getLogger(__name__)

SYSTEM_CHOICES = {
    "all seed systems (1, 2s, 2a)": ("1", "2s", "2a"),
    "type 1 only (fast)": ("1",),
    "type 2a only": ("2a",),
}
UNKNOWN_RGB = nd.CERT_UNKNOWN_RGB  # cyan: no other C-space mark uses it
UNKNOWN_MIN_BOX = 0.05  # world units (the square is 1 wide): an unknown box (~1e-5 L) is drawn at least this wide
CERT_MARK = "✓"
NODE = "/cspace/certify/unknown"


def _remote_certify(points: Any, degree: int, seeds: Sequence[tuple[str, tuple[float, float]]], system: str) -> Any:
    """Runs in the helper process: rebuild the contour (bit-identical, as app.compute does) and
    certify one system; ``seeds`` are ``(type, u)`` pairs (all :func:`certify` reads of a seed)."""
    from graspcore.certify import certify

    contour = Contour.from_pieces(points) if degree == 0 else Contour.from_control_points(points, degree)
    proxies = [SimpleNamespace(type=t, grasp=SimpleNamespace(u=np.asarray(u, dtype=np.float64))) for t, u in seeds]
    return certify(contour, proxies, (system,))


def _warm_certify() -> None:
    import graspcore.certify.solver  # noqa: F401  (python-flint and the solver, before the first call)


def combine(parts: Sequence[Certificate]) -> Certificate:
    """One certificate of several systems from one certificate per system: complete only if
    each is (each checks its own seeds), counts and times summed, boxes in order."""
    first = parts[0]
    return dataclasses.replace(
        first,
        complete=all(c.complete for c in parts),
        boxes=tuple(b for c in parts for b in c.boxes),
        leaves=sum(c.leaves for c in parts),
        excluded=sum(c.excluded for c in parts),
        unknown=sum(c.unknown for c in parts),
        band=sum(c.band for c in parts),
        families=sum(c.families for c in parts),
        seconds=sum(c.seconds for c in parts),
        systems=tuple(s for c in parts for s in c.systems),
    )


def status_text(cert: Certificate, wall: float) -> str:
    """The status line of a finished certificate (``wall``: seconds from the click)."""
    systems = ", ".join(cert.systems)
    whole = set(cert.systems) == {"1", "2s", "2a"}
    what = "seed list" if whole else f"type {systems} seeds"
    n_cert = len(cert.certified_seeds)
    counts = f"{cert.leaves} leaves, {wall:.1f} s"
    if cert.complete:
        band = (
            f"; type 2 outside {cert.band_spans:g} knot spans of the diagonal"
            if any(s != "1" for s in cert.systems) and cert.band_spans > 0
            else ""
        )
        return (
            f"**{what.capitalize()} proven complete** ({counts}): "
            f"{n_cert} seeds in a unique box, marked {CERT_MARK}{band}."
        )
    n_boxes = sum(b.status == "unknown" for b in cert.boxes)
    if n_boxes == 0:
        return (
            f"**{what.capitalize()} not proven complete**: a seed lies in no unique box (the type 2 band) ({counts})."
        )
    reasons = sorted({b.reason.split(":")[0] for b in cert.boxes if b.status == "unknown"})
    return (
        f"**{what.capitalize()} not proven complete: {n_boxes} unknown box{'es' if n_boxes != 1 else ''}** "
        f"(cyan on the C-space; {'; '.join(reasons)}) ({counts}); {n_cert} seeds certified {CERT_MARK}."
    )


def unknown_box_segments(cert: Certificate | None, perimeter: float, scale: float = 1.0) -> FloatArray:
    """Outline segments (k, 2, 3) of the certificate's unknown boxes on the C-space square,
    each split at the torus seams (``s_hi`` may pass L) and drawn at least
    ``UNKNOWN_MIN_BOX * scale`` wide (drawing only: the status line and the JSON hold the true
    boxes); an empty (1, 2, 3) when there are none."""
    if cert is None:
        return nd.empty_segments()
    L = perimeter
    segs = []
    for b in cert.boxes:
        if b.status != "unknown":
            continue
        for lo1, hi1 in _wrapped(b.s[0], L):
            for lo2, hi2 in _wrapped(b.s[1], L):
                a = s_to_cspace(np.array([[lo1, lo2], [hi1, hi2]]), L)
                x0, x1, _ = enlarged_span(float(a[0, 0]), float(a[1, 0]), UNKNOWN_MIN_BOX * scale)
                y0, y1, _ = enlarged_span(float(a[0, 1]), float(a[1, 1]), UNKNOWN_MIN_BOX * scale)
                rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
                segs.append(nd.segments3(rect, Z_SELECTION + 0.002, closed=True))
    return np.concatenate(segs) if segs else nd.empty_segments()


def _wrapped(span: FloatArray, L: float) -> list[tuple[float, float]]:
    """An arc-length interval [lo, hi] (lo in [0, L), hi may pass L) as pieces inside [0, L]."""
    lo, hi = float(span[0]), float(span[1])
    lo, hi = lo - L * np.floor(lo / L), hi - L * np.floor(lo / L)
    if hi <= L:
        return [(lo, hi)]
    return [(lo, L), (0.0, min(hi - L, L))]


@dataclasses.dataclass
class _Job:
    """One click's run: the result it certifies, whether it was superseded."""

    res: Any
    systems: tuple[str, ...]
    started: float
    cancelled: threading.Event = dataclasses.field(default_factory=threading.Event)


class CertifyLane:
    """The Certify button, its progress and its result for one client (see the module docstring).

    Parameters
    ----------
    ctx : the client's context (its latest ``result``, ``notify``, ``request_analysis``, client).
    folder : the panel folder to build the controls in (the seed table's).
    use_process : run the certificate in a helper process (default: as app.compute does);
        False runs it on the lane's thread (cancelled between systems only).
    """

    def __init__(self, ctx: Any, folder: Any, use_process: bool | None = None) -> None:
        from app import compute

        self.ctx = ctx
        self.use_process = compute.USE_PROCESS if use_process is None else use_process
        self._lock = threading.Lock()
        self._job: _Job | None = None
        self._thread: threading.Thread | None = None
        self._helper: Helper | None = None
        self.cert: Certificate | None = None  # the finished certificate of ``cert_res``
        self.cert_res: Any = None
        self._drawn: Any = None
        self._about: Contour | None = None  # the contour of the last run, its status line's subject
        gui = ctx.client.gui
        with folder:
            self.systems = gui.add_dropdown("Certify", tuple(SYSTEM_CHOICES), initial_value=next(iter(SYSTEM_CHOICES)))
            self.button = gui.add_button(
                "Certify seed list",
                hint="Prove in ball arithmetic where every root of the seed systems lies "
                "(seconds; it runs in the background)",
            )
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status = gui.add_markdown("")
        self.button.on_click(ctx.guard(self._on_click))

    # ------------------------------------------------------------------ the button
    def _on_click(self, _: Any) -> None:
        res = self.ctx.result
        if res is None or res.analysis is None:
            self._set_status("_No analysis yet: certify once the seeds are shown._")
            return
        self.start(res, SYSTEM_CHOICES[str(self.systems.value)])

    def start(self, res: Any, systems: tuple[str, ...]) -> None:
        """Certify ``res`` (a :class:`app.compute.Result`) for ``systems`` on the lane's thread,
        superseding a run in progress."""
        self.cancel()
        job = _Job(res, tuple(systems), time.perf_counter())
        with self._lock:
            self._job, self._about = job, res.contour
            self.cert, self.cert_res = None, None
        self._draw()
        self._set_progress(0.0, True)
        self._set_status(f"_Certifying type {', '.join(job.systems)}…_")
        self.ctx.request_analysis()  # the seed table drops its marks
        t = threading.Thread(target=self._run, args=(job,), name=f"certify-{self.ctx.client.client_id}", daemon=True)
        self._thread = t
        t.start()

    def cancel(self) -> None:
        """Stop a run in progress (its helper process is stopped at once)."""
        with self._lock:
            job, self._job = self._job, None
            helper = self._helper if job is not None else None
            if helper is not None:
                self._helper = None
        if job is None:
            return
        job.cancelled.set()
        if helper is not None:
            helper.stop(wait=0.0)
        self._set_progress(0.0, False)

    def note_result(self, res: Any) -> None:
        """The analysis lane published ``res``: a new contour supersedes the run and clears the
        certificate, its marks and its boxes (another grid of the same contour keeps them)."""
        with self._lock:
            about, running, had = self._about, self._job is not None, self.cert is not None
        if about is None or about is res.contour:
            self._draw()  # at the C-space's mark scale (a zoom asks for an analysis pass)
            return
        self.cancel()
        with self._lock:
            self.cert, self.cert_res, self._about = None, None, None
        self._draw()
        # a refusal's or a failure's line is about the old contour too: it goes
        self._set_status("_Certificate cleared: the contour changed._" if running or had else "")

    def wait(self, timeout: float = 60.0) -> bool:
        """Block until the current run ends (tests)."""
        t = self._thread
        if t is not None:
            t.join(timeout)
            return not t.is_alive()
        return True

    def close(self) -> None:
        self.cancel()
        with self._lock:
            helper, self._helper = self._helper, None
        if helper is not None:
            helper.stop(wait=0.0)

    # ------------------------------------------------------------------ the run
    def _run(self, job: _Job) -> None:
        res = job.res
        c: Contour = res.contour
        points = c.pieces if c.is_piecewise else c.control_points
        degree = 0 if c.is_piecewise else c.degree
        seeds = [(str(sd.type), (float(sd.grasp.u[0]), float(sd.grasp.u[1]))) for sd in res.seeds]
        parts: list[Certificate] = []
        ended = threading.Event()
        threading.Thread(target=self._tick, args=(job, parts, ended), name="certify-tick", daemon=True).start()
        try:
            for k, system in enumerate(job.systems):
                if job.cancelled.is_set():
                    return
                parts.append(self._call(job, points, degree, seeds, system))
                if k + 1 < len(job.systems) and not job.cancelled.is_set():
                    self._set_progress(100.0 * (k + 1) / len(job.systems), True)
                    self._set_status(_running_text(job, parts))
        except ContourError as exc:
            if job.cancelled.is_set():
                return
            self._finish(job, None)
            self._set_status(f"_Not certified: {exc}_")
            self.ctx.notify("Cannot certify this contour", str(exc), color="yellow", key="certify", every=1.0)
            return
        except HelperDiedError:
            if job.cancelled.is_set():
                return  # superseded: its process was stopped
            self._finish(job, None)
            self._set_status("_Certification stopped: its process exited._")
            return
        except Exception as exc:
            if job.cancelled.is_set():
                return
            self._finish(job, None)
            self._set_status(f"_Certification failed: {type(exc).__name__}: {exc}_")
            self.ctx.report("certify", exc)
            return
        finally:
            ended.set()
        cert = combine(parts)
        if self._finish(job, cert):
            self._set_status(status_text(cert, time.perf_counter() - job.started))
            self._draw()
            self.ctx.request_analysis()  # the seed table's marks

    def _tick(self, job: _Job, parts: list[Certificate], ended: threading.Event) -> None:
        """Every second of a run: the progress line with the time so far (a system gives no
        progress of its own until it ends)."""
        while not ended.wait(1.0):
            with self._lock:  # held while writing: the final status cannot come before this one
                if self._job is not job or job.cancelled.is_set():
                    return
                self._set_status(_running_text(job, list(parts)))

    def _call(self, job: _Job, points: Any, degree: int, seeds: Any, system: str) -> Certificate:
        if not self.use_process:
            return _remote_certify(points, degree, seeds, system)
        with self._lock:
            if job.cancelled.is_set():
                raise HelperDiedError("superseded")
            helper = self._helper
            if helper is None or not helper.alive:
                helper = self._helper = Helper(initializer=_warm_certify, name="grasp-explorer-certify")
        return helper.call(_remote_certify, points, degree, seeds, system, timeout=3600.0)

    def _finish(self, job: _Job, cert: Certificate | None) -> bool:
        """End ``job`` with ``cert``; False if it was superseded meanwhile."""
        with self._lock:
            if self._job is not job or job.cancelled.is_set():
                return False
            self._job = None
            self.cert, self.cert_res = cert, (job.res if cert is not None else None)
        self._set_progress(100.0, False)
        return True

    # ------------------------------------------------------------------ what the views show
    @property
    def running(self) -> bool:
        with self._lock:
            return self._job is not None

    def certified_ranks(self, res: Any) -> frozenset[int]:
        """Ranks of the seeds of ``res`` that sit in a unique box of the certificate: its own
        seeds by index, or (another grid of the same contour) the seeds of the same type within
        1e-9 in u of a certified one."""
        with self._lock:
            cert, cres = self.cert, self.cert_res
        if cert is None or cres is None or cres.contour is not res.contour:
            return frozenset()
        held = cert.certified_seeds
        if cres is res:
            return frozenset(int(res.seeds[i].rank) for i in held)
        out = set()
        for i in held:
            a = cres.seeds[i]
            for sd in res.seeds:
                if sd.type == a.type and _same_u(np.asarray(sd.grasp.u), np.asarray(a.grasp.u)):
                    out.add(int(sd.rank))
        return frozenset(out)

    def with_certificate(self, data: bytes, res: Any) -> bytes:
        """The analysis JSON export ``data`` of ``res`` with the finished certificate added as its
        ``"certificate"`` (issue 27's object, as ``graspcore analyze --certify --json`` writes it,
        so ``graspcore verify-certificate`` re-checks the file), when the certificate is of the
        same contour and seeds (its seed indices are theirs); else ``data`` unchanged."""
        with self._lock:
            cert, cres = self.cert, self.cert_res
        if cert is None or cres is None or not _same_seeds(cres, res):
            return data
        import json

        d = json.loads(data)
        d["certificate"] = cert.to_dict()
        return (json.dumps(d, indent=2, allow_nan=False) + "\n").encode()

    def mark(self, label: str, sd: Any, ranks: frozenset[int]) -> str:
        """A seed-table label with ``✓`` after its rank (``#3 ✓  type 1 …``) when the seed is in
        ``ranks`` (:meth:`certified_ranks`); the rank stays the label's first word."""
        if int(sd.rank) not in ranks:
            return label
        head, sep, tail = label.partition(" ")
        return f"{head} {CERT_MARK}{sep}{tail}"

    def _draw(self) -> None:
        """Outline the unknown boxes on the C-space (or hide them)."""
        with self._lock:
            cert, res = self.cert, self.cert_res
        scale = float(getattr(getattr(self.ctx, "cspace", None), "mark_scale", 1.0))  # a zoomed view's
        key = (id(cert), None if res is None else res.contour.perimeter, scale)
        if key == self._drawn:
            return
        self._drawn = key
        show = cert is not None and res is not None and any(b.status == "unknown" for b in cert.boxes)
        segs = unknown_box_segments(cert, res.contour.perimeter, scale) if show and res is not None else None
        try:
            self.ctx.client.scene.add_line_segments(
                NODE,
                nd.empty_segments() if segs is None else segs,
                UNKNOWN_RGB,
                thickness=0.006 * scale,
                visible=show,
            )
        except Exception:  # a closed client: nothing to draw on
            log.debug("could not draw the unknown boxes", exc_info=True)

    def _set_status(self, text: str) -> None:
        if self.status.content != text:
            self.status.content = text

    def _set_progress(self, value: float, visible: bool) -> None:
        self.progress.value = float(value)
        self.progress.visible = visible


def _running_text(job: _Job, parts: Sequence[Certificate]) -> str:
    """The progress line: the systems done (their leaves), the one running, the time so far."""
    done = "".join(f"type {p.systems[0]}: {p.leaves} leaves, {p.unknown} unknown; " for p in parts)
    left = job.systems[len(parts) :]
    now = f"type {left[0]} running" if left else "finishing"
    return f"_Certifying… {done}{now} ({time.perf_counter() - job.started:.0f} s)_"


def _same_seeds(a: Any, b: Any) -> bool:
    """Results ``a`` and ``b`` are of one contour with the same seeds in the same order."""
    if a is b:
        return True
    if a.contour is not b.contour or len(a.seeds) != len(b.seeds):
        return False
    return all(
        x.type == y.type and np.array_equal(np.asarray(x.grasp.u), np.asarray(y.grasp.u))
        for x, y in zip(a.seeds, b.seeds, strict=True)
    )


def _same_u(a: FloatArray, b: FloatArray) -> bool:
    d = np.abs(np.remainder(a - b + 0.5, 1.0) - 0.5)
    e = np.abs(np.remainder(a - b[::-1] + 0.5, 1.0) - 0.5)
    return bool(np.all(d < 1e-9) or np.all(e < 1e-9))
