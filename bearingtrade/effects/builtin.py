"""The built-in effects: what a measurement may reveal beyond the paper's three components.

Each is declared exactly as a user's plug-in would be, with :func:`bearingtrade.effects.effect`.
"""

from __future__ import annotations

import numpy as np

from ..spec import PRELOAD_FLOOR_N
from . import INF, Effect, EffectContext, Param, effect

@effect(kind="torque", nonnegative=True,
        physics="Seals, shields, harness or a rig bias add a constant drag torque independent of load and rate.",
        formula="T = T_seal",
        params={"torque_Nm": Param(0.0, "N*m", (0.0, INF), 1e-4, "constant drag torque")},
        fit_hint="a preload sweep: seal drag stays constant while bearing friction grows with load")
def seal_drag(ctx: EffectContext, torque_Nm: float) -> np.ndarray:
    return np.full(np.shape(ctx.inputs["axial_preload_N"]), 1.0) * torque_Nm


@effect(kind="torque", fixed_sign=True,
        physics="The rig's torque reading has a zero offset (load-cell zero, gravity unbalance, cable preload): "
                "a constant torque of fixed sign, whatever the direction of motion.",
        formula="T_measured = T_friction(direction) + b",
        citation="a transducer's zero error; e.g. ISO 15242-1 (bearing torque rigs) on zeroing",
        params={"offset_Nm": Param(0.0, "N*m", (-INF, INF), 1e-4, "zero offset b (signed)")},
        fit_hint="a trace with motion both ways: the offset shifts both strokes alike, friction reverses with them "
                 "(on a table of magnitudes it is a constant drag, as seal_drag)")
def rig_offset(ctx: EffectContext, offset_Nm: float) -> np.ndarray:
    # On a trace (model.trace) this is added to the signed torque, not to the running torque's magnitude.
    return np.full(np.shape(ctx.inputs["axial_preload_N"]), 1.0) * offset_Nm


@effect(kind="torque", nonnegative=True, needs=("speed_deg_s",),
        physics="Lubricant (grease or oil film) shear adds a drag proportional to the joint rate.",
        formula="T = c * omega,  omega = speed_deg_s * pi/180",
        citation="Newtonian film shear; e.g. Harris & Kotzalas, Rolling Bearing Analysis, viscous friction",
        params={"coefficient_Nms_per_rad": Param(0.0, "N*m*s/rad", (0.0, INF), 1e-4, "viscous coefficient c")},
        fit_hint="a speed sweep at constant preload")
def viscous_drag(ctx: EffectContext, coefficient_Nms_per_rad: float) -> np.ndarray:
    return coefficient_Nms_per_rad * np.deg2rad(np.abs(ctx.conditions["speed_deg_s"]))


@effect(kind="input", changes=("axial_preload_N",),
        physics="The preload actually in the bearings differs from its nominal value by a fixed fraction "
                "(spacer tolerance, settling, mis-set nut).",
        formula="F_a = F_nom * (1 + fraction)",
        params={"fraction": Param(0.0, "-", (-0.95, 5.0), 0.1, "relative preload error")},
        fit_hint="a direct preload measurement (load washer, or axial stiffness) or a sweep over contact angle")
def preload_error(ctx: EffectContext, fraction: float) -> dict[str, np.ndarray]:
    return {"axial_preload_N": ctx.inputs["axial_preload_N"] * (1.0 + fraction)}


@effect(kind="input", changes=("axial_preload_N",), needs=("temperature_C",),
        physics="Differential thermal expansion of shaft, housing and spacers changes the preload with temperature.",
        formula="F_a = F_nom + s * (T - T_ref)",
        params={"slope_N_per_K": Param(0.0, "N/K", (-INF, INF), 1.0, "preload change per kelvin"),
                "reference_temperature_C": Param(20.0, "degC", (-273.15, INF), 1.0,
                                                 "temperature at which the preload is nominal", fit=False)},
        fit_hint="a temperature run at constant preload")
def thermal_preload(ctx: EffectContext, slope_N_per_K: float, reference_temperature_C: float = 20.0
                    ) -> dict[str, np.ndarray]:
    force = ctx.inputs["axial_preload_N"] + slope_N_per_K * (ctx.conditions["temperature_C"] - reference_temperature_C)
    # a preload that falls to zero unloads the bearings (a loose joint): clamped to the floor, and every
    # output flags those points (preload_lost) rather than failing a sweep or a fit part-way
    return {"axial_preload_N": np.maximum(force, PRELOAD_FLOOR_N)}


@effect(kind="torque", nonnegative=True,
        physics="A load-proportional friction (Palmgren's f1 term: differential slip and lubricant losses "
                "not in the microslip model) grows linearly with the preload.",
        formula="T = f1 * F_a * R_m,  R_m = (R_i + R_o)/2",
        citation="Palmgren, Ball and Roller Bearing Engineering (1959), load term M1 = f1 P1 d_m",
        params={"f1": Param(0.0, "-", (0.0, 1.0), 1e-4, "load friction factor")},
        fit_hint="a wide preload sweep: this term is linear in F_a, bearing microslip grows as F_a^1.5")
def load_friction(ctx: EffectContext, f1: float) -> np.ndarray:
    mean_radius = 0.5 * (ctx.inputs["inner_race_radius_m"] + ctx.core.outer_contact_radius_m)
    return f1 * ctx.inputs["axial_preload_N"] * mean_radius


@effect(kind="torque", needs=("rotation_deg",), after_steady=True,
        physics="After a start or a reversal the torque builds up over a small pre-rolling angle "
                "(Dahl's model) instead of jumping to the steady rolling torque.",
        formula="T = T_ss * (1 - exp(-sigma * phi / T_ss)),  phi = rotation_deg * pi/180",
        citation="Dahl, 'Solid friction damping of mechanical vibrations', AIAA J. 14 (1976); paper ref. 22",
        params={"rest_slope_Nm_per_rad": Param(1.0, "N*m/rad", (1e-9, INF), 1.0, "rest slope sigma")},
        fit_hint="small rotations (< 0.5 deg) after a reversal")
def dahl(ctx: EffectContext, rest_slope_Nm_per_rad: float) -> np.ndarray:
    # Returned as the change to the steady torque: T_dahl - T_ss = -T_ss exp(-sigma phi / T_ss).
    steady = ctx.steady_torque_Nm
    phi = np.deg2rad(np.abs(ctx.conditions["rotation_deg"]))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        decay = np.exp(-rest_slope_Nm_per_rad * phi / np.where(steady > 0, steady, np.inf))
    return -steady * np.where(np.isfinite(phi), decay, 0.0)


BUILTIN_EFFECTS: dict[str, Effect] = {e.name: e for e in
                                      (seal_drag, viscous_drag, preload_error, thermal_preload, load_friction, dahl,
                                       rig_offset)}


