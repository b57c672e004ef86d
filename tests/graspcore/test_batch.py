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

from graspcore.analysis import analyze_fingers
from graspcore.batch.run import run_batch
from graspcore.batch.spec import load_spec
from graspcore.batch.synthetic import random_contour, write_catalogue, write_part
from graspcore.cli import main as cli_main
from graspcore.formats import load_contour
from graspcore.grasp import evaluate_grasp
from graspcore.gripper import reachability

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
N_GOOD = 24  # thin designs analyse the 4 mm offset (~20x a point analysis); enough tasks that a worker dies mid-run
N_POINTS = 6  # of which point clouds (CSV, NPY), fitted on reading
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
    good = write_catalogue(str(folder), N_GOOD - N_POINTS, seed=7, formats=("json", "svg"))
    rng = np.random.default_rng(8)
    for i in range(N_POINTS):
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

    # the dashboard on any free port: other clusters may run on the machine (8787 taken)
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
            # a thin-finger design is analysed as `analyze --finger-radius R`, plates on the part
            radius = d.gripper.radius if d.gripper.thin else 0.0
            argv = ["analyze", p, "--grid", "256", "--mu", str(d.mu), "--json", str(out)]
            assert cli_main([*argv, "--finger-radius", str(radius)] if radius else argv) == 0
            capsys.readouterr()
            doc = json.loads(out.read_text())
            row = rows[(p, d.name)]
            assert row["analysed_on"] == ("part" if radius == 0 else f"offset R={radius:g} m")
            minima = [sd for sd in doc["seeds"] if sd["kind"] == "min"]
            assert row["perimeter"] == pytest.approx(doc["perimeter"], rel=1e-12)
            assert row["n_type1"] == sum(sd["type"] == "1" for sd in doc["seeds"])
            assert row["n_type2_min"] == sum(sd["type"] != "1" for sd in minima)
            assert row["best_S"] == pytest.approx(min(sd["S"] for sd in minima), abs=1e-12)
            # the design's reach, checked here seed by seed in the analysis' rank order, on the
            # part at each seed's contacts there
            contour = load_contour(p)
            a = analyze_fingers(contour, radius, grid=256, mu_static=d.mu)
            analysed = a.contour

            on_part = [a.on_part(evaluate_grasp(analysed, *sd["u"])) for sd in minima]
            ok = [sd for sd, g in zip(minima, on_part, strict=True) if reachability(contour, g, d.gripper).reachable]
            assert row["n_reachable"] == len(ok)
            if not ok:
                assert row["best_reachable_s1"] is None and row["min_mu_to_hold"] is None
                continue
            best = ok[0]
            assert row["best_reachable_type"] == best["type"]
            assert (row["best_reachable_s1"], row["best_reachable_s2"]) == pytest.approx(best["s"], abs=1e-12)
            assert row["best_reachable_S"] == pytest.approx(best["S"], abs=1e-12)
            contacts = a.contacts(evaluate_grasp(analysed, *best["u"]))
            xy = [row[f"best_reachable_{c}{i}"] for i in (1, 2) for c in "xy"]
            assert xy == pytest.approx(contacts.ravel(), abs=1e-12)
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
    # the plug and the gear have concave features narrower than a 4 mm disc: the disc bridges
    # them (its offset is the outer boundary of part ⊕ disc), so every row is analysed
    assert "9 parts x 2 designs: 9 analysed" in text.out and "0 error rows" in text.out
    assert "graspcore batch: 1 worker, " in text.err
    table = pads.dataset(str(out)).to_table()
    assert table.num_rows == 18
    assert all(r["error"] is None for r in table.to_pylist())
    thin = {Path(r["part"]).name: r for r in table.to_pylist() if r["design"] == "thin_4mm"}
    assert thin["plug.json"]["analysed_on"] == thin["gear_points.csv"]["analysed_on"] == "offset R=0.004 m"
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


def test_a_design_with_a_scene_on_the_cluster(client: Any, tmp_path: Path) -> None:
    """A design's scene travels with the task: a mug 2 mm from the face where the narrow
    design's finger must descend blocks its one grasp, 40 mm away it does not; a rerun of the
    same designs does nothing, and moving the mug (a new design hash) redoes that design."""
    from tests.graspcore.test_batch_scene import NARROW, box, mug

    (tmp_path / "box.json").write_text(json.dumps(box(0.04, 0.03)))
    for name, gap in (("near", 0.002), ("far", 0.040)):
        doc = {**NARROW, "scene": {"objects": [mug(gap)]}, "pose": [0.55, 0.0, 0.0], "height": 0.02}
        (tmp_path / f"{name}.json").write_text(json.dumps(doc))
    designs = (load_spec(tmp_path / "near.json"), load_spec(tmp_path / "far.json"))
    out = str(tmp_path / "r")
    s = run_batch([str(tmp_path / "box.json")], designs, out, client=client, grid=64, progress=False, report=False)
    assert (s.n_rows, s.n_errors) == (2, 0)
    rows = {r["design"]: r for r in _rows(out)}
    assert rows["near"]["n_reachable"] == 0 and rows["near"]["n_blocked"] == 1
    assert rows["near"]["best_reachable_blocked_by"] == "finger 2 would hit the mug on its way down"
    assert rows["far"]["n_reachable"] == 1 and rows["far"]["n_blocked"] == 0
    assert rows["far"]["best_reachable_blocked_by"] is None
    again = run_batch([str(tmp_path / "box.json")], designs, out, client=client, grid=64, progress=False, report=False)
    assert again.n_skipped == 1 and again.n_rows == 0
    doc = json.loads((tmp_path / "near.json").read_text())
    doc["scene"]["objects"][0]["pose"][1] += 0.038  # the mug moves 38 mm further: 40 mm from the face
    (tmp_path / "near.json").write_text(json.dumps(doc))
    moved = (load_spec(tmp_path / "near.json"), designs[1])
    s = run_batch([str(tmp_path / "box.json")], moved, out, client=client, grid=64, progress=False, report=False)
    assert s.n_rows == 1  # only the moved design's row is redone
    rows = {r["design"]: r for r in _rows(out)}
    assert len(_rows(out)) == 2 and rows["near"]["n_reachable"] == 1 and rows["near"]["n_blocked"] == 0


def test_design_row_judges_a_family_over_its_extent() -> None:
    """Keyhole against thin 2 mm fingers opening 10-40 mm: the circle family's representative
    (at the junction corner) collides, but its horizontal diameter is reachable, and with a
    safe range of 2 r atan μ = 1.0 mm it beats the vertical axis (0.75 mm): the row's best
    reachable grasp is that member, with the family's reachable sub-extent."""
    from graspcore.analysis import analyze
    from graspcore.batch.rows import _base, design_row
    from graspcore.batch.spec import spec_from_dict
    from graspcore.families import FamilySeed

    path = Path(__file__).resolve().parents[2] / "samples" / "cad" / "keyhole.dxf"
    contour = load_contour(path)
    spec = spec_from_dict(
        "thin2", {"finger": "thin", "radius": 0.002, "max_opening": 0.04, "stroke": 0.015, "mu": 0.05}
    )
    analysis = analyze(contour, grid=128, mu_static=spec.mu)
    reach = {type(sd).__name__ + sd.family_kind if isinstance(sd, FamilySeed) else type(sd).__name__: reachability(
        contour, sd, spec.gripper).reachable for sd in analysis.minima()}  # fmt: skip
    assert reach == {"Seed": True, "FamilySeedarcs": False, "FamilySeededges": False, "CornerSeed": False}
    row = design_row(_base("keyhole", spec, None, "s", 128), analysis, spec, None)
    assert row["n_reachable"] == 2 and row["best_reachable_type"] == "1"
    u = contour.u_of_s(np.array([row["best_reachable_s1"], row["best_reachable_s2"]]))
    pts = contour.point(u)
    assert np.sort(pts[:, 0]) == pytest.approx([-0.01, 0.01], abs=1e-9)
    assert np.abs(pts[:, 1]).max() < 1e-9
    extent = np.array(json.loads(row["best_reachable_extent"]))
    assert extent.shape == (1, 2, 2)
    lo, hi = np.sort(extent[0, :, 0])
    assert lo < row["best_reachable_s1"] < hi or lo < row["best_reachable_s2"] < hi
    assert row["best_reachable_safe_range"] == pytest.approx(0.01 * 2 * np.arctan(0.05), rel=1e-9)


def test_the_embedded_cluster_keeps_short_message_logs_and_no_profiler(monkeypatch: pytest.MonkeyPatch) -> None:
    """Dask's comm logs would keep the last 1000 task messages, each with its parts' bytes; the
    embedded cluster's workers run without the statistical profiler, and without Dask's
    MALLOC_TRIM_THRESHOLD_ (glibc's dynamic mmap threshold stays on) but with its BLAS threads,
    also after an earlier cluster of this process left that variable in its environment (a
    Nanny writes its pre-spawn variables into its parent's, as the suite's other clusters do)."""
    import dask
    import distributed  # noqa: F401  (its defaults enter dask's config on import)

    from graspcore.batch.run import DASK_LOG_LENGTH, start_client

    dask_trim = str(dask.config.get("distributed.nanny.pre-spawn-environ")["MALLOC_TRIM_THRESHOLD_"])
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", dask_trim)

    before = dask.config.get("distributed.admin.low-level-log-length")
    client, cluster, n = start_client(None, 1)
    try:
        assert n == 1
        assert client.scheduler_comm.recent_message_log.maxlen == DASK_LOG_LENGTH
        comms = list(cluster.scheduler.stream_comms.values())
        assert comms and all(c.recent_message_log.maxlen == DASK_LOG_LENGTH for c in comms)

        def worker_side(dask_worker: Any) -> tuple[int, bool, str | None, str | None]:
            import os

            return (
                dask_worker.batched_stream.recent_message_log.maxlen,
                dask.config.get("distributed.worker.profile.enabled"),
                os.environ.get("MALLOC_TRIM_THRESHOLD_"),
                os.environ.get("OMP_NUM_THREADS"),
            )

        assert list(client.run(worker_side).values()) == [(DASK_LOG_LENGTH, False, None, "1")]
    finally:
        client.close()
        cluster.close()
    assert dask.config.get("distributed.admin.low-level-log-length") == before  # the caller's config is back
    assert os.environ["MALLOC_TRIM_THRESHOLD_"] == dask_trim  # and its environment
