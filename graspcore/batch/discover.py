"""Parts of a catalogue run: files, folders (walked, hidden entries skipped), globs, fsspec
URLs and catalogue files listing them, found lazily (nothing here holds the whole list)."""

from __future__ import annotations

import glob
import hashlib
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

# Extensions picked up from folders and globs; a file named explicitly is read whatever its name.
PART_EXTENSIONS = (".json", ".svg", ".csv", ".txt", ".npy", ".dxf", ".png", ".jpg", ".jpeg")
_GLOB_CHARS = set("*?[")
# ``@FILE``: a catalogue, one part (path or URL) per line; blank lines and ``#`` comments skipped
CATALOGUE_PREFIX = "@"


@dataclass(frozen=True)
class PartRef:
    """A part to analyse.

    Attributes
    ----------
    part : the path or URL as given (or as expanded from a folder or glob): the row's ``part``.
    path : the absolute path the client reads, or the part's fsspec URL (which the workers
        read themselves, see :func:`is_url`).
    sha256 : hash of the file's bytes as read by the client (None if unreadable or not read
        yet; the run then gives the part error rows).
    """

    part: str
    path: str
    sha256: str | None


def is_url(part: str) -> bool:
    """Whether ``part`` is an fsspec URL (``file://``, ``s3://``, ``memory://``, ...)."""
    return "://" in part


def expand(parts: list[str]) -> list[str]:
    """:func:`iter_parts` as a list (small catalogues, tests)."""
    return list(iter_parts(parts))


def iter_parts(parts: Iterable[str]) -> Iterator[str]:
    """Files named by ``parts``, in order, each once (by absolute path or URL), lazily.

    A folder gives every file with a :data:`PART_EXTENSIONS` extension under it (sorted,
    hidden files and folders and ``_``-prefixed ones skipped: they are bookkeeping, e.g. a
    results folder); a glob gives its sorted matches the same way; a URL (:func:`is_url`) of
    a folder or with a glob is listed through its fsspec filesystem the same way; ``@FILE``
    reads FILE's lines as more parts. A name that is neither an existing path nor a glob with
    matches is kept as is, so it becomes an error row.

    Duplicates are dropped by an 8-byte digest of each absolute path (a set of ints, about
    60 bytes a part), and only when more than one item or a glob could repeat a file: one
    folder is walked without any.
    """
    items = list(parts)
    single_folder = len(items) == 1 and not is_url(items[0]) and os.path.isdir(items[0])
    seen: set[int] | None = None if single_folder else set()
    for item in items:
        for p in _one(item):
            if seen is not None:
                key = p if is_url(p) else os.path.abspath(p)
                h = int.from_bytes(hashlib.blake2b(key.encode("utf-8", "surrogateescape"), digest_size=8).digest())
                if h in seen:
                    continue
                seen.add(h)
            yield p


def _one(item: str) -> Iterator[str]:
    if item.startswith(CATALOGUE_PREFIX) and len(item) > 1:
        yield from _catalogue(item[1:])
    elif is_url(item):
        yield from _url(item)
    elif os.path.isdir(item):
        yield from _walk(item)
    elif os.path.exists(item) or not (_GLOB_CHARS & set(item)):
        yield item
    else:
        matches = sorted(glob.glob(item, recursive=True))
        if not matches:
            yield item
        for m in matches:
            if os.path.isdir(m):
                yield from _walk(m)
            elif _wanted(os.path.basename(m)):
                yield m


def _catalogue(path: str) -> Iterator[str]:
    """The parts listed in a catalogue file (each line as a PARTS item: a folder is walked)."""
    from graspcore.errors import ContourError

    try:
        fh = open(path, encoding="utf-8")  # noqa: SIM115 (read line by line, closed below)
    except OSError as exc:
        raise ContourError(f"cannot read the catalogue {path}: {exc.strerror or exc}") from exc
    with fh:
        for line in fh:
            line = line.strip()
            if line and not line.startswith("#"):
                yield from _one(line)


def _url(url: str) -> Iterator[str]:
    """A URL's files: a folder listed recursively, a glob matched, anything else as is."""
    from fsspec.core import url_to_fs

    fs, path = url_to_fs(url)
    if _GLOB_CHARS & set(path):
        found = sorted(str(p) for p in fs.glob(path))
    elif fs.isdir(path):
        root = str(path).rstrip("/")
        found = [
            str(p) for p in sorted(fs.find(path))
            if _wanted(os.path.basename(str(p))) and not _hidden(str(p)[len(root) :])
        ]  # fmt: skip
    else:
        yield url
        return
    for p in found:
        if _wanted(os.path.basename(p)):
            yield fs.unstrip_protocol(p)


def _hidden(rel: str) -> bool:
    return any(c.startswith((".", "_")) for c in rel.split("/") if c)


def _wanted(name: str) -> bool:
    return not name.startswith((".", "_")) and name.lower().endswith(PART_EXTENSIONS)


def _walk(folder: str) -> Iterator[str]:
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith((".", "_")))
        for f in sorted(files):
            if _wanted(f):
                yield os.path.join(root, f)


def file_sha256(path: str) -> str | None:
    """SHA-256 of a file's bytes (a path or an fsspec URL), None if it cannot be read."""
    h = hashlib.sha256()
    try:
        with open_part(path) as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except Exception:
        return None
    return h.hexdigest()


def open_part(path: str) -> Any:
    """A binary file object for a path or an fsspec URL."""
    if is_url(path):
        from fsspec.core import url_to_fs

        fs, where = url_to_fs(path)
        return fs.open(where, "rb")
    return open(path, "rb")


def discover(parts: list[str]) -> list[PartRef]:
    """Expand ``parts`` and hash each file (client side: small reads, nothing sent anywhere)."""
    return [PartRef(part=p, path=ref_path(p), sha256=file_sha256(p)) for p in iter_parts(parts)]


def ref_path(part: str) -> str:
    """What the run opens for ``part``: its URL, or its absolute path."""
    return part if is_url(part) else os.path.abspath(part)
