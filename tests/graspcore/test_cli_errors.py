"""Usage errors of the command line are bad input too: exit status 2 and one line on stderr."""

from __future__ import annotations

import pytest

from graspcore.cli import main


@pytest.mark.parametrize(
    "argv",
    [[], ["analyze"], ["analyze", "x.json", "--grid", "abc"], ["analyze", "x.json", "--mu", ""], ["nope"]],
)
def test_usage_errors_are_one_line(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("graspcore: ") and "--help" in err[0]


def test_help_still_shows_the_usage(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["analyze", "--help"])
    assert info.value.code == 0 and "usage: graspcore analyze" in capsys.readouterr().out
