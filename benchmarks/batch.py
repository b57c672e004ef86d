"""Throughput, scaling and memory of the catalogue run: ``python -m benchmarks.batch``.

On a generated catalogue (random smooth parts, exact B-splines in JSON and SVG) against the
shipped ``thin_4mm`` design at grid 256:

1. parts/s of ``run_batch`` on a 2-worker LocalCluster it starts itself (cluster start, worker
   warm-up and the final compaction included; the report is timed apart);
2. the speed-up from 1 to 2 workers on warm clusters (the same parts, fresh result folders);
3. a 4-worker LocalCluster run, with the overhead per task: ``(workers × wall − Σ task
   compute) / tasks`` and the round trip of an empty task;
4. with ``--memory N``: worker RSS over a run of N parts (each task reports its worker's
   RSS), first tenth against last tenth;
5. with ``--scale N`` (e.g. 100000): the *pipeline* at scale, N cheap parts (small JSON
   B-splines, grid ``--scale-grid``, default 16) on a 2-worker LocalCluster: parts/s, the
   client's RSS at the start, its maximum and at the end, the workers' RSS at the start and
   the end, the scheduler's CPU time per task, and the report's time and the client's RSS
   after it (the report scans the dataset's columns); a line a minute gives the client's and
   the workers' RSS so far. ``--skip cold scaling four`` runs it alone. It measures the
   submission as the cluster drains, the memory, the scheduler and the report, not the
   analysis, so its parts are cheap *by design*: it runs its own design, :data:`SCALE_DESIGN`,
   parallel plates that open 10 mm at most, which no part of the catalogue (15–90 mm across)
   fits. Each row is still a full analysis of the part (seeds, ``fc_fraction``, the reach
   of every seed, the reason nothing is reachable), but with no reachable seed there are no
   safe intervals and no ε, p_hold or ICR (85 % of a part's cost at grid 16 for plates that
   reach it) and, plates being analysed on the part itself, no disc offset (53 % of
   ``thin_4mm``'s): about 15 ms of worker CPU a part (one process, CPU time) instead of
   290 ms for ``thin_4mm``. The minute line also says what the scheduler holds;
6. with ``--client-side N``: the client's bookkeeping alone over N cheap parts, no cluster
   (parts found, read and hashed, tasks made, each task's rows written as a fragment, the
   compaction, then a rerun that finds everything done): the client's RSS at the start, its
   maximum and at the end of each phase. The workers' analysis is replaced by error rows
   (the keys are what the bookkeeping holds), so it runs in minutes where ``--scale``
   takes half an hour or more.

The load average is printed with each figure: the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from graspcore.batch.run import BatchSummary, run_batch
from graspcore.batch.spec import DesignSpec, load_spec, spec_from_dict
from graspcore.batch.synthetic import write_catalogue, write_cheap_catalogue

DESIGN = Path(__file__).resolve().parents[1] / "samples" / "grippers" / "thin_4mm.json"
# The --scale run's own design (see the docstring, item 5): plates opening 10 mm at most, so no
# part of the cheap catalogue fits and each row is the analysis without the quality columns.
SCALE_DESIGN = {"finger": "plates", "mu": 0.3, "max_opening": 0.01, "stroke": 0.004}


def scale_design() -> DesignSpec:
    """:data:`SCALE_DESIGN` as the run's design, named ``plates_10mm_open``."""
    return spec_from_dict("plates_10mm_open", SCALE_DESIGN, where="benchmarks.batch.SCALE_DESIGN")


def _load() -> str:
    a, b, c = os.getloadavg()
    return f"load {a:.1f}/{b:.1f}/{c:.1f} on {os.cpu_count()} cores"


def _cluster(n: int) -> tuple[Any, Any]:
    """The embedded cluster ``graspcore batch`` starts (its Dask settings included)."""
    from graspcore.batch.run import start_client

    client, cl, _ = start_client(None, n)
    return client, cl


def _warm(client: Any, tmp: str, designs: tuple[Any, ...], catalogue: str, grid: int = 256) -> None:
    """One small run so every worker has its kernels loaded."""
    parts = sorted(os.listdir(catalogue))[:40]
    run_batch([os.path.join(catalogue, p) for p in parts], designs, os.path.join(tmp, "warm"), client=client,
              grid=grid, progress=False, report=False)  # fmt: skip
    shutil.rmtree(os.path.join(tmp, "warm"))


def _compute(s: BatchSummary) -> float:
    return sum(t.seconds for t in s.tasks)


def _cpu_ms(s: BatchSummary) -> float:
    """Worker CPU time per part (ms): what the run costs whatever else the machine runs."""
    return sum(t.cpu_seconds for t in s.tasks) / max(1, s.n_parts - s.n_skipped) * 1e3


def throughput(tmp: str, catalogue: str, designs: tuple[Any, ...], workers: int) -> BatchSummary:
    out = os.path.join(tmp, f"cold{workers}")
    s = run_batch([catalogue], designs, out, workers=workers, progress=False, report=False)
    t = time.perf_counter()
    from graspcore.batch.report import write_report

    write_report(out, [d.name for d in designs])
    print(
        f"cold {workers}-worker run, cluster start included: {s.n_parts} parts in {s.seconds:.1f} s = "
        f"{s.parts_per_second:.1f} parts/s (cluster start {s.cluster_seconds:.1f} s; report "
        f"{time.perf_counter() - t:.1f} s apart); worker CPU {_cpu_ms(s):.1f} ms/part [{_load()}]",
        flush=True,
    )
    return s


def warm_run(tmp: str, catalogue: str, designs: tuple[Any, ...], workers: int, tag: str) -> BatchSummary:
    client, cl = _cluster(workers)
    try:
        _warm(client, tmp, designs, catalogue)
        s = run_batch([catalogue], designs, os.path.join(tmp, f"{tag}{workers}"), client=client, progress=False,
                      report=False)  # fmt: skip
        if workers >= 4:
            from distributed import wait

            t = time.perf_counter()
            futs = client.map(_noop, range(400), pure=False)
            wait(futs)
            rt = (time.perf_counter() - t) / 400
            n_tasks = max(1, len(s.tasks))
            over = (workers * s.seconds - _compute(s)) / n_tasks
            write = sum(t.write_seconds for t in s.tasks) / n_tasks
            print(
                f"{workers}-worker warm run: {s.n_parts} parts in {s.seconds:.1f} s = "
                f"{s.parts_per_second:.1f} parts/s, {len(s.tasks)} tasks of {s.n_parts / n_tasks:.0f} parts, "
                f"worker CPU {_cpu_ms(s):.1f} ms/part; per task: empty-task round trip {rt * 1e3:.1f} ms, "
                f"Parquet write {write * 1e3:.1f} ms, idle worker time (workers x wall - task time) "
                f"{over * 1e3:.0f} ms [{_load()}]",
                flush=True,
            )
        return s
    finally:
        client.close()
        cl.close()


def scaling(tmp: str, small: str, designs: tuple[Any, ...], repeats: int) -> None:
    """1 against 2 warm workers, interleaved (1, 2, 1, 2, ...) so that a change in the
    machine's load hits both; the median of the paired speed-ups."""
    ups = []
    for k in range(repeats):
        one = warm_run(tmp, small, designs, 1, f"scale{k}-")
        two = warm_run(tmp, small, designs, 2, f"scale{k}-")
        ups.append(two.parts_per_second / one.parts_per_second)
        print(
            f"1 warm worker: {one.parts_per_second:.1f} parts/s (CPU {_cpu_ms(one):.1f} ms/part); 2 warm workers: "
            f"{two.parts_per_second:.1f} parts/s (CPU {_cpu_ms(two):.1f} ms/part): speed-up {ups[-1]:.2f}x "
            f"[{_load()}]",
            flush=True,
        )
    print(f"speed-up 1 -> 2 workers, median of {repeats}: {statistics.median(ups):.2f}x", flush=True)


def _noop(i: int) -> int:
    return i


def memory(tmp: str, n: int, designs: tuple[Any, ...]) -> None:
    folder = os.path.join(tmp, f"mem{n}")
    write_catalogue(folder, n, seed=11, formats=("json", "svg"))
    s = run_batch([folder], designs, os.path.join(tmp, f"memout{n}"), workers=2, progress=True, report=False)
    by_pid: dict[int, list[int]] = {}
    for t in s.tasks:
        by_pid.setdefault(t.pid, []).append(t.rss)
    print(f"memory over {n} parts ({s.seconds:.0f} s, {s.parts_per_second:.1f} parts/s) [{_load()}]:")
    for pid, rss in by_pid.items():
        k = max(1, len(rss) // 10)
        first, last = statistics.median(rss[:k]), statistics.median(rss[-k:])
        print(
            f"  worker {pid}: {len(rss)} tasks, RSS first tenth {first / 2**20:.0f} MiB, last tenth "
            f"{last / 2**20:.0f} MiB, max {max(rss) / 2**20:.0f} MiB ({(last - first) / 2**20:+.0f} MiB)",
            flush=True,
        )


def _proc_cpu() -> float:
    """CPU seconds of the calling process (run on the scheduler)."""
    import psutil

    t = psutil.Process().cpu_times()
    return float(t.user + t.system)


def _scheduler_state(dask_scheduler: Any) -> str:
    """What the scheduler holds (run on it): tasks, task groups, and the groups its
    computations keep (what may grow with a long run while the client's own state stays flat)."""
    s = dask_scheduler
    held = sum(len(getattr(c, "groups", ())) for c in getattr(s, "computations", ()))
    return f"{len(s.tasks)} tasks, {len(s.task_groups)} task groups, {held} groups in its computations"


def _proc_rss() -> int:
    import psutil

    return int(psutil.Process().memory_info().rss)


def scale(tmp: str, n: int, grid: int) -> None:
    """The 10⁵-part run: throughput, client and worker memory, the scheduler's cost per task
    (on :data:`SCALE_DESIGN`, whatever the other runs' design)."""
    import threading

    designs = (scale_design(),)
    folder = os.path.join(tmp, f"scale{n}")
    t = time.perf_counter()
    size = write_cheap_catalogue(folder, n, seed=5)
    print(
        f"scale catalogue: {n} parts ({size / n:.0f} B each), written in {time.perf_counter() - t:.0f} s; design "
        f"{designs[0].name} ({designs[0].gripper.describe()}, mu {designs[0].mu}) [{_load()}]",
        flush=True,
    )
    client, cl = _cluster(2)
    try:
        _warm(client, tmp, designs, os.path.join(folder, "0000"), grid)
        mib = 2**20
        # the scheduler's own CPU while idle (heartbeats, ...), to take out of its cost per task
        i0, ti = client.run_on_scheduler(_proc_cpu), time.perf_counter()
        time.sleep(10)
        idle = (client.run_on_scheduler(_proc_cpu) - i0) / (time.perf_counter() - ti)
        c0, w0 = _proc_rss(), client.run(_proc_rss)
        s0 = client.run_on_scheduler(_proc_cpu)
        p0 = time.process_time()
        peak = [c0]
        stop = threading.Event()
        t_run = time.perf_counter()

        def sample() -> None:
            k = 0
            while not stop.wait(0.5):
                peak.append(_proc_rss())
                k += 1
                if k % 120 == 0:  # a line a minute, so a run cut short still tells its memory and load
                    try:  # the workers' RSS and the scheduler's CPU so far (per task: / the tasks done)
                        w = ", ".join(f"{v / mib:.0f}" for v in client.run(_proc_rss).values())
                        held = client.run_on_scheduler(_scheduler_state)
                        sc = f"{client.run_on_scheduler(_proc_cpu) - s0:.1f} s; it holds {held}"
                    except Exception as exc:  # a worker restarting: say so, keep sampling
                        w = sc = f"? ({type(exc).__name__})"
                    print(
                        f"  {time.perf_counter() - t_run:.0f} s: client RSS {peak[-1] / mib:.0f} MiB (max so far "
                        f"{max(peak) / mib:.0f}), client CPU {time.process_time() - p0:.0f} s; workers' RSS {w} MiB; "
                        f"scheduler CPU {sc} [{_load()}]",
                        flush=True,
                    )

        th = threading.Thread(target=sample, daemon=True)
        th.start()
        out = os.path.join(tmp, f"scaleout{n}")
        s = run_batch([folder], designs, out, client=client, grid=grid, progress=True, report=False)
        stop.set()
        th.join()
        c1, w1 = _proc_rss(), client.run(_proc_rss)
        s1 = client.run_on_scheduler(_proc_cpu)
        p1 = time.process_time() - p0
        n_tasks = max(1, len(s.tasks))
        write = sum(x.write_seconds for x in s.tasks)
        print(
            f"scale run: {s.n_parts} parts x {s.n_designs} design at grid {grid}: {s.seconds:.0f} s = "
            f"{s.parts_per_second:.1f} parts/s, {n_tasks} tasks of {s.n_parts / n_tasks:.0f}, {s.n_errors} error rows; "
            f"worker CPU {_cpu_ms(s):.1f} ms/part, client CPU {p1 / max(1, s.n_parts) * 1e3:.2f} ms/part "
            f"(the LocalCluster's scheduler included) [{_load()}]",
            flush=True,
        )
        print(
            f"  client RSS start {c0 / mib:.0f} MiB, max {max(peak) / mib:.0f} MiB, end {c1 / mib:.0f} MiB; "
            f"workers' RSS start {', '.join(f'{v / mib:.0f}' for v in w0.values())} MiB, end "
            f"{', '.join(f'{w1.get(k, 0) / mib:.0f}' for k in w0)} MiB",
            flush=True,
        )
        print(
            f"  scheduler CPU {s1 - s0:.1f} s = {(s1 - s0) / n_tasks * 1e3:.2f} ms per task, "
            f"{(s1 - s0 - idle * s.seconds) / n_tasks * 1e3:.2f} ms above its idle {idle * 1e3:.0f} ms/s; "
            "client Parquet writes "
            f"{write / n_tasks * 1e3:.1f} ms per task; idle worker time per task "
            f"{(2 * s.seconds - _compute(s)) / n_tasks * 1e3:.0f} ms",
            flush=True,
        )
        from graspcore.batch.report import write_report

        t = time.perf_counter()
        write_report(out, [d.name for d in designs])
        print(
            f"  report from the dataset: {time.perf_counter() - t:.1f} s, client RSS after it "
            f"{_proc_rss() / mib:.0f} MiB",
            flush=True,
        )
    finally:
        client.close()
        cl.close()


def client_side(tmp: str, n: int, designs: tuple[Any, ...]) -> None:
    """The client's memory over N parts with no cluster: see the module's docstring, item 6."""
    import threading

    from graspcore.batch import store
    from graspcore.batch.discover import iter_parts
    from graspcore.batch.run import Settings, _error_rows, _Plan, stream_tasks

    folder = os.path.join(tmp, f"client{n}")
    t = time.perf_counter()
    write_cheap_catalogue(folder, n, seed=5)
    print(f"client-side catalogue: {n} parts, written in {time.perf_counter() - t:.0f} s", flush=True)
    mib = 2**20
    out = os.path.join(tmp, f"clientout{n}")
    store.check_writable(out)
    settings = Settings(grid=16)
    # pyarrow's and numpy's import and first use, so that the start is the bookkeeping's
    warm = os.path.join(tmp, "client-warm")
    store.check_writable(warm)
    first = next(stream_tasks(iter_parts([os.path.join(folder, "0000")]), designs, settings, store.done_digests(out),
                              25, _Plan(out=warm)))  # fmt: skip
    store.write_rows(warm, first.key, _error_rows(first, "warm-up"))
    store.compact(warm, _Plan().current)
    peak = [_proc_rss()]
    stop = threading.Event()

    def sample() -> None:
        while not stop.wait(0.2):
            peak.append(_proc_rss())

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    try:
        for label in ("first run", "rerun"):
            c0, k0, t0 = _proc_rss(), len(peak), time.perf_counter()
            n_parts = sum(1 for _ in iter_parts([folder]))
            account = _Plan(out=out)
            done = store.done_digests(out)
            tasks = 0
            for task in stream_tasks(iter_parts([folder]), designs, settings, done, 25, account):
                store.write_rows(out, task.key, _error_rows(task, "not analysed (client-side benchmark)"))
                tasks += 1
            t1, c1 = time.perf_counter(), _proc_rss()
            dropped, _ = store.compact(out, account.current)
            print(
                f"client-side {label}: {n_parts} parts, {account.skipped} already done, {tasks} fragments written in "
                f"{t1 - t0:.0f} s, compaction {time.perf_counter() - t1:.1f} s ({dropped} rows dropped); client RSS "
                f"start {c0 / mib:.0f} MiB, before the compaction {c1 / mib:.0f} MiB, max {max(peak[k0:]) / mib:.0f} "
                f"MiB, end {_proc_rss() / mib:.0f} MiB [{_load()}]",
                flush=True,
            )
            del account, done
    finally:
        stop.set()
        th.join()


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--parts", type=int, default=2000, help="catalogue size for throughput (default 2000)")
    ap.add_argument("--scaling-parts", type=int, default=600, help="catalogue size for 1 vs 2 workers")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved 1/2-worker pairs (default 3)")
    ap.add_argument("--memory", type=int, default=0, metavar="N", help="also run N parts for the memory figure")
    ap.add_argument("--scale", type=int, default=0, metavar="N", help="also run N cheap parts (e.g. 100000)")
    ap.add_argument("--scale-grid", type=int, default=16, help="grid of the --scale run (default 16)")
    ap.add_argument("--client-side", type=int, default=0, metavar="N", help="the client's bookkeeping alone, N parts")
    ap.add_argument("--skip", nargs="*", default=[], choices=["cold", "scaling", "four"])
    args = ap.parse_args()
    designs = (load_spec(DESIGN),)
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        cat = os.path.join(tmp, "catalogue")
        small = os.path.join(tmp, "small")
        if {"cold", "scaling", "four"} - set(args.skip):  # the --scale and --client-side runs write their own
            write_catalogue(cat, args.parts, seed=3, formats=("json", "svg"))
            os.makedirs(small)
            for p in sorted(os.listdir(cat))[: args.scaling_parts]:
                shutil.copy(os.path.join(cat, p), small)
            print(f"catalogue: {args.parts} parts (JSON and SVG), design {designs[0].name}, grid 256 [{_load()}]")
        if "cold" not in args.skip:
            throughput(tmp, cat, designs, 2)
        if "scaling" not in args.skip:
            scaling(tmp, small, designs, args.repeats)
        if "four" not in args.skip:
            warm_run(tmp, cat, designs, 4, "four")
        if args.memory:
            memory(tmp, args.memory, designs)
        if args.scale:
            scale(tmp, args.scale, args.scale_grid)
        if args.client_side:
            client_side(tmp, args.client_side, designs)


if __name__ == "__main__":
    main()
