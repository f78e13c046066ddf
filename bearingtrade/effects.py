"""Effects: named, documented units that add a torque or change a model input.

The paper's three components (spin, conformity, hysteresis) are the core of
:mod:`bearingtrade.model`; everything a measurement may reveal beyond them is
an :class:`Effect`. A user's effect is written exactly like the built-ins below,
with the :func:`effect` decorator, in a Python file named by ``[plugins] files``
or ``--plugin``; it is then listed, fitted, diagnosed and plotted like them.

Two kinds:

* ``kind="torque"``: the function returns a torque  [N*m] added to the total.
* ``kind="input"``: the function returns a dict of changed model inputs (for
  example ``{"axial_preload_N": ...}``); the core model is then re-evaluated
  with them.

An effect function takes an :class:`EffectContext` first, then its parameters
as keyword arguments (their names must match the declaration, lmfit-style).
Parameters are SI and carry their unit in the name.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from .errors import PluginError

INF = math.inf


@dataclass(frozen=True)
class Param:
    """A parameter of an effect: default, unit, bounds (data, not code), and fitting scale.

    ``scale`` is a typical magnitude, used to condition the fit. ``fit=False``
    makes it a setting that is read from the config but never fitted.
    """

    default: float
    unit: str
    bounds: tuple[float, float] = (-INF, INF)
    scale: float = 1.0
    doc: str = ""
    fit: bool = True


@dataclass(frozen=True)
class Condition:
    """A test condition column an effect may need, with the value it takes when none is given."""

    unit: str
    doc: str
    neutral: float


#: Known test conditions. ``neutral`` is used by single-point commands when neither
#: the data nor ``[conditions]`` give a value: it is the quasi-static, steady,
#: reference state the paper's model describes.
CONDITIONS: dict[str, Condition] = {
    "speed_deg_s": Condition("deg/s", "joint rate", 0.0),
    "temperature_C": Condition("degC", "bearing temperature", 20.0),
    "rotation_deg": Condition("deg", "rotation since the start or the last reversal", INF),
}


@dataclass
class EffectContext:
    """What an effect function sees.

    ``inputs``: model inputs by config key (SI, angle in deg as keyed), after
    input effects. ``conditions``: condition arrays. ``core``: the contact state
    (``bearingtrade.model.ContactState``; ``None`` for input effects).
    ``steady_torque_Nm``: core plus the additive torque effects (for effects
    declared ``after_steady=True``, such as Dahl pre-rolling).
    """

    inputs: Mapping[str, np.ndarray]
    conditions: Mapping[str, np.ndarray]
    core: Any = None
    steady_torque_Nm: np.ndarray | None = None


@dataclass(frozen=True)
class Effect:
    """A registered effect. Call it as ``effect.func(ctx, **params)``."""

    name: str
    kind: str
    func: Callable[..., Any]
    physics: str
    formula: str
    params: Mapping[str, Param]
    needs: tuple[str, ...] = ()
    citation: str = ""
    changes: tuple[str, ...] = ()
    after_steady: bool = False
    nonnegative: bool = False
    source: str = "built-in"
    fit_hint: str = ""

    @property
    def fitted_params(self) -> dict[str, Param]:
        return {k: p for k, p in self.params.items() if p.fit}

    def defaults(self) -> dict[str, float]:
        return {k: p.default for k, p in self.params.items()}

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description (the ``effects`` command)."""
        return {
            "name": self.name, "kind": self.kind, "physics": self.physics, "formula": self.formula,
            "citation": self.citation, "needs": list(self.needs), "changes": list(self.changes),
            "source": self.source,
            "params": {k: {"default": p.default, "unit": p.unit, "bounds": [p.bounds[0], p.bounds[1]],
                           "fitted": p.fit, "doc": p.doc} for k, p in self.params.items()},
        }


def _check_declaration(name: str, kind: str, func: Callable, params: Mapping[str, Param],
                       changes: tuple[str, ...], source: str) -> None:
    where = f"effect {name!r} ({source})"
    if kind not in ("torque", "input"):
        raise PluginError(f"{where}: kind must be 'torque' or 'input', not {kind!r}")
    if not isinstance(params, Mapping) or not params:
        raise PluginError(f"{where}: declares no parameters; an effect needs at least one Param")
    for pname, p in params.items():
        if not isinstance(p, Param):
            raise PluginError(f"{where}: parameter {pname!r} must be a bearingtrade.Param, not {type(p).__name__}")
        lo, hi = p.bounds
        if not (lo <= p.default <= hi):
            raise PluginError(f"{where}: default {p.default} of {pname!r} lies outside its bounds {p.bounds}")
        if not (p.scale > 0 and math.isfinite(p.scale)):
            raise PluginError(f"{where}: scale of {pname!r} must be a positive number")
    if kind == "input" and not changes:
        raise PluginError(f"{where}: an input effect must say which inputs it changes (changes=...)")
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError) as exc:
        raise PluginError(f"{where}: cannot read the function signature: {exc}") from None
    args = list(sig.parameters)
    if not args:
        raise PluginError(f"{where}: the function must take the context as its first argument")
    missing = [p for p in params if p not in sig.parameters]
    if missing and not any(v.kind == v.VAR_KEYWORD for v in sig.parameters.values()):
        raise PluginError(f"{where}: the function does not accept parameter(s) {', '.join(missing)}")


def effect(*, kind: str, physics: str, formula: str, params: Mapping[str, Param],
           needs: tuple[str, ...] | list[str] = (), citation: str = "", changes: tuple[str, ...] | list[str] = (),
           after_steady: bool = False, nonnegative: bool = False, name: str | None = None,
           fit_hint: str = "") -> Callable[[Callable], Effect]:
    """Declare an effect. Used for the built-ins and for user plug-ins alike.

    Example
    -------
    >>> @effect(kind="torque", physics="Grease shear adds drag proportional to rate.",
    ...         formula="T = c w", params={"c_Nms": Param(0.0, "N*m*s/rad", (0, INF), 1e-4)},
    ...         needs=("speed_deg_s",))
    ... def my_drag(ctx, c_Nms):
    ...     return c_Nms * np.deg2rad(ctx.conditions["speed_deg_s"])
    """
    def wrap(func: Callable) -> Effect:
        ename = name or func.__name__
        source = getattr(func, "__module__", "?")
        source = "built-in" if source == __name__ else source
        _check_declaration(ename, kind, func, params, tuple(changes), source)
        return Effect(name=ename, kind=kind, func=func, physics=physics.strip(), formula=formula,
                      params=dict(params), needs=tuple(needs), citation=citation, changes=tuple(changes),
                      after_steady=after_steady, nonnegative=nonnegative, source=source, fit_hint=fit_hint)
    return wrap


# --------------------------------------------------------------------------- built-ins

@effect(kind="torque", nonnegative=True,
        physics="Seals, shields, harness or a rig bias add a constant drag torque independent of load and rate.",
        formula="T = T_seal",
        params={"torque_Nm": Param(0.0, "N*m", (0.0, INF), 1e-4, "constant drag torque")},
        fit_hint="a preload sweep: seal drag stays constant while bearing friction grows with load")
def seal_drag(ctx: EffectContext, torque_Nm: float) -> np.ndarray:
    return np.full(np.shape(ctx.inputs["axial_preload_N"]), 1.0) * torque_Nm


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
    return {"axial_preload_N": np.maximum(force, 1e-9)}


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
                                      (seal_drag, viscous_drag, preload_error, thermal_preload, load_friction, dahl)}


@dataclass(frozen=True)
class EffectSetting:
    """An effect switched on, with its parameter values (SI)."""

    effect: Effect
    params: dict[str, float] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.effect.name


def free_input_effect(key: str, bounds: tuple[float, float], scale: float, unit: str, default: float) -> Effect:
    """Wrap a core model input (e.g. ``sliding_mu``) as an input effect, so fitting it is a candidate too."""
    def setter(ctx: EffectContext, **params: float) -> dict[str, np.ndarray]:
        return {key: np.full(np.shape(ctx.inputs[key]), 1.0) * params[key]}
    return Effect(name=key, kind="input", func=setter,
                  physics=f"The model input {key} differs from its configured value.",
                  formula=f"{key} = fitted value", params={key: Param(default, unit, bounds, scale)},
                  changes=(key,), source="config input")
