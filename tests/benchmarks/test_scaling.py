"""The scaling benchmark runs (briefly) and reports sane numbers."""

from __future__ import annotations

import math

from benchmarks.scaling import gear, run, star


def test_the_outlines_have_the_edges_asked_for() -> None:
    assert gear(48).n_pieces == 48 and gear(200).n_pieces == 192  # 12 teeth x (2 flanks + 2 x 7 chords)
    assert star(200).n_pieces == 200


def test_a_short_run_reports_every_figure() -> None:
    rows = run(edges=(48, 96), grid=64, repeat=1, search_only=True)
    assert [(r["shape"], r["edges"]) for r in rows] == [("gear", 48), ("gear", 96), ("star", 48), ("star", 96)]
    for r in rows:
        assert float(r["search_ms"]) > 0 and float(r["naive_ms"]) > 0  # type: ignore[arg-type]
        assert math.isnan(float(r["analysis_ms"]))  # type: ignore[arg-type]
    # opposite teeth carry families of parallel chords (flanks, tip and root chords); the blob has none
    assert int(rows[1]["families"]) > int(rows[0]["families"]) > 0  # type: ignore[call-overload]
    assert rows[2]["families"] == 0
    full = run(edges=(48,), grid=64, repeat=1, shapes=("gear",))[0]
    assert int(full["seeds"]) >= int(full["families"]) and float(full["ratio"]) > 0  # type: ignore[call-overload, arg-type]
    assert {"curves", "seeds"} <= set(full["stages"])  # type: ignore[arg-type]
