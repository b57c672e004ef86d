"""The results folder: one Parquet file per finished task, written atomically, deduplicated.

``RESULTS/part-<task key>.parquet`` holds the rows of one task; it is written to a hidden
temporary name in the same folder and renamed, so a reader (``pyarrow.dataset.dataset``) or
a killed writer never sees half a file. RESULTS is a local folder or any fsspec URL
(``file://``, ``s3://``, ``gs://``, ...): every access goes through its fsspec filesystem, and
only the client writes here (the workers send their rows back). On an object store the
"rename" is a copy of a hidden object, each of which appears whole. The task key is a hash of the task's parts, their
content, the designs and the settings, so a retried task rewrites the same file with the same
rows. Everything else in the folder has a ``_`` or ``.`` name, which dataset discovery skips.
"""

from __future__ import annotations

import contextlib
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


def fs_of(out: str) -> tuple[Any, str]:
    """The fsspec filesystem of ``out`` (a path or URL) and the folder's path on it."""
    from fsspec.core import url_to_fs

    fs, root = url_to_fs(out)
    return fs, str(root).rstrip("/") or "/"


def check_writable(out: str) -> None:
    """Create ``out`` and prove the client can write and remove a file in it.

    Raises
    ------
    ContourError
        One line naming ``out`` and the reason.
    """
    from graspcore.batch.rows import one_line
    from graspcore.errors import ContourError

    try:
        fs, root = fs_of(out)
        fs.makedirs(root, exist_ok=True)
        probe = f"{root}/.probe-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        with fs.open(probe, "wb") as fh:
            fh.write(b"graspcore")
        fs.rm(probe)
    except Exception as exc:
        raise ContourError(f"cannot write the results to {out}: {one_line(exc)}") from exc


def task_file(out: str, key: str) -> str:
    """The path (on ``out``'s filesystem) of the rows of task ``key``."""
    return f"{fs_of(out)[1]}/part-{key}.parquet"


def result_files(out: str) -> list[str]:
    """The finished task files, sorted (the dedupe keeps the first)."""
    fs, root = fs_of(out)
    try:
        names = fs.ls(root, detail=False)
    except FileNotFoundError:
        return []
    files = [str(n) for n in names if os.path.basename(str(n).rstrip("/")).startswith("part-")]
    return sorted(f for f in files if f.endswith(".parquet"))


def write_rows(out: str, key: str, rows: list[Row]) -> str:
    """Write ``rows`` as the task file of ``key``: temp file, then rename."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows, schema=schema())
    fs, root = fs_of(out)
    final = f"{root}/part-{key}.parquet"
    tmp = f"{root}/.tmp-{key}-{os.getpid()}-{uuid.uuid4().hex[:8]}.parquet"
    try:
        with fs.open(tmp, "wb") as fh:
            pq.write_table(table, fh)
        # the rename is atomic on a local disk; no fsync (it doubled the write): a file lost to
        # a power cut reads as corrupt, and read_keys removes it so that its rows are redone
        fs.mv(tmp, final)
    finally:
        if fs.exists(tmp):
            fs.rm(tmp)
    return final


def write_designs(out: str, designs: Iterable[DesignSpec]) -> None:
    """Each design's spec as ``out/_designs/<name>.json``, so the rows can be reopened with
    the gripper that produced them (the explorer's "Open results")."""
    fs, root = fs_of(out)
    folder = f"{root}/_designs"
    fs.makedirs(folder, exist_ok=True)
    for d in designs:
        tmp = f"{folder}/.{d.name}.{os.getpid()}.tmp"
        with fs.open(tmp, "w", encoding="utf-8") as fh:
            json.dump(d.to_dict(), fh, indent=2)
        fs.mv(tmp, f"{folder}/{d.name}.json")


def read_designs(out: str) -> dict[str, DesignSpec]:
    """The designs recorded by :func:`write_designs` (unreadable ones are left out)."""
    from graspcore.batch.spec import SpecError, spec_from_dict

    fs, root = fs_of(out)
    found = {}
    for p in sorted(fs.glob(f"{root}/_designs/*.json")):
        try:
            with fs.open(p, "r", encoding="utf-8") as fh:
                doc = json.load(fh)
            spec = spec_from_dict(os.path.splitext(os.path.basename(p))[0], doc, where=str(p))
        except (SpecError, ValueError, OSError):
            continue
        found[spec.name] = spec
    return found


def remove_stale_temps(out: str) -> None:
    """Temp files of writers that died before their rename."""
    fs, root = fs_of(out)
    for p in fs.glob(f"{root}/.tmp-*.parquet"):
        with contextlib.suppress(OSError):
            fs.rm(p)


def read_keys(out: str) -> list[tuple[str, dict[str, list[Any]]]]:
    """Per result file, the identifying columns (part, design, versions, error)."""
    import pyarrow.parquet as pq

    cols = [*ROW_ID, *VERSION, "error"]
    found = []
    fs, _ = fs_of(out)
    for f in result_files(out):
        try:
            with fs.open(f, "rb") as fh:
                found.append((f, pq.read_table(fh, columns=cols).to_pydict()))
        except Exception:  # a truncated file (a power cut after the rename): its rows are redone
            with contextlib.suppress(OSError):
                fs.rm(f)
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

    fs, _ = fs_of(out)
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
            fs.rm(f)
            continue
        with fs.open(f, "rb") as fh:
            table = pq.read_table(fh, schema=schema())
        table = table.filter(pa.array(keep))
        key = os.path.basename(f)[len("part-") : -len(".parquet")]
        write_rows(out, key, table.to_pylist())
    return dropped, changed


def read_results(out: str) -> Any:
    """All rows of ``out`` as a pyarrow Table (the dataset's own reader)."""
    return dataset(out).to_table()


def dataset(out: str) -> Any:
    """The result files of ``out`` as a ``pyarrow.dataset.Dataset``: scan the columns (and
    filter the rows) you need instead of loading it whole."""
    import pyarrow.dataset as ds

    files = result_files(out)
    if not files:
        return ds.dataset(schema().empty_table())
    fs, _ = fs_of(out)
    return ds.dataset(files, format="parquet", schema=schema(), filesystem=fs)


# result files per dataset in :func:`scan`: a dataset of thousands of small files holds every
# fragment's metadata at once (about 100 kB each: +390 MiB for 4000 files), a few hundred do not
SCAN_FILES = 256


def scan(out: str, columns: list[str], filter: Any = None) -> Any:
    """``columns`` of the rows of ``out`` matching ``filter`` (a ``pyarrow.dataset`` expression)
    as one pyarrow Table, read :data:`SCAN_FILES` result files at a time."""
    import pyarrow as pa
    import pyarrow.dataset as ds

    files = result_files(out)
    if not files:
        return schema().empty_table().select(columns)
    fs, _ = fs_of(out)
    tables = []
    for i in range(0, len(files), SCAN_FILES):
        part = ds.dataset(files[i : i + SCAN_FILES], format="parquet", schema=schema(), filesystem=fs)
        tables.append(part.to_table(columns=columns, filter=filter))
    return pa.concat_tables(tables)
