"""One memo for viser (1.1): the type hints of a handle's props class, computed once per class.

Every viser handle looks up ``typing.get_type_hints`` of its props dataclass on its first
property access and keeps it per *instance*. The explorer re-creates its overlay nodes and the
seed-table buttons on every pass, so that lookup (which compiles every annotation string again)
was about a third of the cost of publishing a frame: ~6 ms of an 18 ms heat pass, measured with
cProfile. The hints depend only on the class, so here they are cached per class; values are
shared read-only dicts, which is how viser uses them.
"""

from __future__ import annotations

import functools
import logging
import typing
from typing import Any

log = logging.getLogger(__name__)
_installed = False


@functools.cache
def _hints(cls: type[Any]) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _prop_hints(self: Any) -> dict[str, Any]:
    return _hints(type(self._impl.props))


def install() -> bool:
    """Replace viser's per-instance hint lookup by the per-class one (idempotent).

    Returns
    -------
    True if installed (now or before); False if this viser has no such lookup, in which case
    nothing is changed.
    """
    global _installed
    if _installed:
        return True
    try:
        from viser import _assignable_props_api as api
    except ImportError:
        return False
    base = getattr(api, "AssignablePropsBase", None)
    current = None if base is None else base.__dict__.get("_prop_hints")
    if not isinstance(current, functools.cached_property):
        log.info("viser has no cached _prop_hints; type-hint memo not installed")
        return False
    base._prop_hints = property(_prop_hints)  # type: ignore[union-attr]
    _installed = True
    return True
