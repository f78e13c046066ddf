"""The trace commands: ``loop`` (a rig trace's hysteresis loop against the model's) and ``simulate``
(the torque the model gives for an angle history: a sinusoid, or a CSV of time and angle).

Each parses its options, makes one library call (:mod:`bearingtrade.reporting.traces`) and renders the
result with :func:`bearingtrade.cli.render.render_table`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (ConfigArg, CsvOpt, DecimalOpt, DelimiterOpt, DetailOpt, JsonOpt, PluginOpt, PngOpt, SetOpt, app,
                     bullets, check, console, deliver, detail_hint, exclusive, guarded, headline, load, said_written,
                     say, sci, sentences, show, show_warnings, sig)

#: Generated motions: the largest |angle| and the smallest amplitude [deg] (1e-7 deg = 1.7 nrad).
MAX_ANGLE_DEG = 1e6
MIN_AMPLITUDE_DEG = 1e-7
from .render import Column

TraceArg = Annotated[Path, typer.Argument(help="Rig trace CSV: time_s, angle_deg and a signed torque_Nm (or "
                                          "torque_ozin), positive while the angle increases.", show_default=False)]
ConfigReq = Annotated[Path, typer.Argument(help="Joint TOML file.", show_default=False)]
ThresholdOpt = Annotated[Optional[float], typer.Option("--threshold", help="Reversal deadband [deg]; default from "
                                                       "the angle noise and encoder step (12 sd + 2 steps).",
                                                       show_default=False)]


def _opt(v) -> str:
    return "-" if v is None else sig(v)


def _table_rows(rows: list[dict], model: bool) -> list[list[str]]:
    out = []
    for r in rows:
        row = [sig(r["amplitude_deg"]), sig(r["speed_deg_s"]), str(r["cycles"]), _opt(r["steady_positive_Nm"]),
               _opt(r["steady_negative_Nm"]), _opt(r["loop_width_Nm"])]
        if model:
            row.append(_opt(r.get("model_loop_width_Nm")))
        row.append(_opt(r["energy_J"]))
        if model:
            row.append(_opt(r.get("model_energy_J")))
        if "noise_Nm" in r:
            row.append(_opt(r["noise_Nm"]))
        out.append(row)
    return out


@app.command()
@guarded
def loop(config: ConfigReq, data: TraceArg, json_out: JsonOpt = False, png: PngOpt = None, csv: CsvOpt = None,
         plugin: PluginOpt = None, set_: SetOpt = None, delimiter: DelimiterOpt = None, decimal: DecimalOpt = None,
         threshold: ThresholdOpt = None,
         steady_fraction: Annotated[float, typer.Option("--steady-fraction", help="Part of a stroke's travel after "
                                                        "which its torque counts as steady.")] = 0.5,
         no_fit: Annotated[bool, typer.Option("--no-fit", help="Skip the free Dahl fit of the trace's own rest "
                                              "slope and running torque.")] = False,
         detail: DetailOpt = False) -> None:
    """A rig trace's hysteresis loop against the model's: steady torque each way, loop width, energy per cycle,
    torque noise, per stroke and against amplitude and speed (the model: the joint's steady torque, with Dahl
    pre-rolling from each reversal when the joint has the dahl effect)."""
    from ..io.traces import read_trace
    from ..reporting.plots_traces import plot_loop
    from ..reporting.reports import csv_identity
    from ..reporting.traces import loop_csv, loop_report
    if threshold is not None and not (math.isfinite(threshold) and threshold > 0):
        raise typer.BadParameter(f"{threshold:g}: the reversal deadband must be a finite angle > 0",
                                 param_hint="--threshold")
    if not (math.isfinite(steady_fraction) and 0 < steady_fraction < 1):
        raise typer.BadParameter(f"{steady_fraction:g}: must lie strictly between 0 and 1",
                                 param_hint="--steady-fraction")
    joint = load(config, plugin, set_)
    outs = check({"--png": png, "--csv": csv}, [config, data], joint, plots=["--png"], json_out=json_out)
    trace = read_trace(data, delimiter=delimiter, decimal=decimal, threshold_deg=threshold)
    r, model = loop_report(joint, trace, steady_fraction=steady_fraction, fit=not no_fit)
    show_warnings([f"{data}: {w}" for w in r["warnings"]])

    def write(path):
        from ..io.outputs import write_csv
        write_csv(path, *loop_csv(r), comments=csv_identity(r) + ["one row per stroke; the "
                                                                  "cycle columns on the first stroke of each cycle"])

    if deliver(r, json_out, csv=outs["--csv"], write_csv=write, png=outs["--png"],
               plot=lambda rep, path: plot_loop(rep, path, trace.kinematics, trace.torque_Nm, model.torque_Nm)):
        return
    con = console()
    k = r["kinematics"]
    ms, mm = r["measured"], r["model_loop"]
    a = r["agreement"]
    color = {"agrees": "green", "differs": "red"}.get(a["kind"], "cyan")

    def pair(key, unit):
        return f"{_opt(ms[key])} measured, {_opt(mm[key])} model [{unit}]"
    headline(con, f"{r['joint']} vs {r['data']}: hysteresis loop",
             [("steady torque +/-", f"{_opt(ms['steady_positive_Nm'])} / {_opt(ms['steady_negative_Nm'])} measured, "
                                    f"{_opt(mm['steady_positive_Nm'])} / {_opt(mm['steady_negative_Nm'])} model [N*m]"),
              ("loop width", pair("loop_width_Nm", "N*m")),
              ("energy per cycle", pair("energy_J", "J")),
              ("torque noise", f"{_opt(ms['noise_Nm'])} N*m rms about the running torque"),
              ("trace", f"{r['samples']} samples over {sig(r['duration_s'])} s, {r['reversals']} reversals, "
                        f"{r['strokes_n']} strokes, {r['cycles_n']} complete cycles (width and energy: means over the "
                        f"complete cycles; steady torques: medians)")])
    bullets(con, "loop:", sentences(a["message"]), f"bold {color}")
    if not detail:
        detail_hint(con, "the reversal deadband, the model, the amplitude x speed table, the strokes and the "
                         "trace's own Dahl fit")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    say(con, f"reversal deadband {sig(k['reversal_threshold_deg'], 3)} deg (angle noise {sig(k['angle_noise_deg'], 3)} "
             f"deg, encoder step {sig(k['encoder_step_deg'], 3)} deg); angle {sig(k['angle_range_deg'][0])} to "
             f"{sig(k['angle_range_deg'][1])} deg")
    say(con, f"model: {r['model']['text']}")
    if r["table"]:
        show(con, f"Against amplitude and speed ({r['table_bins']})",
             [Column("amplitude", "deg", key=True), Column("speed", "deg/s", key=True), Column("cycles"),
              Column("steady +", "N*m"), Column("steady -", "N*m"), Column("width", "N*m"),
              Column("model width", "N*m"), Column("energy", "J"), Column("model energy", "J"),
              Column("noise", "N*m")], _table_rows(r["table"], True))
    strokes = r["strokes"]
    shown = strokes if len(strokes) <= 12 else strokes[:6] + strokes[-6:]
    show(con, "Strokes" + (f" (first and last 6 of {len(strokes)}; all in --csv / --json)" if len(strokes) > 12 else ""),
         [Column("stroke", key=True), Column("dir"), Column("lines", numeric=False), Column("travel", "deg"),
          Column("speed", "deg/s"), Column("steady", "N*m"), Column("model", "N*m"), Column("noise", "N*m"),
          Column("flags", numeric=False)],
         [[str(s["stroke"]), f"{s['direction']:+d}", f"{s['start_line']}-{s['end_line']}", sig(s["travel_deg"]),
           _opt(s["speed_deg_s"]), _opt(s["steady_torque_Nm"]), _opt(s["model_steady_torque_Nm"]), _opt(s["noise_Nm"]),
           ", ".join(f for f, on in (("partial", not s["complete"]), ("not settled", not s["settled"]),
                                     ("gap", s["gap"])) if on) or "-"] for s in shown])
    fit = r["dahl_fit"]
    if fit:
        p, e = fit["params"], fit["stderr"]
        res = fit.get("rest_slope_resolution") or {}
        rows = [[name, (f">= {sig(res['lower_bound_Nm_per_rad'], 3)} (not resolved)"
                        if key == "rest_slope_Nm_per_rad" and res.get("resolved") is False else sig(p[key], 5)),
                 _opt(e.get(key)), unit] for name, key, unit in
                (("rest slope sigma", "rest_slope_Nm_per_rad", "N*m/rad"),
                 ("running torque T_ss", "steady_torque_Nm", "N*m"), ("bias torque", "offset_Nm", "N*m")) if key in p]
        rows.append(["rms residual", sig(fit["rmse_Nm"]), "-", "N*m"])
        show(con, "The trace's own Dahl fit (running torque free; `fit --with dahl` fits the rest slope on the "
                  "model's running torque)",
             [Column("parameter", numeric=False, key=True), Column("value"), Column("+/- standard error"),
              Column("unit", numeric=False)], rows)
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


@app.command()
@guarded
def simulate(config: ConfigArg = None, json_out: JsonOpt = False, png: PngOpt = None, csv: CsvOpt = None,
             plugin: PluginOpt = None, set_: SetOpt = None,
             amplitude: Annotated[float, typer.Option("--amplitude", help="Half peak-to-peak angle of the "
                                                      "sinusoid [deg].")] = 1.0,
             frequency: Annotated[float, typer.Option("--frequency", help="Frequency of the sinusoid [Hz].")] = 0.5,
             cycles: Annotated[int, typer.Option("--cycles", help="Whole cycles, from rest.")] = 3,
             rate: Annotated[float, typer.Option("--rate", help="Samples per second [Hz].")] = 1000.0,
             centre: Annotated[float, typer.Option("--centre", help="Mean angle [deg].")] = 0.0,
             motion: Annotated[str, typer.Option("--motion", help="sine or triangle.")] = "sine",
             angles: Annotated[Optional[Path], typer.Option("--angles", help="CSV with time_s and angle_deg: simulate "
                                                            "that history instead of a sinusoid.",
                                                            show_default=False)] = None,
             delimiter: DelimiterOpt = None, decimal: DecimalOpt = None, detail: DetailOpt = False) -> None:
    """The torque the joint's model gives for an angle history, with its hysteresis loop: a sinusoid (--amplitude,
    --frequency, --cycles, --rate) or a CSV (--angles). --csv writes the simulated trace, which `loop` reads."""
    from ..fitting.traces import angle_history
    from ..io.outputs import write_csv_blocks
    from ..reporting.plots_traces import plot_simulate
    from ..reporting.reports import csv_identity
    from ..reporting.traces import MAX_SIMULATE_SAMPLES, simulate_csv, simulate_report
    joint = load(config, plugin, set_)
    outs = check({"--png": png, "--csv": csv}, [config, angles], joint, plots=["--png"], json_out=json_out)
    lines, where = None, ""
    if angles is not None:
        exclusive("--angles", ("--amplitude", "--frequency", "--cycles", "--rate", "--centre", "--motion"),
                  "amplitude", "frequency", "cycles", "rate", "centre", "motion")
        from ..io.traces import read_angle_history
        hist = read_angle_history(angles, delimiter=delimiter, decimal=decimal)
        t, a, lines, where = hist.time_s, hist.angle_deg, hist.lines, f"{angles}: "
        for note in hist.notes:
            from .common import warn
            warn(f"{angles}: {note}")
        mo = {"kind": "file", "file": str(angles)}
    else:
        for name, v in (("--amplitude", amplitude), ("--frequency", frequency), ("--rate", rate)):
            if not (math.isfinite(v) and v > 0):
                raise typer.BadParameter(f"{v:g}: must be a finite number > 0", param_hint=name)
        if not (math.isfinite(centre) and abs(centre) <= MAX_ANGLE_DEG):
            raise typer.BadParameter(f"{centre:g}: must lie in [-{MAX_ANGLE_DEG:g}, {MAX_ANGLE_DEG:g}] deg",
                                     param_hint="--centre")
        if not MIN_AMPLITUDE_DEG <= amplitude <= MAX_ANGLE_DEG:
            raise typer.BadParameter(f"{amplitude:g} deg: must lie in [{MIN_AMPLITUDE_DEG:g}, {MAX_ANGLE_DEG:g}] deg "
                                     f"(below, no encoder resolves the motion)", param_hint="--amplitude")
        if amplitude < 1e-9 * abs(centre):
            raise typer.BadParameter(f"{amplitude:g} deg about a centre of {centre:g} deg is below the resolution of "
                                     f"the angle's numbers there; give a smaller --centre", param_hint="--amplitude")
        if cycles < 1:
            raise typer.BadParameter(f"{cycles}: at least one cycle", param_hint="--cycles")
        if motion not in ("sine", "triangle"):
            raise typer.BadParameter(f"{motion!r}: choose sine or triangle", param_hint="--motion")
        samples = cycles * rate / frequency
        if samples > MAX_SIMULATE_SAMPLES:
            raise typer.BadParameter(f"{cycles} cycles at {frequency:g} Hz sampled at {rate:g} Hz are {samples:.3g} "
                                     f"samples, above the cap of {MAX_SIMULATE_SAMPLES}", param_hint="--cycles/--rate")
        if rate < 8 * frequency:
            raise typer.BadParameter(f"{rate:g} Hz samples a {frequency:g} Hz motion fewer than 8 times per cycle: "
                                     f"raise --rate", param_hint="--rate")
        t, a, _ = angle_history(amplitude, frequency, cycles, rate, centre, motion)
        mo = {"kind": "sinusoid", "motion": motion, "amplitude_deg": amplitude, "frequency_Hz": frequency,
              "cycles": cycles, "sample_rate_Hz": rate, "centre_deg": centre, "start": "from rest at the centre"}
    r, kin, model = simulate_report(joint, t, a, motion=mo, lines=lines, where=where)
    show_warnings(r["warnings"])

    def write(path):
        header, block = simulate_csv(kin, model)
        write_csv_blocks(path, header, (block[i:i + 100_000] for i in range(0, block.shape[0], 100_000)),
                         comments=csv_identity(r) + [f"SIMULATED by bearingtrade simulate ({r['model']['form']}): "
                                                     f"not a measurement"])

    if deliver(r, json_out, csv=outs["--csv"], write_csv=write, png=outs["--png"],
               plot=lambda rep, path: plot_simulate(rep, path, kin, model.torque_Nm)):
        return
    con = console()
    what = (f"{motion} +/-{sig(amplitude)} deg at {sig(frequency)} Hz, {cycles} cycles from rest, {sig(rate)} Hz"
            if angles is None else f"the angle history of {angles}")
    s, e = r["summary"], r["expected"]

    def vs(key):
        return _opt(s[key]) + (f" (closed form {_opt(e[key])})" if e else "")
    headline(con, f"{r['joint']}: simulated loop, {what}",
             [("reversal torque", vs("reversal_torque_Nm") + " N*m (at the last reversal)"),
              ("loop width", vs("loop_width_at_reversals_Nm") + " N*m (at the reversals)"),
              ("energy per cycle", vs("energy_J") + " J (last cycle)"),
              ("steady loop width", f"{_opt(s['steady_loop_width_Nm'])} N*m (as `loop` reports it)"),
              ("peak |torque|", f"{sci(s['peak_torque_Nm'])} N*m"),
              ("samples", f"{r['samples']}, {r['reversals']} reversals")])
    if not detail:
        detail_hint(con, "the model and the amplitude x speed table")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    say(con, f"model: {r['model']['text']}")
    if r["table"]:
        show(con, "Against amplitude and speed",
             [Column("amplitude", "deg", key=True), Column("speed", "deg/s", key=True), Column("cycles"),
              Column("steady +", "N*m"), Column("steady -", "N*m"), Column("width", "N*m"), Column("energy", "J")],
             _table_rows(r["table"], False))
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])
