"""The ``grasp-explorer`` command line: subcommands, the default ``serve``, one-line errors."""

from __future__ import annotations

import argparse
import sys
import types

import pytest

from app import main as cli


def test_help_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        cli.main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "serve" in out and "plan-reach" in out


def test_serve_is_the_default_command() -> None:
    assert cli.parse_args([]).command == "serve"
    args = cli.parse_args(["--port", "8081", "--grid", "128"])
    assert (args.command, args.port, args.grid, args.host) == ("serve", 8081, 128, "127.0.0.1")
    assert cli.parse_args(["serve", "--sample", "kidney"]).sample == "kidney"
    assert cli.parse_args(["plan-reach", "ellipse", "--grasp", "0", "0.1", "--json", "x.json"]).command == "plan-reach"


def test_bad_usage_is_one_line_with_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["--no-such-option"], ["serve", "--port", "x"], ["plan-reach", "ellipse"]):
        with pytest.raises(SystemExit) as info:
            cli.main(argv)
        assert info.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("grasp-explorer: "), err
    assert cli.main(["--grid", "4"]) == 2
    assert capsys.readouterr().err.strip() == "grasp-explorer: --grid must be between 16 and 1024"


def test_a_registered_module_adds_its_command(monkeypatch: pytest.MonkeyPatch) -> None:
    mod = types.ModuleType("fake_command")

    def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
        sub.add_parser("fake", help="a registered command").add_argument("--n", type=int, default=3)

    mod.add_parser = add_parser  # type: ignore[attr-defined]
    mod.run = lambda args: 40 + args.n  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "fake_command", mod)
    monkeypatch.setattr(cli, "_COMMANDS", (*cli._COMMANDS, "fake_command"))
    assert cli.main(["fake", "--n", "2"]) == 42
