"""The presenter key: a short secret printed on the server's console; a tab becomes the
presenter (which every follower mirrors) only with it, so that on a shared network
(``--host 0.0.0.0``) no student can take the class over."""

from __future__ import annotations

import hmac
import secrets


def new_key() -> str:
    """Six lowercase hex digits, fresh each start (easy to read out to a class, 16.7 million)."""
    return secrets.token_hex(3)


def keys_match(given: str, key: str) -> bool:
    """Constant-time comparison, case and surrounding spaces ignored."""
    return hmac.compare_digest(given.strip().lower().encode(), key.strip().lower().encode())
