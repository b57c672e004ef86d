"""Writing a static export: the lesson recordings, the viser client that plays them, and the
lesson index with its thumbnails.

Layout of the output folder::

    OUT/index.html            the lesson index (from static/index.html and static/card.html)
    OUT/style.css             its styles (static/style.css)
    OUT/thumbs/KEY.jpg        one thumbnail per lesson (drawn by static/thumbnails.py)
    OUT/lessons/KEY.viser     one recording per lesson
    OUT/viewer/index.html     the viser client, copied from the installed viser wheel

Every link is relative, so the folder plays from any static web server (or a course
website); a lesson is ``viewer/index.html?playbackPath=../lessons/KEY.viser``.

The hand-written sources live in the repository's top-level ``static/`` folder. In a source
checkout or an editable install they are found next to the ``app`` package; a wheel installs
them as data files under ``<prefix>/share/grasp-explorer/static`` (see pyproject.toml).
"""

from __future__ import annotations

import html
import importlib.util
import shutil
import string
import sys
import sysconfig
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import viser

from app.export_static.arm import ArmMotion
from app.export_static.explorer import DEFAULT_GRID, Analyses
from app.export_static.studio import Studio
from app.lessons import Context, Lesson, Poster
from app.samples import Sample, load_samples

STATIC_FILES = ("index.html", "card.html", "style.css", "thumbnails.py")
SHARE = Path("share") / "grasp-explorer" / "static"
MAX_LESSON_BYTES = 5 * 1024 * 1024  # a lesson recording must stay below this (issue budget)
VIEWER = "viewer"
LESSONS = "lessons"
THUMBS = "thumbs"


class ExportError(Exception):
    """The export cannot be written (missing sources, an unwritable folder)."""


def static_dir() -> Path:
    """The folder of hand-written sources (see the module docstring)."""
    candidates = [Path(__file__).resolve().parents[2] / "static"]
    schemes = {sysconfig.get_default_scheme(), f"{sysconfig.get_preferred_scheme('user')}"}
    for scheme in sorted(schemes):
        try:
            candidates.append(Path(sysconfig.get_path("data", scheme)) / SHARE)
        except KeyError:
            continue
    candidates.append(Path(sys.prefix) / SHARE)
    for c in candidates:
        if all((c / name).is_file() for name in STATIC_FILES):
            return c
    raise ExportError(f"the static/ sources ({', '.join(STATIC_FILES)}) were not found; looked in {candidates[0]}")


def viewer_build() -> Path:
    """The viser client build inside the installed viser package (one ``index.html``)."""
    build = Path(viser.__file__).resolve().parent / "client" / "build"
    if not (build / "index.html").is_file():
        raise ExportError(f"the viser client build is missing from the installed viser ({build})")
    return build


def load_thumbnails(folder: Path | None = None) -> ModuleType:
    """The thumbnail builder ``static/thumbnails.py`` as a module."""
    path = (folder or static_dir()) / "thumbnails.py"
    spec = importlib.util.spec_from_file_location("grasp_explorer_static_thumbnails", path)
    if spec is None or spec.loader is None:
        raise ExportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@dataclass(frozen=True)
class Entry:
    """One exported lesson: its key, title and description, the recording's length in seconds
    and size in bytes, and the seconds it took to record."""

    key: str
    title: str
    description: str
    duration: float
    size: int
    seconds: float

    @property
    def recording(self) -> str:
        return f"{LESSONS}/{self.key}.viser"

    @property
    def href(self) -> str:
        return f"{VIEWER}/index.html?playbackPath=../{self.recording}"

    @property
    def thumb(self) -> str:
        return f"{THUMBS}/{self.key}.jpg"


def record(
    lesson: Lesson, samples: dict[str, Sample], analyses: Analyses, grid: int, motion: ArmMotion | None = None
) -> tuple[bytes, Poster, float]:
    """Record one lesson: the ``.viser`` bytes, its poster and its duration (s). ``motion``
    replaces the arm's default motion (:data:`app.export_static.arm.DEFAULT_MOTION`)."""
    with Studio() as studio:
        poster = lesson.record(Context(studio, analyses, samples, grid, motion))
        duration = studio.time
        data = studio.finish()
    return data, poster, duration


def export_static(
    out: Path,
    lessons: Sequence[Lesson],
    grid: int = DEFAULT_GRID,
    samples: dict[str, Sample] | None = None,
    progress: Callable[[Entry], None] | None = None,
    motion: ArmMotion | None = None,
) -> list[Entry]:
    """Write the export of ``lessons`` into ``out`` (see the module docstring); ``progress`` is
    called after each lesson, ``motion`` replaces the arm's default motion."""
    src = static_dir()
    thumbs = load_thumbnails(src)
    build = viewer_build()
    samples = load_samples() if samples is None else samples
    out = Path(out)
    try:
        for sub in (VIEWER, LESSONS, THUMBS):
            (out / sub).mkdir(parents=True, exist_ok=True)
        shutil.copytree(build, out / VIEWER, dirs_exist_ok=True)
        shutil.copyfile(src / "style.css", out / "style.css")
    except OSError as exc:
        raise ExportError(f"cannot write to {out}: {exc.strerror or exc}") from exc
    analyses = Analyses(grid)
    entries: list[Entry] = []
    for lesson in lessons:
        t0 = time.perf_counter()
        data, poster, duration = record(lesson, samples, analyses, grid, motion)
        (out / LESSONS / f"{lesson.key}.viser").write_bytes(data)
        img = thumbs.thumbnail(poster.heat, poster.outline, poster.fingers, poster.seeds, poster.badge)
        (out / THUMBS / f"{lesson.key}.jpg").write_bytes(thumbs.encode(img))
        entry = Entry(lesson.key, lesson.title, lesson.description, duration, len(data), time.perf_counter() - t0)
        entries.append(entry)
        if progress is not None:
            progress(entry)
    write_index(out, entries, src, thumbs)
    return entries


def fmt_duration(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 60} min {s % 60:02d} s" if s >= 60 else f"{s} s"


def fmt_size(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{max(1, round(n / 1e3))} kB"


def write_index(out: Path, entries: Sequence[Entry], src: Path | None = None, thumbs: ModuleType | None = None) -> Path:
    """The lesson index page ``out/index.html``."""
    folder = src or static_dir()
    page = string.Template((folder / "index.html").read_text(encoding="utf-8"))
    card = string.Template((folder / "card.html").read_text(encoding="utf-8"))
    mod = thumbs or load_thumbnails(folder)
    e = html.escape
    cards = "\n".join(
        card.substitute(
            key=e(en.key),
            href=e(en.href),
            thumb=e(en.thumb),
            thumb_width=mod.WIDTH,
            thumb_height=mod.HEIGHT,
            title=e(en.title),
            description=e(en.description),
            duration=e(fmt_duration(en.duration)),
            size=e(fmt_size(en.size)),
        ).rstrip("\n")
        for en in entries
    )
    total = sum(en.duration for en in entries)
    text = page.substitute(
        title="Grasp explorer: lessons",
        lead=e(
            "Two-fingered planar grasps after A. Blake (1992): guided tours of the paper's figures, the morph, the "
            "friction sweep and the arm, recorded from the explorer. Each lesson plays in the browser with a "
            "play/pause bar, a time scrubber and a speed selector; drag to turn the view."
        ),
        lessons=cards,
        footer=e(f"{len(entries)} lessons, {fmt_duration(total)} in all. Made with grasp-explorer export-static."),
    )
    path = out / "index.html"
    path.write_text(text, encoding="utf-8")
    return path
