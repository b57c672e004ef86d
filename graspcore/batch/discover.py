"""Parts of a catalogue run: files, folders (walked, hidden entries skipped) and globs."""

from __future__ import annotations

import glob
import hashlib
import os
from dataclasses import dataclass

# Extensions picked up from folders and globs; a file named explicitly is read whatever its name.
PART_EXTENSIONS = (".json", ".svg", ".csv", ".txt", ".npy", ".dxf", ".png", ".jpg", ".jpeg")
_GLOB_CHARS = set("*?[")


@dataclass(frozen=True)
class PartRef:
    """A part to analyse.

    Attributes
    ----------
    part : the path as given (or as expanded from a folder or glob): the row's ``part``.
    path : the absolute path the client reads (workers never open it: the bytes travel).
    sha256 : hash of the file's bytes as read by the client (None if unreadable or not read
        yet; the run then gives the part error rows).
    """

    part: str
    path: str
    sha256: str | None


def expand(parts: list[str]) -> list[str]:
    """Files named by ``parts``, in order, each once (by absolute path).

    A folder gives every file with a :data:`PART_EXTENSIONS` extension under it (sorted,
    hidden files and folders and ``_``-prefixed ones skipped: they are bookkeeping, e.g. a
    results folder); a glob gives its sorted matches the same way. A name that is neither an
    existing path nor a glob with matches is kept as is, so it becomes an error row.
    """
    out: list[str] = []
    seen: set[str] = set()

    def add(p: str) -> None:
        key = os.path.abspath(p)
        if key not in seen:
            seen.add(key)
            out.append(p)

    for item in parts:
        if os.path.isdir(item):
            for f in _walk(item):
                add(f)
        elif os.path.exists(item) or not (_GLOB_CHARS & set(item)):
            add(item)
        else:
            matches = sorted(glob.glob(item, recursive=True))
            if not matches:
                add(item)
            for m in matches:
                if os.path.isdir(m):
                    for f in _walk(m):
                        add(f)
                elif _wanted(os.path.basename(m)):
                    add(m)
    return out


def _wanted(name: str) -> bool:
    return not name.startswith((".", "_")) and name.lower().endswith(PART_EXTENSIONS)


def _walk(folder: str) -> list[str]:
    found: list[str] = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith((".", "_")))
        found.extend(os.path.join(root, f) for f in sorted(files) if _wanted(f))
    return found


def file_sha256(path: str) -> str | None:
    """SHA-256 of a file's bytes, None if it cannot be read."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return None
    return h.hexdigest()


def discover(parts: list[str]) -> list[PartRef]:
    """Expand ``parts`` and hash each file (client side: small reads, nothing sent anywhere)."""
    return [PartRef(part=p, path=os.path.abspath(p), sha256=file_sha256(p)) for p in expand(parts)]
