"""Presenting needs the key printed on the server's console."""

from __future__ import annotations

import asyncio
from types import SimpleNamespace
from typing import Any

from app.controller import ClientApp
from app.presenter_key import keys_match, new_key


def test_keys() -> None:
    k = new_key()
    assert len(k) == 6 and int(k, 16) >= 0
    assert keys_match(f"  {k.upper()} ", k) and not keys_match("", k) and not keys_match("000000x", k)


def _fake(typed: str) -> Any:
    calls: list[tuple[Any, bool]] = []
    notes: list[str] = []
    fake: Any = SimpleNamespace(
        panel=SimpleNamespace(present=SimpleNamespace(value=True), presenter_key=SimpleNamespace(value=typed)),
        app=SimpleNamespace(presenter_key="a1b2c3", set_presenter=lambda c, on: calls.append((c, on))),
        notify=lambda title, body, color="red": notes.append(title),
    )
    return fake, calls, notes


def test_present_without_the_key_is_refused() -> None:
    fake, calls, notes = _fake("nope")
    asyncio.run(ClientApp._on_present(fake, None))
    assert calls == [] and fake.panel.present.value is False and notes == ["Presenter key needed"]


def test_present_with_the_key() -> None:
    fake, calls, notes = _fake("A1B2C3")
    asyncio.run(ClientApp._on_present(fake, None))
    assert calls == [(fake, True)] and notes == []
