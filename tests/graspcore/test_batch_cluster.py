"""The catalogue run on a cluster that shares no folder with the client.

A ``dask scheduler`` and two ``dask worker`` processes are started by hand on loopback, each
in a temporary folder of its own and, where the machine allows it, in a private mount
namespace where an empty tmpfs covers the client's temporary root (so the client's catalogue
and results do not exist for them, while the code they run does, wherever the checkout is).
An audit hook on every worker records any attempt to open a path of the client's. The rows
must equal those of ``part_rows`` run here, file by file.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.dataset as pads
import pytest

from graspcore.batch.rows import part_rows
from graspcore.batch.run import Settings, check_workers, worker_probe
from graspcore.batch.spec import load_spec
from graspcore.batch.synthetic import random_contour, write_catalogue, write_part
from graspcore.cli import main as cli_main
from graspcore.errors import ContourError
from tests.graspcore.test_batch import CORRUPT as BATCH_CORRUPT

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples"
GRID = 64
CORRUPT = BATCH_CORRUPT  # the same unreadable files as the local-cluster tests


Rows = dict[tuple[str, str], dict[str, Any]]  # (part, design) -> its row


def _private_mounts() -> bool:
    """Whether this machine lets a process cover a folder with an empty tmpfs of its own."""
    if not shutil.which("unshare"):
        return False
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run(["unshare", "-m", "sh", "-c", f"mount -t tmpfs none {d}"], capture_output=True, timeout=10)
    return r.returncode == 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _spawn(args: list[str], home: str, hide: str | None) -> subprocess.Popen[bytes]:
    """Start ``python -m ARGS`` with cwd ``home``; with ``hide``, in a private mount namespace
    where an empty tmpfs covers that folder."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", *args]
    os.makedirs(home, exist_ok=True)
    if hide is not None:
        inner = f"mount -t tmpfs none {hide} && cd {home} && exec " + " ".join(cmd)
        cmd = ["unshare", "-m", "sh", "-c", inner]
    return subprocess.Popen(cmd, cwd=home, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _watch_opens(prefix: str, name: str = "client") -> None:
    """On a worker: record every open() of a path under ``prefix`` (the client's folders, or
    the shared one)."""
    import sys as _sys

    seen: list[str] = []

    def hook(event: str, args: tuple[Any, ...]) -> None:
        if event == "open" and isinstance(args[0], str) and args[0].startswith(prefix):
            seen.append(args[0])

    _sys.addaudithook(hook)
    _sys.modules["__main__"].__dict__[f"_graspcore_test_opens_{name}"] = seen


def _opens(name: str = "client") -> list[str]:
    import sys as _sys

    return list(_sys.modules["__main__"].__dict__.get(f"_graspcore_test_opens_{name}", []))


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    from distributed import Client

    client_dir = tmp_path_factory.mktemp("client")  # the client's side: catalogue and results
    private = _private_mounts()
    hide = str(tmp_path_factory.getbasetemp()) if private else None  # every folder of the client's
    # the cluster's own folders: temporary folders the client never uses
    base = tempfile.mkdtemp(prefix="graspcore-cluster-")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = [
        _spawn(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
               f"{base}/scheduler", hide),
    ]  # fmt: skip
    for i in range(2):
        procs.append(
            _spawn(["distributed.cli.dask_worker", addr, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                    "--host", "127.0.0.1", "--local-directory", f"{base}/worker{i}"], f"{base}/worker{i}", hide)
        )  # fmt: skip
    client = None
    try:
        deadline = time.monotonic() + 40
        while client is None:
            try:
                client = Client(addr, timeout="2s")
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        client.wait_for_workers(2, timeout=40)
        client.run(_watch_opens, str(client_dir))
        # a folder both sides reach (as a bucket would be): URL parts and worker-written results
        shared = Path(base) / "shared"
        shared.mkdir()
        client.run(_watch_opens, str(shared), "shared")
        yield {"client": client, "address": addr, "dir": client_dir, "private": private, "shared": shared}
        assert client.run(_opens) == {w: [] for w in client.scheduler_info()["workers"]}
    finally:
        if client is not None:
            client.close()
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        shutil.rmtree(base, ignore_errors=True)


@pytest.fixture(scope="module")
def catalogue(cluster: dict[str, Any]) -> dict[str, Any]:
    folder = cluster["dir"] / "parts"
    good = write_catalogue(str(folder), 12, seed=3, formats=("json", "svg"))
    good.append(write_part(random_contour(np.random.default_rng(4)), str(folder / "pts"), "csv"))
    bad = []
    for name, data in CORRUPT.items():
        (folder / name).write_bytes(data)
        bad.append(str(folder / name))
    return {"folder": str(folder), "good": good, "bad": bad, "all": sorted(good + bad)}


@pytest.fixture(scope="module")
def designs() -> tuple[Any, ...]:
    return (load_spec(SAMPLES / "grippers" / "thin_4mm.json"), load_spec(SAMPLES / "grippers" / "plates_30mm.json"))


def _argv(parts: list[str], out: str, address: str) -> list[str]:
    return [
        "batch", *parts, "--gripper", str(SAMPLES / "grippers" / "thin_4mm.json"),
        "--gripper", str(SAMPLES / "grippers" / "plates_30mm.json"),
        "--out", out, "--scheduler", address, "--grid", str(GRID), "--no-report",
    ]  # fmt: skip


@pytest.fixture(scope="module")
def local_rows(catalogue: dict[str, Any], designs: tuple[Any, ...]) -> Rows:
    """The reference: every part analysed here, in this process, from its file (once a module:
    each part is a full analysis per design)."""
    st = Settings(grid=GRID)
    ref = {}
    for p in catalogue["all"]:
        for r in part_rows(p, os.path.abspath(p), designs, st.sha256, GRID):
            r.pop("analysis_ms")
            ref[(r["part"], r["design"])] = r
    return ref


def _rows(folder: str) -> dict[tuple[str, str], dict[str, Any]]:
    rows = pads.dataset(folder, format="parquet").to_table().to_pylist()
    out = {}
    for r in rows:
        r.pop("analysis_ms")
        assert (r["part"], r["design"]) not in out
        out[(r["part"], r["design"])] = r
    return out


def test_a_cluster_that_sees_no_client_folder_gives_the_local_rows(
    cluster: dict[str, Any],
    catalogue: dict[str, Any],
    designs: tuple[Any, ...],
    local_rows: Rows,
    capsys: pytest.CaptureFixture[str],
) -> None:
    client = cluster["client"]
    if cluster["private"]:  # a tmpfs covers the client's folders for the workers: they are not there
        assert set(client.run(os.path.exists, catalogue["folder"]).values()) == {False}
    out = str(cluster["dir"] / "results")
    assert cli_main(_argv([catalogue["folder"]], out, cluster["address"])) == 0
    text = capsys.readouterr()
    n = len(catalogue["all"])
    assert f"{n} parts x 2 designs: {n} analysed, 0 already done, {2 * len(CORRUPT)} error rows" in text.out
    assert "graspcore batch: 2 workers, " in text.err
    got = _rows(out)
    assert got == local_rows
    for p in catalogue["bad"]:
        for d in designs:
            e = got[(p, d.name)]["error"]
            assert e and "internal error" not in e and "cannot read" not in e, e
    # a rerun reads every part again (to hash it) and ships nothing
    assert cli_main(_argv([catalogue["folder"]], out, cluster["address"])) == 0
    assert f"{n} parts x 2 designs: 0 analysed, {n} already done" in capsys.readouterr().out
    if cluster["private"]:
        assert set(client.run(os.path.exists, out).values()) == {False}


def test_out_as_an_fsspec_url_the_rows_travel_back(
    cluster: dict[str, Any],
    catalogue: dict[str, Any],
    designs: tuple[Any, ...],
    local_rows: Rows,
    capsys: pytest.CaptureFixture[str],
) -> None:
    folder = cluster["dir"] / "url-results"
    some = catalogue["good"][:6] + catalogue["bad"][:2]
    argv = _argv(some, f"file://{folder}", cluster["address"])
    argv.remove("--no-report")
    assert cli_main(argv) == 0
    capsys.readouterr()
    assert _rows(str(folder)) == {k: v for k, v in local_rows.items() if k[0] in some}
    assert (folder / "_report" / "index.html").exists() and (folder / "_designs" / "thin_4mm.json").exists()
    if cluster["private"]:
        assert set(cluster["client"].run(os.path.exists, str(folder)).values()) == {False}


def test_a_run_whose_every_part_failed_exits_non_zero(
    cluster: dict[str, Any], catalogue: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(cluster["dir"] / "all-bad")
    assert cli_main(_argv(catalogue["bad"], out, cluster["address"])) == 1
    text = capsys.readouterr()
    assert f"{len(CORRUPT)} analysed" in text.out
    assert text.err.strip().endswith(
        f"graspcore: every one of the {len(CORRUPT)} parts analysed failed (see the error column)"
    )


class _FakeClient:
    """What :func:`check_workers` sees of a cluster: the probe's answer per worker."""

    def __init__(self, answer: dict[str, Any] | Exception) -> None:
        self.answer = answer

    def run(self, fn: Any, *args: Any) -> dict[str, Any]:
        if isinstance(self.answer, Exception):
            raise self.answer
        return self.answer


def test_workers_that_cannot_do_the_run_stop_it_in_one_line() -> None:
    mine = worker_probe()
    assert check_workers(_FakeClient({"tcp://a:1": mine, "tcp://b:1": mine})) == 2
    cases = [
        ({"tcp://a:1": mine, "tcp://b:1": {**mine, "version": "0.0.9"}},
         "the Dask worker tcp://b:1 runs another graspcore than the client (version 0.0.9 there, "),
        ({"tcp://a:1": {**mine, "schema": "0" * 16}}, "runs another graspcore than the client (row schema 0000"),
        ({"tcp://a:1": {**mine, "source": "f" * 16}}, "(sources ffff"),
        ({"tcp://a:1": {**mine, "missing": "--simulate needs graspcore.physics (MuJoCo), which fails to load (x)"}},
         "the Dask worker tcp://a:1 cannot do this run: --simulate needs graspcore.physics"),
        ({}, "the Dask scheduler has no workers"),
        (ModuleNotFoundError("No module named 'graspcore'"),
         "the Dask workers cannot run graspcore (internal error (ModuleNotFoundError: No module named 'graspcore'))"),
    ]  # fmt: skip
    for answer, needle in cases:
        with pytest.raises(ContourError) as err:
            check_workers(_FakeClient(answer))
        assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_parts_failing_inside_the_workers_stop_the_run(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, designs: tuple[Any, ...]
) -> None:
    """A cluster on which graspcore itself fails (here: every part an internal error) stops
    after the first parts, in one line, instead of writing a table of internal errors."""
    import logging

    from distributed import Client, LocalCluster

    import graspcore.batch.run as run

    def broken(part: str, path: str, ds: tuple[Any, ...], settings: str, *a: Any, **k: Any) -> list[dict[str, Any]]:
        return [{"part": part, "design": d.name, "error": "internal error (RuntimeError: broken build)"} for d in ds]

    monkeypatch.setattr(run, "part_rows", broken)
    parts = write_catalogue(str(tmp_path / "parts"), 60, seed=1, formats=("json",))
    # in-process workers (threads), so that they see the patched function
    cl = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0",
                      silence_logs=logging.CRITICAL)  # fmt: skip
    with cl, Client(cl) as client, pytest.raises(ContourError) as err:
        run.run_batch(parts, designs, str(tmp_path / "out"), client=client, grid=GRID, progress=False)
    msg = str(err.value)
    assert msg.startswith("stopped: the first ") and msg.endswith("internal error (RuntimeError: broken build)")
    assert int(msg.split()[3]) >= run.FAIL_FAST_PARTS and "\n" not in msg


def _shared_catalogue(cluster: dict[str, Any], catalogue: dict[str, Any], name: str) -> tuple[Path, list[str]]:
    """A few good and bad parts of the catalogue copied to the shared folder ``name``."""
    folder = cluster["shared"] / name
    folder.mkdir()
    picked = catalogue["good"][:3] + catalogue["bad"][:1]
    for p in picked:
        shutil.copy(p, folder)
    return folder, picked


def _as(ref: dict[tuple[str, str], dict[str, Any]], picked: list[str], names: dict[str, str]) -> dict[Any, Any]:
    """The local reference rows of ``picked``, each renamed to how the run names it."""
    return {(names[p], d): {**r, "part": names[p]} for (p, d), r in ref.items() if p in picked}


def test_parts_as_urls_are_read_by_the_workers(
    cluster: dict[str, Any],
    catalogue: dict[str, Any],
    designs: tuple[Any, ...],
    local_rows: Rows,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A folder URL and a catalogue file of URLs: the client ships only the URL and the hash,
    the workers read the bytes themselves (the audit hook sees them open the files)."""
    folder, picked = _shared_catalogue(cluster, catalogue, "url-parts")
    names = {p: f"file://{folder}/{os.path.basename(p)}" for p in picked}
    out = str(cluster["dir"] / "from-urls")
    assert cli_main(_argv([f"file://{folder}"], out, cluster["address"])) == 0
    assert f"{len(picked)} parts x 2 designs: {len(picked)} analysed" in capsys.readouterr().out
    assert _rows(out) == _as(local_rows, picked, names)
    opened = {os.path.basename(p) for ps in cluster["client"].run(_opens, "shared").values() for p in ps}
    assert {os.path.basename(p) for p in picked} <= opened
    # the same parts listed in a catalogue file (one URL a line) are already done
    listing = cluster["dir"] / "catalogue.txt"
    listing.write_text("# parts\n" + "\n".join(names[p] for p in picked) + "\n")
    assert cli_main(_argv([f"@{listing}"], out, cluster["address"])) == 0
    assert f"{len(picked)} parts x 2 designs: 0 analysed, {len(picked)} already done" in capsys.readouterr().out


def test_workers_write_their_rows_and_the_client_commits_them(
    cluster: dict[str, Any],
    catalogue: dict[str, Any],
    designs: tuple[Any, ...],
    local_rows: Rows,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``--worker-writes`` to a ``file://`` URL both sides reach: the rows are the local ones,
    no staging file is left, and a rerun finds every row done (each counted once)."""
    folder, picked = _shared_catalogue(cluster, catalogue, "ww-parts")
    names = {p: f"file://{folder}/{os.path.basename(p)}" for p in picked}
    results = cluster["shared"] / "ww-results"
    argv = [*_argv([f"file://{folder}"], f"file://{results}", cluster["address"]), "--worker-writes"]
    assert cli_main(argv) == 0
    assert f"{len(picked)} parts x 2 designs: {len(picked)} analysed" in capsys.readouterr().out
    assert _rows(str(results)) == _as(local_rows, picked, names)
    assert not [p for p in os.listdir(results) if p.startswith(".tmp-")]
    # the compaction merged the workers' fragments into the dataset's merged file
    assert [p[:12] for p in os.listdir(results) if p.startswith("part-")] == ["part-merged-"]
    opened = [p for ps in cluster["client"].run(_opens, "shared").values() for p in ps]
    assert any(p.startswith(f"{results}/.tmp-") for p in opened)  # the workers wrote the fragments
    assert cli_main(argv) == 0
    assert f"{len(picked)} parts x 2 designs: 0 analysed, {len(picked)} already done" in capsys.readouterr().out
    if cluster["private"]:
        # results the workers cannot reach (under the client's hidden root, outside the folder
        # the audit hook watches): the run stops before any task, in one line
        hidden = f"file://{cluster['dir'].parent / 'ww-hidden'}"
        assert cli_main([*_argv([f"file://{folder}"], hidden, cluster["address"]), "--worker-writes"]) != 0
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert err.startswith("graspcore: the Dask worker tcp://") and "cannot write the results to " in err, err
        assert "the client's files there are not there for the worker" in err, err


def _readme_block(after: str) -> str:
    """The first ```python block of the README after the line ``after``."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    rest = text[text.index(after) :]
    start = rest.index("```python\n") + len("```python\n")
    return rest[start : rest.index("```", start)]


def test_the_readme_slurm_snippet_starts_single_threaded_graspcore_workers() -> None:
    """The README's dask-jobqueue snippet, run up to ``cluster.scale`` (which would submit
    jobs): its job script starts one single-threaded ``dask worker`` per job, in the venv,
    connected to the scheduler the snippet started, as the README says."""
    code = _readme_block("**On SLURM with dask-jobqueue.**")
    head, tail = code.split("cluster.scale(", 1)
    assert "run_batch(" in tail and "client=client" in tail
    env: dict[str, Any] = {"print": lambda *a, **k: None}
    # loopback and any free dashboard port: the machine may run other clusters (8787 taken)
    local = "SLURMCluster(scheduler_options={'host': '127.0.0.1', 'dashboard_address': '127.0.0.1:0'}, "
    assert head.count("SLURMCluster(") == 1
    exec(compile(head.replace("SLURMCluster(", local), "README.md", "exec"), env)
    cluster = env["cluster"]
    try:
        script = cluster.job_script()
        worker = next(line for line in script.splitlines() if "distributed.cli.dask_worker" in line)
        assert f" -m distributed.cli.dask_worker {cluster.scheduler_address} " in worker
        assert "--nthreads 1" in worker and "#SBATCH --cpus-per-task=1" in script
        assert "source ~/venv/bin/activate" in script.split(worker)[0]  # the venv holding grasp-explorer
    finally:
        cluster.close()
