"""The results folder: one Parquet file per finished task, written atomically, deduplicated.

``RESULTS/part-<task key>.parquet`` holds the rows of one task; it is written to a hidden
temporary name in the same folder and renamed, so a reader (``pyarrow.dataset.dataset``) or
a killed writer never sees half a file. The task key is a hash of the task's parts, their
content, the designs and the settings, so a retried task rewrites the same file with the same
rows. Everything else in the folder has a ``_`` or ``.`` name, which dataset discovery skips.
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import uuid
from collections.abc import Iterable
from typing import Any

from graspcore.batch.rows import COLUMNS, Row
from graspcore.batch.spec import DesignSpec

ROW_ID = ("part", "design")
# what makes a row current: the same part content, the same design spec and the same settings
VERSION = ("content_sha256", "design_sha256", "settings")


def schema() -> Any:
    """The pyarrow schema of every result file."""
    import pyarrow as pa

    return pa.schema([pa.field(name, getattr(pa, typ)()) for name, typ in COLUMNS])


def task_file(out: str, key: str) -> str:
    return os.path.join(out, f"part-{key}.parquet")


def result_files(out: str) -> list[str]:
    """The finished task files, sorted (the dedupe keeps the first)."""
    return sorted(glob.glob(os.path.join(glob.escape(out), "part-*.parquet")))


def write_rows(out: str, key: str, rows: list[Row]) -> str:
    """Write ``rows`` as the task file of ``key``: temp file, then rename."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows, schema=schema())
    final = task_file(out, key)
    tmp = os.path.join(out, f".tmp-{key}-{os.getpid()}-{uuid.uuid4().hex[:8]}.parquet")
    try:
        pq.write_table(table, tmp)
        # the rename is atomic; no fsync (it doubled the write): a file lost to a power cut
        # reads as corrupt, and read_keys removes it so that its rows are redone
        os.replace(tmp, final)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return final


def write_designs(out: str, designs: Iterable[DesignSpec]) -> None:
    """Each design's spec as ``out/_designs/<name>.json``, so the rows can be reopened with
    the gripper that produced them (the explorer's "Open results")."""
    folder = os.path.join(out, "_designs")
    os.makedirs(folder, exist_ok=True)
    for d in designs:
        tmp = os.path.join(folder, f".{d.name}.{os.getpid()}.tmp")
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(d.to_dict(), fh, indent=2)
        os.replace(tmp, os.path.join(folder, f"{d.name}.json"))


def read_designs(out: str) -> dict[str, DesignSpec]:
    """The designs recorded by :func:`write_designs` (unreadable ones are left out)."""
    from graspcore.batch.spec import SpecError, load_spec

    found = {}
    for p in sorted(glob.glob(os.path.join(glob.escape(out), "_designs", "*.json"))):
        try:
            spec = load_spec(p)
        except SpecError:
            continue
        found[spec.name] = spec
    return found


def remove_stale_temps(out: str) -> None:
    """Temp files of writers that died before their rename."""
    for p in glob.glob(os.path.join(glob.escape(out), ".tmp-*.parquet")):
        with contextlib.suppress(OSError):
            os.unlink(p)


def read_keys(out: str) -> list[tuple[str, dict[str, list[Any]]]]:
    """Per result file, the identifying columns (part, design, versions, error)."""
    import pyarrow.parquet as pq

    cols = [*ROW_ID, *VERSION, "error"]
    found = []
    for f in result_files(out):
        try:
            found.append((f, pq.read_table(f, columns=cols).to_pydict()))
        except Exception:  # a truncated file (a power cut after the rename): its rows are redone
            with contextlib.suppress(OSError):
                os.unlink(f)
    return found


def done_rows(out: str) -> set[tuple[Any, ...]]:
    """(part, design, content, design spec, settings) of every finished row.

    An error row for a file that could not be read at all (no content hash) is not done: the
    next run tries the file again.
    """
    done = set()
    for _, cols in read_keys(out):
        for vals in zip(*(cols[c] for c in (*ROW_ID, *VERSION, "error")), strict=True):
            if vals[2] is None and vals[-1] is not None:
                continue
            done.add(vals[:-1])
    return done


def compact(out: str, current: dict[tuple[str, str], tuple[Any, ...]]) -> tuple[int, int]:
    """Leave exactly one row per (part, design) in ``out``.

    ``current`` maps each (part, design) of this run to the version it must have; other rows
    of those pairs (an older content or spec, other settings) are dropped. Pairs not in this
    run keep their first row (files in sorted order). A file left with no rows is removed, a
    file that loses some is rewritten atomically; the others are untouched.

    Returns
    -------
    (rows dropped, files changed).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    seen: set[tuple[str, str]] = set()
    dropped = changed = 0
    for f, cols in read_keys(out):
        keep = []
        for vals in zip(*(cols[c] for c in (*ROW_ID, *VERSION)), strict=True):
            rid, ver = (vals[0], vals[1]), vals[2:]
            want = current.get(rid)
            ok = rid not in seen and (want is None or ver == want)
            if ok:
                seen.add(rid)
            keep.append(ok)
        if all(keep):
            continue
        dropped += keep.count(False)
        changed += 1
        if not any(keep):
            os.unlink(f)
            continue
        table = pq.read_table(f, schema=schema())
        table = table.filter(pa.array(keep))
        key = os.path.basename(f)[len("part-") : -len(".parquet")]
        write_rows(out, key, table.to_pylist())
    return dropped, changed


def read_results(out: str) -> Any:
    """All rows of ``out`` as a pyarrow Table (the dataset's own reader)."""
    import pyarrow.dataset as ds

    files = result_files(out)
    if not files:
        return schema().empty_table()
    return ds.dataset(out, format="parquet", schema=schema()).to_table()
