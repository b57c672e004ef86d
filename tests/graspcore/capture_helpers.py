"""Shared by the capture and tracking tests: the synthetic-picture renderer in ``samples/``."""

from __future__ import annotations

import importlib.util
import sys
from functools import cache
from pathlib import Path
from types import ModuleType

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@cache
def renderer() -> ModuleType:
    """``samples/make_capture_samples.py`` as a module (the samples folder is not a package)."""
    name = "make_capture_samples"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, SAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
