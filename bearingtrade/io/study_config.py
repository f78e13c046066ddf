"""The study sections of a joint TOML: ``[uncertainty]``, ranged ``[conditions]``, ``[fit]`` and ``[drive]``.

Called from :func:`bearingtrade.io.config.joint_from_dict`; every error is a
:class:`~bearingtrade.errors.ConfigError` naming the key. The parsed objects live on the joint:
``joint.uncertainty`` maps each uncertain quantity to its
:class:`~bearingtrade.studies.distributions.Distribution` (inputs, effect parameters and condition
ranges), and the correlated fitted parameters to one
:class:`~bearingtrade.studies.distributions.CorrelatedNormal` under the key :data:`FIT_GROUP`.

``[uncertainty]`` keys
    * a model input (``axial_preload_N``...): today's ``"10%"`` or a bare half-width (uniform over
      the +/- band, GUM's rectangular reading), or a distribution table (``dist = "normal"``,
      ``"uniform"``, ``"triangular"``, ``"lognormal"``; :mod:`bearingtrade.studies.distributions`);
      truncated to the input's valid range;
    * ``"effect.param"`` of a switched-on effect: the same forms around the value in
      ``[effects.NAME]``, truncated to the parameter's bounds;
    * either of them ``= "fit"``: drawn from the ``[fit]`` record that ``fit --write`` stores
      (fitted values, standard errors, covariance), as one multivariate normal truncated to the
      parameters' bounds. Only the parameters marked ``"fit"`` are drawn (their marginal, the
      sub-matrix of the covariance); the others stay at their values. A fitted core input is
      named ``key`` (``sliding_mu = "fit"``; the fit calls it ``sliding_mu.sliding_mu``).

Condition ranges (``[conditions]``)
    ``temperature_C = [-40, 60]`` or ``{low = -40, high = 60}`` (optional ``nominal``, default the
    midpoint) is an operating range; ``{dist = "normal", mean = 20, sd = 5}`` a distribution. The
    nominal is the value single-point commands use. ``uncertainty`` and ``sensitivity`` draw a
    range uniformly; ``margin`` takes the worst case over it.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..effects import EffectSetting
from ..errors import ConfigError, config_number, did_you_mean
from ..spec import INPUTS
from ..studies import distributions as D

#: Key of ``joint.uncertainty`` that holds the correlated fitted parameters.
FIT_GROUP = "fit"
#: The ``[uncertainty]`` value that means "drawn from the [fit] record".
FIT_MARK = "fit"
_RANGE_KEYS = ("low", "high", "nominal")


def _suggest(name: str, valid: Sequence[str]) -> str:
    """A close valid name, else nothing."""
    return did_you_mean(name, valid, list_valid=False)


# ----------------------------------------------------------------------------- conditions

def condition_range_valid(key: str) -> D.ValidRange:
    """The valid range of a condition: above absolute zero for a temperature, any real otherwise."""
    return D.TEMPERATURE_RANGE_C if key == "temperature_C" else D.ValidRange()


def condition_value(key: str, value: Any, where: str = "") -> tuple[float, D.Distribution | None]:
    """One ``[conditions]`` value: a number, or a range or distribution with its nominal.

    Parameters
    ----------
    key : the condition (``temperature_C`` [degC], ``speed_deg_s`` [deg/s]...)
    value : a number; ``[low, high]``; ``{low, high, nominal}``; or a distribution table with
        ``dist`` (and an optional ``nominal``)
    where : message prefix

    Returns
    -------
    (nominal, distribution): the value single-point commands use [the condition's unit], and
    the range's :class:`~bearingtrade.studies.distributions.Distribution` (None for a number).
    """
    loc = f"{where}[conditions] {key}"
    valid = condition_range_valid(key)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = config_number(loc, value)
        if not valid.contains(v):
            raise ConfigError(f"{loc} = {v:g}: outside the valid range {valid.text()}")
        return v, None
    if isinstance(value, list):
        dist = D.parse_condition_range(key, value, valid, where, "conditions")
        return float(dist.nominal), dataclasses.replace(dist, source=list(value))
    if not isinstance(value, Mapping):
        raise ConfigError(f"{loc} = {value!r}: give a number, a range [low, high] or {{low = ..., high = ...}}, "
                          f"or a distribution table {{dist = \"normal\", mean = ..., sd = ...}}")
    body = {k: v for k, v in value.items() if k != "nominal"}
    if "dist" in body:
        dist = D.parse_distribution(key, body, None, valid, where, "conditions")
    else:
        for k in value:
            if k not in _RANGE_KEYS:
                raise ConfigError(f"{loc} {k}: unknown key of a range{_suggest(k, _RANGE_KEYS)}; a range is "
                                  f"{{low = ..., high = ...}} (optional nominal), a distribution needs dist")
        if "low" not in value or "high" not in value:
            raise ConfigError(f"{loc}: a range needs low and high")
        dist = D.parse_condition_range(key, [value["low"], value["high"]], valid, where, "conditions")
    if "nominal" in value:
        nominal = config_number(f"{loc} nominal", value["nominal"])
        lo, hi = dist.interval(0.0, 1.0)
        if not lo <= nominal <= hi:
            raise ConfigError(f"{loc} nominal = {nominal:g}: outside the range [{lo:g}, {hi:g}]")
    else:
        p = dist.params
        nominal = {"normal": lambda: p["mean"], "lognormal": lambda: p["median"], "triangular": lambda: p["mode"],
                   "uniform": lambda: 0.5 * (p["low"] + p["high"])}[dist.kind]()
        if not valid.contains(nominal):
            nominal = float(dist.ppf(0.5))
    return float(nominal), dataclasses.replace(dist, nominal=float(nominal), source=copy.deepcopy(dict(value)))


# ----------------------------------------------------------------------------- [fit]

def _fit_list(loc: str, fit: Mapping, key: str, n: int | None) -> list:
    if key not in fit:
        raise ConfigError(f"{loc}: the [fit] record has no {key} (fit --write stores parameters, values, stderr "
                          f"and covariance)")
    v = fit[key]
    if not isinstance(v, list) or (n is not None and len(v) != n):
        raise ConfigError(f"[fit] {key}: must be a list" + (f" of {n} entries, one per parameter" if n else ""))
    return v


def _fit_number(loc: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{loc} must be a number, not {type(value).__name__} {value!r}")
    try:
        v = float(value)
    except OverflowError:
        raise ConfigError(f"{loc}: the number has {len(str(abs(int(value))))} digits; too large") from None
    if not math.isfinite(v):
        raise ConfigError(f"{loc} = {value}: the fit could not determine it (NaN or inf); these parameters "
                          f"cannot be drawn from the fit: refit with data that determine them, or give them a "
                          f"distribution table")
    return v


def fitted_group(marked: Sequence[str], fit: Mapping[str, Any] | None, current: Mapping[str, float],
                 bounds: Mapping[str, tuple[float, float]], where: str = "") -> D.CorrelatedNormal:
    """The parameters marked ``"fit"`` as one truncated multivariate normal, from the ``[fit]`` record.

    Parameters
    ----------
    marked : the ``[uncertainty]`` keys given as ``"fit"`` (inputs or ``effect.param``)
    fit : the ``[fit]`` table: ``parameters``, ``values`` [each parameter's unit], ``stderr``
        [same], ``covariance`` [unit_i * unit_j] (in the order of ``parameters``), and the
        provenance ``data``, ``date``, ``error_model``, ``noise``
    current : the joint's value of each marked key [its unit] (from the inputs or ``[effects]``)
    bounds : closed bounds per key [its unit] (the input's valid range, the effect's Param bounds)
    where : message prefix

    Returns
    -------
    :class:`~bearingtrade.studies.distributions.CorrelatedNormal` over ``marked`` (the marginal of
    the fit's normal: the sub-matrix of its covariance).

    Raises
    ------
    ConfigError
        no ``[fit]``; a key the fit did not fit; its fitted value differing from the joint's
        (the covariance belongs to the fit's values); a missing or undetermined standard error;
        several parameters and no covariance.
    """
    loc = f"{where}[uncertainty]"
    if not fit:
        raise ConfigError(f"{loc} {marked[0]} = \"fit\": the joint has no [fit] record; write one with "
                          f"`bearingtrade fit ... --write`, or give the parameter a distribution table")
    names = _fit_list(loc, fit, "parameters", None)
    if not all(isinstance(n, str) for n in names):
        raise ConfigError("[fit] parameters: must be a list of names (\"effect.param\")")
    values = _fit_list(loc, fit, "values", len(names))
    idx = []
    for key in marked:
        cands = [key, f"{key}.{key}"] if key in INPUTS else [key]
        i = next((names.index(c) for c in cands if c in names), None)
        if i is None:
            raise ConfigError(f"{loc} {key} = \"fit\": the [fit] record did not fit {key} (it fitted "
                              f"{', '.join(names) or 'nothing'}); give it a distribution table instead")
        fitted = _fit_number(f"[fit] values[{i}] ({names[i]})", values[i])
        now = current[key]
        if abs(fitted - now) > 1e-9 * max(abs(fitted), abs(now), 1e-300):
            raise ConfigError(f"{loc} {key} = \"fit\": the joint's value {now:.6g} is not the fitted {fitted:.6g} of "
                              f"the [fit] record; its covariance belongs to the fitted values (refit, or give the "
                              f"parameter a distribution table)")
        idx.append(i)
    mean = {key: current[key] for key in marked}
    label = "fitted group"
    if fit.get("data"):
        label = f"fit to {Path(str(fit['data'])).name}" + (f" ({fit['date']})" if fit.get("date") else "")
    bnd = {key: bounds[key] for key in marked}
    if "covariance" in fit:
        cov = fit["covariance"]
        if not isinstance(cov, list) or len(cov) != len(names) or \
                not all(isinstance(r, list) and len(r) == len(names) for r in cov):
            raise ConfigError(f"[fit] covariance: must be a {len(names)} x {len(names)} matrix (parameters order)")
        sub = [[_fit_number(f"[fit] covariance[{i}][{j}]", cov[i][j]) for j in idx] for i in idx]
        return D.parse_fitted(mean, covariance=sub, bounds=bnd, where=where, label=label)
    if len(marked) > 1:
        raise ConfigError(f"{loc}: {', '.join(marked)} are drawn from the fit, but the [fit] record has no "
                          f"covariance; without it their correlation is unknown (refit with fit --write)")
    se = _fit_list(loc, fit, "stderr", len(names))
    return D.parse_fitted(mean, {marked[0]: _fit_number(f"[fit] stderr[{idx[0]}] ({names[idx[0]]})", se[idx[0]])},
                          bounds=bnd, where=where, label=label)


# ----------------------------------------------------------------------------- [uncertainty]

def _effect_param(key: str, effects: Sequence[EffectSetting], registry: Mapping, where: str):
    name, _, pname = key.partition(".")
    setting = next((s for s in effects if s.name == name), None)
    loc = f"{where}[uncertainty] {key}"
    if setting is None:
        if name in registry:
            raise ConfigError(f"{loc}: the effect {name!r} is not switched on; add [effects.{name}] with its "
                              f"parameter values")
        raise ConfigError(f"{loc}: unknown input or effect parameter"
                          f"{_suggest(key, list(INPUTS) + [f'{s.name}.{p}' for s in effects for p in s.params])}")
    if pname not in setting.effect.params:
        raise ConfigError(f"{loc}: {name} has no parameter {pname!r}{_suggest(pname, list(setting.effect.params))}")
    return setting, pname


def parse_uncertainty(table: Mapping[str, Any], inputs: Mapping[str, float], effects: Sequence[EffectSetting],
                      registry: Mapping, fit: Mapping[str, Any] | None, conditions: Sequence[str],
                      where: str = "") -> dict[str, Any]:
    """Validate an ``[uncertainty]`` table into distributions (see the module docstring).

    Parameters
    ----------
    table : the ``[uncertainty]`` table
    inputs : the joint's inputs [their units] (the nominals)
    effects : the switched-on effects (their parameter values are the nominals)
    registry : every known effect (for messages)
    fit : the ``[fit]`` record, or None
    conditions : the known condition names (their ranges belong in ``[conditions]``)
    where : message prefix

    Returns
    -------
    {key: Distribution} in the table's order, with the fitted parameters as one
    CorrelatedNormal under :data:`FIT_GROUP` (at the place of the first ``"fit"`` key).
    """
    out: dict[str, Any] = {}
    marked: list[str] = []
    current: dict[str, float] = {}
    bounds: dict[str, tuple[float, float]] = {}
    for raw_key, value in table.items():
        key = raw_key
        head, _, tail = raw_key.partition(".")
        if head in INPUTS and tail == head:  # the fit's name of a fitted core input
            key = head
        loc = f"{where}[uncertainty] {raw_key}"
        if key in out or key in marked:
            raise ConfigError(f"{loc}: given twice")
        if key in conditions and key not in INPUTS:
            raise ConfigError(f"{loc}: a condition; give its range in [conditions], e.g. {key} = "
                              f"{{low = ..., high = ...}} (or [low, high])")
        if key in INPUTS:
            spec = INPUTS[key]
            try:
                valid = D.input_range(key)
            except ConfigError as exc:
                raise ConfigError(f"{where}{exc}") from None
            nominal = inputs.get(key)
            if nominal is None and spec.fallback is not None:
                nominal = inputs.get(spec.fallback)  # an optional input not given: it equals its fallback
            if nominal is None:
                raise ConfigError(f"{loc}: {key} is an optional input that this joint does not set; give its "
                                  f"value in [{spec.section}] first")
            bound = (spec.low, spec.high)
        elif "." in key:
            setting, pname = _effect_param(key, effects, registry, where)
            lo, hi = setting.effect.params[pname].bounds
            valid, nominal, bound = D.ValidRange(lo, hi, True, True), float(setting.params[pname]), (lo, hi)
        else:
            names = list(INPUTS) + [f"{s.name}.{p}" for s in effects for p in s.params]
            raise ConfigError(f"{loc}: unknown input or effect parameter{_suggest(key, names)}"
                              + ("" if _suggest(key, names) else "; keys are model inputs or \"effect.param\" of "
                                                                  "a switched-on effect"))
        if isinstance(value, str) and value.strip() == FIT_MARK:
            if not marked:
                out[FIT_GROUP] = None  # keeps the group's place in the order
            marked.append(key)
            current[key], bounds[key] = nominal, bound
            continue
        out[key] = D.parse_distribution(key, value, nominal, valid, where)
    if marked:
        out[FIT_GROUP] = fitted_group(marked, fit, current, bounds, where)
    return out


def distribution_to_toml(dist: D.Distribution) -> Any:
    """The TOML value of a distribution: the value it was parsed from, else a table of its parameters."""
    if dist.source is not None:
        return copy.deepcopy(dist.source)
    p = dist.params
    if dist.kind == "fixed":
        return 0.0
    table: dict[str, Any] = {"dist": dist.kind}
    table.update({"normal": lambda: {"mean": p["mean"], "sd": p["sd"]},
                  "uniform": lambda: {"low": p["low"], "high": p["high"]},
                  "triangular": lambda: {"low": p["low"], "mode": p["mode"], "high": p["high"]},
                  "lognormal": lambda: {"median": p["median"], "sigma_log": p["sigma_log"]}}[dist.kind]())
    return table


def uncertainty_to_toml(uncertainty: Mapping[str, Any], fit: Mapping[str, Any] | None
                        ) -> tuple[dict[str, Any], dict[str, Any]]:
    """``joint.uncertainty`` back to TOML: the ``[uncertainty]`` table and the ranged ``[conditions]`` values.

    Raises
    ------
    ConfigError
        correlated parameters built in code, with no ``[fit]`` record to refer to.
    """
    table: dict[str, Any] = {}
    conditions: dict[str, Any] = {}
    for key, dist in uncertainty.items():
        if isinstance(dist, D.CorrelatedNormal):
            if not fit:
                raise ConfigError(f"{', '.join(dist.names)}: correlated parameters with no [fit] record cannot be "
                                  f"written to TOML")
            table.update({name: FIT_MARK for name in dist.names})
        elif key in INPUTS or "." in key:
            table[key] = distribution_to_toml(dist)
        else:
            conditions[key] = distribution_to_toml(dist)
    return table, conditions


# ----------------------------------------------------------------------------- [drive]

def validate_drive(table: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """Check a ``[drive]`` table now (so a typo fails at load), and keep it as plain data.

    The bearing friction is only known when ``margin`` runs (a percentile of the uncertainty),
    so the check uses a stand-in friction; everything else is validated by
    :func:`bearingtrade.studies.margin.parse_drive`.
    """
    from ..studies.margin import parse_drive
    parse_drive(table, 1.0, where)
    return copy.deepcopy(dict(table))
