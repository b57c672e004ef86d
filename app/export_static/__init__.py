"""Static export: the explorer's lessons and arm animations as web pages that play without a
server (``grasp-explorer export-static OUT``).

- :mod:`app.export_static.studio`: recording a headless viser scene into a ``.viser`` file;
- :mod:`app.export_static.explorer`: the app's views drawn on a recording's scene;
- :mod:`app.export_static.arm`: the arm cell and its motion (one swappable function);
- :mod:`app.export_static.site`: the output folder (viewer, recordings, index, thumbnails);
- :mod:`app.export_static.cli`: the subcommand.

The lessons themselves are in :mod:`app.lessons`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from app.export_static.arm import DEFAULT_MOTION, ArmCell, ArmFrames, ArmMotion, kinematic_motion
from app.export_static.explorer import Analyses, ExplorerScene, Frame
from app.export_static.studio import Camera, Studio, reading_time

if TYPE_CHECKING:
    from app.export_static.site import Entry, ExportError, export_static, static_dir, viewer_build, write_index

_SITE = ("Entry", "ExportError", "export_static", "static_dir", "viewer_build", "write_index")

__all__ = [
    "DEFAULT_MOTION",
    "Analyses",
    "ArmCell",
    "ArmFrames",
    "ArmMotion",
    "Camera",
    "Entry",
    "ExplorerScene",
    "ExportError",
    "Frame",
    "Studio",
    "export_static",
    "kinematic_motion",
    "reading_time",
    "static_dir",
    "viewer_build",
    "write_index",
]


def __getattr__(name: str) -> Any:
    # the site module imports app.lessons, which imports this package: load it on first use
    if name in _SITE:
        from app.export_static import site

        return getattr(site, name)
    raise AttributeError(name)
