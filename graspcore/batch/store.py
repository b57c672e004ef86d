"""The results folder: one Parquet file per finished task, written atomically, deduplicated.

``RESULTS/part-<task key>.parquet`` holds the rows of one task; it is written to a hidden
temporary name in the same folder and renamed, so a reader (``pyarrow.dataset.dataset``) or
a killed writer never sees half a file. RESULTS is a local folder or any fsspec URL
(``file://``, ``s3://``, ``gs://``, ...): every access goes through its fsspec filesystem, and
the client commits every file here: the workers send their rows back, or with
``--worker-writes`` stage them under a hidden name here themselves (:func:`stage_rows`), and a
fragment counts only once the client has renamed it (:func:`commit`). On an object store the
"rename" is a copy of a hidden object, each of which appears whole. The task key is a hash of the task's parts, their
content, the designs and the settings, so a retried task rewrites the same file with the same
rows. Everything else in the folder has a ``_`` or ``.`` name, which dataset discovery skips.

**Fragments are merged.** A task file holds a few rows (25 parts × the designs): 10⁵ parts make
4000 of them. The compaction at the end of a run (:func:`compact`) merges them (and merged files
left small by earlier runs) into ``part-merged-<uuid>.parquet`` files of up to
:data:`MERGED_ROWS` rows, streamed batch by batch, without the rows it drops. A merge writes its
file under a hidden name, records its sources in a journal ``_merging/<name>.json``, renames
the file, removes the sources and then the journal; a merge cut short is finished by
:func:`finish_merges` (at the start of a run and of a compaction): with the merged file in
place its sources still there are removed, without it the journal is. So every row is in
exactly one visible file except while a merge is removing its sources.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import uuid
from collections.abc import Iterable, Iterator
from typing import Any

from graspcore.batch.rows import COLUMNS, Row
from graspcore.batch.spec import DesignSpec

ROW_ID = ("part", "design")
# an error row saying a worker could not read a URL part (or read other bytes than the
# client): a fault of the cluster or of the moment, not of the part, so it is not done
WORKER_READ = "the worker cannot read"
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


def probe_writable(out: str) -> str:
    """ "" if this process can write and remove a file in ``out``, else the one-line reason
    (run on each worker for ``--worker-writes``)."""
    from graspcore.batch.rows import one_line

    try:
        fs, root = fs_of(out)
        fs.makedirs(root, exist_ok=True)
        probe = f"{root}/.probe-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        with fs.open(probe, "wb") as fh:
            fh.write(b"graspcore")
        fs.rm(probe)
    except Exception as exc:
        return one_line(exc)
    return ""


def check_writable(out: str) -> None:
    """Create ``out`` and prove the client can write and remove a file in it.

    Raises
    ------
    ContourError
        One line naming ``out`` and the reason.
    """
    from graspcore.errors import ContourError

    why = probe_writable(out)
    if why:
        raise ContourError(f"cannot write the results to {out}: {why}")


def task_file(out: str, key: str) -> str:
    """The path (on ``out``'s filesystem) of the rows of task ``key``."""
    return f"{fs_of(out)[1]}/part-{key}.parquet"


MERGED_PREFIX = "part-merged-"
# rows per merged file: large enough that 10⁵ parts make a few files, small enough that a
# reader's row groups and a rewrite stay cheap
MERGED_ROWS = 50_000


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
    return commit(out, stage_rows(out, key, rows), key)


def stage_rows(out: str, key: str, rows: list[Row]) -> str:
    """Write ``rows`` to a hidden staging file under ``out`` and return its path there.

    Dataset discovery skips it (a ``.`` name) and so does the bookkeeping: the rows count
    only once :func:`commit` has renamed it. A worker that writes its rows itself
    (``--worker-writes``) stages them with this; the client commits. A staging file never
    committed (its writer or the client died) is removed by :func:`remove_stale_temps`.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows, schema=schema())
    fs, root = fs_of(out)
    tmp = f"{root}/.tmp-{key}-{os.getpid()}-{uuid.uuid4().hex[:8]}.parquet"
    try:
        with fs.open(tmp, "wb") as fh:
            pq.write_table(table, fh)
    except BaseException:
        with contextlib.suppress(Exception):
            fs.rm(tmp)
        raise
    return tmp


def commit(out: str, staged: str, key: str) -> str:
    """Rename the staging file ``staged`` to the task file of ``key``: from then on its rows count.

    The rename is atomic on a local disk; no fsync (it doubled the write): a file lost to a
    power cut reads as corrupt, and :func:`iter_keys` removes it so that its rows are redone.
    """
    fs, root = fs_of(out)
    final = f"{root}/part-{key}.parquet"
    try:
        fs.mv(staged, final)
    finally:
        if fs.exists(staged):
            fs.rm(staged)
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


def iter_keys(out: str) -> Iterator[tuple[str, dict[str, list[Any]]]]:
    """Per result file, one at a time, the identifying columns (part, design, versions, error).

    A file that cannot be read (truncated by a power cut after its rename) is removed, so
    that its rows are redone.
    """
    import pyarrow.parquet as pq

    cols = [*ROW_ID, *VERSION, "error"]
    fs, _ = fs_of(out)
    for f in result_files(out):
        try:
            with fs.open(f, "rb") as fh:
                keys = pq.read_table(fh, columns=cols).to_pydict()
        except Exception:
            with contextlib.suppress(OSError):
                fs.rm(f)
            continue
        yield f, keys


def read_keys(out: str) -> list[tuple[str, dict[str, list[Any]]]]:
    """:func:`iter_keys` as a list (small folders, tests)."""
    return list(iter_keys(out))


def _digest(fields: Iterable[str | None]) -> int:
    doc = "\x1e".join("\x00" if f is None else f for f in fields)
    return int.from_bytes(hashlib.blake2b(doc.encode("utf-8", "surrogateescape"), digest_size=8).digest())


def row_digest(part: str, design: str, content: str | None, design_sha: str, settings: str) -> int:
    """A row's identity and version as 8 bytes (the bookkeeping's unit, see :func:`done_digests`).

    Two different rows share a digest with probability about 2⁻⁶⁴ per pair: over 10⁵ rows
    done and 10⁵ asked about, a part wrongly taken as done about once in 10⁹ runs.
    """
    return _digest((part, design, content, design_sha, settings))


def id_digest(part: str, design: str) -> int:
    """The (part, design) pair as 8 bytes."""
    return _digest((part, design))


def _sorted(values: Iterable[int]) -> Any:
    import numpy as np

    return np.unique(np.fromiter(values, dtype=np.uint64))


def contains(table: Any, value: int) -> bool:
    """Whether the sorted uint64 array ``table`` holds ``value``."""
    import numpy as np

    i = int(np.searchsorted(table, np.uint64(value)))
    return i < len(table) and int(table[i]) == value


def done_digests(out: str) -> Any:
    """:func:`row_digest` of every finished row, a sorted ``numpy.uint64`` array (8 bytes a row:
    the client never holds the rows themselves).

    An error row for a file that could not be read at all (no content hash), or that a worker
    could not read, is not done: the next run tries the file again.
    """

    def digests() -> Iterator[int]:
        for _, cols in iter_keys(out):
            for vals in zip(*(cols[c] for c in (*ROW_ID, *VERSION, "error")), strict=True):
                if _redo(vals[2], vals[-1]):
                    continue
                yield row_digest(*vals[:-1])

    return _sorted(digests())


def _redo(content: str | None, error: str | None) -> bool:
    """An error row to try again: the file could not be read at all (no content hash), or a
    worker could not read the URL part."""
    return error is not None and (content is None or error.startswith(WORKER_READ))


def done_rows(out: str) -> set[tuple[Any, ...]]:
    """(part, design, content, design spec, settings) of every finished row, as tuples (small
    folders, tests; the run uses :func:`done_digests`)."""
    done = set()
    for _, cols in iter_keys(out):
        for vals in zip(*(cols[c] for c in (*ROW_ID, *VERSION, "error")), strict=True):
            if _redo(vals[2], vals[-1]):
                continue
            done.add(vals[:-1])
    return done


class Current:
    """The version each (part, design) of this run must have, as two growing arrays of
    8-byte digests (:func:`id_digest`, :func:`row_digest`): 16 bytes a row."""

    def __init__(self) -> None:
        from array import array

        self.ids = array("Q")
        self.rows = array("Q")

    def add(self, part: str, design: str, content: str | None, design_sha: str, settings: str) -> None:
        self.ids.append(id_digest(part, design))
        self.rows.append(row_digest(part, design, content, design_sha, settings))


# rows per record batch when a result file is rewritten by :func:`compact`
COMPACT_BATCH = 4096


def compact(out: str, current: Current) -> tuple[int, int]:
    """Leave exactly one row per (part, design) in ``out``, the task files merged.

    ``current`` holds each (part, design) of this run with the version it must have; other
    rows of those pairs (an older content or spec, other settings) are dropped. Pairs not in
    this run keep their first row (files in sorted order). The task files (fragments) and the
    merged files with fewer than half :data:`MERGED_ROWS` rows left are merged, a group of
    up to :data:`MERGED_ROWS` kept rows into one new ``part-merged-*`` file (see the module
    docstring); of the other files, one left with no rows is removed, one that loses some is
    rewritten atomically; the rest are untouched. Everything is streamed batch by batch
    through a filter. Memory: 16 bytes a row of the dataset (its digests) and a few record
    batches, never the rows.

    Returns
    -------
    (rows dropped, files changed: removed, rewritten or merged into another).
    """
    import numpy as np

    finish_merges(out)
    run_ids, run_rows = _sorted(current.ids), _sorted(current.rows)
    files: list[str] = []
    sizes: list[int] = []
    ids: list[Any] = []
    rows: list[Any] = []
    for f, cols in iter_keys(out):
        keys = list(zip(*(cols[c] for c in (*ROW_ID, *VERSION)), strict=True))
        files.append(f)
        sizes.append(len(keys))
        ids.append(np.fromiter((id_digest(k[0], k[1]) for k in keys), dtype=np.uint64, count=len(keys)))
        rows.append(np.fromiter((row_digest(*k) for k in keys), dtype=np.uint64, count=len(keys)))
    if not files:
        return 0, 0
    all_ids, all_rows = np.concatenate(ids), np.concatenate(rows)
    del ids, rows
    # a pair of this run keeps only its current version; then the first row of each pair
    ok = ~np.isin(all_ids, run_ids) | np.isin(all_rows, run_rows)
    cand = np.flatnonzero(ok)
    _, first = np.unique(all_ids[cand], return_index=True)
    keep = np.zeros(len(all_ids), dtype=bool)
    keep[cand[first]] = True
    fs, _ = fs_of(out)
    dropped = changed = 0
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    groups: list[list[tuple[str, Any]]] = [[]]
    kept_in_group = 0
    for f, lo, hi in zip(files, bounds[:-1], bounds[1:], strict=True):
        mask = keep[lo:hi]
        n_keep = int(mask.sum())
        dropped += len(mask) - n_keep
        if n_keep and (not _merged(f) or n_keep < MERGED_ROWS // 2):
            if kept_in_group + n_keep > MERGED_ROWS and groups[-1]:
                groups.append([])
                kept_in_group = 0
            groups[-1].append((f, mask))
            kept_in_group += n_keep
            continue
        if mask.all():
            continue
        changed += 1
        if not n_keep:
            fs.rm(f)
            continue
        _rewrite(out, f, mask)
    for group in groups:
        if not group or (len(group) == 1 and _merged(group[0][0]) and group[0][1].all()):
            continue  # a merged file alone that loses nothing
        _merge(out, group)
        changed += len(group)
    return dropped, changed


def _merged(f: str) -> bool:
    return os.path.basename(f).startswith(MERGED_PREFIX)


def _conform(batch: Any) -> Any:
    """A record batch of a result file in the current :func:`schema`: the columns of a file
    written under an older schema are taken by name, the ones it lacks are null."""
    import pyarrow as pa

    sch = schema()
    if batch.schema.equals(sch):
        return batch
    cols = []
    for fld in sch:
        i = batch.schema.get_field_index(fld.name)
        cols.append(batch.column(i).cast(fld.type) if i >= 0 else pa.nulls(batch.num_rows, fld.type))
    return pa.RecordBatch.from_arrays(cols, schema=sch)


def _kept_batches(fs: Any, f: str, mask: Any) -> Iterator[Any]:
    """The record batches of result file ``f`` with the rows where ``mask`` (one bool per row
    of the file, in order), each conformed to :func:`schema`; batches left empty are skipped.
    Read :data:`COMPACT_BATCH` rows at a time (both the compaction's merge and its rewrite)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    with fs.open(f, "rb") as src:
        at = 0
        for batch in pq.ParquetFile(src).iter_batches(batch_size=COMPACT_BATCH):
            kept = batch.filter(pa.array(mask[at : at + batch.num_rows]))
            at += batch.num_rows
            if kept.num_rows:
                yield _conform(kept)


def _merge(out: str, group: list[tuple[str, Any]]) -> str:
    """Merge the files of ``group`` (each with its keep mask) into one new merged file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    fs, root = fs_of(out)
    name = f"{MERGED_PREFIX}{uuid.uuid4().hex}.parquet"
    final = f"{root}/{name}"
    tmp = f"{root}/.tmp-merge-{os.getpid()}-{uuid.uuid4().hex[:8]}.parquet"
    journal = f"{root}/_merging/{name}.json"
    try:
        with fs.open(tmp, "wb") as dst:
            writer = pq.ParquetWriter(dst, schema())
            pending: list[Any] = []
            n_pending = 0
            for f, mask in group:
                for kept in _kept_batches(fs, f, mask):
                    pending.append(kept)
                    n_pending += kept.num_rows
                    if n_pending >= COMPACT_BATCH:  # row groups of a few thousand rows, not of 25
                        writer.write_table(pa.Table.from_batches(pending, schema=schema()))
                        pending, n_pending = [], 0
            if pending:
                writer.write_table(pa.Table.from_batches(pending, schema=schema()))
            writer.close()
        fs.makedirs(f"{root}/_merging", exist_ok=True)
        with fs.open(f"{journal}.tmp", "w", encoding="utf-8") as fh:
            json.dump({"merged": name, "sources": [os.path.basename(f) for f, _ in group]}, fh)
        fs.mv(f"{journal}.tmp", journal)
        fs.mv(tmp, final)
    finally:
        if fs.exists(tmp):
            fs.rm(tmp)
    _finish(fs, root, journal)
    return final


def _finish(fs: Any, root: str, journal: str) -> None:
    """Complete the merge of ``journal``: remove its sources if its merged file is in place."""
    with fs.open(journal, "r", encoding="utf-8") as fh:
        doc = json.load(fh)
    if fs.exists(f"{root}/{doc['merged']}"):
        for src in doc["sources"]:
            if fs.exists(f"{root}/{src}"):
                fs.rm(f"{root}/{src}")
    fs.rm(journal)


def finish_merges(out: str) -> int:
    """Finish the merges that a killed client left half done (see the module docstring);
    returns how many there were."""
    fs, root = fs_of(out)
    journals = [str(p) for p in fs.glob(f"{root}/_merging/*.json")]
    for j in journals:
        try:
            _finish(fs, root, j)
        except (OSError, ValueError, KeyError):  # a journal cut short: its merge never renamed
            with contextlib.suppress(OSError):
                fs.rm(j)
    return len(journals)


def _rewrite(out: str, f: str, mask: Any) -> None:
    """Rewrite result file ``f`` with the rows where ``mask``, batch by batch, atomically."""
    import pyarrow.parquet as pq

    fs, root = fs_of(out)
    tmp = f"{root}/.tmp-compact-{os.getpid()}-{uuid.uuid4().hex[:8]}.parquet"
    try:
        with fs.open(tmp, "wb") as dst:
            writer = pq.ParquetWriter(dst, schema())
            for kept in _kept_batches(fs, f, mask):
                writer.write_batch(kept)
            writer.close()
        fs.mv(tmp, f)
    finally:
        if fs.exists(tmp):
            fs.rm(tmp)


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
