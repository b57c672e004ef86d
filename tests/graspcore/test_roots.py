"""graspcore.roots: vectorised Illinois regula falsi."""

from __future__ import annotations

import numpy as np

from graspcore.roots import illinois


def test_finds_known_roots_in_each_bracket() -> None:
    def f(x: np.ndarray) -> np.ndarray:
        return x**3 - np.array([2.0, 27.0, 0.5])

    a, b = np.array([0.0, 1.0, 0.0]), np.array([2.0, 4.0, 1.0])
    x = illinois(f, a, b, f(a), f(b))
    np.testing.assert_allclose(x, np.cbrt([2.0, 27.0, 0.5]), rtol=0, atol=1e-14)


def test_a_transcendental_root_to_round_off() -> None:
    a, b = np.array([3.0]), np.array([3.3])
    x = illinois(np.sin, a, b, np.sin(a), np.sin(b))
    assert abs(float(x[0]) - np.pi) < 1e-15


def test_no_sign_change_returns_the_end_nearer_to_zero() -> None:
    def f(x: np.ndarray) -> np.ndarray:
        return x * x + 1.0

    a, b = np.array([-3.0, 0.5]), np.array([-1.0, 2.0])
    x = illinois(f, a, b, f(a), f(b))
    np.testing.assert_array_equal(x, [-1.0, 0.5])


def test_an_exact_root_at_an_end_is_kept() -> None:
    a, b = np.array([1.0]), np.array([2.0])
    x = illinois(lambda x: x - 1.0, a, b, a - 1.0, b - 1.0)
    assert float(x[0]) == 1.0
