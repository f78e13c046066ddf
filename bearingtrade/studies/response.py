"""The joint as a vectorised function of its uncertain quantities, for Monte Carlo, Sobol' and the margin.

``joint_response(joint)`` is ``f(draws) -> {output: array}``: the draws of inputs, effect
parameters (``effect.param``) and conditions replace the joint's own values, and the block goes
through :func:`bearingtrade.model.evaluate` once, with the joint's ``[model]`` variants, its
effects and its conditions. Outputs:

* ``torque_Nm``: the friction torque of the set [N*m];
* ``gravity_ratio``: ``T / (r_cg m_j g)`` [-], the share of the gravity torque capacity of the
  paper's breakaway test (Eq. 41): the joint breaks away at ``asin(ratio)`` when ratio <= 1 and
  not at all under gravity when it exceeds 1;
* ``check:NAME``: 1 where a design check passes, 0 where it fails (see :data:`Check`).

**Design checks (the hook for ``[limits]``).** A check is ``(name, passes)`` with
``passes(evaluation) -> bool array``, or a check set ``f(evaluation) -> {name: bool array}`` (for
checks that share one computation, such as every ``[limits]`` check of one design state). Each is
evaluated on the same block of draws as the torque (``evaluation.inputs`` holds each draw's
effective inputs, after input effects; ``evaluation.inputs`` minus the effects' changes is the
configured joint). The studies report the share of draws that fail each check.
With ``limits=True`` the joint's own ``[limits]`` checks join them (:func:`limits_checks`), so
``uncertainty`` reports the share of draws that fail each design check (contact stress,
stiffness, launch gapping) with no extra option.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..effects import EffectSetting
from ..mechanics import friction
from ..model import Evaluation, Joint, evaluate
from ..model.design import joint_design
from ..model.checks import preload_lost
from ..spec import INPUTS
from .distributions import CorrelatedNormal, Distribution

#: A design check: its name and ``passes(evaluation) -> bool array`` (True where the draw passes), or a
#: check set ``f(evaluation) -> {name: bool array}``.
Check = tuple[str, Callable[[Evaluation], np.ndarray]] | Callable[[Evaluation], Mapping[str, np.ndarray]]
OUTPUTS = ("torque_Nm", "gravity_ratio")


def _rank(key: str, item: Any, effect_order: Sequence[str]) -> tuple:
    if isinstance(item, CorrelatedNormal):
        return (2, 0, key)
    if key in INPUTS:
        return (0, list(INPUTS).index(key), key)
    if "." in key:
        name = key.partition(".")[0]
        return (1, effect_order.index(name) if name in effect_order else len(effect_order), key)
    return (3, 0, key)


def study_items(joint: Joint, exclude: Sequence[str] = ()) -> list[Distribution | CorrelatedNormal]:
    """The joint's uncertain quantities, in a fixed order (not the TOML's, so a seed reproduces after a rewrite).

    Parameters
    ----------
    joint : the joint (its ``uncertainty``)
    exclude : keys to leave out (e.g. ``temperature_C`` while the margin sweeps it)

    Returns
    -------
    Model inputs in the spec's order, effect parameters in the effects' order, the fitted group,
    then the condition ranges. Zero-width entries (``"0%"``: fixed values) are left out.
    """
    order = [s.name for s in joint.effects]
    keys = sorted((k for k, v in joint.uncertainty.items()
                   if k not in exclude and not (isinstance(v, Distribution) and v.kind == "fixed")),
                  key=lambda k: _rank(k, joint.uncertainty[k], order))
    return [joint.uncertainty[k] for k in keys]


def inert_conditions(joint: Joint) -> list[str]:
    """Condition ranges that no switched-on effect depends on (they change nothing)."""
    needed = {n for s in joint.effects for n in s.effect.needs}
    return [k for k, v in joint.uncertainty.items()
            if isinstance(v, Distribution) and k not in INPUTS and "." not in k and k not in needed]


def limits_checks(joint: Joint, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Pass/fail of every ``[limits]`` check at each draw (empty when the joint has none).

    ``inputs`` are the drawn inputs before input effects: as in ``torque`` and ``map``, the checks use
    the configured preload, angle and radii, while effects (a thermal preload change at the test
    conditions) change the friction only. Exact Hertz, the joint's ``contact_angle`` reading,
    arrangement and grade (:func:`bearingtrade.model.design.joint_design`; Harris and Kotzalas 2007,
    ch. 7).
    """
    if joint.limits is None or joint.limits.empty:
        return {}
    with np.errstate(all="ignore"):
        _, checks = joint_design(joint, inputs)
    return {c.name: np.asarray(c.passes, dtype=bool) for c in checks}


def joint_response(joint: Joint, checks: Sequence[Check] = (), limits: bool = False
                   ) -> Callable[[Mapping[str, np.ndarray]], dict]:
    """The joint as ``f(draws) -> {torque_Nm, gravity_ratio, check:NAME}``, vectorised over the draws.

    Parameters
    ----------
    joint : the joint; its inputs, effects and conditions are the values of everything not drawn
    checks : design checks, ``(name, passes(evaluation) -> bool array)`` or check sets
        ``f(evaluation) -> {name: bool array}``
    limits : also give a ``check:NAME`` for every ``[limits]`` check of the joint, at each draw's
        configured inputs (:func:`limits_checks`)

    Returns
    -------
    A function of ``{name: array of n draws}`` (input keys [their units], ``effect.param`` [the
    parameter's unit], condition names [their units]) returning arrays of n: ``torque_Nm``
    [N*m], ``gravity_ratio`` [-], ``preload_lost`` (1.0 where an input effect took the whole
    preload away, :func:`bearingtrade.model.checks.preload_lost`) and one ``check:NAME`` per check (1.0 pass, 0.0 fail, NaN where
    the model could not evaluate the draw).

    Notes
    -----
    ``gravity_ratio = T / (r_cg m_j g)``, Eq. 41 of the paper (:func:`bearingtrade.mechanics.friction.gravity_torque_capacity`).
    """
    names_by_effect = {s.name: s for s in joint.effects}

    def f(draws: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        inputs = dict(joint.inputs)
        conditions = dict(joint.conditions)
        params: dict[str, dict[str, Any]] = {}
        for key, v in draws.items():
            if key in INPUTS:
                inputs[key] = v
            elif "." in key:
                name, _, pname = key.partition(".")
                params.setdefault(name, {})[pname] = v
            else:
                conditions[key] = v
        effects = [EffectSetting(s.effect, {**s.params, **params[s.name]}) if s.name in params else s
                   for s in names_by_effect.values()]
        ev = evaluate(inputs, **joint.model_options, effects=effects, conditions=conditions)
        torque = np.asarray(ev.torque_Nm, dtype=float)
        cap = friction.gravity_torque_capacity(ev.inputs["cg_radius_m"], ev.inputs["moving_mass_kg"])
        lost = preload_lost(ev.inputs)
        out = {"torque_Nm": torque, "gravity_ratio": torque / cap,
               "preload_lost": np.where(np.isfinite(torque), np.broadcast_to(lost, torque.shape), False).astype(float)}
        sets = [check(ev) if callable(check) else {check[0]: check[1](ev)} for check in checks]
        if limits:
            sets.append(limits_checks(joint, inputs))
        for results in sets:
            for name, passes in results.items():
                ok = np.broadcast_to(np.asarray(passes, dtype=bool), torque.shape)
                out[f"check:{name}"] = np.where(np.isfinite(torque), ok.astype(float), np.nan)
        return out
    return f
