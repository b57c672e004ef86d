"""The summary report of a catalogue run: ``RESULTS/_report/index.html`` and its figures.

For each design, the share of parts graspable against μ (a part is graspable at μ when a
seed grasp the design reaches needs at most μ: ``min_mu_to_hold <= μ``); the designs side by
side (the force-closure fraction counted over what each design reaches, the mean ε and p_hold
of its best reachable grasps); the designs ranked per part by ε and p_hold and compared in
pairs (on how many parts B beats A and by how much, with a scatter of ε_A against ε_B); and
each design's worst parts with thumbnails. Simulation columns appear only when the run
simulated. Drawn with matplotlib (Agg).
"""

from __future__ import annotations

import html
import math
import os
from typing import Any

import numpy as np

from graspcore.batch.rows import Row

WORST_SHOWN = 8


def worst_key(row: Row) -> tuple[float, ...]:
    """Sort key, worst first.

    1. no seed grasp the design reaches;
    2. reachable, but every reachable seed needs more friction than the design's μ (most
       needed first);
    3. held: by the safe range at the best reachable grasp (the smaller finger half-range at
       μ, least first: the part that tolerates the least placement error);
    4. error rows last.
    """
    if row.get("error") is not None:
        return (4.0, 0.0)
    if not row.get("n_reachable"):
        return (1.0, 0.0)
    need = row.get("min_mu_to_hold")
    if need is None or need >= row["mu"]:
        return (2.0, -(need if need is not None else math.inf))
    safe = row.get("best_reachable_safe_range")
    return (3.0, safe if safe is not None else 0.0)


def worst_first(rows: list[Row], design: str) -> list[Row]:
    """``design``'s rows, worst first (see :func:`worst_key`); ties by part name."""
    mine = [r for r in rows if r["design"] == design]
    return sorted(mine, key=lambda r: (*worst_key(r), r["part"]))


def graspable_curve(rows: list[Row], mus: Any) -> Any:
    """Share of the design's readable parts graspable at each μ in ``mus`` (m,)."""
    ok = [r for r in rows if r.get("error") is None]
    if not ok:
        return np.full(len(mus), np.nan)
    need = np.array([r["min_mu_to_hold"] if r["min_mu_to_hold"] is not None else np.inf for r in ok])
    return np.mean(need[None, :] <= np.asarray(mus)[:, None], axis=1)


# the columns the report reads (the rest of the dataset is never loaded)
REPORT_COLUMNS = (
    "part", "design", "error", "mu", "n_reachable", "min_mu_to_hold", "fc_fraction", "best_reachable_safe_range",
    "best_reachable_reason", "best_reachable_s1", "best_reachable_s2", "best_reachable_x1", "best_reachable_y1",
    "best_reachable_x2", "best_reachable_y2", "analysed_on", "fc_fraction_reachable", "max_reachable_epsilon_l1",
    "max_reachable_p_hold", "sim_held",
)  # fmt: skip


def design_rows(out: str, design: str, settings: str | None = None) -> Any:
    """``design``'s rows of ``out`` (those of ``settings`` if given), only the
    :data:`REPORT_COLUMNS`, as a pyarrow Table (a dataset scan with a filter)."""
    import pyarrow.dataset as pads

    from graspcore.batch.store import scan

    where = pads.field("design") == design
    if settings is not None:
        where = where & (pads.field("settings") == settings)
    return scan(out, list(REPORT_COLUMNS), where)


def worst_of(table: Any, k: int) -> list[Row]:
    """The ``k`` worst rows without an error of a design's table, worst first, in the order of
    :func:`worst_first` (computed on the columns, so only those ``k`` rows become dicts)."""
    import pyarrow as pa

    ok = np.asarray(table.column("error").is_null())
    need = table.column("min_mu_to_hold").to_numpy(zero_copy_only=False)
    need = np.where(np.isnan(need.astype(float)), np.inf, need.astype(float))
    reach = table.column("n_reachable").fill_null(0).to_numpy(zero_copy_only=False)
    mu = table.column("mu").to_numpy(zero_copy_only=False).astype(float)
    safe = table.column("best_reachable_safe_range").fill_null(0.0).to_numpy(zero_copy_only=False).astype(float)
    short = need >= mu  # no finite need, or more than the design's mu
    cat = np.where(~ok, 4.0, np.where(reach == 0, 1.0, np.where(short, 2.0, 3.0)))
    val = np.where(cat == 2.0, -need, np.where(cat == 3.0, safe, 0.0))
    keys = pa.table({"cat": cat, "val": val, "part": table.column("part"), "i": np.arange(table.num_rows)})
    keys = keys.filter(pa.array(ok)).sort_by([("cat", "ascending"), ("val", "ascending"), ("part", "ascending")])
    idx = keys.column("i").to_numpy()[:k]
    return table.take(pa.array(idx, type=pa.int64())).to_pylist()


def _curve(table: Any, mus: Any) -> Any:
    """:func:`graspable_curve` on a design's table."""
    ok = np.asarray(table.column("error").is_null())
    if not ok.any():
        return np.full(len(mus), np.nan)
    need = table.column("min_mu_to_hold").to_numpy(zero_copy_only=False).astype(float)[ok]
    need = np.where(np.isnan(need), np.inf, need)
    return np.mean(need[None, :] <= np.asarray(mus)[:, None], axis=1)


def _table_stats(table: Any) -> dict[str, float]:
    """Shares of a design's rows: with a reachable seed, graspable at the design's μ (both of
    the rows without an error), the mean fc fraction of what the design reaches (NaN for
    plates, which reach a curve), the mean ε and p_hold of the best reachable grasps (0 on a
    part with none), the share held in simulation (NaN if nothing was simulated), and the
    share of error rows."""
    n = table.num_rows
    if n == 0:
        return dict.fromkeys(("reachable", "graspable", "fc", "eps", "p_hold", "sim", "errors"), math.nan) | {"n": 0}
    ok = np.asarray(table.column("error").is_null())
    reach = ok & (table.column("n_reachable").fill_null(0).to_numpy(zero_copy_only=False) > 0)
    need = table.column("min_mu_to_hold").to_numpy(zero_copy_only=False).astype(float)
    mu = table.column("mu").to_numpy(zero_copy_only=False).astype(float)
    grasp = reach & ~np.isnan(need) & (need <= mu)
    fc = table.column("fc_fraction_reachable").to_numpy(zero_copy_only=False).astype(float)[ok]
    fc = fc[~np.isnan(fc)]
    n_ok = int(ok.sum())
    eps, hold = (_filled(table, c)[ok] for c in ("max_reachable_epsilon_l1", "max_reachable_p_hold"))
    sim = table.column("sim_held").drop_null().to_numpy(zero_copy_only=False)
    return {
        "n": n,
        "reachable": int(reach.sum()) / max(1, n_ok),
        "graspable": int(grasp.sum()) / max(1, n_ok),
        "fc": float(np.mean(fc)) if fc.size else math.nan,
        "eps": float(np.mean(eps)) if eps.size else math.nan,
        "p_hold": float(np.mean(hold)) if hold.size else math.nan,
        "sim": float(np.mean(sim.astype(float))) if sim.size else math.nan,
        "errors": (n - n_ok) / n,
    }


def _filled(table: Any, column: str) -> Any:
    """A float column with 0 where null: no reachable grasp has ε = 0 and p_hold = 0."""
    return table.column(column).fill_null(0.0).to_numpy(zero_copy_only=False).astype(float)


def per_part(table: Any) -> dict[str, tuple[float, float]]:
    """Part -> (ε, p_hold) of the design's best reachable grasps, rows without an error."""
    ok = np.asarray(table.column("error").is_null())
    parts = table.column("part").to_pylist()
    eps, hold = _filled(table, "max_reachable_epsilon_l1"), _filled(table, "max_reachable_p_hold")
    return {p: (float(e), float(h)) for p, e, h, k in zip(parts, eps, hold, ok, strict=True) if k}


def paired(a: dict[str, tuple[float, float]], b: dict[str, tuple[float, float]]) -> dict[str, float]:
    """Design B against design A on the parts both analysed: how many parts (``n``), on how
    many B has the larger ε (``eps_wins``; ``eps_losses`` the other way, ties neither) and the
    median ε_B − ε_A (``eps_median``), the same for p_hold."""
    common = sorted(set(a) & set(b))
    out: dict[str, float] = {"n": float(len(common))}
    for k, key in enumerate(("eps", "p_hold")):
        d = np.array([b[p][k] - a[p][k] for p in common])
        scale = np.array([max(abs(a[p][k]), abs(b[p][k]), 1e-300) for p in common])
        tie = np.abs(d) <= 1e-9 * scale  # equal to round-off: the same grasp
        out[f"{key}_wins"] = float(np.count_nonzero((d > 0) & ~tie))
        out[f"{key}_losses"] = float(np.count_nonzero((d < 0) & ~tie))
        out[f"{key}_median"] = float(np.median(d)) if d.size else math.nan
    return out


def write_report(out: str, designs: list[str] | None = None, settings: str | None = None) -> str:
    """Draw the report of the rows in ``out`` (those of ``settings`` if given); returns the
    path of index.html (on ``out``'s filesystem: a local path, or the URL's path).

    The rows are never loaded whole: per design, a dataset scan of :data:`REPORT_COLUMNS`
    gives the curves and shares, and only the worst parts and the first errors become dicts.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    import pyarrow.dataset as pads

    from graspcore.batch.store import fs_of, scan

    if designs is None:
        names = sorted(set(scan(out, ["design"]).column("design").unique().to_pylist()))
    else:
        names = list(designs)
    fs, root = fs_of(out)
    folder = f"{root}/_report"
    fs.makedirs(folder, exist_ok=True)
    tables = {d: design_rows(out, d, settings) for d in names}

    def save(fig: Any, name: str) -> None:
        with fs.open(f"{folder}/{name}", "wb") as fh:
            fig.savefig(fh, format="png")
        plt.close(fig)

    mus = np.linspace(0.0, 1.0, 201)
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    for d in names:
        ax.plot(mus, _curve(tables[d], mus), label=d)
        mu_col = tables[d].column("mu").drop_null()
        if len(mu_col):
            ax.axvline(mu_col[0].as_py(), ls=":", lw=0.8, color=ax.lines[-1].get_color())
    ax.set_xlabel("friction coefficient μ")
    ax.set_ylabel("share of parts graspable")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("graspable parts against μ (dotted: each design's μ)")
    fig.tight_layout()
    save(fig, "graspable.png")

    stats = {d: _table_stats(tables[d]) for d in names}
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    labels = ["reachable seed", "graspable at its μ", "fc fraction reached", "mean ε (L1)", "mean p_hold", "errors"]
    width = 0.8 / max(1, len(names))
    x = np.arange(len(labels))
    for k, d in enumerate(names):
        s = stats[d]
        vals = [s["reachable"], s["graspable"], s["fc"], s["eps"], s["p_hold"], s["errors"]]
        ax.bar(x + k * width, np.nan_to_num(vals, nan=0.0), width, label=d)
    ax.tick_params(axis="x", labelsize=7)
    ax.set_xticks(x + 0.4 - width / 2, labels)
    ax.set_ylabel("share of parts")
    ax.set_ylim(0, 1.02)
    ax.legend()
    ax.set_title("designs compared")
    fig.tight_layout()
    save(fig, "designs.png")

    # designs against each other, part by part: the best reachable grasp's ε and p_hold
    parts_of = {d: per_part(tables[d]) for d in names}
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    comparison = {(a, b): paired(parts_of[a], parts_of[b]) for a, b in pairs}
    scatter = ""
    if pairs:
        shown = pairs[:6]
        fig, axes = plt.subplots(1, len(shown), figsize=(3.4 * len(shown), 3.4), dpi=100, squeeze=False)
        for ax, (a, b) in zip(axes[0], shown, strict=True):
            common = sorted(set(parts_of[a]) & set(parts_of[b]))
            ea = [parts_of[a][p][0] for p in common]
            eb = [parts_of[b][p][0] for p in common]
            top = max([*ea, *eb, 1e-6]) * 1.05
            ax.plot([0, top], [0, top], color="#999999", lw=0.8, ls=":")
            ax.scatter(ea, eb, s=12, color="#2c6fbb")
            ax.set_xlim(0, top)
            ax.set_ylim(0, top)
            ax.set_aspect("equal")
            ax.set_xlabel(f"ε {a}", fontsize=8)
            ax.set_ylabel(f"ε {b}", fontsize=8)
            ax.set_title(f"{b} above the line: better", fontsize=8)
        fig.tight_layout()
        save(fig, "epsilon_pairs.png")
        scatter = "<img src='epsilon_pairs.png' alt='epsilon of one design against another, per part'>"
    simulated = any(math.isfinite(stats[d]["sim"]) for d in names)

    sections = []
    for i, d in enumerate(names):
        t = tables[d]
        worst = worst_of(t, WORST_SHOWN)
        img = f"worst_{i}.png"
        save(_thumbnails(worst, d), img)
        bad = t.filter(t.column("error").is_valid())
        errors = bad.slice(0, 50).select(["part", "error"]).to_pylist()
        sections.append(_section(d, stats[d], worst, img, errors, bad.num_rows))
    where = pads.field("settings") == settings if settings is not None else None
    n_parts = len(scan(out, ["part"], where).column("part").unique())
    page = _PAGE.format(
        n=n_parts,
        designs=", ".join(html.escape(d) for d in names),
        table=_table(names, stats, simulated),
        ranking=_ranking(names, parts_of) + _pairs_table(comparison) + scatter,
        sections="\n".join(sections),
    )
    index = f"{folder}/index.html"
    with fs.open(index, "w", encoding="utf-8") as fh:
        fh.write(page)
    return index


def _thumbnails(rows: list[Row], design: str) -> Any:
    import matplotlib.pyplot as plt

    from graspcore.batch.rows import read_part

    cols = 4
    nrows = max(1, math.ceil(len(rows) / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(2.2 * cols, 2.3 * nrows), dpi=90, squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, r in zip(axes.ravel(), rows, strict=False):
        try:
            c, _ = read_part(r["part"])
        except Exception:
            ax.set_title(f"{os.path.basename(r['part'])}\n(unreadable now)", fontsize=7)
            continue
        p = np.asarray(c.dense_points)
        ax.fill(p[:, 0], p[:, 1], color="#d8d8d8", ec="#333333", lw=0.8)
        if r.get("best_reachable_x1") is not None:
            # the contacts on the part (s1, s2 are along the offset for disc fingers)
            q = np.array(
                [[r["best_reachable_x1"], r["best_reachable_y1"]], [r["best_reachable_x2"], r["best_reachable_y2"]]]
            )
            ax.plot(q[:, 0], q[:, 1], "o-", color="#c0392b", ms=3, lw=0.8)
        ax.set_aspect("equal")
        ax.set_title(f"{os.path.basename(r['part'])}\n{_verdict(r)}", fontsize=7)
    fig.suptitle(f"{design}: worst parts", fontsize=9)
    fig.tight_layout()
    return fig


def _verdict(row: Row) -> str:
    """What the design makes of the part, in a few words."""
    if row.get("error") is not None:
        return "error"
    if not row.get("n_reachable"):
        return "no reachable seed"
    need = row.get("min_mu_to_hold")
    if need is None or need >= row["mu"]:
        return f"needs μ ≥ {_mu(need)}" if need is not None else "not held"
    safe = row.get("best_reachable_safe_range")
    # "holds at μ" is the static analysis' verdict; the simulation's is its own column
    verdict = f"holds at μ, safe ±{safe * 1e3:.2f} mm" if safe is not None else "holds at μ"
    sim = row.get("sim_held")
    return verdict if sim is None else f"{verdict}; simulated: {'held' if sim else 'dropped'}"


def _mu(x: float) -> str:
    """A friction value as a reader expects it: 0 where the seed needs none (S of a double
    normal is 0 to round-off, e.g. 7e-17), else four significant digits."""
    return "0" if abs(x) < 1e-9 else format(x, ".4g")


def _pct(x: float) -> str:
    return "–" if not math.isfinite(x) else f"{100 * x:.1f} %"


def _table(names: list[str], stats: dict[str, dict[str, float]], simulated: bool = False) -> str:
    cols = ["design", "rows", "reachable seed", "graspable at its μ", "fc fraction reached", "mean ε", "mean p_hold"]
    cols += ["held in simulation"] if simulated else []
    cols += ["errors"]
    head = "<tr>" + "".join(f"<th>{c}</th>" for c in cols) + "</tr>"
    body = "".join(
        f"<tr><td>{html.escape(d)}</td><td>{int(stats[d]['n'])}</td><td>{_pct(stats[d]['reachable'])}</td>"
        f"<td>{_pct(stats[d]['graspable'])}</td><td>{_pct(stats[d]['fc'])}</td><td>{_num(stats[d]['eps'])}</td>"
        f"<td>{_num(stats[d]['p_hold'])}</td>"
        + (f"<td>{_pct(stats[d]['sim'])}</td>" if simulated else "")
        + f"<td>{_pct(stats[d]['errors'])}</td></tr>"
        for d in names
    )
    return f"<table>{head}{body}</table>"


def _num(x: float) -> str:
    """A quality figure: 0 as 0 (not 3e-17), else four significant digits; – if none."""
    if not math.isfinite(x):
        return "–"
    return "0" if abs(x) < 1e-12 else format(x, ".4g")


RANKED_PARTS = 100


def _ranking(names: list[str], parts_of: dict[str, dict[str, tuple[float, float]]]) -> str:
    """Per part, the designs ranked by the ε of their best reachable grasp (p_hold breaks
    ties), with both figures; the first :data:`RANKED_PARTS` parts."""
    parts = sorted(set().union(*(set(v) for v in parts_of.values()))) if parts_of else []
    if len(names) < 2 or not parts:
        return ""
    rows = []
    for p in parts[:RANKED_PARTS]:
        have = [(parts_of[d][p], d) for d in names if p in parts_of[d]]
        have.sort(key=lambda x: (-x[0][0], -x[0][1], x[1]))
        cells = "".join(f"<td>{html.escape(d)}: ε {_num(e)}, p_hold {_num(h)}</td>" for (e, h), d in have)
        rows.append(f"<tr><td>{html.escape(p)}</td>{cells}</tr>")
    more = f"<p>… and {len(parts) - RANKED_PARTS} more parts.</p>" if len(parts) > RANKED_PARTS else ""
    head = "<tr><th>part</th>" + "".join(f"<th>#{k + 1}</th>" for k in range(len(names))) + "</tr>"
    return (
        "<h2>Designs ranked per part</h2><p>By the Ferrari–Canny ε (L1) of the best reachable grasp, "
        "then its p_hold; a design that reaches no grasp of a part has 0 for both.</p>"
        f"<table>{head}{''.join(rows)}</table>{more}"
    )


def _pairs_table(comparison: dict[tuple[str, str], dict[str, float]]) -> str:
    if not comparison:
        return ""
    body = "".join(
        f"<tr><td>{html.escape(b)} vs {html.escape(a)}</td><td>{int(c['n'])}</td>"
        f"<td>{int(c['eps_wins'])} / {int(c['eps_losses'])}</td><td>{_num(c['eps_median'])}</td>"
        f"<td>{int(c['p_hold_wins'])} / {int(c['p_hold_losses'])}</td><td>{_num(c['p_hold_median'])}</td></tr>"
        for (a, b), c in comparison.items()
    )
    return (
        "<h2>Designs in pairs</h2><table><tr><th>B vs A</th><th>parts</th><th>B better / worse by ε</th>"
        "<th>median ε_B − ε_A</th><th>B better / worse by p_hold</th><th>median Δp_hold</th></tr>"
        f"{body}</table>"
    )


def _section(design: str, stats: dict[str, float], worst: list[Row], img: str, errors: list[Row], n_errors: int) -> str:
    items = "".join(
        f"<tr><td>{html.escape(r['part'])}</td><td>{r['n_reachable']}</td>"
        f"<td>{'–' if r['min_mu_to_hold'] is None else _mu(r['min_mu_to_hold'])}</td><td>{_verdict(r)}</td>"
        f"<td>{html.escape(r['best_reachable_reason'] or '')}</td>"
        f"<td>{html.escape(r.get('analysed_on') or '–')}</td></tr>"
        for r in worst
    )
    errs = "".join(f"<li>{html.escape(r['part'])}: {html.escape(r['error'])}</li>" for r in errors[:50])
    more = f"<p>… and {n_errors - 50} more.</p>" if n_errors > 50 else ""
    return (
        f"<h2>{html.escape(design)}</h2><img src='{img}' alt='worst parts of {html.escape(design)}'>"
        "<table><tr><th>part</th><th>reachable seeds</th><th>μ needed</th><th>verdict</th><th>why not</th>"
        "<th>analysed on</th></tr>"
        f"{items}</table>" + (f"<h3>errors ({n_errors})</h3><ul>{errs}</ul>{more}" if n_errors else "")
    )


_PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>graspcore batch report</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}table{{border-collapse:collapse;margin:1em 0}}
td,th{{border:1px solid #ccc;padding:2px 8px;font-size:90%}}img{{max-width:100%}}</style></head>
<body><h1>Catalogue run: {n} parts, designs {designs}</h1>
<p>A part is graspable at μ when the design reaches one of its seed grasps and that grasp needs
friction at most μ (column <code>min_mu_to_hold</code>). ε is the Ferrari–Canny quality (L1,
wrenches (f, τ/ρ) with ρ the part's largest centroid distance) and p_hold the probability that the
grasp holds under each design's placement error σ_s and friction uncertainty σ_μ; the fc
fraction counts the share of the grasp space in force closure that the design reaches.
A thin-finger design of radius R is analysed on the part's R-offset, as
<code>graspcore analyze --finger-radius R</code> does (column <code>analysed_on</code>); a part
whose offset cannot be built is an error row.</p>
{table}
<img src="graspable.png" alt="graspable against mu"><img src="designs.png" alt="designs compared">
{ranking}
{sections}
</body></html>
"""


def open_results(out: str) -> tuple[dict[str, list[Row]], dict[str, Any]]:
    """A results folder for browsing: per design its rows worst first, and the design specs
    recorded with them (``RESULTS/_designs``; a design without one maps to None).

    Raises
    ------
    ContourError
        One line if ``out`` holds no results.
    """
    from graspcore.batch.store import read_designs, read_results, result_files
    from graspcore.errors import ContourError

    if not os.path.isdir(out):
        raise ContourError(f"{out} is not a folder")
    if not result_files(out):
        raise ContourError(f"{out} holds no batch results (part-*.parquet files)")
    rows: list[Row] = read_results(out).to_pylist()
    specs = read_designs(out)
    names = sorted({r["design"] for r in rows})
    return {d: worst_first(rows, d) for d in names}, {d: specs.get(d) for d in names}


def row_label(row: Row) -> str:
    """One short line for a list of parts: name and what the design lacks."""
    return f"{os.path.basename(row['part'])}: {_verdict(row)}"
