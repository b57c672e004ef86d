"""The graspcore command line: a readable table, the JSON schema, clean failures."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graspcore.cli import main
from graspcore.formats import contour_to_json
from tests.conftest import ellipse_contour

SEED_KEYS = {
    "type", "kind", "stability", "u", "s", "points", "S", "alpha_deg", "det_j", "convex", "on_hull", "safe_range",
}  # fmt: skip


@pytest.fixture(scope="module")
def ellipse_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "ellipse.json"
    path.write_text(contour_to_json(ellipse_contour(n_control=64)))
    return path


def test_analyze_prints_a_table_and_writes_json(
    ellipse_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out.json"
    assert main(["analyze", str(ellipse_file), "--grid", "64", "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "conditional" in table and "unstable" in table and "saddle" in table
    data = json.loads(out.read_text())
    assert data["perimeter"] > 0
    seeds = data["seeds"]
    assert {sd["type"] for sd in seeds} >= {"1", "2a"}
    for sd in seeds:
        assert sd.keys() >= SEED_KEYS
        assert sd["type"] in ("1", "2s", "2a") and sd["kind"] in ("min", "saddle", "regular")
        assert len(sd["u"]) == len(sd["s"]) == len(sd["points"]) == 2
        if sd["type"] == "1":
            assert sd["stability"] in ("stable", "conditional", "unstable")
            assert all(r > 0 for r in sd["safe_range"])
        else:
            assert sd["stability"] is None
    # most stable first: the minor-axis grasp leads
    assert seeds[0]["type"] == "1" and seeds[0]["stability"] == "conditional"


@pytest.mark.parametrize(
    "content",
    [b"{not json", b'{"kind": "bspline", "control_points": [[0, 0], [1, 1]]}', b"\x00\x01garbage", b"1,2\n3,4\n"],
)
def test_bad_input_exits_2_with_one_line(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.json"
    path.write_bytes(content)
    proc = subprocess.run(
        [sys.executable, "-m", "graspcore.cli", "analyze", str(path)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("graspcore: ")
    assert "Traceback" not in proc.stderr


def test_missing_file_and_bad_options(tmp_path: Path, ellipse_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", str(tmp_path / "nope.json")]) == 2
    assert main(["analyze", str(ellipse_file), "--grid", "3"]) == 2
    assert main(["analyze", str(ellipse_file), "--mu", "-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("graspcore: ") for line in err)


def test_points_csv_input(tmp_path: Path) -> None:
    t = np.linspace(0, 2 * np.pi, 800, endpoint=False)
    path = tmp_path / "pts.csv"
    path.write_text("x,y\n" + "\n".join(f"{0.05 * np.cos(a)},{0.03 * np.sin(a)}" for a in t))
    assert main(["analyze", str(path), "--grid", "64"]) == 0


def test_help_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("analyze", "capture", "track"))
