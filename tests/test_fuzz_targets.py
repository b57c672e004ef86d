"""A short run of every fuzz target of ``scripts/fuzz`` (see ``tests/fuzzing.py``).

``FUZZ_EXAMPLES`` (default 25 here, 3000 in the script) sets the cases per target; a hang is
caught by the per-case watchdog and by pytest-timeout.
"""

from __future__ import annotations

import os

import pytest

from tests.fuzzing import TARGETS, run_target, warm_up_parsers

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "25"))


@pytest.fixture(scope="module", autouse=True)
def _warm() -> None:
    warm_up_parsers()


@pytest.mark.timeout(600)
@pytest.mark.parametrize("name", list(TARGETS))
def test_fuzz_target(name: str) -> None:
    res = run_target(TARGETS[name], EXAMPLES, seed_value=int(os.environ.get("FUZZ_SEED", "0")))
    if res.skipped:
        pytest.skip(res.skipped)
    print(res.line())
    assert res.failures == [], res.failures
    assert res.cases >= 1
