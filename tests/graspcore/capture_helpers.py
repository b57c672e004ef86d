"""Shared by the capture and tracking tests: the synthetic-picture renderer."""

from __future__ import annotations

from types import ModuleType

from tests import make_capture_samples


def renderer() -> ModuleType:
    """The synthetic-picture renderer :mod:`tests.make_capture_samples`."""
    return make_capture_samples
