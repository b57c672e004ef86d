"""The catalogue run on Dask: parts × designs, batched into tasks, resumable, exactly once.

The client expands and hashes the parts, skips every (part, content, design, settings)
already in the results folder, and submits tasks of a few parts each. A task carries only
paths and specs: the worker reads its parts from disk, analyses them and writes its rows as
one Parquet file (:mod:`graspcore.batch.store`); back to the client comes a small summary.
Dask reschedules the tasks of a worker that dies; a task that keeps killing workers is split
into single parts, and a single part that still does becomes an error row, so the batch
always finishes with every row. At the end the folder is compacted to one row per (part,
design) and the report is drawn.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from graspcore.batch import store
from graspcore.batch.discover import PartRef, discover
from graspcore.batch.rows import COLUMN_NAMES, Row, load_simulator, one_line, part_rows
from graspcore.batch.spec import DesignSpec
from graspcore.errors import ContourError
from graspcore.heal import DEFAULT_HEAL, check_heal_tol

# Rows' meaning changes with this: a new value redoes every part.
SCHEMA_VERSION = 2  # 2: thin fingers analysed on the offset, contact columns, families over their extent
MAX_PARTS_PER_TASK = 25
TASKS_PER_WORKER = 4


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
    """A batch of parts against some designs (small: paths, hashes and specs)."""

    key: str
    out: str
    parts: tuple[PartRef, ...]
    designs: tuple[DesignSpec, ...]
    settings: Settings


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


def run_task(task: Task) -> TaskDone:
    """Worker side: analyse the task's parts and write their rows (idempotent)."""
    t0, c0 = time.perf_counter(), time.process_time()
    final = store.task_file(task.out, task.key)
    if os.path.exists(final):  # a retry of a task whose file is in: nothing to redo
        n = len(task.parts) * len(task.designs)
        return TaskDone(task.key, len(task.parts), n, 0, 0.0, _rss(), os.getpid(), skipped=True)
    sim = load_simulator() if task.settings.simulate else None
    rows: list[Row] = []
    for p in task.parts:
        rows.extend(
            part_rows(p.part, p.path, task.designs, task.settings.sha256, task.settings.grid, sim, task.settings.heal)
        )
    t1 = time.perf_counter()
    store.write_rows(task.out, task.key, rows)
    t2 = time.perf_counter()
    errors = sum(1 for r in rows if r["error"] is not None)
    return TaskDone(
        task.key, len(task.parts), len(rows), errors, t2 - t0, _rss(), os.getpid(),
        cpu_seconds=time.process_time() - c0, write_seconds=t2 - t1,
    )  # fmt: skip


def _error_rows(task: Task, message: str) -> list[Row]:
    rows = []
    for p in task.parts:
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
                finger=d.gripper.finger,
                error=message,
            )
            rows.append(row)
    return rows


def plan(
    refs: list[PartRef], designs: tuple[DesignSpec, ...], settings: Settings, out: str, n_workers: int
) -> tuple[list[Task], int]:
    """Tasks for everything not yet done; returns (tasks, parts fully skipped)."""
    done = store.done_rows(out)
    todo: dict[tuple[str, ...], list[PartRef]] = {}
    skipped = 0
    for r in refs:
        need = tuple(d.name for d in designs if (r.part, d.name, r.sha256, d.sha256, settings.sha256) not in done)
        if not need:
            skipped += 1
            continue
        todo.setdefault(need, []).append(r)
    by_name = {d.name: d for d in designs}
    tasks = []
    n_pending = sum(len(v) for v in todo.values())
    size = max(1, min(MAX_PARTS_PER_TASK, math.ceil(n_pending / max(1, n_workers * TASKS_PER_WORKER))))
    for names, parts in todo.items():
        ds = tuple(by_name[n] for n in names)
        for i in range(0, len(parts), size):
            chunk = tuple(parts[i : i + size])
            tasks.append(Task(task_key(chunk, ds, settings), out, chunk, ds, settings))
    return tasks, skipped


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


def start_client(scheduler: str | None, workers: int | None) -> tuple[Any, Any, int]:
    """A Dask client: on ``scheduler`` if given, else on a new loopback LocalCluster with
    ``workers`` single-threaded worker processes (default: one per core).

    Returns (client, cluster or None, number of workers).
    """
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except Exception as exc:
            raise ContourError(f"cannot connect to the Dask scheduler at {scheduler}: {one_line(exc)}") from exc
        n = len(client.scheduler_info().get("workers", {}))
        if workers:
            client.wait_for_workers(workers, timeout=60)
            n = max(n, workers)
        return client, None, max(n, 1)
    n = workers or os.cpu_count() or 1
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
    """Parts done / total, rate and ETA: a live bar on a terminal, a line every few seconds elsewhere."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.t0 = total, 0, time.perf_counter()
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

    def advance(self, n: int) -> None:
        self.done += n
        if not self.enabled:
            return
        dt = time.perf_counter() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        if self._bar is not None:
            self._bar.update(self._id, completed=self.done, rate=f"{rate:.1f} parts/s")
        elif dt - self._last >= 5.0 or self.done >= self.total:
            self._last = dt
            eta = (self.total - self.done) / rate if rate > 0 else math.inf
            print(f"parts {self.done}/{self.total}, {rate:.1f} parts/s, ETA {eta:.0f} s", file=sys.stderr, flush=True)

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
) -> BatchSummary:
    """Run every part against every design into the Parquet dataset ``out``.

    Parameters
    ----------
    parts : files, folders or globs (:func:`graspcore.batch.discover.expand`).
    designs : the gripper designs.
    out : results folder (created).
    scheduler : address of an existing Dask scheduler; None starts a LocalCluster.
    workers : worker processes of the LocalCluster (default one per core), or workers to wait for.
    grid : C-space grid of the analysis.
    simulate : also run the physics check at each design's best reachable grasp.
    heal : tessellation healing tolerance when a part is read, metres (0: as drawn).
    progress : print progress to stderr.
    report : draw the report under ``out/_report``.
    client : an existing ``distributed.Client`` to use instead (not closed here).
    on_start : called with the client once the tasks are submitted (tests use it to kill a worker).

    Returns
    -------
    A :class:`BatchSummary`.
    """
    if not 8 <= grid <= 2048:
        raise ContourError("--grid must be between 8 and 2048")
    if simulate:
        load_simulator()  # fail now, in one line, not once per part
    t_start = time.perf_counter()
    os.makedirs(out, exist_ok=True)
    store.remove_stale_temps(out)
    settings = Settings(grid=grid, simulate=simulate, heal=check_heal_tol(heal))
    store.write_designs(out, designs)
    refs = discover(parts)
    cluster = None
    own = client is None
    if own:
        client, cluster, n_workers = start_client(scheduler, workers)
    else:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    try:
        t_cluster = time.perf_counter() - t_start
        dashboard = _dashboard(client)
        if progress:
            where = f"dashboard {dashboard}{_bokeh_note()}" if dashboard else "no dashboard"
            print(f"graspcore batch: {n_workers} worker{'s' * (n_workers != 1)}, {where}", file=sys.stderr, flush=True)
        tasks, skipped = plan(refs, designs, settings, out, n_workers)
        summary = BatchSummary(
            out=out, n_parts=len(refs), n_designs=len(designs), n_skipped=skipped, n_rows=0, n_errors=0,
            seconds=0.0, cluster_seconds=t_cluster, dashboard=dashboard, n_workers=n_workers,
        )  # fmt: skip
        bar = _Progress(len(refs) - skipped, progress)
        try:
            _execute(client, tasks, summary, bar, on_start)
        finally:
            bar.close()
        current = {(r.part, d.name): (r.sha256, d.sha256, settings.sha256) for r in refs for d in designs}
        summary.dropped, _ = store.compact(out, current)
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


def _execute(client: Any, tasks: list[Task], summary: BatchSummary, bar: _Progress, on_start: Any) -> None:
    from distributed import as_completed

    by_key = {f"graspcore-batch-{t.key}": t for t in tasks}
    futures = [client.submit(run_task, t, key=k, pure=False) for k, t in by_key.items()]
    if on_start is not None:
        on_start(client)
    pending = as_completed(futures)
    for fut in pending:
        task = by_key[fut.key]
        try:
            done: TaskDone = fut.result()
        except Exception as exc:
            fut.release()
            if len(task.parts) > 1:
                # isolate the part that kills workers: the others then finish normally
                for p in task.parts:
                    one = Task(task_key((p,), task.designs, task.settings), task.out, (p,), task.designs, task.settings)
                    k = f"graspcore-batch-{one.key}"
                    by_key[k] = one
                    pending.add(client.submit(run_task, one, key=k, pure=False))
                continue
            msg = f"the worker analysing this part failed ({one_line(exc)})"
            rows = _error_rows(task, msg)
            store.write_rows(task.out, task.key, rows)
            done = TaskDone(task.key, 1, len(rows), len(rows), 0.0, 0, os.getpid())
        summary.tasks.append(done)
        summary.n_rows += done.n_rows
        summary.n_errors += done.n_errors
        bar.advance(done.n_parts)
        fut.release()
