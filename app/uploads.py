"""Uploads: a size cap applied while the file arrives, and a safe display name.

viser assembles an upload in memory from 512 KiB parts and only then calls the upload
callback, whatever the size the browser declared; the callback's own size check came after the
whole file was held. :func:`limit_uploads` watches the transfer messages of one client and
drops a transfer as soon as its declared size, its received bytes, or the bytes of all the
client's transfers in flight exceed the cap, so a hostile or mistaken client cannot make the
server hold more than about ``limit`` (plus one websocket message) per client.

:func:`display_name` turns the browser-supplied file name into something safe to show: the
panel renders markdown with raw HTML enabled, and a presenter's file name is shown to the tabs
that follow it, so a name such as ``<img src=x onerror=...>.json`` must never reach it as is.
The name is only displayed; no file is ever opened or written by it.

:func:`heal_metres` reads the panel's "Heal tessellation (µm)" input as the tolerance that
:func:`graspcore.heal.heal_path` applies when an uploaded file is read, and :func:`heal_note`
words its report for the import notification.
"""

from __future__ import annotations

import logging
import re
import unicodedata
from collections.abc import Callable
from typing import Any

import viser

from app import _viser_compat
from graspcore.errors import ContourError
from graspcore.heal import HealReport, check_heal_tol

log = logging.getLogger(__name__)

MAX_NAME_CHARS = 60
DEFAULT_TRANSFER_CAP = 64 * 1024 * 1024
"""Cap for upload buttons without their own limit (the largest accepted file is a 50 MiB video)."""
_UNSAFE = re.compile(r"[^\w .,()+=@~-]")


def display_name(raw: object, fallback: str = "upload") -> str:
    """A file name fit for the panel and notifications.

    Parameters
    ----------
    raw
        The name the browser sent (any object; only a string is used).
    fallback
        What to show when nothing usable is left.

    Returns
    -------
    The last path component, without control or format characters, with every character other
    than letters, digits, space and ``. , ( ) + = @ ~ - _`` replaced by ``_``, whitespace
    collapsed, at most :data:`MAX_NAME_CHARS` characters (the extension kept).
    """
    if not isinstance(raw, str):
        return fallback
    name = re.split(r"[/\\]", raw)[-1]
    name = "".join(ch for ch in name if unicodedata.category(ch)[0] not in "CZ" or ch == " ")
    name = " ".join(_UNSAFE.sub("_", name).split())
    if len(name) > MAX_NAME_CHARS:
        stem, dot, ext = name.rpartition(".")
        if dot and 0 < len(ext) <= 8:
            name = stem[: MAX_NAME_CHARS - len(ext) - 2] + "…." + ext
        else:
            name = name[: MAX_NAME_CHARS - 1] + "…"
    return name.strip(" .") or fallback


def heal_metres(value_um: object) -> float:
    """The healing tolerance in metres from the panel's value in micrometres (0: as drawn).

    Raises
    ------
    ContourError
        If the value is not a number from 0 to 1 m (the check of :func:`graspcore.heal.check_heal_tol`).
    """
    if isinstance(value_um, bool) or not isinstance(value_um, (int, float)):
        raise ContourError(f"the healing tolerance must be a number of micrometres, got {type(value_um).__name__}")
    return check_heal_tol(float(value_um) * 1e-6)


def heal_note(report: HealReport | None) -> str:
    """What healing merged, as a sentence for the import notification ("" if nothing was)."""
    if report is None or not report.changed:
        return ""
    text = report.describe()
    return f" {text[0].upper()}{text[1:]}."


class UploadLimit:
    """Drops one client's uploads that exceed their button's limit while they arrive.

    Parameters
    ----------
    client
        The viser client whose uploads (to its own GUI) are watched.
    default
        Largest accepted file, in bytes, for buttons without a limit of their own (see
        :meth:`set_limit`). All the client's transfers in flight together may hold at most twice
        the largest limit.
    on_refused
        Called as ``on_refused(filename, size_bytes, limit)`` (on the event loop; keep it short)
        when a transfer is dropped.
    """

    def __init__(self, client: viser.ClientHandle, default: int, on_refused: Callable[[str, int, int], None]) -> None:
        self.default = int(default)
        self._limits: dict[str, int] = {}
        self.refused = 0
        self._client = client
        self._on_refused = on_refused
        self._states: dict[str, Any] | None = _viser_compat.upload_states(client)
        if self._states is None or not _viser_compat.watch_uploads(client, self._on_start, self._on_part):
            self._states = None
            log.warning("this viser keeps no upload state where expected; uploads are capped after arrival only")

    def set_limit(self, button: Any, limit: int) -> None:
        """Cap the uploads of one upload button (a viser ``GuiUploadButtonHandle``) at ``limit`` bytes."""
        self._limits[_viser_compat.handle_uuid(button)] = int(limit)

    def limit_for(self, component: str | None) -> int:
        """The cap of the button with uuid ``component``."""
        return self._limits.get(str(component), self.default)

    # viser's own handlers run first (registered when the GUI was built) and create or extend
    # the transfer state; these run right after them on the event loop and may drop it.
    def _on_start(self, client_id: int, message: Any) -> None:
        size = int(getattr(message, "size_bytes", 0))
        if size > self.limit_for(message.source_component_uuid):
            self._drop(message.transfer_uuid, message.source_component_uuid, size)

    def _on_part(self, client_id: int, message: Any) -> None:
        assert self._states is not None
        state = self._states.get(message.transfer_uuid)
        if state is None:
            return
        in_flight = sum(int(s.get("transferred_bytes", 0)) for s in list(self._states.values()))
        budget = 2 * max(self.default, *self._limits.values()) if self._limits else 2 * self.default
        if int(state.get("transferred_bytes", 0)) > self.limit_for(message.source_component_uuid) or in_flight > budget:
            size = max(int(state.get("total_bytes", 0)), in_flight)
            self._drop(message.transfer_uuid, message.source_component_uuid, size)

    def _drop(self, transfer_uuid: str, component: str | None, size: int) -> None:
        assert self._states is not None
        state = self._states.pop(transfer_uuid, None)
        if state is None:
            return
        self.refused += 1
        name = str(state.get("filename", "upload"))
        cid = self._client.client_id
        limit = self.limit_for(component)
        log.info("client %s: upload %r refused (%d bytes; the limit is %d)", cid, name, size, limit)
        total = int(state.get("total_bytes", 0))
        try:  # end the browser's progress bar (it would spin forever without acks)
            _viser_compat.end_upload(self._client, component, transfer_uuid, total)
        except Exception:
            log.exception("could not end the upload progress of client %s", self._client.client_id)
        try:
            self._on_refused(name, size, limit)
        except Exception:
            log.exception("upload refusal handler failed")


def limit_uploads(client: viser.ClientHandle, default: int, on_refused: Callable[[str, int, int], None]) -> UploadLimit:
    """Cap the uploads of ``client`` while they arrive; see :class:`UploadLimit`."""
    return UploadLimit(client, default, on_refused)
