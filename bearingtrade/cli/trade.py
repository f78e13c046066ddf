"""The trade commands: torque, sweep-angle, sweep-preload, optimize-beta, breakaway, map.

Each parses its options, makes one library call (:mod:`bearingtrade.reporting.reports`) and renders
the result with :func:`bearingtrade.cli.render.render_table`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from .common import (MAX_MAP_POINTS, ConfigArg, CsvOpt, DecimalOpt, DelimiterOpt, DetailOpt, JsonOpt, PluginOpt, PngOpt,
                     SetOpt, app, check, console, deliver, exclusive, guarded, linspace_checked, load, parse_floats,
                     parse_range, said_written, say, sci, show, show_warnings, sig, headline, detail_hint, bullets)
from ..units import NM_PER_OZIN
from .render import Column

#: The largest preload multiplier a sweep accepts: beyond it the model's arithmetic overflows.
MAX_SCALE = 1e6


# ----------------------------------------------------------------------------- torque

@app.command()
@guarded
def torque(config: ConfigArg = None, json_out: JsonOpt = False, plugin: PluginOpt = None, set_: SetOpt = None,
           detail: DetailOpt = False) -> None:
    """Total friction torque of the joint and its breakdown (Eq. 35), with the contact state."""
    from ..reporting.headlines import torque_headline
    from ..reporting.reports import effective_changes, torque_report
    joint = load(config, plugin, set_)
    r = torque_report(joint)
    show_warnings(r["warnings"])
    if deliver(r, json_out):
        return
    con = console()
    h = torque_headline(r, joint)
    headline(con, f"{r['joint']}  ({r['config']})", h["items"], h["notes"])
    for ch in effective_changes(r, joint):
        say(con, f"effective {ch['key']} = {ch['effective']:.5g} (config {ch['config']:.5g}), changed by the input "
                 f"effects")
    if r["design"]["checks"] and any(not c["passes"] for c in r["design"]["checks"]) and not detail:
        _show_checks(con, r["design"], bases=False)
    if not detail:
        detail_hint(con, "the torque table, the inputs and their sources, the contact state, the contacts, the "
                         "design and [limits] tables")
        return
    title = "Friction torque (Eq. 35" + (" components + effects)" if r["effects"] else ", steady rolling)")
    rows = [[k, sci(v), sig(v / NM_PER_OZIN), f"{100 * r['components_share'][k]:.1f} %"]
            for k, v in r["components_Nm"].items()]
    rows.append(["total", sci(r["torque_Nm"]), sig(r["torque_ozin"]), "100 %"])
    show(con, title, [Column("quantity", numeric=False, key=True), Column("torque", "N*m"), Column("torque", "oz-in"),
                      Column("share")], rows, styles=[None] * (len(rows) - 1) + ["bold"])
    show(con, "Inputs", [Column("input", numeric=False, key=True), Column("value"),
                         Column("unit", numeric=False), Column("source", numeric=False)],
         [[row["key"], sig(row["value"], 6), row["unit"], row["source"]] for row in r["inputs"]])
    a = (f"{sig(r['A1'])} / {sig(r['A2'])} / {sig(r['A3'])}" if r["A1"] is not None
         else "n/a (circular formulas only)")
    # the angles, the ball load and the semi-axes are in the contact and design tables below: shown once
    state = [("balls in the set n_b", str(r["n_balls"]), "-"), ("ball normal load P", sig(r["ball_load_N"]), "N"),
             ("outer contact radius R_o", sig(r["outer_contact_radius_m"]), "m"),
             ("spin parameter eps", sig(r["epsilon"]), "-"), ("band half-width delta", sig(r["delta"]), "-"),
             ("spin coefficient C_z", sig(r["spin_coefficient"]), "-"),
             ("conformity coefficient C_r", sig(r["conformity_coefficient"]), "-"),
             ("compression parameter K", sig(r["compression_parameter"]), "-"),
             ("conformity ratio c", sig(r["conformity_ratio"]), "-"),
             ("Eq. 37 coefficients A1 / A2 / A3", a, "-"),
             ("nondimensional torque T/(n_b P r_b)", sig(r["nondimensional_torque"]), "-")]
    if r["hertz"] != "circular":
        state[4:4] = [("spin parameter eps_o (outer)", sig(r["epsilon_outer"]), "-")]
        state[8:8] = [("conformity coefficient C_ro (outer)", sig(r["conformity_coefficient_outer"]), "-")]
    show(con, "Contact state (per ball)", [Column("quantity", numeric=False, key=True), Column("value"),
                                           Column("unit", numeric=False)], [list(s) for s in state])
    _show_design(con, r)
    if r["design"]["checks"]:
        _show_checks(con, r["design"])
    extra = f"; effects: {', '.join(r['effects'])}" if r["effects"] else ""
    say(con, f"kinematics = {r['kinematics']}, hertz = {r['hertz']}, contact_angle = {r['contact_angle']}{extra}", "dim")


def _gpa(x) -> str:
    return sig(None if x is None else x / 1e9, 4)


def _um(x) -> str:
    return sig(None if x is None else x * 1e6, 4)


def _show_design(con, r: dict) -> None:
    """The torque command's contact and design tables: the friction model's own contacts, then the exact checks."""
    fc, d = r["contacts"], r["design"]
    cols = [Column("quantity", numeric=False, key=True), Column("inner", numeric=True), Column("outer", numeric=True),
            Column("unit", numeric=False)]

    def rows_of(ci, co):
        return [["semi-axis across the groove b", _um(ci["semi_axis_transverse_m"]), _um(co["semi_axis_transverse_m"]), "um"],
                ["semi-axis along rolling a", _um(ci["semi_axis_rolling_m"]), _um(co["semi_axis_rolling_m"]), "um"],
                ["peak pressure p0", _gpa(ci["peak_pressure_Pa"]), _gpa(co["peak_pressure_Pa"]), "GPa"],
                ["mean pressure P/(pi a b)", _gpa(ci["mean_pressure_Pa"]), _gpa(co["mean_pressure_Pa"]), "GPa"],
                ["approach delta", _um(ci["approach_m"]), _um(co["approach_m"]), "um"],
                ["contact stiffness dP/d delta", sig(ci["stiffness_N_per_um"]), sig(co["stiffness_N_per_um"]), "N/um"]]
    show(con, f"Contacts of the friction model (hertz = {fc['model']})", cols, rows_of(fc["inner"], fc["outer"]))
    if fc["model"] != d["contact_model"]:
        show(con, f"Contacts for the design checks ({d['contact_model']} Hertz)", cols, rows_of(d["inner"], d["outer"]))
    st = d["stiffness"]
    spacing = st["bearing_spacing_m"]
    rows = [["operating / free contact angle", f"{sig(d['operating_contact_angle_deg'], 5)} / "
             f"{sig(d['free_contact_angle_deg'], 5)}", "deg"],
            ["largest b/r_b (Hertz validity < 0.3)", sig(d["contact_size_ratio"], 3), "-"],
            ["axial stiffness: one bearing / pair", f"{sig(st['bearing_axial_N_per_um'])} / {sig(st['pair_axial_N_per_um'])}",
             "N/um"],
            ["radial stiffness of the pair", sig(st["pair_radial_N_per_um"]), "N/um"],
            [f"moment stiffness of the pair ({st['arrangement']}"
             + (f", spacing {spacing * 1e3:g} mm)" if spacing is not None else ")"),
             sig(st["pair_moment_Nm_per_mrad"]) if st["pair_moment_Nm_per_mrad"] is not None else "needs bearing_spacing_m",
             "N*m/mrad"],
            ["gapping load (external axial, one bearing unloads)", f"{sig(d['gapping_load_N'])} "
             f"({sig(d['gapping_ratio'], 4)} x preload)", "N"]]
    if d["launch"] is not None:
        ln = d["launch"]
        rows += [["launch: external axial load", sig(ln["external_load_N"]), "N"],
                 ["launch: axial load loaded / relieved bearing", f"{sig(ln['axial_load_loaded_N'])} / "
                  f"{sig(ln['axial_load_relieved_N'])}", "N"],
                 ["launch: ball load loaded / relieved bearing", f"{sig(ln['ball_load_loaded_N'])} / "
                  f"{sig(ln['ball_load_relieved_N'])}", "N"],
                 ["launch: peak pressure p0 (loaded bearing)", _gpa(ln["peak_pressure_Pa"]), "GPa"],
                 ["launch: pair gaps", "yes" if ln["gapped"] else "no", "-"]]
    show(con, f"Design (exact Hertz, rigid rings; contact angle read as {d['contact_angle']})",
         [Column("quantity", numeric=False, key=True), Column("value"), Column("unit", numeric=False)], rows)
    for note in d["notes"]:
        say(con, note, "dim")
    say(con, d["basis"], "dim")


def _show_checks(con, d: dict, bases: bool = True) -> None:
    """The [limits] checks: limit, actual, margin and result; with ``bases`` the sentence behind each."""
    crow = []
    for c in d["checks"]:
        stress = "GPa, mean" if c["basis"].startswith("mean") else "GPa, p0"
        scale, unit = (1e-9, stress) if c["unit"] == "Pa" else (1e-6, "N/um") if c["unit"] == "N/m" else (
            (1e-3, "N*m/mrad") if c["unit"] == "N*m/rad" else (1.0, c["unit"]))
        crow.append([c["name"], ("<= " if c["sense"] == "max" else ">= ") + sig(c["limit"] * scale if c["limit"]
                                                                               is not None else None),
                     sig(c["actual"] * scale if c["actual"] is not None else None), unit,
                     f"{100 * c['margin']:+.1f} %" if c["margin"] is not None else "unbounded",
                     "pass" if c["passes"] else "FAIL"])
    show(con, "Limits ([limits]; margin = allowable/actual - 1 for a maximum, actual/required - 1 for a minimum)",
         [Column("check", numeric=False, key=True), Column("limit"), Column("actual"), Column("unit", numeric=False),
          Column("margin"), Column("result", numeric=False)], crow,
         styles=[None if c["passes"] else "bold red" for c in d["checks"]])
    if bases:
        for c in d["checks"]:
            say(con, f"{c['name']}: {c['basis']}", "dim")


# ----------------------------------------------------------------------------- sweeps

def _flag_text(flags: list[str]) -> str:
    return ", ".join(flags) if flags else ""


@app.command("sweep-angle")
@guarded
def sweep_angle(config: ConfigArg = None,
                beta_from: Annotated[float, typer.Option("--from", help="First contact angle [deg].")] = 5.0,
                beta_to: Annotated[float, typer.Option("--to", help="Last contact angle [deg].")] = 45.0,
                steps: Annotated[int, typer.Option(help="Number of angles.")] = 161,
                preload_scale: Annotated[str, typer.Option(help="Preload multipliers, comma-separated, one curve each.")] = "1",
                png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None,
                set_: SetOpt = None, detail: DetailOpt = False) -> None:
    """Torque against contact angle (Fig. 10), the nondimensional minimum of each curve marked."""
    from ..io.outputs import write_csv
    from ..reporting import plots
    from ..reporting.reports import csv_identity
    from ..reporting.trade_studies import ANGLE_OBJECTIVE, sweep_angle_csv, sweep_angle_report
    scales = parse_floats(preload_scale, "--preload-scale", limit=MAX_SCALE)
    betas = linspace_checked(beta_from, beta_to, steps, "--from/--to")
    if betas[0] <= 0 or betas[-1] >= 90:
        raise typer.BadParameter("contact angles must lie in (0, 90) deg", param_hint="--from/--to")
    joint = load(config, plugin, set_)
    outs = check({"--png": png, "--csv": csv}, [config], joint, plots=["--png"], json_out=json_out)
    r = sweep_angle_report(joint, betas, scales)
    show_warnings(r["warnings"])
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: write_csv(path, *sweep_angle_csv(r),
                                                                              comments=csv_identity(r)),
               png=outs["--png"], plot=plots.plot_sweep_angle):
        return
    from ..reporting.headlines import sweep_angle_headline
    con = console()
    h = sweep_angle_headline(r)
    headline(con, f"{r['joint']}: torque vs contact angle, {beta_from:g}-{beta_to:g} deg", h["items"], h["notes"])
    rows = []
    free = r["contact_angle"] == "free"
    limited = r["limits"] is not None
    for c in r["curves"]:
        m = c["minimum"]
        if limited:
            say(con, f"at the nondimensional optimum ({c['axial_preload_N']:.4g} N) [limits] fail: "
                     f"{', '.join(m['violates'])}" if m["violates"] else
                     f"at the nondimensional optimum ({c['axial_preload_N']:.4g} N) every [limits] check passes",
                "yellow" if m["violates"] else None)
    if not detail:
        detail_hint(con, "the table of each curve's nondimensional optimum with its contact stress")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    for c in r["curves"]:
        m = c["minimum"]
        p0 = max(m["peak_pressure_inner_Pa"] or 0.0, m["peak_pressure_outer_Pa"] or 0.0)
        rows.append([f"{c['preload_scale']:g}x", sig(c["axial_preload_N"]),
                     f"{m['contact_angle_deg']:.2f}" + ("" if m["interior"] else " (range edge)"),
                     *([sig(m["operating_contact_angle_deg"], 4)] if free else []),
                     sci(m["nondimensional_torque"]), sci(m["torque_Nm"]), sig(m["torque_Nm"] / NM_PER_OZIN),
                     _gpa(p0), sig(m["pair_axial_stiffness_N_per_um"]),
                     *([", ".join(m["violates"]) or "none"] if limited else [])])
    angle = "nondimensional optimum free beta" if free else "nondimensional optimum beta"
    show(con, f"{r['joint']}: minimum of T/(n_b P r_b) over {beta_from:g}-{beta_to:g} deg",
         [Column("preload scale", key=True), Column("preload", "N"), Column(angle, "deg"),
          *([Column("operating beta", "deg")] if free else []),
          Column("T/(n_b P r_b)"), Column("T there", "N*m"), Column("T there", "oz-in"),
          Column("p0 there", "GPa"), Column("pair K_a there", "N/um"),
          *([Column("violates", numeric=False)] if limited else [])], rows)
    say(con, f"objective: {ANGLE_OBJECTIVE}", "dim")
    say(con, "p0 (larger of the two races) and the pair's axial stiffness K_a: exact Hertz at the optimum"
             + ("; the swept angle is the free (unloaded) angle" if free else ""), "dim")
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


@app.command("sweep-preload")
@guarded
def sweep_preload(config: ConfigArg = None,
                  f_from: Annotated[float, typer.Option("--from", help="First axial preload [N].")] = 20.0,
                  f_to: Annotated[float, typer.Option("--to", help="Last axial preload [N].")] = 440.0,
                  steps: Annotated[int, typer.Option(help="Number of preloads.")] = 22,
                  values: Annotated[Optional[str], typer.Option(help="Explicit preloads [N], comma-separated "
                                                                     "(instead of --from/--to/--steps).")] = None,
                  png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None,
                  set_: SetOpt = None, detail: DetailOpt = False) -> None:
    """Torque against axial preload (Fig. 11), with its components and log-slope."""
    from ..io.outputs import write_csv
    from ..reporting import plots
    from ..reporting.reports import csv_identity
    from ..reporting.trade_studies import sweep_preload_csv, sweep_preload_report
    from ..spec import INPUTS
    limit = INPUTS["axial_preload_N"].high if np.isfinite(INPUTS["axial_preload_N"].high) else None
    if values is not None:
        exclusive("--values", ("--from", "--to", "--steps"), "f_from", "f_to", "steps")
        preloads = np.asarray(parse_floats(values, "--values", limit=limit))
    else:
        preloads = linspace_checked(f_from, f_to, steps, "--from/--to", positive=True)
    joint = load(config, plugin, set_)
    for f in preloads:
        INPUTS["axial_preload_N"].check(float(f), "--values ")
    outs = check({"--png": png, "--csv": csv}, [config], joint, plots=["--png"], json_out=json_out)
    r = sweep_preload_report(joint, preloads)
    show_warnings(r["warnings"])
    if deliver(r, json_out, csv=outs["--csv"], write_csv=lambda path: write_csv(path, *sweep_preload_csv(r),
                                                                              comments=csv_identity(r)),
               png=outs["--png"], plot=plots.plot_sweep_preload):
        return
    from ..reporting.headlines import sweep_preload_headline
    con = console()
    h = sweep_preload_headline(r)
    headline(con, f"{r['joint']}: torque vs axial preload ({len(preloads)} preloads)", h["items"], h["notes"])
    if not detail:
        detail_hint(con, "the table of every preload (components, log-slope, p0, K_a, flags)")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    comps = list(r["components_Nm"])
    flagged = any(r["flags"])
    free = r["contact_angle"] == "free"
    limited = "violates" in r
    p0 = np.maximum(r["peak_pressure_inner_Pa"], r["peak_pressure_outer_Pa"])
    rows = [[sig(float(f)), sci(r["torque_Nm"][i]), sig(float(r["torque_ozin"][i])), sci(r["nondimensional_torque"][i]),
             *[sci(r["components_Nm"][c][i], 3) for c in comps], sig(float(r["log_slope"][i]), 3),
             *([sig(float(r["operating_contact_angle_deg"][i]), 4)] if free else []), _gpa(float(p0[i])),
             sig(float(r["axial_stiffness_N_per_m"][i]) * 1e-6)]
            + ([", ".join(r["violates"][i]) or "none"] if limited else [])
            + ([_flag_text(r["flags"][i])] if flagged else []) for i, f in enumerate(preloads)]
    show(con, f"{r['joint']}: torque vs axial preload",
         [Column("preload", "N", key=True), Column("torque", "N*m"), Column("torque", "oz-in"), Column("T/(n_b P r_b)"),
          *[Column(c, "N*m") for c in comps], Column("d ln T/d ln F"),
          *([Column("operating beta", "deg")] if free else []), Column("p0", "GPa"), Column("pair K_a", "N/um")]
         + ([Column("violates", numeric=False)] if limited else [])
         + ([Column("flags", numeric=False)] if flagged else []), rows)
    say(con, "p0 (larger of the two races) and the pair's axial stiffness K_a: exact Hertz", "dim")
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])


@app.command("optimize-beta")
@guarded
def optimize_beta(config: ConfigArg = None,
                  preload_scale: Annotated[str, typer.Option(help="Preload multipliers, comma-separated (objective "
                                                                  "nondimensional only).")] = "1",
                  objective: Annotated[str, typer.Option(help="What to minimise: nondimensional (the paper's, at "
                                                              "fixed preload), least-torque (at the least preload "
                                                              "meeting [limits]), torque-at-axial-stiffness, "
                                                              "torque-at-radial-stiffness, torque-at-moment-stiffness, "
                                                              "torque-at-peak-pressure.")] = "nondimensional",
                  target: Annotated[Optional[float], typer.Option(help="Held value of a torque-at-* objective, SI "
                                                                       "(N/m, N*m/rad, Pa); default the joint's own.")
                                    ] = None,
                  search: Annotated[str, typer.Option(help="Angle search range FROM:TO [deg].")] = "0.5:89.5",
                  write: Annotated[Optional[Path], typer.Option("--write", help="Write the joint with the optimum "
                                                                "angle (first preload scale; and the preload when the "
                                                                "objective sets it) to this TOML.")] = None,
                  force: Annotated[bool, typer.Option("--force", help="Allow --write onto the input file.")] = False,
                  json_out: JsonOpt = False, plugin: PluginOpt = None, set_: SetOpt = None,
                  detail: DetailOpt = False) -> None:
    """The contact angle that minimises an objective (default the paper's T/(n_b P r_b)), subject to [limits]."""
    from ..reporting.trade_studies import optimize_report
    from ..studies.constrained import OBJECTIVES
    if objective not in OBJECTIVES:
        raise typer.BadParameter(f"{objective!r}: choose one of {', '.join(OBJECTIVES)}", param_hint="--objective")
    if target is not None and not objective.startswith("torque-at-"):
        raise typer.BadParameter("--target is the held value of a torque-at-* objective", param_hint="--target")
    if target is not None and not (np.isfinite(target) and target > 0):
        raise typer.BadParameter(f"{target!r}: must be a finite number > 0", param_hint="--target")
    scales = parse_floats(preload_scale, "--preload-scale", limit=MAX_SCALE)
    if objective != "nondimensional" and scales != [1.0]:
        raise typer.BadParameter(f"objective {objective} sets the preload itself; --preload-scale applies to "
                                 f"nondimensional only", param_hint="--preload-scale")
    try:
        lo, hi = (float(v) for v in search.split(":"))
    except ValueError:
        raise typer.BadParameter(f"{search!r}: give FROM:TO in degrees, e.g. 5:45", param_hint="--search") from None
    if not (0 < lo < hi < 90):
        raise typer.BadParameter(f"{search!r}: need 0 < FROM < TO < 90 deg", param_hint="--search")
    joint = load(config, plugin, set_)
    outs = check({"--write": write}, [config], joint, force=["--write"] if force else [])
    write = outs["--write"]
    r = optimize_report(joint, scales, objective, target, (lo, hi))
    show_warnings(r["warnings"])
    first = r["optima"][0]
    if write:
        if first["contact_angle_deg"] is None:
            from ..errors import InputError
            raise InputError(f"no angle meets every [limits] check ({'; '.join(first.get('notes', []))}): nothing "
                             f"written to {write}")
        from ..io.config import write_joint
        changes = {"contact_angle_deg": round(first["contact_angle_deg"], 4)}
        if objective != "nondimensional":
            changes["axial_preload_N"] = float(f"{first['axial_preload_N']:.6g}")
        write_joint(joint.with_inputs(**changes), write, source=config)
        r["written"] = str(write)
        r["written_inputs"] = changes
    if deliver(r, json_out):
        return
    from ..reporting.headlines import optimize_headline
    con = console()
    h = optimize_headline(r)
    headline(con, f"{r['joint']}: contact angle minimising {objective}", h["items"], h["notes"])
    for o in r["optima"]:
        for note in o.get("notes", []):
            say(con, note, "yellow")
    if r["limits"] is not None:
        m = first.get("margins") or {}
        if m:
            say(con, "margins at the optimum: " + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in m.items()), "dim")
    if write:
        said_written(con, joint=write)
        say(con, ", ".join(f"{k} = {v:.6g}" for k, v in r["written_inputs"].items()) + " in the written joint")
    if not detail:
        detail_hint(con, "the table of every optimum (where, active limit, p0, K_a) and the objective in full")
        return
    free = r["contact_angle"] == "free"
    rows = []
    for o in r["optima"]:
        d = o.get("design") or {}
        where = o.get("where", "interior")
        active = ", ".join(o.get("active_constraints") or []) or "none"
        value = o.get("objective_value", o["nondimensional_torque"])
        rows.append([f"{sig(o['nominal_axial_preload_N'])} ({o['preload_scale']:g}x)" if objective == "nondimensional"
                     else f"{sig(o['nominal_axial_preload_N'])} (joint)", sig(o["axial_preload_N"]),
                     f"{o['contact_angle_deg']:.2f}" if o["contact_angle_deg"] is not None else "none feasible",
                     *([sig(o.get("operating_contact_angle_deg", d.get("operating_contact_angle_deg")), 4)] if free else []),
                     sci(value), sci(o["torque_Nm"]), where, active,
                     _gpa(max(d.get("peak_pressure_inner_Pa") or 0.0, d.get("peak_pressure_outer_Pa") or 0.0))
                     if d else "-", sig(d.get("pair_axial_stiffness_N_per_um")) if d else "-",
                     f"{o['nominal_contact_angle_deg']:g}",
                     f"{o['nominal_above_optimum_pct']:+.1f} %" if "nominal_above_optimum_pct" in o else "-"])
    what = "T/(n_b P r_b)" if objective == "nondimensional" else "T [N*m]"
    show(con, f"{r['joint']}: optimum contact angle ({objective})",
         [Column("preload (nominal)", "N", key=True), Column("preload at optimum", "N"),
          Column(f"{objective} optimum free beta" if free else f"{objective} optimum beta", "deg"),
          *([Column("operating beta", "deg")] if free else []), Column(f"min {what}"),
          Column("T at optimum", "N*m"), Column("where", numeric=False), Column("active limit", numeric=False),
          Column("p0", "GPa"), Column("pair K_a", "N/um"), Column("nominal beta", "deg"),
          Column("nominal above min")], rows)
    say(con, f"minimised: {r['objective']}", "dim")
    if first.get("target") is not None:
        say(con, f"held at {sig(first['target'], 5)} {first['target_unit']} ({first['target_source']})", "dim")


# ----------------------------------------------------------------------------- breakaway

@app.command()
@guarded
def breakaway(config: ConfigArg = None,
              measured_deg: Annotated[Optional[list[str]], typer.Option("--measured-deg", help="Measured breakaway "
                                                                        "angle(s) [deg]; repeat or comma-separate.")] = None,
              measured: Annotated[Optional[Path], typer.Option("--measured", help="CSV with a column breakaway_deg.")] = None,
              json_out: JsonOpt = False, plugin: PluginOpt = None, set_: SetOpt = None,
              delimiter: DelimiterOpt = None, decimal: DecimalOpt = None) -> None:
    """Predicted breakaway angle of the gravity test, theta = asin(T/(r_cg m_j g)) (Eq. 41), vs measurements."""
    from ..reporting.reports import breakaway_report
    angles: list[float] = []
    for item in measured_deg or []:
        angles += parse_floats(item, "--measured-deg")
    if measured is not None:
        from ..io.measurements import read_column
        angles += list(read_column(measured, "breakaway_deg", delimiter=delimiter, decimal=decimal))
    joint = load(config, plugin, set_)
    r = breakaway_report(joint, angles or None)
    show_warnings(r["warnings"])
    if deliver(r, json_out):
        return
    from ..reporting.headlines import fmt_torque
    con = console()
    items = [("predicted breakaway angle", f"{sig(r['predicted_angle_deg'])} deg (Eq. 41)" if r["breaks_away"]
              else "never: the friction exceeds the largest gravity torque"),
             ("predicted friction torque", fmt_torque(r["torque_Nm"])),
             ("gravity torque capacity", f"{sci(r['gravity_torque_capacity_Nm'])} N*m (r_cg m_j g)")]
    if "measured_torque_Nm" in r:
        m = r["measured_angles_deg"]
        items += [("measured angle", f"mean {m['mean']:.4g} deg over {m['n']} trial(s)"
                   + (f", sd {sig(m['std'], 3)} deg, {m['min']:.4g} to {m['max']:.4g} deg" if m["n"] > 1 else "")),
                  ("measured torque", fmt_torque(r["measured_torque_Nm"]) + " (at the mean angle)"),
                  ("model error", f"{r['error_pct']:+.1f} % (predicted - measured)/measured")]
    headline(con, f"{r['joint']}: gravity breakaway test (Eq. 41)", items)
    if not r["breaks_away"]:
        say(con, r["message"], "yellow")


# ----------------------------------------------------------------------------- map

@app.command("map")
@guarded
def torque_map(config: ConfigArg = None,
               beta: Annotated[str, typer.Option("--beta", help="Contact angles FROM:TO:N [deg].")] = "5:45:161",
               preload: Annotated[Optional[str], typer.Option("--preload", help="Axial preloads FROM:TO:N [N] "
                                                              "(default: F/4 to 4F, 81 points, centred on the "
                                                              "joint's own preload F).",
                                                              show_default=False)] = None,
               png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None,
               set_: SetOpt = None, detail: DetailOpt = False) -> None:
    """Dense torque map over contact angle x preload, with the minimum-friction angle traced at each preload."""
    from ..io.outputs import write_csv_blocks
    from ..reporting import plots_design
    from ..reporting.reports import csv_identity
    from ..reporting.trade_studies import map_csv_blocks, map_report, map_stream_keys, map_summary
    from ..spec import INPUTS
    from ..reporting.headlines import default_preload_range, map_headline
    betas = parse_range(beta, "--beta", 0.0, 90.0)
    if preload is not None:
        loads = parse_range(preload, "--preload", 0.0, None)
        INPUTS["axial_preload_N"].check(float(loads[-1]), "--preload ")
        if betas.size * loads.size > MAX_MAP_POINTS:
            raise typer.BadParameter(f"{betas.size} x {loads.size} points exceeds the cap of {MAX_MAP_POINTS:,}",
                                     param_hint="--beta/--preload")
    joint = load(config, plugin, set_)
    if preload is None:
        loads = parse_range(default_preload_range(float(joint.inputs["axial_preload_N"])), "--preload", 0.0, None)
    outs = check({"--png": png, "--csv": csv}, [config], joint, plots=["--png"], json_out=json_out)
    r = map_report(joint, betas, loads)
    show_warnings(r["warnings"])
    if deliver(r, json_out, csv=outs["--csv"],
               write_csv=lambda path: write_csv_blocks(path, *map_csv_blocks(r), comments=csv_identity(r)),
               png=outs["--png"], plot=plots_design.plot_design_map, stream_keys=map_stream_keys(r)):
        return
    con = console()
    h = map_headline(r)
    headline(con, f"{r['joint']}: torque map over contact angle x preload", h["items"], h["notes"])
    if not detail:
        detail_hint(con, "the table of 9 preloads across the map (nondimensional optimum, torque, p0 and K_a at the "
                         "nominal angle)")
        said_written(con, plot=outs["--png"], CSV=outs["--csv"])
        return
    limited = "feasible" in r
    rows = [[sig(row["axial_preload_N"]), f"{row['optimum_angle_deg']:.2f}" if row["optimum_angle_deg"] is not None
             else "range edge", sci(row["nondimensional_at_optimum"]), sci(row["nondimensional_at_nominal"]),
             sci(row["torque_at_nominal_Nm"]), _gpa(row.get("peak_pressure_at_nominal_Pa")),
             sig(None if row.get("axial_stiffness_at_nominal_N_per_m") is None
                 else row["axial_stiffness_at_nominal_N_per_m"] * 1e-6)]
            + ([f"{row['constrained_optimum_angle_deg']:.2f}" if row["constrained_optimum_angle_deg"] is not None
                else "none feasible", row["active_constraint"] or "none"] if limited else [])
            for row in map_summary(r)]
    angle = "free beta" if r["contact_angle"] == "free" else "beta"
    show(con, f"{r['joint']}: {betas.size} x {loads.size} torque map; nondimensional optimum = min of T/(n_b P r_b) "
              f"at each preload",
         [Column("preload", "N", key=True), Column(f"nondim. optimum {angle}", "deg"),
          Column("T/(n_b P r_b) at optimum"),
          Column(f"T/(n_b P r_b) at nominal {angle}"), Column(f"T at nominal {angle}", "N*m"),
          Column("p0 at nominal", "GPa"), Column("pair K_a at nominal", "N/um")]
         + ([Column(f"feasible optimum {angle}", "deg"), Column("bounded by", numeric=False)] if limited else []), rows)
    if limited:
        say(con, f"feasible optimum: {r['constrained_objective']}; 'bounded by' names the [limits] check that stops it",
            "dim")
        best = r.get("least_torque_optimum")
        if best and best["contact_angle_deg"] is not None:
            say(con, f"least torque meeting [limits]: preload set by {best['preload_set_by']}; optimize-beta "
                     f"--objective least-torque gives it with its margins", "dim")
    said_written(con, plot=outs["--png"], CSV=outs["--csv"])
