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
    assert store.compact(out, account.current) == (1, 1)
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
