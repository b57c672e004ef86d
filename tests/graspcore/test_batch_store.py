"""The catalogue run's bookkeeping without a cluster: lazy part discovery (paths, URLs,
catalogue files), the digest sets the client holds instead of rows, the streamed
compaction, staged fragments that count only once committed, and URL parts read by the
worker against the client's hash."""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path
from typing import Any

import fsspec
import numpy as np
import pyarrow.dataset as pads
import pytest

from graspcore.batch import store
from graspcore.batch.discover import iter_parts
from graspcore.batch.rows import part_rows
from graspcore.batch.run import Settings, Staged, Task, _Plan, run_task, stream_tasks, task_key
from graspcore.batch.spec import load_spec
from graspcore.batch.synthetic import write_catalogue

ROOT = Path(__file__).resolve().parents[2]
DESIGNS = (load_spec(ROOT / "samples" / "grippers" / "thin_4mm.json"),)
GRID = 16


@pytest.fixture
def parts(tmp_path: Path) -> list[str]:
    files = write_catalogue(str(tmp_path / "parts"), 6, seed=2, formats=("json",))
    (tmp_path / "parts" / "_skip.json").write_text("{}")
    (tmp_path / "parts" / ".hidden").mkdir()
    (tmp_path / "parts" / ".hidden" / "h.json").write_text("{}")
    return sorted(files)


def test_parts_are_found_lazily_each_once_from_paths_urls_and_catalogues(tmp_path: Path, parts: list[str]) -> None:
    folder = str(tmp_path / "parts")
    it = iter_parts([folder])
    assert isinstance(it, types.GeneratorType) and list(it) == parts
    # overlapping items give each file once; a missing name is kept (it becomes an error row)
    assert list(iter_parts([parts[2], folder, f"{folder}/*.json", "nope.json"])) == [
        parts[2], *[p for p in parts if p != parts[2]], "nope.json",
    ]  # fmt: skip
    urls = [f"file://{p}" for p in parts]
    assert list(iter_parts([f"file://{folder}"])) == urls  # hidden and _ entries skipped
    assert list(iter_parts([f"file://{folder}/*.json"])) == urls
    listing = tmp_path / "catalogue.txt"
    listing.write_text(f"# a catalogue\n\n{urls[0]}\n{parts[1]}\n{folder}\n")
    # a URL and a path of the same file are two parts (the run names them differently)
    assert list(iter_parts([f"@{listing}"])) == [urls[0], parts[1], parts[0], *parts[2:]]


def _rows_of(task: Task) -> list[dict[str, Any]]:
    done, rows = run_task(task)
    assert isinstance(rows, list) and done.n_rows == len(rows)
    return rows


def test_done_rows_are_digests_and_the_compaction_keeps_the_current_version(tmp_path: Path, parts: list[str]) -> None:
    out = str(tmp_path / "out")
    store.check_writable(out)
    st = Settings(grid=GRID)
    account = _Plan(out=out)
    tasks = list(stream_tasks(iter_parts(parts[:4]), DESIGNS, st, store.done_digests(out), 2, account))
    assert [len(t.parts) for t in tasks] == [2, 2] and all(t.data[0] is not None for t in tasks)
    for t in tasks:
        store.write_rows(out, t.key, _rows_of(t))
    done = store.done_digests(out)
    assert done.dtype == np.uint64 and len(done) == 4 and np.all(np.diff(done.astype(np.int64)) != 0)
    assert {store.row_digest(*k) for k in store.done_rows(out)} == set(done.tolist())
    # a part edited since: only it is redone, and the compaction drops its old row
    Path(parts[0]).write_text(Path(parts[5]).read_text())
    account = _Plan(out=out)
    again = list(stream_tasks(iter_parts(parts[:4]), DESIGNS, st, store.done_digests(out), 2, account))
    assert [[p.part for p in t.parts] for t in again] == [[parts[0]]] and account.skipped == 3
    store.write_rows(out, again[0].key, _rows_of(again[0]))
    assert len(pads.dataset(out).to_table()) == 5
    assert store.compact(out, account.current) == (1, 3)  # the three task files merged into one
    assert [os.path.basename(f)[:12] for f in store.result_files(out)] == [store.MERGED_PREFIX]
    table = pads.dataset(out).to_table().to_pylist()
    assert sorted(r["part"] for r in table) == sorted(parts[:4])
    sha = hashlib.sha256(Path(parts[0]).read_bytes()).hexdigest()
    assert next(r for r in table if r["part"] == parts[0])["content_sha256"] == sha
    assert store.compact(out, account.current) == (0, 0)


def test_a_staged_fragment_counts_only_once_committed(tmp_path: Path, parts: list[str]) -> None:
    out = f"file://{tmp_path / 'out'}"
    store.check_writable(out)
    st = Settings(grid=GRID)
    (task,) = stream_tasks(iter_parts(parts[:2]), DESIGNS, st, store.done_digests(out), 2, _Plan(out=out))
    done, staged = run_task(Task(task.key, task.parts, task.designs, st, task.data, out=out))
    assert isinstance(staged, Staged) and staged.internal == () and done.n_rows == 2
    assert os.path.basename(staged.path).startswith(".tmp-") and len(store.done_digests(out)) == 0
    store.remove_stale_temps(out)  # a client that died before committing: the rows are redone
    assert not os.path.exists(staged.path) and len(store.done_digests(out)) == 0
    _, staged = run_task(Task(task.key, task.parts, task.designs, st, task.data, out=out))
    assert isinstance(staged, Staged)
    store.commit(out, staged.path, task.key)
    assert len(store.done_digests(out)) == 2 and os.listdir(tmp_path / "out") == [f"part-{task.key}.parquet"]


def test_a_url_part_is_read_by_the_worker_and_checked_against_the_clients_hash(parts: list[str]) -> None:
    fs = fsspec.filesystem("memory")
    data = Path(parts[0]).read_bytes()
    fs.pipe("/graspcore-test/a.json", data)
    try:
        url = "memory:///graspcore-test/a.json"
        st = Settings(grid=GRID)
        (task,) = stream_tasks(iter_parts([url]), DESIGNS, st, store.done_digests("memory:///graspcore-empty"), 5,
                               _Plan())  # fmt: skip
        assert task.data == (None,) and task.parts[0].sha256 == hashlib.sha256(data).hexdigest()
        (row,) = _rows_of(task)
        (ref,) = part_rows(url, parts[0], DESIGNS, st.sha256, GRID)
        assert row | {"analysis_ms": 0} == ref | {"part": url, "analysis_ms": 0}
        fs.pipe("/graspcore-test/a.json", Path(parts[1]).read_bytes())  # changed after the client read it
        (row,) = _rows_of(task)
        assert row["error"].startswith(f"{store.WORKER_READ} {url} as the client did: it changed in between")
        fs.rm("/graspcore-test/a.json")
        (row,) = _rows_of(task)
        assert row["error"].startswith(f"{store.WORKER_READ} {url} (")
        # such rows are redone by the next run, not taken as done
        assert store._redo(row["content_sha256"], row["error"])
    finally:
        if fs.exists("/graspcore-test"):
            fs.rm("/graspcore-test", recursive=True)


def test_task_keys_are_those_of_the_parts_and_their_content(parts: list[str]) -> None:
    st = Settings(grid=GRID)
    (a,) = stream_tasks(iter_parts(parts[:2]), DESIGNS, st, store.done_digests("memory:///graspcore-empty"), 5,
                        _Plan())  # fmt: skip
    assert a.key == task_key(a.parts, DESIGNS, st)


def _fake_rows(parts: range, content: str = "c", design: str = "d") -> list[dict[str, Any]]:
    """Rows of the current schema with only their keys (the merge never reads the figures)."""
    from graspcore.batch.rows import COLUMN_NAMES

    rows = []
    for i in parts:
        row: dict[str, Any] = dict.fromkeys(COLUMN_NAMES)
        row.update(part=f"p{i:04d}", design=design, content_sha256=content, design_sha256="D", settings="s")
        row.update(n_reachable=i, best_reachable_blocked_by=f"why {i}")
        rows.append(row)
    return rows


def _current(parts: range, content: str = "c") -> store.Current:
    cur = store.Current()
    for i in parts:
        cur.add(f"p{i:04d}", "d", content, "D", "s")
    return cur


def _visible(out: str) -> list[tuple[str, str]]:
    t = pads.dataset(store.result_files(out), format="parquet", schema=store.schema()).to_table()
    return sorted(zip(t["part"].to_pylist(), t["content_sha256"].to_pylist(), strict=True))


def test_compaction_merges_the_fragments_each_row_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """40 fragments (worker-staged and committed, as --worker-writes leaves them) of 5 rows,
    one task written twice and 5 parts since edited: the compaction leaves merged files of at
    most MERGED_ROWS rows, each (part, design) once, at its current version."""
    monkeypatch.setattr(store, "MERGED_ROWS", 60)
    out = f"file://{tmp_path / 'out'}"
    store.check_writable(out)
    for k in range(40):
        rows = _fake_rows(range(5 * k, 5 * k + 5))
        store.commit(out, store.stage_rows(out, f"k{k:02d}", rows), f"k{k:02d}")
    store.write_rows(out, "again", _fake_rows(range(0, 5)))  # a task that ran twice: the same rows
    store.write_rows(out, "edited", _fake_rows(range(10, 15), content="new"))
    assert len(store.result_files(out)) == 42 and len(_visible(out)) == 210
    current = store.Current()
    for i in range(200):
        current.add(f"p{i:04d}", "d", "new" if 10 <= i < 15 else "c", "D", "s")
    assert store.compact(out, current) == (10, 42)
    files = store.result_files(out)
    assert all(os.path.basename(f).startswith(store.MERGED_PREFIX) for f in files)
    sizes = [pads.dataset(f, format="parquet").count_rows() for f in files]
    assert len(files) == 4 and sum(sizes) == 200 and max(sizes) <= 60
    expected = sorted((f"p{i:04d}", "new" if 10 <= i < 15 else "c") for i in range(200))
    assert _visible(out) == expected
    t = store.read_results(out).to_pylist()
    assert sorted((r["part"], r["n_reachable"], r["best_reachable_blocked_by"]) for r in t) == [
        (f"p{i:04d}", i, f"why {i}") for i in range(200)
    ]
    assert os.listdir(tmp_path / "out" / "_merging") == []
    assert store.compact(out, current) == (0, 0)  # nothing left to merge: the files stay
    assert store.result_files(out) == files
    # the next run's fragments join a merged file left small (below half MERGED_ROWS)
    store.write_rows(out, "next", _fake_rows(range(200, 203)))
    assert store.compact(out, _current(range(200, 203))) == (0, 2)
    assert len(store.result_files(out)) == 4 and len(_visible(out)) == 203


def test_a_merge_cut_short_is_finished_by_the_next_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = str(tmp_path / "out")
    store.check_writable(out)
    for k in range(3):
        store.write_rows(out, f"k{k}", _fake_rows(range(3 * k, 3 * k + 3)))
    # the client dies after renaming the merged file, before removing its sources
    monkeypatch.setattr(store, "_finish", lambda fs, root, journal: None)
    store.compact(out, _current(range(9)))
    assert len(store.result_files(out)) == 4 and len(_visible(out)) == 18  # visible twice meanwhile
    monkeypatch.undo()
    assert store.finish_merges(out) == 1
    assert [os.path.basename(f)[:12] for f in store.result_files(out)] == [store.MERGED_PREFIX]
    assert _visible(out) == [(f"p{i:04d}", "c") for i in range(9)]
    # a journal whose merged file was never renamed: the sources stay, the journal goes
    store.write_rows(out, "k9", _fake_rows(range(9, 12)))
    (tmp_path / "out" / "_merging" / "part-merged-x.parquet.json").write_text(
        '{"merged": "part-merged-x.parquet", "sources": ["part-k9.parquet"]}'
    )
    assert store.finish_merges(out) == 1 and len(_visible(out)) == 12
    assert os.listdir(tmp_path / "out" / "_merging") == []


def test_rows_of_an_older_schema_are_merged_with_nulls_in_the_new_columns(tmp_path: Path) -> None:
    """A results folder of schema 3 (no n_blocked, best_reachable_blocked_by): its rows of
    parts not in this run are kept, merged into the current schema, the new columns null."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = str(tmp_path / "out")
    store.check_writable(out)
    old_schema = pa.schema([f for f in store.schema() if f.name not in ("n_blocked", "best_reachable_blocked_by")])
    old = [{k: v for k, v in r.items() if k in old_schema.names} for r in _fake_rows(range(0, 4), content="v3")]
    pq.write_table(pa.Table.from_pylist(old, schema=old_schema), tmp_path / "out" / "part-old.parquet")
    store.write_rows(out, "new", _fake_rows(range(2, 6)))
    # this run has parts 2..5 at their new version: the old rows of 2, 3 are dropped
    assert store.compact(out, _current(range(2, 6))) == (2, 2)
    t = store.read_results(out).to_pylist()
    got = sorted((r["part"], r["content_sha256"], r["n_reachable"], r["best_reachable_blocked_by"]) for r in t)
    assert got == [("p0000", "v3", 0, None), ("p0001", "v3", 1, None)] + [
        (f"p{i:04d}", "c", i, f"why {i}") for i in range(2, 6)
    ]
