"""The catalogue run on a real Dask cluster (two worker processes on loopback).

A generated catalogue (random smooth parts in JSON, SVG, CSV and NPY, corrupt files and DXF
outlines) against two designs: every part × design exactly once, rows equal to the
single-part ``graspcore analyze``, a worker killed mid-run, a rerun that skips everything.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.dataset as pads
import pytest

from graspcore.batch.run import run_batch
from graspcore.batch.spec import load_spec
from graspcore.batch.synthetic import random_contour, write_catalogue, write_part
from graspcore.cli import main as cli_main
from graspcore.formats import load_contour
from graspcore.grasp import evaluate_grasp
from graspcore.gripper import reachability

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
N_GOOD = 200
CORRUPT = {
    "empty.json": b"",
    "truncated.json": b'{"kind": "bspline", "control_points": [[0, 0], [0.01, 0',
    "junk.npy": b"\x93NUMPY\x01\x00garbage",
    "figure8.csv": b"x,y\n0,0\n0.02,0.02\n0.02,0\n0,0.02\n",
    "fake.png": b"\x89PNG\r\n\x1a\n" + b"\x00" * 40,
    "binary.svg": bytes(range(256)),
}


def _write_dxf(folder: Path) -> list[str]:
    """Two DXF outlines drawn with ezdxf: a closed polyline and a closed spline."""
    import ezdxf

    out = []
    c = random_contour(np.random.default_rng(99))
    pts = np.asarray(c.dense_points)[::8] * 1e3  # millimetres
    doc = ezdxf.new()
    doc.modelspace().add_lwpolyline([tuple(p) for p in pts], close=True)
    out.append(str(folder / "poly.dxf"))
    doc.saveas(out[-1])
    doc = ezdxf.new()
    doc.modelspace().add_spline(fit_points=[tuple(p) for p in pts[::4]]).closed = True
    out.append(str(folder / "spline.dxf"))
    doc.saveas(out[-1])
    return out


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    folder = tmp_path_factory.mktemp("catalogue")
    # mostly exact B-splines (fast); some point clouds, which are fitted on reading
    good = write_catalogue(str(folder), N_GOOD - 12, seed=7, formats=("json", "svg"))
    rng = np.random.default_rng(8)
    for i in range(12):
        good.append(write_part(random_contour(rng), str(folder / f"pts{i:02d}"), ("csv", "npy")[i % 2]))
    bad = []
    for name, data in CORRUPT.items():
        (folder / name).write_bytes(data)
        bad.append(str(folder / name))
    dxf = _write_dxf(folder)
    return {"folder": str(folder), "good": good, "bad": bad, "dxf": dxf, "all": sorted(good + bad + dxf)}


@pytest.fixture(scope="module")
def designs() -> tuple[Any, ...]:
    return (load_spec(SAMPLES / "grippers" / "thin_4mm.json"), load_spec(SAMPLES / "grippers" / "plates_30mm.json"))


@pytest.fixture(scope="module")
def client() -> Any:
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
        silence_logs=logging.CRITICAL,
    )  # fmt: skip
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def _rows(out: str) -> list[dict[str, Any]]:
    return pads.dataset(out, format="parquet").to_table().to_pylist()


def _check_complete(rows: list[dict[str, Any]], parts: list[str], names: list[str]) -> None:
    count = Counter((r["part"], r["design"]) for r in rows)
    assert max(count.values()) == 1, [k for k, v in count.items() if v > 1][:5]
    assert set(count) == {(p, d) for p in parts for d in names}


@pytest.fixture(scope="module")
def first_run(
    catalogue: dict[str, Any], designs: tuple[Any, ...], client: Any, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Any]:
    out = str(tmp_path_factory.mktemp("results") / "RESULTS")
    killed: list[int] = []

    def kill_a_worker(c: Any) -> None:
        def later() -> None:
            # once the first task file is in, the run is under way: kill one worker process
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not any(f.startswith("part-") for f in os.listdir(out)):
                time.sleep(0.02)
            pid = sorted(c.run(os.getpid).values())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

        threading.Thread(target=later, daemon=True).start()

    s = run_batch([catalogue["folder"]], designs, out, client=client, grid=256, progress=False, on_start=kill_a_worker)
    return {"out": out, "summary": s, "killed": killed, "rows": _rows(out)}


def test_killed_worker_leaves_a_complete_result(
    first_run: dict[str, Any], catalogue: dict[str, Any], designs: tuple[Any, ...]
) -> None:
    assert first_run["killed"], "the worker was not killed"
    s = first_run["summary"]
    assert s.n_parts == len(catalogue["all"]) and s.n_skipped == 0
    _check_complete(first_run["rows"], catalogue["all"], [d.name for d in designs])
    # nothing but result files and underscore/dot names in the folder
    for f in os.listdir(first_run["out"]):
        assert f.startswith(("part-", "_", ".")) and not f.startswith(".tmp-")
    assert os.path.exists(os.path.join(first_run["out"], "_report", "index.html"))


def test_good_parts_have_rows_bad_parts_error_rows(first_run: dict[str, Any], catalogue: dict[str, Any]) -> None:
    by_part: dict[str, list[dict[str, Any]]] = {}
    for r in first_run["rows"]:
        by_part.setdefault(r["part"], []).append(r)
    for p in catalogue["good"]:
        for r in by_part[p]:
            assert r["error"] is None, (p, r["error"])
            assert r["n_type1"] >= 2 and r["perimeter"] > 0 and 0 < r["fc_fraction"] < 1
    for p in catalogue["bad"]:
        for r in by_part[p]:
            assert r["error"] and "\n" not in r["error"] and "internal error" not in r["error"], (p, r["error"])
            assert r["n_type1"] is None
    for p in catalogue["dxf"]:  # a row if a DXF reader exists, else a clear error row
        for r in by_part[p]:
            assert (r["error"] is None and r["n_type1"] >= 2) or (r["error"] and "\n" not in r["error"])


def test_rows_match_single_part_analyze(
    first_run: dict[str, Any],
    catalogue: dict[str, Any],
    designs: tuple[Any, ...],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    rows = {(r["part"], r["design"]): r for r in first_run["rows"]}
    sample = catalogue["good"][:: len(catalogue["good"]) // 6][:6]
    for p in sample:
        for d in designs:
            out = tmp_path / "a.json"
            assert cli_main(["analyze", p, "--grid", "256", "--mu", str(d.mu), "--json", str(out)]) == 0
            capsys.readouterr()
            doc = json.loads(out.read_text())
            row = rows[(p, d.name)]
            minima = [sd for sd in doc["seeds"] if sd["kind"] == "min"]
            assert row["perimeter"] == pytest.approx(doc["perimeter"], rel=1e-12)
            assert row["n_type1"] == sum(sd["type"] == "1" for sd in doc["seeds"])
            assert row["n_type2_min"] == sum(sd["type"] != "1" for sd in minima)
            assert row["best_S"] == pytest.approx(min(sd["S"] for sd in minima), abs=1e-12)
            # the design's reach, checked here seed by seed in the analysis' rank order
            contour = load_contour(p)
            ok = [sd for sd in minima if reachability(contour, evaluate_grasp(contour, *sd["u"]), d.gripper).reachable]
            assert row["n_reachable"] == len(ok)
            if not ok:
                assert row["best_reachable_s1"] is None and row["min_mu_to_hold"] is None
                continue
            best = ok[0]
            assert row["best_reachable_type"] == best["type"]
            assert (row["best_reachable_s1"], row["best_reachable_s2"]) == pytest.approx(best["s"], abs=1e-12)
            assert row["best_reachable_S"] == pytest.approx(best["S"], abs=1e-12)
            assert row["best_reachable_stability"] == best["stability"]
            assert row["min_mu_to_hold"] == pytest.approx(min(sd["S"] for sd in ok), abs=1e-12)
            if best["type"] == "1":
                lo1, hi1 = best["safe_interval"][0]
                assert (row["best_reachable_safe_lo1"], row["best_reachable_safe_hi1"]) == pytest.approx(
                    (lo1, hi1), rel=1e-9
                )
                assert row["best_reachable_safe_range"] == pytest.approx(min(best["safe_range"]), rel=1e-9)


def test_rerun_skips_what_is_done(
    first_run: dict[str, Any], catalogue: dict[str, Any], designs: tuple[Any, ...], client: Any
) -> None:
    out = first_run["out"]
    before = {f: os.stat(os.path.join(out, f)).st_mtime_ns for f in os.listdir(out) if f.startswith("part-")}
    s = run_batch([catalogue["folder"]], designs, out, client=client, progress=False, report=False)
    assert s.n_skipped == s.n_parts == len(catalogue["all"]) and not s.tasks
    after = {f: os.stat(os.path.join(out, f)).st_mtime_ns for f in os.listdir(out) if f.startswith("part-")}
    assert after == before
    # one part changes: only it is redone, and it still has one row per design
    changed = catalogue["good"][0]
    Path(changed).write_text(Path(catalogue["good"][1]).read_text())
    s = run_batch([catalogue["folder"]], designs, out, client=client, progress=False, report=False)
    assert s.n_skipped == s.n_parts - 1 and s.dropped == len(designs)
    rows = _rows(out)
    _check_complete(rows, catalogue["all"], [d.name for d in designs])
    mine = [r for r in rows if r["part"] == changed]
    twin = [r for r in rows if r["part"] == catalogue["good"][1]]
    assert {r["content_sha256"] for r in mine} == {r["content_sha256"] for r in twin}
    assert [r["n_reachable"] for r in mine] == [r["n_reachable"] for r in twin]


def test_cli_runs_the_readme_example_on_the_samples(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The README's command, on its own LocalCluster (started and stopped by the command)."""
    out = tmp_path / "results"
    argv = [
        "batch", str(SAMPLES / "*.json"), str(SAMPLES / "gear_points.csv"),
        "--gripper", str(SAMPLES / "grippers" / "thin_4mm.json"),
        "--gripper", str(SAMPLES / "grippers" / "plates_30mm.json"),
        "--out", str(out), "--workers", "1",  # one process to start: the machine is small
    ]  # fmt: skip
    assert cli_main(argv) == 0
    text = capsys.readouterr()
    assert "9 parts x 2 designs: 9 analysed" in text.out and "0 error rows" in text.out
    assert "graspcore batch: 1 worker, " in text.err
    table = pads.dataset(str(out)).to_table()
    assert table.num_rows == 18
    assert os.path.exists(out / "_report" / "index.html") and os.path.exists(out / "_report" / "graspable.png")


def test_cli_bad_spec_and_simulate_fail_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "g.json"
    spec.write_text('{"finger": "thin"}')
    assert cli_main(["batch", str(SAMPLES / "kidney.json"), "--gripper", str(spec), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"graspcore: {spec}: 'mu' is required"


def test_simulate_adds_whether_physics_holds_the_best_grasp(client: Any, tmp_path: Path) -> None:
    """--simulate: MuJoCo squeezes and lifts each part at its best reachable grasp."""
    argv = [
        "batch", str(SAMPLES / "ellipse.json"), "--gripper", str(SAMPLES / "grippers" / "thin_4mm.json"),
        "--out", str(tmp_path / "r"), "--no-report", "--simulate", "--scheduler", client.scheduler.address,
    ]  # fmt: skip
    assert cli_main(argv) == 0
    rows = pads.dataset(str(tmp_path / "r")).to_table().to_pylist()
    assert len(rows) == 1 and rows[0]["error"] is None
    # the ellipse's best reachable seed is a type 1 grasp (S = 0): it holds at the design's mu
    assert rows[0]["best_reachable_S"] < 1e-9 and rows[0]["sim_held"] is True


def test_cli_on_an_existing_scheduler(client: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--scheduler: the same run on a cluster the command did not start (and leaves running)."""
    base = [
        "batch", str(SAMPLES / "kidney.json"), str(SAMPLES / "plug.json"),
        "--gripper", str(SAMPLES / "grippers" / "thin_4mm.json"), "--out", str(tmp_path / "r"), "--no-report",
    ]  # fmt: skip
    assert cli_main([*base, "--scheduler", client.scheduler.address]) == 0
    assert "2 parts x 1 designs: 2 analysed" in capsys.readouterr().out
    assert pads.dataset(str(tmp_path / "r")).to_table().num_rows == 2
    assert client.submit(int, 7).result() == 7  # the cluster is still up
    assert cli_main([*base, "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "cannot connect to the Dask scheduler at tcp://127.0.0.1:1" in capsys.readouterr().err
