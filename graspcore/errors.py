"""Errors raised for bad input: one clear message, never a traceback for the user."""

from __future__ import annotations


class ContourError(ValueError):
    """A contour (or a file describing one) cannot be used.

    Parameters
    ----------
    message
        One human-readable sentence saying what is wrong.
    where
        Optional location of the problem, in the input's own coordinates
        (e.g. the point of a self-intersection, shape ``(2,)``).
    """

    def __init__(self, message: str, where: tuple[float, ...] | None = None) -> None:
        super().__init__(message)
        self.where = where
