"""The catalogue run on Dask: parts × designs, batched into tasks, resumable, exactly once.

No filesystem is shared with the workers. The client finds the parts lazily and reads each
once (its SHA-256 is the content's address: a part whose (content, design, settings) rows
are already in the results is skipped, looked up among 8-byte digests of the done rows),
ships the bytes with a task of a few parts, or only the URL and hash of a part given as an
fsspec URL (the worker reads it and checks the hash), and writes the rows the task sends
back as one Parquet file (:mod:`graspcore.batch.store`; the results may be any fsspec URL).
With ``worker_writes`` the workers write those files themselves, staged, and the client
commits each. Tasks are submitted as the cluster drains them, a bounded window at a time,
and the client keeps no list of parts and no rows, so its memory does not grow with the
catalogue (16 bytes a row of digests). Before the first task every worker is probed
(graspcore's version, schema and source hash, its compiled kernels, the physics for
``--simulate``, the results folder for ``worker_writes``): a cluster that cannot do the run
stops it in one line. Dask reschedules the tasks of a worker that dies; a task that keeps
killing workers is split into single parts, and a single part that still does becomes an
error row, so the batch always finishes with every row. At the end the folder is compacted
to one row per (part, design) and the report is drawn.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import math
import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

from graspcore.batch import store
from graspcore.batch.discover import PartRef, iter_parts
from graspcore.batch.rows import COLUMN_NAMES, COLUMNS, Row, load_simulator, one_line, part_rows
from graspcore.batch.spec import DesignSpec
from graspcore.errors import ContourError
from graspcore.heal import DEFAULT_HEAL, check_heal_tol

# Rows' meaning changes with this: a new value redoes every part.
# 2: thin fingers analysed on the offset, contact columns, families over their extent;
# 3: ε, p_hold, ICR half-width, the reachable fc fraction, σ_s and σ_μ per design
# 4: a design's scene: n_blocked, best_reachable_blocked_by
SCHEMA_VERSION = 4
MAX_PARTS_PER_TASK = 25
TASKS_PER_WORKER = 4
# tasks in flight per worker: one running, the next ones queued so that no worker waits
WINDOW_PER_WORKER = 3
# stop when this many parts in a row failed inside the workers and none has succeeded yet
FAIL_FAST_PARTS = 20
# Dask keeps the last N messages of every comm stream for debugging (default 1000). A batch's
# task messages carry their parts' bytes (up to MAX_PARTS_PER_TASK parts each), so at the
# default those logs held ~2 part records per part done in a 10⁵-part run and could reach
# ~1 GB with 40 kB parts; a short log keeps the client's memory at its bookkeeping's.
DASK_LOG_LENGTH = 20


@dataclass(frozen=True)
class Settings:
    """What else besides the part and the design decides a row."""

    grid: int = 256
    simulate: bool = False
    heal: float = DEFAULT_HEAL  # tessellation healing when a part is read, metres

    @property
    def sha256(self) -> str:
        # healing changes what a tessellated part is, so rows stored before it (or at another
        # tolerance) are redone
        doc = {"grid": self.grid, "simulate": self.simulate, "schema": SCHEMA_VERSION, "heal": self.heal}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Task:
    """A batch of parts against some designs: the parts' bytes travel with it, or their URLs.

    ``data[i]`` is the content of ``parts[i]`` as the client read it (``parts[i].sha256`` its
    hash), or None for a part given as an fsspec URL: the worker reads ``parts[i].path``
    itself and checks the bytes against ``parts[i].sha256``. The worker never opens a path
    of the client's. With ``out`` (``--worker-writes``) the worker writes the rows itself, to a
    hidden staging file under that URL, which the client then commits.
    """

    key: str
    parts: tuple[PartRef, ...]
    designs: tuple[DesignSpec, ...]
    settings: Settings
    data: tuple[bytes | None, ...] = ()
    out: str | None = None


@dataclass(frozen=True)
class Staged:
    """What a task that wrote its own rows (``--worker-writes``) sends back instead of them:
    the staging file to commit and the internal errors among its rows (for fail-fast)."""

    path: str
    internal: tuple[str, ...]


@dataclass(frozen=True)
class TaskDone:
    """What a task sends back: counts, timing and the worker's memory, never the rows.

    ``seconds`` is the task's wall time on the worker, ``cpu_seconds`` its process CPU time
    (the two differ on a shared machine), ``write_seconds`` the Parquet write.
    """

    key: str
    n_parts: int
    n_rows: int
    n_errors: int
    seconds: float
    rss: int
    pid: int
    skipped: bool = False
    cpu_seconds: float = 0.0
    write_seconds: float = 0.0


@dataclass
class BatchSummary:
    """The outcome of :func:`run_batch`."""

    out: str
    n_parts: int
    n_designs: int
    n_skipped: int
    n_rows: int
    n_errors: int
    seconds: float
    cluster_seconds: float
    dashboard: str | None
    n_workers: int
    dropped: int = 0
    tasks: list[TaskDone] = field(default_factory=list)
    report: str | None = None

    @property
    def parts_per_second(self) -> float:
        done = self.n_parts - self.n_skipped
        return done / self.seconds if self.seconds > 0 else math.nan


def task_key(parts: tuple[PartRef, ...], designs: tuple[DesignSpec, ...], settings: Settings) -> str:
    """Deterministic: the same parts (and content), designs and settings give the same key."""
    doc = {
        "parts": [[p.part, p.sha256] for p in parts],
        "designs": [[d.name, d.sha256] for d in designs],
        "settings": settings.sha256,
    }
    return hashlib.sha256(json.dumps(doc).encode()).hexdigest()[:32]


def _rss() -> int:
    try:
        import psutil

        return int(psutil.Process().memory_info().rss)
    except Exception:
        return 0


def run_task(task: Task) -> tuple[TaskDone, list[Row] | Staged]:
    """Worker side: analyse the task's parts; the rows go back to the client, or with
    ``task.out`` to a staging file there (the client commits it)."""
    t0, c0 = time.perf_counter(), time.process_time()
    sim = load_simulator() if task.settings.simulate else None
    rows: list[Row] = []
    st = task.settings
    for p, data in zip(task.parts, task.data, strict=True):
        if data is None:
            data, why = _worker_read(p)
            if data is None:
                rows.extend(_part_error_rows(p, task, why))
                continue
        rows.extend(part_rows(p.part, p.path, task.designs, st.sha256, st.grid, sim, st.heal, data=data))
    errors = sum(1 for r in rows if r["error"] is not None)
    t1 = time.perf_counter()
    result: list[Row] | Staged = rows
    if task.out is not None:
        internal = tuple(str(r["error"]) for r in rows if _internal(r["error"]))
        result = Staged(store.stage_rows(task.out, task.key, rows), internal)
    done = TaskDone(
        task.key, len(task.parts), len(rows), errors, time.perf_counter() - t0, _rss(), os.getpid(),
        cpu_seconds=time.process_time() - c0, write_seconds=time.perf_counter() - t1 if task.out else 0.0,
    )  # fmt: skip
    return done, result


def _worker_read(p: PartRef) -> tuple[bytes | None, str]:
    """A URL part's bytes as the worker reads them, checked against the client's hash."""
    from graspcore.batch.discover import open_part
    from graspcore.formats import MAX_UPLOAD_BYTES

    try:
        with open_part(p.path) as fh:
            data = fh.read(MAX_UPLOAD_BYTES + 1)
    except Exception as exc:
        return None, f"{store.WORKER_READ} {p.path} ({one_line(exc)})"
    sha = hashlib.sha256(data).hexdigest()
    if sha != p.sha256:
        return None, (
            f"{store.WORKER_READ} {p.path} as the client did: it changed in between (SHA-256 {sha[:12]}... on "
            f"the worker, {str(p.sha256)[:12]}... on the client)"
        )
    return data, ""


def schema_sha256() -> str:
    """What a row is: the columns and :data:`SCHEMA_VERSION` (client and workers must agree)."""
    doc = {"columns": COLUMNS, "schema": SCHEMA_VERSION}
    return hashlib.sha256(json.dumps(doc).encode()).hexdigest()[:16]


def source_sha256() -> str:
    """Hash of graspcore's sources (``*.py``, ``*.pyx``): the same code on client and workers."""
    import pathlib

    import graspcore

    root = pathlib.Path(graspcore.__file__).parent
    h = hashlib.sha256()
    for f in sorted([*root.rglob("*.py"), *root.rglob("*.pyx")]):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("grasp-explorer")
    except PackageNotFoundError:
        return "not installed"


def worker_probe(simulate: bool = False) -> dict[str, str]:
    """What a worker can do (run there by :func:`check_workers`, and on the client to compare).

    Returns
    -------
    ``version``, ``schema`` and ``source`` (see :func:`schema_sha256`, :func:`source_sha256`),
    ``python``, and ``missing``: "" or the one-line reason the analysis (or, with
    ``simulate``, the physics) cannot run there.
    """
    import platform

    missing = ""
    try:
        import importlib

        importlib.import_module("graspcore._kernels_c")  # the compiled kernels every analysis needs
        importlib.import_module("graspcore.analysis")

        if simulate:
            load_simulator()
    except Exception as exc:
        missing = one_line(exc)
    return {
        "version": _version(),
        "schema": schema_sha256(),
        "source": source_sha256(),
        "python": platform.python_version(),
        "missing": missing,
    }


def check_workers(client: Any, simulate: bool = False) -> int:
    """Probe every worker before the run; returns the number of workers.

    Raises
    ------
    ContourError
        One line: no workers, a worker that cannot import graspcore or lacks what the run
        needs, or graspcore (version, row schema or sources) differing from the client's.
    """
    try:
        infos: dict[str, Any] = client.run(worker_probe, simulate)
    except Exception as exc:
        raise ContourError(
            f"the Dask workers cannot run graspcore ({one_line(exc)}): install the client's graspcore "
            "(and its dependencies) on every worker"
        ) from exc
    if not infos:
        raise ContourError("the Dask scheduler has no workers: start some (dask worker ADDRESS) and run again")
    mine = worker_probe(False)
    for addr, info in sorted(infos.items()):
        if info["missing"]:
            raise ContourError(f"the Dask worker {addr} cannot do this run: {info['missing']}")
        for k, what in (("version", "version"), ("schema", "row schema"), ("source", "sources")):
            if info[k] != mine[k]:
                raise ContourError(
                    f"the Dask worker {addr} runs another graspcore than the client ({what} {info[k]} there, "
                    f"{mine[k]} here): install the same graspcore on the client and every worker"
                )
    return len(infos)


def check_workers_write(client: Any, out: str) -> None:
    """For ``--worker-writes``: every worker must reach the client's ``out`` and write there.

    The client leaves a token file in ``out``; each worker must read the same token there
    (the same storage, not a folder of the same name on its own disk) and write a file of
    its own.

    Raises
    ------
    ContourError
        One line naming the first worker that cannot, and why.
    """
    import uuid

    fs, root = store.fs_of(out)
    token = uuid.uuid4().hex
    marker = f"{root}/.probe-client-{token[:12]}"
    with fs.open(marker, "w") as fh:
        fh.write(token)
    try:
        answers = client.run(_worker_write_probe, out, marker, token)
    finally:
        fs.rm(marker)
    for addr, why in sorted(answers.items()):
        if why:
            raise ContourError(f"the Dask worker {addr} cannot write the results to {out} (--worker-writes): {why}")


def _worker_write_probe(out: str, marker: str, token: str) -> str:
    """On a worker: "" if it sees the client's token in ``out`` and can write there."""
    try:
        fs, _ = store.fs_of(out)
        with fs.open(marker, "r") as fh:
            seen = fh.read()
    except Exception as exc:
        return f"the client's files there are not there for the worker ({one_line(exc)})"
    if seen != token:
        return "the worker sees another folder under that name"
    return store.probe_writable(out)


def _error_rows(task: Task, message: str) -> list[Row]:
    rows = []
    for p in task.parts:
        rows.extend(_part_error_rows(p, task, message))
    return rows


def _part_error_rows(p: PartRef, task: Task, message: str) -> list[Row]:
    rows = []
    for d in task.designs:
        row: Row = dict.fromkeys(COLUMN_NAMES)
        row.update(
            part=p.part,
            design=d.name,
            content_sha256=p.sha256,
            design_sha256=d.sha256,
            settings=task.settings.sha256,
            grid=task.settings.grid,
            mu=d.mu,
            finger=d.finger,
            error=message,
        )
        rows.append(row)
    return rows


def _read(path: str) -> bytes | None:
    """The part's bytes as the client reads them (a path or a URL), None if it cannot (the
    error row says why)."""
    from graspcore.batch.discover import open_part
    from graspcore.formats import MAX_UPLOAD_BYTES

    try:
        with open_part(path) as fh:
            return bytes(fh.read(MAX_UPLOAD_BYTES + 1))
    except Exception:
        return None


def task_size(n_parts: int, n_workers: int) -> int:
    """Parts per task: about :data:`TASKS_PER_WORKER` tasks per worker, at most
    :data:`MAX_PARTS_PER_TASK`."""
    return max(1, min(MAX_PARTS_PER_TASK, math.ceil(n_parts / max(1, n_workers * TASKS_PER_WORKER))))


# rows of parts the client cannot read, written a fragment of this many at a time
UNREADABLE_ROWS = 1000


@dataclass
class _Plan:
    """The client's running account of the parts (filled as they are read): counts, each
    row's current version as digests (:class:`~graspcore.batch.store.Current`, 16 bytes a
    row) and the error rows of unreadable parts not yet written (fewer than
    :data:`UNREADABLE_ROWS`)."""

    out: str = ""
    skipped: int = 0
    n_unreadable: int = 0
    unreadable: list[Row] = field(default_factory=list)
    current: store.Current = field(default_factory=store.Current)

    def flush_unreadable(self, designs: tuple[DesignSpec, ...], settings: Settings) -> None:
        if not self.unreadable:
            return
        parts = tuple(PartRef(r["part"], "", None) for r in self.unreadable[:: len(designs)])
        store.write_rows(self.out, f"unreadable-{task_key(parts, designs, settings)}", self.unreadable)
        self.n_unreadable += len(self.unreadable)
        self.unreadable = []


def stream_tasks(
    parts: Iterator[str], designs: tuple[DesignSpec, ...], settings: Settings, done: Any, size: int,
    account: _Plan,
) -> Iterator[Task]:  # fmt: skip
    """Tasks for everything not yet done, each part read once, as the caller asks for them.

    A part (a path, or an fsspec URL that the workers will read) is read, hashed, checked
    against ``done`` (a sorted uint64 array of :func:`~graspcore.batch.store.row_digest`) and
    buffered with the parts that need the same designs; a full buffer becomes a task. Only a
    local part's bytes are kept to travel. ``account`` collects the skipped parts, the error
    rows of unreadable parts (written in fragments) and each row's current version.
    """
    from graspcore.batch.discover import is_url, ref_path

    by_need: dict[tuple[str, ...], list[tuple[PartRef, bytes | None]]] = {}
    by_name = {d.name: d for d in designs}

    def flush(need: tuple[str, ...]) -> Task:
        chunk = by_need.pop(need)
        refs = tuple(p for p, _ in chunk)
        ds = tuple(by_name[n] for n in need)
        return Task(task_key(refs, ds, settings), refs, ds, settings, tuple(b for _, b in chunk))

    for part in parts:
        path = ref_path(part)
        data = _read(path)
        sha = hashlib.sha256(data).hexdigest() if data is not None else None
        ref = PartRef(part, path, sha)
        for d in designs:
            account.current.add(part, d.name, sha, d.sha256, settings.sha256)
        if data is None:
            account.unreadable.extend(part_rows(part, path, designs, settings.sha256, settings.grid))
            if len(account.unreadable) >= UNREADABLE_ROWS:
                account.flush_unreadable(designs, settings)
            continue
        need = tuple(
            d.name for d in designs
            if not store.contains(done, store.row_digest(part, d.name, sha, d.sha256, settings.sha256))
        )  # fmt: skip
        if not need:
            account.skipped += 1
            continue
        by_need.setdefault(need, []).append((ref, None if is_url(part) else data))
        if len(by_need[need]) >= size:
            yield flush(need)
    for need in list(by_need):
        yield flush(need)


def _dashboard(client: Any) -> str | None:
    try:
        if "dashboard" not in client.scheduler_info().get("services", {}):
            return None
        return str(client.dashboard_link)
    except Exception:
        return None


def _bokeh_note() -> str:
    """Dask serves its dashboard's plots only with bokeh; without it the page says so."""
    import importlib.util

    return "" if importlib.util.find_spec("bokeh") else " (its plots need bokeh, which is not installed)"


@contextlib.contextmanager
def _unset_env(name: str, dask_env: dict[str, Any]) -> Iterator[None]:
    """Without ``name`` in this process's environment while workers spawn, if it holds Dask's own
    value: a Nanny writes its pre-spawn variables into its parent's ``os.environ`` for good, so an
    earlier cluster of this process would hand it to ours (a value the user chose is kept)."""
    had = os.environ.get(name)
    drop = had is not None and name in dask_env and str(dask_env[name]) == had
    if drop:
        del os.environ[name]
    try:
        yield
    finally:
        if drop and had is not None:
            os.environ[name] = had


def start_client(scheduler: str | None, workers: int | None) -> tuple[Any, Any, int]:
    """A Dask client: on ``scheduler`` if given, else on a new loopback LocalCluster with
    ``workers`` single-threaded worker processes (default: one per core).

    Returns (client, cluster or None, number of workers).
    """
    import dask.config
    from distributed import Client, LocalCluster

    # a comm's message log is sized when it opens: the setting must hold while they connect
    short_logs = {"distributed.admin.low-level-log-length": DASK_LOG_LENGTH}
    if scheduler:
        try:
            with dask.config.set(short_logs):
                client = Client(scheduler, timeout="10s")
        except Exception as exc:
            raise ContourError(f"cannot connect to the Dask scheduler at {scheduler}: {one_line(exc)}") from exc
        n = len(client.scheduler_info().get("workers", {}))
        if workers:
            client.wait_for_workers(workers, timeout=60)
            n = max(n, workers)
        return client, None, max(n, 1)
    n = workers or os.cpu_count() or 1
    # our own workers run without Dask's statistical profiler, whose history (1000 cycles) grew
    # each worker by ~100 MiB over a 10⁵-part run; the workers take the config as they start.
    # Nor with Dask's MALLOC_TRIM_THRESHOLD_: setting it turns off glibc's dynamic mmap
    # threshold, so every numpy temporary above 128 KiB (a 256² grid is 512 KiB) is mapped and
    # unmapped afresh, page faults included: a task of 20 parts cost 6.8 s of worker CPU
    # against 4.4 s in a plain process
    dask_env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    environ = {k: v for k, v in dask_env.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    own = {"distributed.worker.profile.enabled": False, "distributed.nanny.pre-spawn-environ": environ}
    with dask.config.set({**short_logs, **own}), _unset_env("MALLOC_TRIM_THRESHOLD_", dask_env):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",  # any free port: the machine may run other clusters
            # a task's failure is handled (and reported as an error row) here, not logged by workers
            silence_logs=logging.CRITICAL,
        )
        return Client(cluster), cluster, n


class _Progress:
    """Parts done / total, rate and ETA: a live bar on a terminal, a line every few seconds elsewhere.

    Parts found already done count towards the total but not the rate (they cost a read).
    """

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.skipped, self.t0 = total, 0, 0, time.perf_counter()
        self.enabled = enabled
        self._last = 0.0
        self._bar: Any = None
        if enabled and sys.stderr.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self._bar = Progress(
                TextColumn("parts"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
                TextColumn("ETA"), TimeRemainingColumn(), transient=False,
            )  # fmt: skip
            self._bar.start()
            self._id = self._bar.add_task("parts", total=total, rate="")

    def advance(self, n: int, skipped: int = 0) -> None:
        self.done += n
        self.skipped = skipped
        if not self.enabled:
            return
        dt = time.perf_counter() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        finished = self.done + self.skipped
        if self._bar is not None:
            self._bar.update(self._id, completed=finished, rate=f"{rate:.1f} parts/s")
        elif dt - self._last >= 5.0 or (finished >= self.total and self._last != math.inf):
            self._last = math.inf if finished >= self.total else dt  # the last line once
            eta = (self.total - finished) / rate if rate > 0 else math.inf
            skip = f" ({self.skipped} already done)" if self.skipped else ""
            print(
                f"parts {finished}/{self.total}{skip}, {rate:.1f} parts/s, ETA {eta:.0f} s", file=sys.stderr, flush=True
            )

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def run_batch(
    parts: list[str],
    designs: tuple[DesignSpec, ...],
    out: str,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    grid: int = 256,
    simulate: bool = False,
    heal: float = DEFAULT_HEAL,
    progress: bool = True,
    report: bool = True,
    client: Any = None,
    on_start: Callable[[Any], None] | None = None,
    worker_writes: bool = False,
) -> BatchSummary:
    """Run every part against every design into the Parquet dataset ``out``.

    Parameters
    ----------
    parts : files, folders, globs, fsspec URLs (of files, folders or globs) and ``@FILE``
        catalogues (:func:`graspcore.batch.discover.iter_parts`), found lazily. The client
        reads every part once to hash it; a local part's bytes travel with its task, a URL
        part is read again by the worker (which checks the hash).
    designs : the gripper designs.
    out : results folder or fsspec URL (created), written by the client only.
    scheduler : address of an existing Dask scheduler; None starts a LocalCluster.
    workers : worker processes of the LocalCluster (default one per core), or workers to wait for.
    grid : C-space grid of the analysis.
    simulate : also run the physics check at each design's best reachable grasp.
    heal : tessellation healing tolerance when a part is read, metres (0: as drawn).
    progress : print progress to stderr.
    report : draw the report under ``out/_report``.
    client : an existing ``distributed.Client`` to use instead (not closed here).
    on_start : called with the client once the first tasks are submitted (tests use it to kill
        a worker).
    worker_writes : the workers write their rows to ``out`` themselves (staged under hidden
        names; the client commits each task's file when the task is done), so the rows do not
        travel through the client. Every worker must be able to write ``out`` (checked first).

    Returns
    -------
    A :class:`BatchSummary`.

    Raises
    ------
    ContourError
        One line, before any task runs: bad settings, ``out`` not writable, no scheduler, or
        workers that cannot do the run (:func:`check_workers`); or during the run, when the
        first :data:`FAIL_FAST_PARTS` parts all fail inside the workers.
    """
    if not 8 <= grid <= 2048:
        raise ContourError("--grid must be between 8 and 2048")
    if simulate:
        load_simulator()  # fail now, in one line, not once per part
    t_start = time.perf_counter()
    settings = Settings(grid=grid, simulate=simulate, heal=check_heal_tol(heal))
    store.check_writable(out)
    store.remove_stale_temps(out)
    store.finish_merges(out)  # a merge that a killed client left half done
    store.write_designs(out, designs)
    n_parts = sum(1 for _ in iter_parts(parts))  # a counting pass: nothing is kept
    cluster = None
    own = client is None
    if own:
        client, cluster, n_workers = start_client(scheduler, workers)
    try:
        n_workers = check_workers(client, simulate)
        if worker_writes:
            check_workers_write(client, out)
        t_cluster = time.perf_counter() - t_start
        dashboard = _dashboard(client)
        if progress:
            where = f"dashboard {dashboard}{_bokeh_note()}" if dashboard else "no dashboard"
            print(f"graspcore batch: {n_workers} worker{'s' * (n_workers != 1)}, {where}", file=sys.stderr, flush=True)
        account = _Plan(out=out)
        done = store.done_digests(out)
        tasks = stream_tasks(iter_parts(parts), designs, settings, done, task_size(n_parts, n_workers), account)
        del done  # the stream holds it; dropped with the stream
        if worker_writes:
            tasks = (replace(t, out=out) for t in tasks)
        summary = BatchSummary(
            out=out, n_parts=n_parts, n_designs=len(designs), n_skipped=0, n_rows=0, n_errors=0,
            seconds=0.0, cluster_seconds=t_cluster, dashboard=dashboard, n_workers=n_workers,
        )  # fmt: skip
        bar = _Progress(n_parts, progress)
        try:
            _execute(client, out, tasks, account, summary, bar, WINDOW_PER_WORKER * n_workers, on_start)
        finally:
            bar.close()
            if worker_writes:
                store.remove_stale_temps(out)  # staged by a task that ran twice: never committed
        summary.n_skipped = account.skipped
        account.flush_unreadable(designs, settings)
        summary.n_rows += account.n_unreadable
        summary.n_errors += account.n_unreadable
        summary.dropped, _ = store.compact(out, account.current)
        summary.seconds = time.perf_counter() - t_start
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    if report:
        from graspcore.batch.report import write_report

        summary.report = write_report(out, [d.name for d in designs], settings.sha256)
    return summary


def _execute(
    client: Any, out: str, tasks: Iterator[Task], account: _Plan, summary: BatchSummary, bar: _Progress,
    window: int, on_start: Any,
) -> None:  # fmt: skip
    """Keep ``window`` tasks in flight, write each one's rows as it comes back."""
    from distributed import as_completed

    pending = as_completed(loop=client.loop)
    by_key: dict[str, Task] = {}

    def submit(task: Task) -> None:
        k = f"graspcore-batch-{task.key}"
        by_key[k] = task
        pending.add(client.submit(run_task, task, key=k, pure=False))

    def refill() -> None:
        while pending.count() < window:
            task = next(tasks, None)
            if task is None:
                return
            submit(task)

    refill()
    if on_start is not None:
        on_start(client)
    ok_rows = failed_parts = 0
    first_failure = ""
    for fut in pending:
        task = by_key.pop(fut.key)
        try:
            done, result = fut.result()
        except Exception as exc:
            fut.release()
            if len(task.parts) > 1:
                # isolate the part that kills workers: the others then finish normally
                for p, data in zip(task.parts, task.data, strict=True):
                    submit(replace(task, key=task_key((p,), task.designs, task.settings), parts=(p,), data=(data,)))
                continue
            msg = f"the worker analysing this part failed ({one_line(exc)})"
            result = _error_rows(task, msg)
            done = TaskDone(task.key, 1, len(result), len(result), 0.0, 0, os.getpid())
        t0 = time.perf_counter()
        if isinstance(result, Staged):
            # the worker wrote the rows: they count from this rename on
            store.commit(out, result.path, task.key)
            internal = list(result.internal)
        else:
            store.write_rows(out, task.key, result)
            internal = [str(r["error"]) for r in result if _internal(r["error"])]
            done = replace(done, write_seconds=time.perf_counter() - t0)
        summary.tasks.append(done)
        summary.n_rows += done.n_rows
        summary.n_errors += done.n_errors
        fut.release()
        # a cluster that fails every part (not the parts' own errors): stop, in one line
        ok_rows += done.n_rows - done.n_errors
        first_failure = first_failure or (internal[0] if internal else "")
        failed_parts += math.ceil(len(internal) / len(task.designs))
        if not ok_rows and failed_parts >= FAIL_FAST_PARTS:
            for f in list(pending.futures):
                f.cancel()
            raise ContourError(f"stopped: the first {failed_parts} parts all failed on the workers: {first_failure}")
        bar.advance(done.n_parts, account.skipped)
        refill()
    bar.advance(0, account.skipped)


def _internal(error: str | None) -> bool:
    """An error of the worker or of graspcore itself, not of the part (a ContourError)."""
    return error is not None and error.startswith(("internal error", "the worker analysing", store.WORKER_READ))
