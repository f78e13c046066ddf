"""The study commands: uncertainty (Monte Carlo), sensitivity (Sobol' indices and tornado), margin (NASA-STD-5017B).

Each parses its options, makes one library call (:mod:`bearingtrade.reporting.studies`) and renders
the result with :func:`bearingtrade.cli.render.render_table`. ``margin --require`` exits with
:data:`EXIT_MARGIN_FAILED` when the minimum torque margin is negative, after printing everything.
"""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from .common import (ConfigArg, CsvOpt, DetailOpt, JsonOpt, PluginOpt, PngOpt, SetOpt, app, bullets, check, console,
                     deliver, detail_hint, guarded, headline, load, parse_floats, said_written, say, sci, sentences,
                     show, show_warnings, sig)
from .render import Column

#: Exit status of ``margin --require`` when TM < 0 (0 success, 1 internal error, 2 bad input are taken).
EXIT_MARGIN_FAILED = 3
#: Caps that keep a run inside memory (a draw holds ~10 arrays of 8 bytes per input and output).
MAX_DRAWS = 2 ** 22  # = reporting.studies.MAX_MARGIN_DRAWS
MAX_SOBOL_BASE = 2 ** 18

MethodOpt = Annotated[str, typer.Option("--method", help="Sampling: sobol (scrambled Sobol' points), lhs (Latin "
                                        "hypercube) or random.")]
SeedOpt = Annotated[int, typer.Option("--seed", min=0, help="Seed of the draws (the same seed gives the same numbers; "
                                      "change it to see the sampling spread).")]


def _count(value: int, name: str, low: int, high: int) -> int:
    if not low <= value <= high:
        raise typer.BadParameter(f"{value}: must lie in [{low}, {high}]", param_hint=name)
    return value


def _interval(lo, hi, fmt=sci) -> str:
    return f"[{fmt(lo) if lo is not None else 'open'}, {fmt(hi) if hi is not None else 'open'}]"


def _index(x: float) -> str:
    """A Sobol' index to 3 decimals; a small estimate keeps its sign and size (-4e-04, not -0.000)."""
    return f"{x:.1e}" if x != 0 and abs(x) < 5e-4 else f"{x:.3f}"


def _pct(x: float) -> str:
    return f"{100 * x:.3g} %"


def _inputs_table(con, title: str, inputs: list[dict]) -> None:
    rows = []
    for d in inputs:
        if d.get("kind") == "multivariate_normal":
            corr = d["correlation"]
            pairs = [f"r({a}, {b}) = {corr[i][j]:+.2f}" for i, a in enumerate(d["names"])
                     for j, b in enumerate(d["names"]) if j > i]
            for i, name in enumerate(d["names"]):
                rows.append([name, f"{d['label']}: normal, sd = its standard error" + (
                    "; " + "; ".join(pairs) if pairs and i == 0 else ""), sig(d["mean"][i]), sig(d["stderr"][i]),
                    "to its bounds, by rejection"])
            continue
        cut = d["truncation"]
        rows.append([d["name"], d["text"], sig(d["mean"]), sig(d["sd"]),
                     f"{_pct(cut['below'] + cut['above'])} cut" if cut["text"] else "-"])
    show(con, title, [Column("input", numeric=False, key=True), Column("distribution", numeric=False),
                      Column("mean"), Column("sd"), Column("truncation", numeric=False)], rows)


def _show_flagged(con, title: str, columns: list, rows: list) -> None:
    """A table whose last column is a flag, shown only when some row has one."""
    if any(row[-1] for row in rows):
        show(con, title, columns, rows)
    else:
        show(con, title, columns[:-1], [row[:-1] for row in rows])


def _notes(con, notes: list[str]) -> None:
    for n in notes:
        say(con, f"note: {n}", "dim")


# ----------------------------------------------------------------------------- uncertainty

@app.command()
@guarded
def uncertainty(config: ConfigArg = None,
                draws: Annotated[int, typer.Option("--draws", "-n", help="Number of draws.")] = 2 ** 15,
                method: MethodOpt = "sobol", seed: SeedOpt = 0,
                exceed: Annotated[Optional[str], typer.Option("--exceed", help="Torques [N*m], comma-separated, whose "
                                                              "probability of being exceeded to report.",
                                                              show_default=False)] = None,
                png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None,
                set_: SetOpt = None, detail: DetailOpt = False) -> None:
    """Monte Carlo of the friction torque and breakaway angle over the [uncertainty] distributions.

    Mean, sd and the percentiles P0.135, P5, P50, P95, P99.865, each with its 95 % sampling
    interval (a tail percentile resting on fewer than 10 draws is flagged); --exceed gives
    P(T > value); --png a histogram and CDF; --csv every draw.
    """
    from ..reporting import plots_studies
    from ..reporting.studies import uncertainty_report, write_draws_csv
    _count(draws, "--draws", 2, MAX_DRAWS)
    thresholds = parse_floats(exceed, "--exceed") if exceed else []
    joint = load(config, plugin, set_)
    outs = check({"--png": png, "--csv": csv}, [config], joint, plots=["--png"], json_out=json_out)
    r, d = uncertainty_report(joint, draws, method, seed, thresholds)
    show_warnings(r["warnings"])
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: write_draws_csv(path, r, d),
               png=outs["--png"], plot=lambda rep, path: plots_studies.plot_uncertainty(rep, d, path)):
        return
    con = console()
    s = r["sample"]
    t = r["torque"]
    b = r["breakaway"]
    nob = b["no_breakaway"]
    pct = {p["percent"]: p for p in t["percentiles"]}
    names = [n for d in r["inputs"] for n in (d["names"] if d.get("kind") == "multivariate_normal" else [d["name"]])]
    items = [("torque", f"mean {sci(t['mean'])} N*m, sd {sci(t['sd'])} N*m (nominal {sci(r['nominal']['torque_Nm'])})")]
    if 5 in pct and 95 in pct:
        items.append(("torque P5 .. P95", f"{sci(pct[5]['value'])} .. {sci(pct[95]['value'])} N*m"))
    top = t["percentiles"][-1]
    items.append((f"torque P{top['percent']:.10g}", f"{sci(top['value'])} N*m" + (f" ({top['flag']})" if top["flag"]
                                                                                 else "")))
    p50 = next((p for p in b["percentiles"] if p["percent"] == 50), None)
    if p50 is not None:
        items.append(("breakaway angle P50", (f"{sig(p50['value_deg'], 4)} deg" if p50["value_deg"] is not None
                                              else "none") + (f"; {_pct(nob['share'])} of the draws never break away"
                                                              if nob["count"] else "")))
    for k, v in (r["checks"] or {}).items():
        items.append((f"failing {k}", f"{_pct(v['share'])} of the draws"))
    items.append(("draws", f"{s['n']} ({s['method']}, seed {s['seed']}) over {len(names)} uncertain input(s): "
                           f"{', '.join(names)}"))
    headline(con, f"{r['joint']}: torque uncertainty (Monte Carlo)", items)
    for e in t["exceedance"]:
        say(con, f"P(T > {sig(e['threshold'])} N*m) = {_pct(e['share'])} ({e['count']} of {e['n']} draws; 95 % "
                 f"interval {_pct(e['ci_low'])} to {_pct(e['ci_high'])})")
    if not detail:
        detail_hint(con, "the input distributions, every percentile with its 95 % interval, the breakaway angle's "
                         "statistics and the design checks over the draws")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    _inputs_table(con, f"{r['joint']}: uncertain inputs (units of each key)", r["inputs"])
    t = r["torque"]
    rows = [["nominal (no uncertainty)", sci(r["nominal"]["torque_Nm"]), "", ""],
            ["mean", sci(t["mean"]), _interval(*t["mean_ci"]), ""],
            ["sd", sci(t["sd"]), _interval(*t["sd_ci"]), ""]]
    rows += [[f"P{p['percent']:.10g}", sci(p["value"]), _interval(p["ci_low"], p["ci_high"]), p["flag"] or ""]
             for p in t["percentiles"]]
    cols = [Column("statistic", numeric=False, key=True), Column("torque", "N*m"), Column("95 % interval", "N*m"),
            Column("flag", numeric=False)]
    _show_flagged(con, f"Friction torque over {s['n']} draws ({s['method']}, seed {s['seed']})", cols, rows)
    deg = lambda x: sig(x, 4) if x is not None else "none"  # noqa: E731
    cond = f" ({b['mean_note']})" if b["mean_note"] else ""
    rows = [["nominal (no uncertainty)", deg(r["nominal"]["breakaway_deg"]), "", ""],
            ["mean" + cond, deg(b["mean_deg"]), "", ""], ["sd" + cond, deg(b["sd_deg"]), "", ""]]
    rows += [[f"P{p['percent']:.10g}", deg(p["value_deg"]),
              _interval(p["ci_low_deg"], p["ci_high_deg"], lambda x: sig(x, 4)) if p["value_deg"] is not None else "",
              p["flag"] or ""] for p in b["percentiles"]]
    _show_flagged(con, "Breakaway angle, asin(T / (r_cg m_j g)) (Eq. 41)",
                  [Column("statistic", numeric=False, key=True), Column("angle", "deg"), Column("95 % interval", "deg"),
                   Column("flag", numeric=False)], rows)
    if nob["count"]:
        say(con, f"{_pct(nob['share'])} of the draws (95 % interval {_pct(nob['ci_low'])} to {_pct(nob['ci_high'])}) "
                 f"never break away: their torque exceeds the gravity capacity r_cg m_j g, so the joint holds even at "
                 f"90 deg")
    if r["checks"]:
        show(con, "Design checks over the draws", [Column("check", numeric=False, key=True), Column("failing draws"),
                                                   Column("95 % interval")],
             [[k, f"{_pct(v['share'])} ({v['count']} of {v['n']})", f"[{_pct(v['ci_low'])}, {_pct(v['ci_high'])}]"]
              for k, v in r["checks"].items()])
    else:
        say(con, r["checks_note"], "dim")
    _notes(con, r["notes"])
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


# ----------------------------------------------------------------------------- sensitivity

@app.command()
@guarded
def sensitivity(config: ConfigArg = None,
                base: Annotated[int, typer.Option("--base", "-n", help="Sobol' base sample N (a power of 2); the "
                                                  "model runs N x (inputs + 2) times.")] = 2 ** 13,
                bootstrap: Annotated[int, typer.Option("--bootstrap", help="Bootstrap replicates of the "
                                                       "intervals.")] = 1000,
                method: MethodOpt = "sobol", seed: SeedOpt = 0,
                png: PngOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None, set_: SetOpt = None,
                detail: DetailOpt = False) -> None:
    """Which tolerance drives the torque spread: first-order and total Sobol' indices, and a tornado.

    Indices come with 95 % percentile-bootstrap intervals; the fitted parameters of one fit
    (correlated) count as one group. The tornado sets each input alone at the ends of its band.
    """
    from ..reporting import plots_studies
    from ..reporting.studies import sensitivity_report
    _count(base, "--base", 8, MAX_SOBOL_BASE)
    _count(bootstrap, "--bootstrap", 0, 100_000)
    joint = load(config, plugin, set_)
    outs = check({"--png": png}, [config], joint, plots=["--png"], json_out=json_out)
    r = sensitivity_report(joint, base, method, seed, bootstrap)
    show_warnings(r["warnings"])
    if deliver(r, json_out, png=outs["--png"], plot=plots_studies.plot_sensitivity):
        return
    con = console()
    sob = r["sobol"]
    tor = r["tornado"]
    ci = lambda c: f"[{_index(c[0])}, {_index(c[1])}]" if c else "-"  # noqa: E731
    ranked = sorted(sob["indices"], key=lambda x: -x["total"])
    items = [(row["name"], f"total Sobol' {_index(row['total'])} {ci(row['total_ci'])}, first order "
                           f"{_index(row['first_order'])}") for row in ranked[:4]]
    if tor["rows"]:
        w = max(tor["rows"], key=lambda x: x["swing"])
        items.append(("widest tornado swing", f"{w['name']}: {sci(w['swing'])} N*m about {sci(tor['base'])} N*m"))
    headline(con, f"{r['joint']}: which tolerance drives the torque spread", items)
    bullets(con, "", sentences(r["sentence"]), "bold")
    if not detail:
        detail_hint(con, "the Sobol' indices of every input with intervals and the tornado table")
        said_written(con, plot=outs["--png"])
        return
    rows = [[row["name"] + ("" if row["members"] == [row["name"]] else f": {', '.join(row['members'])}"),
             _index(row["first_order"]), ci(row["first_order_ci"]), _index(row["total"]), ci(row["total_ci"])]
            for row in ranked]
    show(con, f"{r['joint']}: Sobol' indices of the torque variance (N = {sob['n_base']}, {sob['evaluations']} model "
              f"runs, {sob['method']}, seed {seed})",
         [Column("input", numeric=False, key=True), Column("first order"), Column("95 % interval"),
          Column("total"), Column("95 % interval")], rows)
    rows = [[row["name"], f"{sig(row['low'])} .. {sig(row['high'])}" + (f" {row['unit']}" if row["unit"] not in
                                                                           ("", "-") else ""),
             sci(row["output_low"]), sci(row["output_high"]), sci(row["swing"])] for row in tor["rows"]]
    show(con, f"Tornado: each input alone at the ends of its band (nominal torque {sci(tor['base'])} N*m)",
         [Column("input", numeric=False, key=True), Column("band", numeric=False), Column("torque at low", "N*m"),
          Column("torque at high", "N*m"), Column("swing", "N*m")], rows)
    _notes(con, r["notes"])
    said_written(con, plot=outs["--png"])


# ----------------------------------------------------------------------------- margin

@app.command()
@guarded
def margin(config: ConfigArg = None,
           percentile: Annotated[float, typer.Option("--percentile", help="Percentile of the friction's uncertainty "
                                                     "taken as its worst case [%].")] = 99.865,
           draws: Annotated[Optional[int], typer.Option("--draws", "-n", help="Draws per temperature (default: "
                                                        "enough for 40 beyond the percentile, at least 32768).",
                                                        show_default=False)] = None,
           method: MethodOpt = "sobol", seed: SeedOpt = 0,
           require: Annotated[bool, typer.Option("--require", help=f"Exit with status {EXIT_MARGIN_FAILED} when the "
                                                 f"minimum torque margin is below 0, or the draws cannot show it is not (for CI).")] = False,
           png: PngOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None, set_: SetOpt = None,
           detail: DetailOpt = False) -> None:
    """NASA-STD-5017B torque margin over the travel of the [drive] table, friction at a percentile.

    TM = T_avail / (sum FS_f T_f + sum FS_v T_v + sum FS_a T_a) - 1, required TM >= 0; the bearing
    friction is a variable torque from analysis unless [drive.bearing] says otherwise. With
    --require a failing margin exits with status 3.
    """
    from ..reporting import plots_studies
    from ..reporting.studies import margin_report
    if draws is not None:
        _count(draws, "--draws", 2, MAX_DRAWS)
    joint = load(config, plugin, set_)
    outs = check({"--png": png}, [config], joint, plots=["--png"], json_out=json_out)
    r = margin_report(joint, percentile, draws, method, seed)
    show_warnings(r["warnings"])
    if not deliver(r, json_out, png=outs["--png"], plot=plots_studies.plot_margin):
        _print_margin(r, outs["--png"], detail)
    if require and r["passed"] is not True:  # a margin the sampling cannot show to pass fails --require too
        raise typer.Exit(EXIT_MARGIN_FAILED)


def _print_margin(r: dict, png, detail: bool = False) -> None:
    from ..reporting.headlines import margin_is_flat, margin_where
    con = console()
    m = r["margin"]
    b = r["bearing"]
    flat = margin_is_flat(m["margin"])
    word = "meets" if r["passed"] else "FAILS" if r["passed"] is False else "cannot be shown to meet"
    items = [("torque margin", f"TM {m['min_margin']:+.3f} {margin_where(r)}: {word} {r['requirement']}"),
             ("TM" if flat else "TM there", f"{sci(m['available']['torque_Nm'])} / {sci(m['factored_total_Nm'])} N*m - 1 "
                          f"(available / factored resistive)"),
             ("bearing friction", f"{sci(b['torque_Nm'])} N*m ({b['basis']})")]
    if r["min_margin_at_ci_high"] is not None:
        items.append(("friction at its 95 % top", f"{sci(b['ci_Nm'][1])} N*m: TM {r['min_margin_at_ci_high']:+.3f}"))
    headline(con, f"{r['joint']}: torque margin over the travel ({m['standard']})", items)
    more = sentences(r["verdict"])[1:]      # the first sentence is the headline's torque margin line
    if more:
        bullets(con, "", more, "bold green" if r["passed"] else "bold red" if r["passed"] is False else "bold yellow")
    if not detail:
        detail_hint(con, "the torque table with its factors, the friction per temperature and the notes")
        said_written(con, plot=png)
        return
    if b["per_temperature"]:
        show(con, f"{r['joint']}: bearing friction at P{b['percentile']:.10g} over the temperature range",
             [Column("temperature", "degC", key=True), Column("friction", "N*m"), Column("95 % interval", "N*m"),
              Column("flag", numeric=False)],
             [[sig(row["temperature_C"]), sci(row["torque_Nm"]), _interval(row["ci_low_Nm"], row["ci_high_Nm"]),
               "; ".join(x for x in ("worst" if row["temperature_C"] == b["temperature_C"] else "", row["flag"] or "")
                         if x)]
              for row in b["per_temperature"]])
    rows = [["available", "", "", sci(m["available"]["torque_Nm"]), ""]]
    for row in m["rows"]:
        rows.append([row["name"], row["source"], f"{row['factor_symbol']} {row['factor']:.2f}", sci(row["torque_Nm"]),
                     sci(row["factored_Nm"])])
    rows.append(["sum, factored", "", "", "", sci(m["factored_total_Nm"])])
    title = ("Torques (the margin is the same over the whole travel)" if flat
             else f"Torques at {m['angle_at_min_deg']:g} deg, where the margin is smallest over the travel")
    show(con, title,
         [Column("torque", numeric=False, key=True), Column("source", numeric=False), Column("factor", numeric=False),
          Column("torque", "N*m"), Column("factored", "N*m")], rows, styles=[None] * (len(rows) - 1) + ["bold"])
    say(con, f"available torque: {m['available']['curve']} ({m['available']['source']})")
    for row in m["rows"]:
        for note in row["notes"]:
            say(con, f"{row['name']}: {note}")
    _notes(con, r["notes"])
    said_written(con, plot=png)
