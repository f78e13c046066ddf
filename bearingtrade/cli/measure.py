"""The measurement commands: effects, compare, diagnose, fit.

Each parses its options, builds the problem (joint + data + noise floor), makes one library call
(:mod:`bearingtrade.fitting`) and renders the result.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (DecimalOpt, DelimiterOpt, DetailOpt, JsonOpt, PluginOpt, PngOpt, SetOpt, app, bullets, check,
                     console, deliver, detail_hint, guarded, headline, load, said_written, say, sci, sentences, show,
                     sig, warn)
from .render import Column
from ..fitting.screen import MAX_OTHER_COLUMNS

ErrorModelOpt = Annotated[str, typer.Option("--error-model", help="auto (sigma if the data or a declaration give "
                                            "it; else angle for breakaway data, relative for torques, stroke for "
                                            "a rig trace), sigma, relative (noise proportional to torque), angle, "
                                            "absolute or stroke (a trace: each stroke's measured torque noise).")]
SigmaOpt = Annotated[Optional[str], typer.Option("--sigma", help="Declared measurement uncertainty (1 sd): "
                                                 "2% (of reading), 1e-5Nm or 0.01ozin (absolute), 0.5deg (breakaway "
                                                 "angle), or a comma-separated mix of these, e.g. 2%,1e-5Nm (absolute "
                                                 "and relative add in quadrature). Overrides the TOML's "
                                                 "[measurement].",
                                                 show_default=False)]
RobustOpt = Annotated[bool, typer.Option("--robust", help="Find outlier rows with a robust fit first, then rank "
                                         "and test on the inliers.")]
DataArg = Annotated[Path, typer.Argument(help="Measurement CSV (torque_Nm, torque_ozin or breakaway_deg, plus "
                                         "input and condition columns; a header may carry its unit instead, e.g. "
                                         "'torque [mN*m]', preload_lbf: see docs/measurement-files.md).",
                                         show_default=False)]
ConfigReq = Annotated[Path, typer.Argument(help="Joint TOML file.", show_default=False)]
ExcludeOpt = Annotated[Optional[list[str]], typer.Option(
    "--exclude", help="Leave out data lines, as the editor numbers them: 12, 12,15 or 20-25 (repeatable); an "
    "optional reason after a colon, e.g. '14:gauge bumped'. Every line left out is listed with its reason.",
    show_default=False)]
DropBlocksOpt = Annotated[bool, typer.Option("--drop-repeated-blocks", help="Leave out blocks of 3 or more lines "
                                             "that repeat an earlier block exactly, in order (a copy-paste slip; "
                                             "by default they are warned of and kept).")]
ResolutionOpt = Annotated[Optional[float], typer.Option(
    "--resolution", help="The torque gauge's reading step [N*m], e.g. 1e-4: its rounding, step/sqrt(12), enters "
    "the noise floor (default: [measurement] resolution_Nm, else detected when every reading is a multiple of one "
    "step).", show_default=False)]
ReplicateTolOpt = Annotated[Optional[list[str]], typer.Option(
    "--replicate-tol", help="COLUMN=TOL (repeatable): rows whose condition COLUMN differs by at most TOL [the "
    "column's unit] count as the same setting when replicates are found, e.g. temperature_C=0.2.",
    show_default=False)]
MaxColumnsOpt = Annotated[int, typer.Option("--max-columns", min=0, help="A wide file: the residual-structure "
                                            "tests take the columns the model and effects use plus at most this "
                                            "many others, the ones most rank-correlated with the residual; the "
                                            "rest are named in a note.")]
RowsCsvOpt = Annotated[Optional[Path], typer.Option("--csv", help="Write the per-row predictions and residuals "
                                                    "(error = predicted - measured) as CSV to this file ('-' for "
                                                    "stdout).", show_default=False)]


def _swapped_hint(config: Path, data: Path) -> None:
    """A CONFIG that looks like a CSV and a DATA that looks like a TOML: say so before anything else fails."""
    from ..errors import BearingtradeError
    if str(config).lower().endswith(".csv") and str(data).lower().endswith(".toml"):
        raise BearingtradeError(f"the arguments look swapped: {config} is a CSV and {data} a TOML; give the joint "
                                f"TOML first, then the data CSV")


def _parse_exclude(items) -> dict[int, str]:
    """--exclude values: line numbers and ranges, comma-separated, with an optional ':reason'."""
    out: dict[int, str] = {}
    for item in items or []:
        spec, _, why = item.partition(":")
        why = why.strip() or "--exclude"
        for part in spec.split(","):
            part = part.strip()
            lo, dash, hi = part.partition("-")
            try:
                a, b = int(lo), int(hi if dash else lo)
            except ValueError:
                raise typer.BadParameter(f"{item!r}: give line numbers or ranges, e.g. 12, 12,15 or 20-25 "
                                         f"(optionally ':reason')", param_hint="--exclude") from None
            if a < 1 or b < a or b - a > 10**7:
                raise typer.BadParameter(f"{item!r}: {part!r} is not a line range (first line 1, first <= last)",
                                         param_hint="--exclude")
            for ln in range(a, b + 1):
                out[ln] = why if why != "--exclude" else "--exclude"
    return out


def _parse_tol(items) -> dict[str, float]:
    import math
    out = {}
    for item in items or []:
        name, eq, val = item.partition("=")
        try:
            t = float(val)
        except ValueError:
            t = math.nan
        if not eq or not name.strip() or not (math.isfinite(t) and t > 0):
            raise typer.BadParameter(f"{item!r}: give COLUMN=TOL with a tolerance > 0 in the column's unit, e.g. "
                                     f"temperature_C=0.2", param_hint="--replicate-tol")
        out[name.strip()] = t
    return out


def _problem(config, data, plugin, error_model, sigma=None, sets=None, delimiter=None, decimal=None,
             exclude=None, drop_blocks=False, resolution=None, replicate_tol=None,
             max_columns: int = MAX_OTHER_COLUMNS):
    from ..fitting.noise import declared_from_text
    from ..fitting.factory import problem_for
    from ..fitting.problem import ERROR_MODELS
    from ..io.measurements import read_measurements
    if error_model not in ERROR_MODELS:
        raise typer.BadParameter(f"{error_model!r}: choose one of {', '.join(ERROR_MODELS)}", param_hint="--error-model")
    _swapped_hint(config, data)
    declared = declared_from_text(sigma) if sigma is not None else None
    joint = load(config, plugin, sets)
    d = read_measurements(data, joint, delimiter=delimiter, decimal=decimal)
    import math
    if resolution is not None and not (math.isfinite(resolution) and 0 < resolution < 1e3):
        raise typer.BadParameter(f"{resolution!r}: the gauge's reading step in N*m, > 0 (e.g. 1e-4)",
                                 param_hint="--resolution")
    d.exclude = _parse_exclude(exclude)
    unknown = sorted(set(d.exclude) - set(int(v) for v in d.lines)) if d.exclude else []  # not 10^6 ints for none
    if unknown:
        raise typer.BadParameter(f"line(s) {', '.join(map(str, unknown[:10]))} of {data} are not data rows "
                                 f"(data rows are lines {int(d.lines[0])}-{int(d.lines[-1])}, less comments and blanks)",
                                 param_hint="--exclude")
    d.drop_repeated_blocks, d.resolution_Nm, d.replicate_tol = drop_blocks, resolution, _parse_tol(replicate_tol)
    for n in d.notes:
        warn(f"{data}: {n}")
    prob = problem_for(joint, d, error_model, declared)
    prob.max_other_columns = max_columns  # the structure tests and proposal search (fitting.screen)
    for n in prob.notes:
        warn(f"{data}: {n}")
    return prob


def _write_rows(path, rows: dict, report: dict) -> None:
    from ..io.outputs import write_csv_columns
    from ..reporting.reports import csv_identity
    write_csv_columns(path, rows, comments=csv_identity(report))


def _title(r, what: str) -> str:
    return f"{r['joint']} vs {r['data']}: {what}"


def _data_items(r) -> list[tuple[str, str]]:
    """The headline lines every measurement command shares: the rows, the error model, the noise floor."""
    return [("rows", f"n = {r['n']}" + (f" (of {r['rows_in_file']} in the file)" if r["rows_in_file"] != r["n"]
                                        else "") + f", error model {r['error_model']}; error = predicted - measured"),
            ("noise floor", r["noise"]["text"])]


def _print_preamble(con, r) -> None:
    """What stays in the default output below the headline: noise findings, units hint (the rest: --detail)."""
    if r.get("excluded"):
        shown = "; ".join(f"line {e['line']}: {e['reason']}" for e in r["excluded"][:10])
        more = f"; and {len(r['excluded']) - 10} more (listed in --json)" if len(r["excluded"]) > 10 else ""
        say(con, f"rows: {r['rows_in_file']} in the file, {len(r['excluded'])} left out ({shown}{more}), n = {r['n']}")
    for f in r["noise"]["findings"]:
        say(con, f"noise floor: {f}", "yellow")
    for s in (r.get("structure") or r.get("structure_after") or {}).get("skipped", []):
        if s["test"] == "screen":  # a wide file: which columns the structure tests left out
            say(con, f"note: {s['reason']}", "yellow")
    if r.get("unit_hint"):
        say(con, f"units? {r['unit_hint']['message']}.", "bold red")
    elif r.get("model_mismatch"):
        say(con, f"scale: {r['model_mismatch']['message']}.", "yellow")


def _print_context(con, r) -> None:
    if r.get("fitted_note"):
        say(con, f"degrees of freedom: {r['fitted_note']}")
    if r.get("trace"):
        say(con, f"trace: {r['trace']['reduction']}; the model: {r['trace']['model_form']}")


def _print_structure(con, struct, title="Residual structure", sentences_too: bool = True) -> None:
    if not struct or not struct["findings"]:
        return
    from ..fitting.noise import fmt_p
    rows = [[f["test"], " x ".join(f["columns"]), f"{f.get('statistic_name', '')} = {sig(f['statistic'], 3)}",
             fmt_p(f["p_value"]), fmt_p(f["p_adjusted"]), "yes" if f["significant"] else "no"]
            for f in struct["findings"]]
    show(con, f"{title} ({struct.get('method', '')}; family-wise alpha {struct['family_alpha']:g})",
         [Column("test", numeric=False, key=True), Column("columns", numeric=False), Column("statistic", numeric=False),
          Column("p"), Column("p (adjusted)"), Column("significant", numeric=False)], rows,
         styles=["bold red" if f["significant"] else None for f in struct["findings"]])
    if sentences_too:
        for f in struct["findings"]:
            if f["significant"]:
                say(con, f"structure: {f['sentence']}", "bold red")


def _print_outliers(con, outliers) -> None:
    if not outliers or not outliers["rows"]:
        return
    rows = [[str(row["line"]), f"{row['z']:+.1f}", sci(row["measured_Nm"]), sci(row["predicted_Nm"])]
            for row in outliers["rows"][:20]]
    show(con, f"Outlier rows ({outliers['rule']}; basis: {outliers['basis']})",
         [Column("line", key=True), Column("z"), Column("measured", "N*m"), Column("predicted", "N*m")], rows)


@app.command()
@guarded
def effects(plugin: PluginOpt = None, json_out: JsonOpt = False,
            config: Annotated[Optional[Path], typer.Option("--config", help="Also list the plug-ins this joint "
                                                           "TOML names.")] = None) -> None:
    """List every effect (built-in and plug-in): physics, formula, parameters with units, needed conditions."""
    from ..effects import CONDITIONS
    from ..effects.plugins import build_registry
    registry = load(config, plugin).registry if config else build_registry(list(plugin or []))
    docs = [e.describe() for e in registry.values()]
    if deliver({"effects": docs, "conditions": {k: {"unit": c.unit, "doc": c.doc, "neutral": c.neutral}
                                                for k, c in CONDITIONS.items()}}, json_out):
        return
    con = console()
    rows = []
    for d in docs:
        params = "\n".join(f"{k} [{p['unit']}] default {p['default']:g}, bounds [{p['bounds'][0]:g}, {p['bounds'][1]:g}]"
                           + ("" if p["fitted"] else " (setting)") for k, p in d["params"].items())
        rows.append([f"{d['name']}\n({d['source']})", d["kind"], d["formula"], params, ", ".join(d["needs"]) or "-"])
    show(con, "Effects (switch on with [effects.NAME] in the joint TOML; fit with `fit --with NAME`)",
         [Column("effect", numeric=False, key=True), Column("kind", numeric=False), Column("formula", numeric=False),
          Column("parameters", numeric=False), Column("needs", numeric=False)], rows)
    for d in docs:
        say(con, f"{d['name']}: {d['physics']}" + (f" ({d['citation']})" if d["citation"] else ""))


@app.command()
@guarded
def compare(config: ConfigReq, data: DataArg, json_out: JsonOpt = False, png: PngOpt = None, csv: RowsCsvOpt = None,
            plugin: PluginOpt = None, error_model: ErrorModelOpt = "auto", sigma: SigmaOpt = None,
            set_: SetOpt = None, delimiter: DelimiterOpt = None, decimal: DecimalOpt = None,
            exclude: ExcludeOpt = None, drop_repeated_blocks: DropBlocksOpt = False,
            resolution: ResolutionOpt = None, replicate_tol: ReplicateTolOpt = None,
            max_columns: MaxColumnsOpt = MAX_OTHER_COLUMNS, detail: DetailOpt = False) -> None:
    """Compare the model with measurements: errors, noise floor, lack of fit, residual structure, outliers."""
    from ..fitting.compare import compare as run_compare
    from ..reporting import plots
    prob = _problem(config, data, plugin, error_model, sigma, set_, delimiter, decimal, exclude,
                    drop_repeated_blocks, resolution, replicate_tol, max_columns)
    outs = check({"--png": png, "--csv": csv}, [config, data], prob.joint, plots=["--png"], json_out=json_out)
    r = run_compare(prob)
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: _write_rows(path, r["rows"], r),
               png=outs["--png"], plot=plots.plot_compare):
        return
    con = console()
    m = r["metrics"]
    a = r["agreement"]
    color = {"within_noise": "green", "disagrees": "red", "scale_mismatch": "red"}.get(a["kind"], "cyan")
    items = [("RMSE", f"{sig(m['rmse_Nm'])} N*m" + (f" ({m['rms_pct']:.2f} % rms)" if m["rms_pct"] is not None else "")),
             ("bias", f"{m['bias_Nm']:+.4g} N*m" + (f" ({m['bias_pct']:+.2f} %)" if m["bias_pct"] is not None else "")),
             ("goodness of fit", r["fitness"]["text"]), *_data_items(r)]
    if r["effects"]:
        items.append(("effects in the model", ", ".join(r["effects"])))
    headline(con, _title(r, "model vs measurements"), items)
    _print_preamble(con, r)
    bullets(con, "agreement:", sentences(a["message"]), f"bold {color}")
    if r["band_Nm"]:
        bullets(con, "[uncertainty]:", sentences(r["uncertainty_verdict"]))
    struct = r["structure"]
    sig_found = [f for f in (struct or {}).get("findings") or [] if f["significant"]]
    if sig_found:
        bullets(con, "residual structure:", [f["sentence"] for f in sig_found], "bold red")
    if not detail:
        detail_hint(con, "every metric, the worst rows, outliers, the [uncertainty] band per parameter and the "
                         "residual-structure tests")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    _print_context(con, r)
    rows = [["rows n", str(m["n"])],
            ["RMSE", f"{sig(m['rmse_Nm'])} N*m" + (f"  ({m['rms_pct']:.2f} % rms)" if m["rms_pct"] is not None else "")],
            ["MAE", f"{sig(m['mae_Nm'])} N*m"],
            ["bias", f"{m['bias_Nm']:+.4g} N*m" + (f"  ({m['bias_pct']:+.2f} %)" if m["bias_pct"] is not None else "")]]
    if m["mape_pct"] is not None:
        rows.append(["MAPE", f"{m['mape_pct']:.2f} %"])
    show(con, "Model vs measurements", [Column("metric", numeric=False, key=True), Column("value", numeric=False)], rows)
    show(con, "Worst rows", [Column("line", key=True), Column("measured", "N*m"), Column("predicted", "N*m"),
                             Column("error", "N*m"), Column("error", "%")],
         [[str(w["line"]), sci(w["measured_Nm"]), sci(w["predicted_Nm"]), f"{w['error_Nm']:+.3e}",
           f"{w['error_pct']:+.2f}" if w["error_pct"] is not None else "-"] for w in r["worst_rows"]])
    _print_outliers(con, r["outliers"])
    if r["band_Nm"]:
        b = r["band_Nm"]
        rows = [[k, v["uncertainty"], _end(v["low_ratio"]), _end(v["high_ratio"], b)]
                for k, v in b["parameters"].items()]
        rows += [["all, worst case", "", _end(b["low_ratio"]), _end(b["high_ratio"], b)],
                 ["all, root-sum-square", "", _end(b["rss_low_ratio"]), _end(b["rss_high_ratio"], b)]]
        show(con, "Torque band from [uncertainty] (ratio to the nominal prediction)",
             [Column("parameter", numeric=False, key=True), Column("uncertainty"), Column("low"), Column("high")], rows)
        for note in b["notes"]:
            say(con, f"note: {note}", "dim")
    else:
        say(con, "no [uncertainty] section in the config: no parameter-uncertainty band", "dim")
    _print_structure(con, r["structure"], sentences_too=False)
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


def _end(v, band=None) -> str:
    """A band end: 3 decimals; an unbounded top (``band`` given) is said; a missing end is '-' (never nan)."""
    return f"{v:.3f}" if v is not None else ("unbounded" if band is not None and band["unbounded_above"] else "-")


def _param_text(values: dict, errors: dict, at_bound=()) -> str:
    parts = []
    for k, v in values.items():
        se = errors.get(k)
        txt = f"{k} = {v:.4g} +/- {se:.2g}" if se is not None else f"{k} = {v:.4g} (+/- undetermined)"
        parts.append(txt + (" (at bound)" if k in at_bound else ""))
    return "; ".join(parts)


@app.command()
@guarded
def diagnose(config: ConfigReq, data: DataArg, json_out: JsonOpt = False, png: PngOpt = None, csv: RowsCsvOpt = None,
             plugin: PluginOpt = None, error_model: ErrorModelOpt = "auto", sigma: SigmaOpt = None,
             robust: RobustOpt = False, set_: SetOpt = None, delimiter: DelimiterOpt = None,
             decimal: DecimalOpt = None, exclude: ExcludeOpt = None, drop_repeated_blocks: DropBlocksOpt = False,
             resolution: ResolutionOpt = None, replicate_tol: ReplicateTolOpt = None, detail: DetailOpt = False,
             max_columns: MaxColumnsOpt = MAX_OTHER_COLUMNS,
             write_plugin: Annotated[Optional[Path], typer.Option(
                 "--write-plugin", help="Write a proposed term (when no library effect reaches the noise) as a "
                 "plug-in effect file (.py) to fit with `fit --plugin FILE --with NAME`.", show_default=False)] = None,
             proposal: Annotated[int, typer.Option("--proposal", min=1, help="Which proposal --write-plugin "
                                                   "writes (1 = the best).")] = 1,
             force: Annotated[bool, typer.Option("--force", help="Let --write-plugin replace an existing "
                                                 "file.")] = False) -> None:
    """Fit every candidate effect the data can test, rank them by BIC, test what remains, and give a verdict."""
    from ..fitting.diagnose import diagnose as run_diagnose
    from ..fitting.noise import fmt_p
    from ..reporting import plots
    if write_plugin is not None:
        from ..io.plugin_file import check_plugin_path
        check_plugin_path(write_plugin, force)
    prob = _problem(config, data, plugin, error_model, sigma, set_, delimiter, decimal, exclude,
                    drop_repeated_blocks, resolution, replicate_tol, max_columns)
    outs = check({"--png": png, "--csv": csv, "--write-plugin": write_plugin}, [config, data], prob.joint,
                 plots=["--png"], json_out=json_out)
    r = run_diagnose(prob, robust=robust)
    if write_plugin is not None:
        _write_proposal(r, write_plugin, proposal, force)
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: _write_rows(path, r["rows"], r),
               png=outs["--png"], plot=plots.plot_diagnose):
        return
    con = console()
    v = r["verdict"]
    color = {"high": "green", "moderate": "yellow", "low": "yellow"}.get(v["confidence"], "cyan")
    items = [("verdict", (v.get("headline") or v["kind"])
              + ("" if v["confidence"] == "none" else f" ({v['confidence']} confidence)"))]
    best = r["candidates"][0] if r["candidates"] else None
    if best is not None:
        items.append(("best candidate", f"{best['effect']}: RMSE {sig(r['baseline_rmse_Nm'])} -> "
                                        f"{sig(best['rmse_Nm'])} N*m, explains "
                                        f"{max(0.0, 100 * best['explained_share']):.0f} %, {_bic_gain(best)}"))
    else:
        items.append(("without a new effect", f"RMSE {sig(r['baseline_rmse_Nm'])} N*m"))
    pair = next((pr for pr in r.get("pairs") or [] if pr["effects"] == v.get("pair")), None)
    if pair is not None:  # the verdict rests on a pair: its figures, on the same BIC scale as the single effects
        items.append(("best pair", f"{' + '.join(pair['effects'])}: RMSE {sig(pair['rmse_Nm'])} N*m, BIC "
                                   f"improvement {_signed(-pair['bic_vs_best_single'])} over {best['effect']} alone"))
    items += _data_items(r)
    headline(con, _title(r, "which effect is missing?"), items)
    _print_preamble(con, r)
    bullets(con, "the evidence:", sentences(v["message"]), f"bold {color}")
    rows = [[c["effect"], sig(c["rmse_Nm"]), f"{max(0.0, 100 * c['explained_share']):.0f} %",
             _signed(-c["bic_vs_none"]), f"{c['delta_bic']:.1f}"] + (
        [_param_text(c["params"], c["stderr"], [n.split(".", 1)[1] for n in c["at_bound"]]),
         fmt_p(c["fitness"]["p_value"]), sig(c["cv_rmse_Nm"])] if detail else [])
        for c in r["candidates"]]
    show(con, "Candidates, best first (BIC of the weighted residual; improvement over adding nothing: higher = "
              "better)",
         [Column("effect", numeric=False, key=True), Column("RMSE, unweighted", "N*m"), Column("explained, weighted"),
          Column("BIC improvement"), Column("delta BIC behind best")]
         + ([Column("fitted parameters +/- standard error", numeric=False), Column("lack of fit p"),
             Column("CV RMSE", "N*m")] if detail else []), rows)
    if r.get("pairs"):
        show(con, "Best pairs (the same BIC scale; improvement over the best single effect: higher = better)",
             [Column("effects", numeric=False, key=True), Column("fitted parameters +/- standard error", numeric=False),
              Column("RMSE, unweighted", "N*m"), Column("BIC improvement"), Column("lack of fit p")],
             [[" + ".join(pr["effects"]),
               "; ".join(_param_text(pr["params"][e], pr["stderr"][e]) for e in pr["effects"]),
               sig(pr["rmse_Nm"]), _signed(-pr["bic_vs_best_single"]), fmt_p(pr["fitness"]["p_value"])]
              for pr in r["pairs"][:3]])
    named = {v.get("effect"), *v.get("also", [])}  # by default the notes of the effects the verdict names
    for c in r["candidates"]:
        for note in c.get("plausibility", []) if detail or c["effect"] in named else []:
            say(con, f"plausibility ({c['effect']}): {note['message']}", "yellow")
    _print_proposals(con, r["proposals"])
    _said_plugin(con, r, config, data)
    if not detail:
        n_sig = sum(1 for f in (r["structure"] or {}).get("findings") or [] if f["significant"])
        if n_sig:
            say(con, f"{n_sig} significant residual structure finding(s) without a new effect (--detail lists them)",
                "yellow")
        detail_hint(con, "the fitted parameters, lack of fit and cross-validation of each candidate, the "
                         "residual-structure tests and outliers")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    _print_context(con, r)
    say(con, f"without a new effect: RMSE {sig(r['baseline_rmse_Nm'])} N*m, {r['baseline_fitness']['text']}"
        + (f"; already in the model: {', '.join(r['existing_effects'])} (refitted with each candidate)"
           if r["existing_effects"] else ""))
    say(con, f"cross-validation: {r['cross_validation']['method']} over {r['cross_validation']['groups']}", "dim")
    for s in r["skipped"]:
        say(con, f"not a candidate: {s['effect']} ({s['reason']})", "dim")
    _print_structure(con, r["structure"], "Residual structure without a new effect")
    _print_outliers(con, r["outliers"])
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


def _said_plugin(con, r: dict, config, data) -> None:
    """The line that says which plug-in --write-plugin wrote, and how to fit it."""
    if r.get("plugin_written"):
        w = r["plugin_written"]
        say(con, f"wrote plug-in {w['path']} (effect {w['effect']}); fit it with: bearingtrade fit {config} {data} "
            f"--plugin {w['path']} --with {w['effect']}")


def _write_proposal(r: dict, path: Path, number: int, force: bool) -> None:
    """Write proposal ``number`` (1-based) of a diagnose report as a plug-in file, and record it in the report."""
    from ..errors import BearingtradeError
    from ..io.plugin_file import write_plugin
    props = r["proposals"]["proposals"]
    if not props:
        why = r["proposals"].get("reason") or "no term of the grammar beats the library answer with held-out rows"
        raise BearingtradeError(f"--write-plugin {path}: nothing to write, no term is proposed for these data "
                                f"({why}; verdict: {r['verdict']['headline']}); no file written")
    if number > len(props):
        raise BearingtradeError(f"--proposal {number}: there are only {len(props)} proposal(s)")
    p = props[number - 1]
    write_plugin(p, r, path, force)
    r["plugin_written"] = {"path": str(path), "effect": p["effect"], "proposal": number}


def _print_proposals(con, result: dict) -> None:
    """The proposal table of diagnose (terms outside the library, fitted in the model)."""
    if not result.get("searched"):
        return
    props = result["proposals"]
    if result.get("note"):
        say(con, f"proposals: {result['note']}", "dim")
    if not props:
        say(con, f"proposals: none of the {result['tried']} grammar terms tried beats {result['library_answer']} "
            f"({result['rule']})", "dim")
        return
    lib_cv = result.get("library_held_out_rmse_Nm")
    rows = [[str(i), p["title"], p["formula"], _param_text(p["params"], p["stderr"]),
             sig(p["rms_over_noise"]) if p["rms_over_noise"] is not None else "-",
             f"{p['delta_bic_vs_library']:+.1f}", sig(p["held_out_rmse_Nm"]), "yes" if p["reaches_noise"] else "no"]
            for i, p in enumerate(props, 1)]
    show(con, f"Proposals outside the library, best first (against {result['library_answer']})",
         [Column("#", key=True), Column("term", numeric=False), Column("formula", numeric=False),
          Column("fitted +/- standard error", numeric=False), Column("RMSE/noise"), Column("delta BIC"),
          Column("held-out RMSE", "N*m"), Column("reaches noise", numeric=False)], rows)
    say(con, f"held-out RMSE of {result['library_answer']}: " + (sig(lib_cv) + " N*m" if lib_cv is not None else "-")
        + f"; {result['rule']}", "dim")


def _signed(x: float) -> str:
    """``+24.4``; a value that rounds to zero is ``+0.0``, never ``-0.0``."""
    return f"{0.0 if abs(x) < 0.05 else x:+.1f}"


def _bic_gain(c) -> str:
    """One BIC convention everywhere (table, plot, verdict): improvement over adding nothing, higher = better."""
    return f"BIC improvement {_signed(-c['bic_vs_none'])} over adding nothing"


@app.command()
@guarded
def fit(config: ConfigReq, data: DataArg,
        with_: Annotated[Optional[list[str]], typer.Option("--with", help="Effect to fit (repeatable); "
                                                           "`bearingtrade effects` lists them.")] = None,
        free: Annotated[Optional[list[str]], typer.Option("--free", help="Config input to fit, e.g. sliding_mu "
                                                          "(repeatable).")] = None,
        write: Annotated[Optional[Path], typer.Option("--write", help="Write the joint with the fitted effects to "
                                                      "this TOML (with a [fit] record of where they came from).")] = None,
        force: Annotated[bool, typer.Option("--force", help="Allow --write onto the input file.")] = False,
        hold_existing: Annotated[bool, typer.Option("--hold-existing", help="Keep the effects already in the "
                                                    "TOML at their values (default: refit them too).")] = False,
        json_out: JsonOpt = False, png: PngOpt = None, csv: RowsCsvOpt = None, plugin: PluginOpt = None,
        error_model: ErrorModelOpt = "auto", sigma: SigmaOpt = None, robust: RobustOpt = False,
        set_: SetOpt = None, delimiter: DelimiterOpt = None, decimal: DecimalOpt = None,
        exclude: ExcludeOpt = None, drop_repeated_blocks: DropBlocksOpt = False,
        resolution: ResolutionOpt = None, replicate_tol: ReplicateTolOpt = None,
        max_columns: MaxColumnsOpt = MAX_OTHER_COLUMNS, detail: DetailOpt = False) -> None:
    """Fit effects and/or config inputs to measurements (bounded least squares) and show the error fall.

    Effects already in the TOML are refitted together with the new ones (as diagnose does),
    unless --hold-existing.
    """
    from ..fitting.noise import fmt_p
    from ..fitting.workflow import fit_workflow, summary_line
    from ..reporting import plots
    if not with_ and not free:
        raise typer.BadParameter("name at least one --with EFFECT or --free INPUT", param_hint="--with/--free")
    prob = _problem(config, data, plugin, error_model, sigma, set_, delimiter, decimal, exclude,
                    drop_repeated_blocks, resolution, replicate_tol, max_columns)
    outs = check({"--write": write, "--png": png, "--csv": csv}, [config, data], prob.joint,
                 force=["--write"] if force else [], plots=["--png"], json_out=json_out)
    write = outs["--write"]
    outcome = fit_workflow(prob, with_ or [], free or [], hold_existing, robust)
    out = outcome.report
    if write:
        from ..io.config import write_joint
        write_joint(outcome.joint, write, source=config, provenance=out["provenance"])
        out["written"] = str(write)
    if deliver(out, json_out, csv=outs["--csv"], write_csv=lambda path: _write_rows(path, out["rows"], out),
               png=outs["--png"], plot=plots.plot_fit):
        return
    con = console()
    mb, ma = out["metrics_before"], out["metrics_after"]
    items = [("fitted", _param_text({(f"{e}.{p}" if e != p else p): v for e, vals in out["params"].items()
                                     for p, v in vals.items()},
                                    {(f"{e}.{p}" if e != p else p): se for e, vals in out["stderr"].items()
                                     for p, se in vals.items()}, out["at_bound"])),
             ("RMSE", f"{sig(mb['rmse_Nm'])} -> {sig(ma['rmse_Nm'])} N*m"),
             ("BIC", f"{out['bic_before']:.1f} -> {out['bic_after']:.1f} (BIC improvement "
                     f"{out['bic_before'] - out['bic_after']:+.1f})"), *_data_items(out)]
    headline(con, _title(out, f"fit of {', '.join(out['with'])}"), items)
    _print_preamble(con, out)
    bullets(con, "", sentences(summary_line(out)))
    if out["stderr_note"]:
        say(con, f"note: {out['stderr_note']}", "yellow")
    for name, b in (out.get("resolution_bounds") or {}).items():
        say(con, f"{name}: {b['text']}", "yellow")
    for note in out["plausibility"]:
        say(con, f"plausibility: {note['message']}", "yellow")
    if out["robust"]:
        rb = out["robust"]
        say(con, f"robust: {len(rb['lines'])} outlier row(s) left out"
            + (f" (lines {', '.join(map(str, rb['lines'][:10]))})" if rb["lines"] else "")
            + "; the figures above are ordinary least squares on the inliers")
    n_sig = sum(1 for f in (out["structure_after"] or {}).get("findings") or [] if f["significant"])
    if n_sig:
        say(con, f"{n_sig} significant residual structure finding(s) after the fit"
            + ("" if detail else " (--detail lists them)"), "yellow")
    if not detail:
        detail_hint(con, "the parameter table with units, correlations, the error before and after, the "
                         "residual-structure tests and outliers")
        said_written(con, joint=write, plot=outs["--png"], CSV=outs["--csv"])
        return
    _print_context(con, out)
    rows = []
    for e, vals in out["params"].items():
        for p, v in vals.items():
            se = out["stderr"][e][p]
            bound = (out.get("resolution_bounds") or {}).get(f"{e}.{p}")
            value = (f">= {bound['lower_bound_Nm_per_rad']:.3g} (not resolved)" if bound else
                     f"{v:.5g}" + (" (at bound)" if f"{e}.{p}" in out["at_bound"] else ""))
            rows.append([f"{e}.{p}" if e != p else p, value,
                         f"{se:.3g}" if se is not None else ("bound only" if bound else "undetermined"),
                         out["units"][f"{e}.{p}"]])
    show(con, f"Fit of {', '.join(out['with'])} (error model {out['error_model']})",
         [Column("parameter", numeric=False, key=True), Column("value"), Column("+/- standard error"),
          Column("unit", numeric=False)], rows)
    if out["correlations"]:
        show(con, "Parameter correlations", [Column("parameters", numeric=False, key=True), Column("correlation")],
             [[k, f"{v:+.3f}"] for k, v in out["correlations"].items()])
    rows = [["RMSE [N*m]", sig(mb["rmse_Nm"]), sig(ma["rmse_Nm"])]]
    if mb["bias_pct"] is not None:
        rows += [["bias [%]", f"{mb['bias_pct']:+.2f}", f"{ma['bias_pct']:+.2f}"],
                 ["MAPE [%]", f"{mb['mape_pct']:.2f}", f"{ma['mape_pct']:.2f}"]]
    rows += [["BIC", f"{out['bic_before']:.1f}", f"{out['bic_after']:.1f}"],
             ["lack of fit p", fmt_p(out["fitness_before"]["p_value"]), fmt_p(out["fitness_after"]["p_value"])]]
    show(con, "Error before and after", [Column("metric", numeric=False, key=True), Column("before"),
                                         Column("after")], rows)
    _print_structure(con, out["structure_after"], "Residual structure after the fit")
    _print_outliers(con, out["outliers"])
    said_written(con, joint=write, plot=outs["--png"], CSV=outs["--csv"])
