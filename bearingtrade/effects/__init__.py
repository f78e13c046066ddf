"""Effects: named, documented units that add a torque or change a model input.

The paper's three components (spin, conformity, hysteresis) are the core of
:mod:`bearingtrade.model`; everything a measurement may reveal beyond them is
an :class:`Effect`. A user's effect is written exactly like the built-ins below,
with the :func:`effect` decorator, in a Python file named by ``[plugins] files``
or ``--plugin``; it is then listed, fitted, diagnosed and plotted like them.

Two kinds:

* ``kind="torque"``: the function returns a torque  [N*m] added to the total. On a rig trace
  (signed torque) a torque effect is friction: it adds to the running torque's magnitude and
  takes the direction of motion's sign. Declared ``fixed_sign=True`` it does not: its value is
  added to the signed torque as it is, whatever the direction (a rig's zero offset, a gravity
  unbalance, a cable's preload; the built-in ``rig_offset``). On a table of magnitudes there is
  no direction, and a fixed-sign torque adds to the magnitude like any other.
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
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import PluginError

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
#:
#: Two angles, two names. ``rotation_deg`` is the rotation since the start or the last
#: reversal (>= 0): what the built-in ``dahl`` (its from-rest form) reads. ``angle_deg`` is the
#: joint angle as measured: what an effect periodic in the angle reads (a race-waviness ripple,
#: ``examples/race_waviness.py``); on a back-and-forth trace the two differ. A rig trace
#: (:mod:`bearingtrade.io.traces`) gives both, and ``speed_deg_s`` and ``direction``; the
#: built-ins ``viscous_drag`` read ``speed_deg_s``, ``thermal_preload`` ``temperature_C``.
CONDITIONS: dict[str, Condition] = {
    "speed_deg_s": Condition("deg/s", "joint rate", 0.0),
    "temperature_C": Condition("degC", "bearing temperature", 20.0),
    "rotation_deg": Condition("deg", "rotation since the start or the last reversal", INF),
    "angle_deg": Condition("deg", "joint angle as measured (an effect periodic in the angle reads it)", 0.0),
    "direction": Condition("-", "direction of motion, +1 while the angle increases, -1 while it decreases", 1.0),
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
    fixed_sign: bool = False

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
            "source": self.source, "fixed_sign": self.fixed_sign,
            "params": {k: {"default": p.default, "unit": p.unit, "bounds": [p.bounds[0], p.bounds[1]],
                           "fitted": p.fit, "doc": p.doc} for k, p in self.params.items()},
        }


#: What an effect or parameter name may be: an ASCII identifier (letters, digits, underscores; no leading
#: digit). It is then a bare TOML key ([effects.NAME], [uncertainty] NAME.PARAM = ...), a --with/--free
#: word and a JSON key as it is: a dot would split "NAME.PARAM" in the wrong place, a space needs quotes.
NAME_RULE = "letters, digits and underscores only, not starting with a digit (an ASCII identifier)"


def valid_name(name: Any) -> bool:
    """Whether ``name`` may name an effect or a parameter (:data:`NAME_RULE`)."""
    return isinstance(name, str) and name.isascii() and name.isidentifier()


def _check_declaration(name: str, kind: str, func: Callable, params: Mapping[str, Param],
                       changes: tuple[str, ...], source: str) -> None:
    where = f"effect {name!r} ({source})"
    if not valid_name(name):
        raise PluginError(f"{where}: the name {name!r} cannot be used: an effect name must be {NAME_RULE}, so that "
                          f"[effects.NAME] and [uncertainty] NAME.PARAM keys can address it; e.g. "
                          f"{_suggest_name(name)!r}")
    if kind not in ("torque", "input"):
        raise PluginError(f"{where}: kind must be 'torque' or 'input', not {kind!r}")
    if not isinstance(params, Mapping) or not params:
        raise PluginError(f"{where}: declares no parameters; an effect needs at least one Param")
    for pname, p in params.items():
        if not valid_name(pname):
            raise PluginError(f"{where}: parameter name {pname!r} cannot be used: a parameter name must be "
                              f"{NAME_RULE}; e.g. {_suggest_name(pname)!r}")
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


def _suggest_name(name: Any) -> str:
    import re
    text = re.sub(r"[^0-9A-Za-z_]+", "_", str(name)).strip("_") or "my_effect"
    return "_" + text if text[0].isdigit() else text


def effect(*, kind: str, physics: str, formula: str, params: Mapping[str, Param],
           needs: tuple[str, ...] | list[str] = (), citation: str = "", changes: tuple[str, ...] | list[str] = (),
           after_steady: bool = False, nonnegative: bool = False, name: str | None = None,
           fit_hint: str = "", fixed_sign: bool = False) -> Callable[[Callable], Effect]:
    """Declare an effect. Used for the built-ins and for user plug-ins alike.

    ``fixed_sign=True`` (torque effects only): on a trace the torque keeps its own sign instead of
    following the direction of motion (see the module docstring).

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
        source = getattr(func, "__module__", None) or "?"
        if source.startswith("bearingtrade.effects"):
            source = "built-in"
        elif getattr(sys.modules.get(source), "__file__", None):  # a plug-in file: named as the user wrote it
            source = Path(sys.modules[source].__file__).name
        _check_declaration(ename, kind, func, params, tuple(changes), source)
        if fixed_sign and kind != "torque":
            raise PluginError(f"effect {ename!r} ({source}): fixed_sign applies to torque effects only")
        if fixed_sign and after_steady:
            raise PluginError(f"effect {ename!r} ({source}): a fixed-sign torque cannot also be after_steady")
        return Effect(name=ename, kind=kind, func=func, physics=physics.strip(), formula=formula,
                      params=dict(params), needs=tuple(needs), citation=citation, changes=tuple(changes),
                      after_steady=after_steady, nonnegative=nonnegative, source=source, fit_hint=fit_hint,
                      fixed_sign=bool(fixed_sign))
    return wrap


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


def condition_values(effects, given: Mapping[str, Any], shape=None) -> tuple[dict[str, np.ndarray], list[str]]:
    """The condition arrays the switched-on effects need: the given ones, else each known condition's
    neutral value (:data:`CONDITIONS`). Returns the conditions and the names that fell back.

    An effect needing a condition that is neither given nor known raises :class:`PluginError`.
    """
    conds = {k: np.asarray(v, dtype=float) for k, v in (given or {}).items()}
    fallback: list[str] = []
    for setting in effects:
        for need in setting.effect.needs:
            if need in conds:
                continue
            if need in CONDITIONS:
                conds[need] = np.asarray(CONDITIONS[need].neutral)
                fallback.append(need)
            else:
                raise PluginError(f"effect {setting.name!r} needs condition {need!r}; give it as a data "
                                  f"column or in [conditions]")
    return conds, fallback


from .builtin import BUILTIN_EFFECTS as BUILTIN_EFFECTS  # noqa: E402  (the built-ins use the declarations above)
