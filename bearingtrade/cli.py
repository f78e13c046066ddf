"""The bearingtrade command line: a thin typer layer over the library.

Every command takes an optional joint TOML (Table 1 when omitted), prints a
rich table by default, and ``--json`` prints one JSON document instead.
Exit codes: 0 success, 2 bad input or usage, 1 internal error (a bug).
"""

from __future__ import annotations

import functools
import json
import os
import sys
import traceback
from pathlib import Path
from typing import Annotated, Any, Callable, Optional

import typer

from .errors import BearingtradeError

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
    help="Friction of preloaded angular-contact ball-bearing joints (Todd/Johnson model, Table 1 hinge by default).",
)

_STATE = {"debug": bool(os.environ.get("BEARINGTRADE_DEBUG"))}
MAX_STEPS = 100_000
MAX_MAP_POINTS = 20_000_000

# ----------------------------------------------------------------------------- plumbing

ConfigArg = Annotated[Optional[Path], typer.Argument(help="Joint TOML file; omit for the paper's Table 1 hinge.",
                                                     show_default=False)]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout instead of tables.")]
PluginOpt = Annotated[Optional[list[Path]], typer.Option("--plugin", help="Python file of user effects (repeatable).",
                                                         show_default=False)]
PngOpt = Annotated[Optional[Path], typer.Option("--png", help="Write a PNG plot to this file.", show_default=False)]
CsvOpt = Annotated[Optional[Path], typer.Option("--csv", help="Write the numbers as CSV to this file.",
                                                show_default=False)]


def _stderr():
    from rich.console import Console
    return Console(stderr=True, highlight=False)


def _stdout():
    from rich.console import Console
    # On a pipe rich assumes 80 columns and would truncate numbers; tables only take the width they need.
    width = None if sys.stdout.isatty() or os.environ.get("COLUMNS") else 200
    return Console(highlight=False, width=width)


def warn(msg: str) -> None:
    _stderr().print(f"[yellow]warning:[/yellow] {msg}", markup=True, soft_wrap=True)


def fail(msg: str, code: int = 2):
    from rich.markup import escape
    _stderr().print(f"[bold red]error:[/bold red] {escape(msg)}", soft_wrap=True)
    raise typer.Exit(code)


def guarded(func: Callable) -> Callable:
    """Turn project errors into a message and exit 2, anything else into a bug-report line and exit 1."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (typer.Exit, typer.Abort, SystemExit):
            raise
        except BearingtradeError as exc:
            if _STATE["debug"]:
                traceback.print_exc()
            fail(str(exc), 2)
        except KeyboardInterrupt:
            _stderr().print("interrupted")
            raise typer.Exit(130)
        except Exception as exc:  # noqa: BLE001
            if _STATE["debug"]:
                traceback.print_exc()
            fail(f"internal error ({type(exc).__name__}: {exc}). This is a bug in bearingtrade: please report it "
                 f"with the command you ran; --debug shows the traceback.", 1)
    return wrapper


def emit_json(doc: Any) -> None:
    from .reports import jsonable
    sys.stdout.write(json.dumps(jsonable(doc), indent=2, allow_nan=False) + "\n")


def load(config: Optional[Path], plugins: Optional[list[Path]] = None):
    from .config import load_joint
    return load_joint(config, plugins=plugins or ())


def show_warnings(warnings: list[str]) -> None:
    for w in warnings:
        warn(w)


def parse_floats(text: str, name: str, positive: bool = True) -> list[float]:
    import math
    try:
        vals = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError:
        raise typer.BadParameter(f"{text!r} is not a comma-separated list of numbers", param_hint=name) from None
    if not vals:
        raise typer.BadParameter("give at least one number", param_hint=name)
    if any(not math.isfinite(v) or (positive and v <= 0) for v in vals):
        raise typer.BadParameter(f"{text!r}: every value must be a finite number" + (" > 0" if positive else ""),
                                 param_hint=name)
    return vals


def linspace_checked(lo: float, hi: float, steps: int, name: str, *, positive: bool = False):
    import math

    import numpy as np
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise typer.BadParameter("--from and --to must be finite", param_hint=name)
    if hi <= lo:
        raise typer.BadParameter(f"empty or reversed range: --from {lo:g} must be below --to {hi:g}", param_hint=name)
    if steps < 2:
        raise typer.BadParameter(f"--steps {steps}: a sweep needs at least 2 points", param_hint="--steps")
    if steps > MAX_STEPS:
        raise typer.BadParameter(f"--steps {steps} exceeds the cap of {MAX_STEPS}", param_hint="--steps")
    if positive and lo <= 0:
        raise typer.BadParameter(f"--from {lo:g}: must be > 0", param_hint=name)
    return np.linspace(lo, hi, steps)


def prepare_output(path: Optional[Path], *inputs, force: bool = False) -> Optional[Path]:
    if path is None:
        return None
    from .outputs import check_output_path
    return check_output_path(path, inputs, force)


def sig(x: float, n: int = 4) -> str:
    import math
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{n}g}"


def table(title: str, *columns: str):
    from rich.table import Table
    t = Table(title=title, title_justify="left", title_style="bold")
    for c in columns:
        t.add_column(c, justify="left" if c in ("quantity", "input", "effect", "parameter", "column", "source",
                                                   "key", "kind", "needs", "unit", "formula", "metric") else "right")
    return t


@app.callback()
def _root(debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks of internal errors.")] = False,
          version: Annotated[bool, typer.Option("--version", help="Print the version and exit.")] = False) -> None:
    if version:
        from . import __version__
        typer.echo(f"bearingtrade {__version__}")
        raise typer.Exit(0)
    _STATE["debug"] = _STATE["debug"] or debug


# ----------------------------------------------------------------------------- torque

@app.command()
@guarded
def torque(config: ConfigArg = None, json_out: JsonOpt = False, plugin: PluginOpt = None) -> None:
    """Total friction torque of the joint and its breakdown (Eq. 35), with the contact state."""
    from .reports import torque_report
    joint = load(config, plugin)
    r = torque_report(joint)
    show_warnings(r["warnings"])
    if json_out:
        return emit_json(r)
    con = _stdout()
    t = table(f"{r['joint']}  ({r['config']})", "input", "value", "unit", "source")
    for row in r["inputs"]:
        src = "[dim]default (Table 1)[/dim]" if row["source"] != "config" else "config"
        t.add_row(row["key"], sig(row["value"], 6), row["unit"], src)
    con.print(t)
    t = table("Friction torque (steady rolling, Eq. 35)", "quantity", "N*m", "oz-in", "share")
    for k, v in r["components_Nm"].items():
        t.add_row(k, f"{v:.4e}", sig(v / 7.0615518e-3), f"{100 * r['components_share'][k]:.1f} %")
    t.add_row("[bold]total[/bold]", f"[bold]{r['torque_Nm']:.4e}[/bold]", f"[bold]{sig(r['torque_ozin'])}[/bold]", "100 %")
    con.print(t)
    t = table("Contact state (per ball)", "quantity", "value", "unit")
    rows = [("ball normal load P", r["ball_load_N"], "N"), ("balls in the set n_b", r["n_balls"], "-"),
            ("semi-major axis b", r["semi_major_axis_m"], "m"), ("semi-minor axis a_i", r["semi_minor_axis_inner_m"], "m"),
            ("semi-minor axis a_o", r["semi_minor_axis_outer_m"], "m"), ("outer contact radius R_o", r["outer_contact_radius_m"], "m"),
            ("spin parameter eps", r["epsilon"], "-"), ("band half-width delta", r["delta"], "-"),
            ("spin coefficient C_z", r["spin_coefficient"], "-"), ("conformity coefficient C_r", r["conformity_coefficient"], "-"),
            ("compression parameter K", r["compression_parameter"], "-"), ("conformity ratio c", r["conformity_ratio"], "-"),
            ("nondimensional torque T/(n_b P r_b)", r["nondimensional_torque"], "-")]
    for name, v, unit in rows:
        t.add_row(name, sig(float(v)), unit)
    con.print(t)
    extra = f"; effects: {', '.join(r['effects'])}" if r["effects"] else ""
    con.print(f"[dim]kinematics = {r['kinematics']}{extra}[/dim]")


# ----------------------------------------------------------------------------- sweeps

@app.command("sweep-angle")
@guarded
def sweep_angle(config: ConfigArg = None,
                beta_from: Annotated[float, typer.Option("--from", help="First contact angle [deg].")] = 5.0,
                beta_to: Annotated[float, typer.Option("--to", help="Last contact angle [deg].")] = 45.0,
                steps: Annotated[int, typer.Option(help="Number of angles.")] = 161,
                preload_scale: Annotated[str, typer.Option(help="Preload multipliers, comma-separated, one curve each.")] = "1",
                png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None) -> None:
    """Torque against contact angle (Fig. 10), minimum of each curve marked."""
    from .reports import ANGLE_OBJECTIVE, sweep_angle_report
    scales = parse_floats(preload_scale, "--preload-scale")
    betas = linspace_checked(beta_from, beta_to, steps, "--from/--to")
    if betas[0] <= 0 or betas[-1] >= 90:
        raise typer.BadParameter("contact angles must lie in (0, 90) deg", param_hint="--from/--to")
    joint = load(config, plugin)
    png, csv = prepare_output(png, config), prepare_output(csv, config)
    r = sweep_angle_report(joint, betas, scales)
    if csv:
        from .outputs import write_csv
        rows = [(c["preload_scale"], c["axial_preload_N"], float(b), float(n), float(t), float(t) / 7.0615518e-3)
                for c in r["curves"] for b, n, t in zip(betas, c["nondimensional_torque"], c["torque_Nm"])]
        write_csv(csv, ["preload_scale", "axial_preload_N", "contact_angle_deg", "nondimensional_torque",
                        "torque_Nm", "torque_ozin"], rows)
    if png:
        from .plots import plot_sweep_angle
        plot_sweep_angle(r, png)
    if json_out:
        return emit_json(r)
    t = table(f"{r['joint']}: minimum of T/(n_b P r_b) over {beta_from:g}-{beta_to:g} deg", "preload scale",
              "preload [N]", "optimum beta [deg]", "T/(n_b P r_b)", "T at optimum [N*m]", "T at optimum [oz-in]")
    for c in r["curves"]:
        m = c["minimum"]
        edge = "" if m["interior"] else " (range edge)"
        t.add_row(f"{c['preload_scale']:g}x", sig(c["axial_preload_N"]), f"{m['contact_angle_deg']:.2f}{edge}",
                  f"{m['nondimensional_torque']:.4e}", f"{m['torque_Nm']:.4e}", sig(m["torque_Nm"] / 7.0615518e-3))
    con = _stdout()
    con.print(t)
    con.print(f"[dim]objective: {ANGLE_OBJECTIVE}[/dim]")
    for p, what in ((png, "plot"), (csv, "CSV")):
        if p:
            con.print(f"wrote {what} {p}")


@app.command("sweep-preload")
@guarded
def sweep_preload(config: ConfigArg = None,
                  f_from: Annotated[float, typer.Option("--from", help="First axial preload [N].")] = 20.0,
                  f_to: Annotated[float, typer.Option("--to", help="Last axial preload [N].")] = 440.0,
                  steps: Annotated[int, typer.Option(help="Number of preloads.")] = 22,
                  values: Annotated[Optional[str], typer.Option(help="Explicit preloads [N], comma-separated "
                                                                     "(instead of --from/--to/--steps).")] = None,
                  png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None) -> None:
    """Torque against axial preload (Fig. 11), with its components and log-slope."""
    import numpy as np

    from .reports import sweep_preload_report
    if values is not None:
        preloads = np.asarray(parse_floats(values, "--values"))
    else:
        preloads = linspace_checked(f_from, f_to, steps, "--from/--to", positive=True)
    joint = load(config, plugin)
    png, csv = prepare_output(png, config), prepare_output(csv, config)
    r = sweep_preload_report(joint, preloads)
    if csv:
        from .outputs import write_csv
        comps = list(r["components_Nm"])
        rows = [(float(f), float(t), float(t) / 7.0615518e-3, float(n), *[float(r["components_Nm"][c][i]) for c in comps])
                for i, (f, t, n) in enumerate(zip(preloads, r["torque_Nm"], r["nondimensional_torque"]))]
        write_csv(csv, ["axial_preload_N", "torque_Nm", "torque_ozin", "nondimensional_torque",
                        *[f"{c}_Nm" for c in comps]], rows)
    if png:
        from .plots import plot_sweep_preload
        plot_sweep_preload(r, png)
    if json_out:
        return emit_json(r)
    comps = list(r["components_Nm"])
    t = table(f"{r['joint']}: torque vs axial preload", "preload [N]", "torque [N*m]", "torque [oz-in]",
              "T/(n_b P r_b)", *[f"{c} [N*m]" for c in comps], "d ln T/d ln F")
    for i, f in enumerate(preloads):
        t.add_row(sig(float(f)), f"{r['torque_Nm'][i]:.4e}", sig(float(r["torque_ozin"][i])),
                  f"{r['nondimensional_torque'][i]:.4e}", *[f"{r['components_Nm'][c][i]:.3e}" for c in comps],
                  sig(float(r["log_slope"][i]), 3))
    con = _stdout()
    con.print(t)
    for p, what in ((png, "plot"), (csv, "CSV")):
        if p:
            con.print(f"wrote {what} {p}")


@app.command("optimize-beta")
@guarded
def optimize_beta(config: ConfigArg = None,
                  preload_scale: Annotated[str, typer.Option(help="Preload multipliers, comma-separated.")] = "1",
                  write: Annotated[Optional[Path], typer.Option("--write", help="Write the joint with the optimum "
                                                                "angle (first preload scale) to this TOML.")] = None,
                  force: Annotated[bool, typer.Option("--force", help="Allow --write onto the input file.")] = False,
                  json_out: JsonOpt = False, plugin: PluginOpt = None) -> None:
    """The contact angle that minimises T/(n_b P r_b) (the paper's objective), and the nominal's distance from it."""
    from .reports import ANGLE_OBJECTIVE, optimize_report
    scales = parse_floats(preload_scale, "--preload-scale")
    joint = load(config, plugin)
    write = prepare_output(write, config, force=force)
    r = optimize_report(joint, scales)
    if write:
        from .config import write_joint
        write_joint(joint.with_inputs(contact_angle_deg=round(r["contact_angle_deg"], 4)), write)
        r["written"] = str(write)
    if json_out:
        return emit_json(r)
    t = table(f"{r['joint']}: optimum contact angle", "preload [N]", "optimum beta [deg]", "min T/(n_b P r_b)",
              "T at optimum [N*m]", "nominal beta [deg]", "nominal T/(n_b P r_b)", "nominal above min")
    for o in r["optima"]:
        t.add_row(f"{sig(o['axial_preload_N'])} ({o['preload_scale']:g}x)",
                  f"{o['contact_angle_deg']:.2f}" + ("" if o["interior"] else " (bound)"),
                  f"{o['nondimensional_torque']:.4e}", f"{o['torque_Nm']:.4e}", f"{o['nominal_contact_angle_deg']:g}",
                  f"{o['nominal_nondimensional_torque']:.4e}", f"{o['nominal_above_optimum_pct']:+.1f} %")
    con = _stdout()
    con.print(t)
    con.print(f"[dim]minimised: {ANGLE_OBJECTIVE}[/dim]")
    if write:
        con.print(f"wrote {write} (contact_angle_deg = {r['contact_angle_deg']:.4f})")


# ----------------------------------------------------------------------------- breakaway

@app.command()
@guarded
def breakaway(config: ConfigArg = None,
              measured_deg: Annotated[Optional[list[str]], typer.Option("--measured-deg", help="Measured breakaway "
                                                                        "angle(s) [deg]; repeat or comma-separate.")] = None,
              measured: Annotated[Optional[Path], typer.Option("--measured", help="CSV with a column breakaway_deg.")] = None,
              json_out: JsonOpt = False, plugin: PluginOpt = None) -> None:
    """Predicted breakaway angle of the gravity test, theta = asin(T/(r_cg m_j g)) (Eq. 41), vs measurements."""
    from .reports import breakaway_report
    angles: list[float] = []
    for item in measured_deg or []:
        angles += parse_floats(item, "--measured-deg")
    if measured is not None:
        from .measurements import read_column
        angles += list(read_column(measured, "breakaway_deg"))
    joint = load(config, plugin)
    r = breakaway_report(joint, angles or None)
    if json_out:
        return emit_json(r)
    con = _stdout()
    t = table(f"{r['joint']}: gravity breakaway test (Eq. 41)", "quantity", "value", "unit")
    t.add_row("predicted friction torque", f"{r['torque_Nm']:.4e}  ({sig(r['torque_ozin'])} oz-in)", "N*m")
    t.add_row("largest gravity torque r_cg m_j g", f"{r['gravity_torque_capacity_Nm']:.4e}", "N*m")
    t.add_row("predicted breakaway angle", sig(r["predicted_angle_deg"]) if r["breaks_away"] else "never", "deg")
    if "measured_torque_Nm" in r:
        m = r["measured_angles_deg"]
        t.add_row("measured angles: n / mean / std", f"{m['n']} / {m['mean']:.4g} / {sig(m['std'], 3)}", "deg")
        t.add_row("measured angles: min / max", f"{m['min']:.4g} / {m['max']:.4g}", "deg")
        t.add_row("measured torque (at mean angle)", f"{r['measured_torque_Nm']:.4e}  ({sig(r['measured_torque_ozin'])} oz-in)", "N*m")
        t.add_row("model error (predicted - measured)/measured", f"{r['error_pct']:+.1f}", "%")
    con.print(t)
    if not r["breaks_away"]:
        con.print(f"[yellow]{r['message']}[/yellow]")


# ----------------------------------------------------------------------------- map

def parse_range(text: str, name: str, lo_limit: float | None = None, hi_limit: float | None = None):
    parts = text.split(":")
    if len(parts) != 3:
        raise typer.BadParameter(f"{text!r}: give FROM:TO:N", param_hint=name)
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise typer.BadParameter(f"{text!r}: FROM and TO must be numbers and N a whole number", param_hint=name) from None
    grid = linspace_checked(lo, hi, n, name)
    if (lo_limit is not None and lo <= lo_limit) or (hi_limit is not None and hi >= hi_limit):
        raise typer.BadParameter(f"{text!r}: must lie in ({lo_limit:g}, {hi_limit if hi_limit else 'inf'})",
                                 param_hint=name)
    return grid


@app.command("map")
@guarded
def torque_map(config: ConfigArg = None,
               beta: Annotated[str, typer.Option("--beta", help="Contact angles FROM:TO:N [deg].")] = "5:45:161",
               preload: Annotated[str, typer.Option("--preload", help="Axial preloads FROM:TO:N [N].")] = "20:440:85",
               png: PngOpt = None, csv: CsvOpt = None, json_out: JsonOpt = False, plugin: PluginOpt = None) -> None:
    """Dense torque map over contact angle x preload, with the minimum-friction angle traced at each preload."""
    from . import sweeps
    betas = parse_range(beta, "--beta", 0.0, 90.0)
    loads = parse_range(preload, "--preload", 0.0, None)
    if betas.size * loads.size > MAX_MAP_POINTS:
        raise typer.BadParameter(f"{betas.size} x {loads.size} points exceeds the cap of {MAX_MAP_POINTS:,}",
                                 param_hint="--beta/--preload")
    joint = load(config, plugin)
    png, csv = prepare_output(png, config), prepare_output(csv, config)
    m = sweeps.torque_map(joint, betas, loads)
    r = {"joint": joint.name, "config": joint.label, "nominal_contact_angle_deg": joint.inputs["contact_angle_deg"],
         "nominal_axial_preload_N": joint.inputs["axial_preload_N"], **m,
         "objective": "ridge = argmin over beta of T/(n_b P r_b) at each preload"}
    if csv:
        import numpy as np

        from .outputs import write_csv
        bb, ff = np.meshgrid(betas, loads)
        write_csv(csv, ["axial_preload_N", "contact_angle_deg", "torque_Nm", "nondimensional_torque"],
                  zip(ff.ravel().tolist(), bb.ravel().tolist(), m["torque_Nm"].ravel().tolist(),
                      m["nondimensional_torque"].ravel().tolist()))
    if png:
        from .plots import plot_map
        plot_map(r, png)
    if json_out:
        return emit_json(r)
    t = table(f"{r['joint']}: {betas.size} x {loads.size} torque map, optimum angle by preload",
              "preload [N]", "optimum beta [deg]", "T at optimum [N*m]", "T at nominal beta [N*m]")
    import numpy as np
    idx = np.unique(np.linspace(0, loads.size - 1, min(loads.size, 9)).round().astype(int))
    nom = joint.inputs["contact_angle_deg"]
    for i in idx:
        rb = r["optimum_angle_deg"][i]
        t_opt = float(np.interp(rb, betas, m["torque_Nm"][i])) if np.isfinite(rb) else float("nan")
        t_nom = float(np.interp(nom, betas, m["torque_Nm"][i])) if betas[0] <= nom <= betas[-1] else float("nan")
        t.add_row(sig(float(loads[i])), f"{rb:.2f}" if np.isfinite(rb) else "edge", f"{t_opt:.4e}", f"{t_nom:.4e}")
    con = _stdout()
    con.print(t)
    for p, what in ((png, "plot"), (csv, "CSV")):
        if p:
            con.print(f"wrote {what} {p}")


def main() -> None:
    """Console-script entry point."""
    app()
