"""Joint definitions at the edge: TOML in, a validated frozen :class:`~bearingtrade.model.Joint` out, and back.

Table 1 of the paper is the embedded default. A file that gives only some keys
inherits the rest; :attr:`Joint.defaulted` records which came from the default.
Unknown sections and keys are errors that suggest the nearest valid name, so a
typo never silently falls back to Table 1. Every input is checked by its spec
(:mod:`bearingtrade.spec`), the same rules the library applies.

Sections: ``[joint] [bearing] [material] [friction] [load]`` (the model inputs),
``[model]`` (variants), ``[conditions]`` (test conditions for single-point
commands; a range ``[low, high]`` is an operating range for the studies),
``[uncertainty]`` (distributions of inputs and effect parameters: ``"10%"``, a half-width, a
distribution table, or ``"fit"``; :mod:`bearingtrade.io.study_config`), ``[fit]`` (the record
``fit --write`` stores), ``[drive]`` (the mechanism for ``margin``),
``[measurement]`` (the test rig's measurement uncertainty, the noise floor of compare/diagnose/fit),
``[limits]`` (design limits: contact-stress allowable, least axial stiffness, launch load),
``[effects.NAME]`` (switched-on effects) and ``[plugins] files = [...]``.

Besides the numeric inputs, ``[bearing] arrangement = "DB" | "DF"`` and ``[material] grade``
(``"440C"``, ``"52100"``, ``"M50"``, ``"M62"``) describe the pair for the design checks.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from pathlib import Path
from typing import Any, Mapping

from ..effects import CONDITIONS, Effect, EffectSetting
from ..effects.plugins import build_registry
from ..errors import ConfigError, InputError, config_number, did_you_mean
from ..files import decode_text, read_input
from ..model import CONTACT_ANGLE_READINGS, HERTZ_MODELS, KINEMATICS, DeclaredNoise, Joint
from ..model.design import ARRANGEMENTS, LIMIT_KEYS, Limits, check_grade, check_limits
from ..model.plausible import REGIMES
from ..units import NM_PER_OZIN, torque_magnitude_error
from ..spec import INPUT_SECTIONS, INPUTS, TABLE1, TABLE1_NAME, geometry_error
from . import study_config

SECTIONS = ("joint", "bearing", "material", "friction", "load", "model", "conditions", "uncertainty",
            "measurement", "limits", "effects", "plugins", "fit", "drive")
#: The ``[fit]`` record that ``fit --write`` leaves: where the fitted values came from, with their
#: standard errors and covariance (in ``parameters`` order; NaN where undetermined).
FIT_KEYS = {"data": str, "date": str, "error_model": str, "noise": str, "rows": int, "parameters": list,
            "values": list, "stderr": list, "covariance": list, "bic": float, "fitness": str}
MODEL_OPTIONS = {"kinematics": KINEMATICS, "hertz": HERTZ_MODELS, "contact_angle": CONTACT_ANGLE_READINGS}
#: Non-numeric keys of the input sections: (section, key) -> Joint field.
TEXT_KEYS = {("joint", "name"): "name", ("bearing", "arrangement"): "arrangement", ("material", "grade"): "grade",
             ("friction", "lubrication"): "lubrication"}
#: ``[measurement]`` keys: name -> (meaning, DeclaredNoise field, factor to SI).
MEASUREMENT_KEYS = {
    "torque_sigma_Nm": ("absolute torque uncertainty, 1 sd [N*m]", "absolute_Nm", 1.0),
    "torque_sigma_ozin": ("absolute torque uncertainty, 1 sd [oz-in]", "absolute_Nm", NM_PER_OZIN),
    "torque_sigma_pct": ("relative torque uncertainty, 1 sd [% of reading]", "relative", 0.01),
    "breakaway_sigma_deg": ("breakaway-angle uncertainty, 1 sd [deg]", "angle_deg", 1.0),
    "resolution_Nm": ("the torque gauge's reading step [N*m]; step/sqrt(12) joins the noise floor", "resolution_Nm",
                      1.0),
}


def _suggest(name: str, valid) -> str:
    """A close valid name, else all of them in alphabetical order."""
    return did_you_mean(name, sorted(valid))


def check_input(key: str, value: Any, where: str = "") -> float:
    """Validate one model input against its spec; ConfigError naming the key and its section."""
    try:
        return INPUTS[key].check(value, where)
    except InputError as exc:
        raise ConfigError(str(exc)) from None


def declared_from_table(table: Mapping[str, Any], where: str = "") -> DeclaredNoise:
    """Validate a ``[measurement]`` table into a :class:`~bearingtrade.model.DeclaredNoise`."""
    values = {"absolute_Nm": 0.0, "relative": 0.0, "angle_deg": 0.0, "resolution_Nm": 0.0}
    for key, value in table.items():
        if key not in MEASUREMENT_KEYS:
            raise ConfigError(f"{where}[measurement] {key}: unknown key{_suggest(key, MEASUREMENT_KEYS)}")
        v = config_number(f"{where}[measurement] {key}", value)
        if not v > 0:
            raise ConfigError(f"{where}[measurement] {key} = {value!r}: an uncertainty must be > 0 (to declare "
                              f"none, leave the key out)")
        _, fld, factor = MEASUREMENT_KEYS[key]
        if fld in ("absolute_Nm", "resolution_Nm"):
            bad = torque_magnitude_error(v * factor, allow_zero=False)
            if bad is not None:
                raise ConfigError(f"{where}[measurement] {key} = {value!r}: {bad[1]}")
        if fld == "angle_deg" and v >= 90:
            raise ConfigError(f"{where}[measurement] {key} = {value!r}: an angle uncertainty must be below 90 deg")
        values[fld] = math.hypot(values[fld], v * factor) if fld == "absolute_Nm" else v * factor
    if values["relative"] >= 1.0:
        raise ConfigError(f"{where}[measurement] torque_sigma_pct = {100 * values['relative']:g}: must be below 100 %")
    return DeclaredNoise(**values, origin=f"{where.rstrip(': ')} [measurement]".strip())


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file; ConfigError naming the file for anything unreadable or malformed."""
    text = decode_text(read_input(path, ConfigError, "a TOML file"), path, ConfigError)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        hint = ""
        if str(path).lower().endswith((".csv", ".tsv", ".txt")) or text.lstrip().split("\n", 1)[0].count(",") >= 1:
            hint = "; it looks like a measurement CSV: give the joint TOML first (e.g. compare JOINT.toml DATA.csv)"
        raise ConfigError(f"{path}: TOML syntax error: {exc}{hint}") from None
    except RecursionError:
        raise ConfigError(f"{path}: TOML nested too deeply to read") from None


def limits_from_table(table: Mapping[str, Any], grade: str | None, where: str = "",
                      spacing_given: bool = True) -> Limits:
    """Validate a ``[limits]`` table into :class:`~bearingtrade.model.design.Limits` (ConfigError naming the key)."""
    values: dict[str, Any] = {}
    for key, value in table.items():
        if key not in LIMIT_KEYS:
            raise ConfigError(f"{where}[limits] {key}: unknown key{_suggest(key, LIMIT_KEYS)}")
        if key == "allowable":
            if not isinstance(value, str):
                raise ConfigError(f"{where}[limits] allowable must be \"quiet\" or \"non-quiet\", not {value!r}")
            values[key] = value.strip().lower().replace("_", "-").replace(" ", "-")
        else:
            values[key] = config_number(f"{where}[limits] {key}", value)
    try:
        return check_limits(Limits(**values), grade, where, spacing_given)
    except InputError as exc:
        raise ConfigError(str(exc)) from None


def _text_option(where: str, section: str, key: str, value: Any) -> str:
    loc = f"{where}[{section}] {key}"
    if key == "grade" and isinstance(value, int) and not isinstance(value, bool):
        value = str(value)  # grade = 52100 reads as a number
    if not isinstance(value, str):
        raise ConfigError(f"{loc} must be a string, not {type(value).__name__}")
    if key == "arrangement":
        v = value.strip().upper()
        if v not in ARRANGEMENTS:
            raise ConfigError(f"{loc} = {value!r}: choose \"DB\" (back-to-back) or \"DF\" (face-to-face)")
        return v
    if key == "grade":
        try:
            return check_grade(value)
        except InputError as exc:
            raise ConfigError(f"{where}{exc}") from None
    if key == "lubrication":  # judges a fitted friction coefficient (bearingtrade.model.plausible)
        v = value.strip().lower()
        if v not in REGIMES:
            raise ConfigError(f"{loc} = {value!r}: choose one of {', '.join(map(repr, REGIMES))}")
        return v
    return value


def _check_effect_params(name: str, eff: Effect, table: Any, where: str) -> dict[str, float]:
    loc = f"{where}[effects.{name}]"
    if not isinstance(table, dict):
        raise ConfigError(f"{loc} must be a table of parameters")
    params = eff.defaults()
    for key, value in table.items():
        if key not in eff.params:
            raise ConfigError(f"{loc} {key}: unknown parameter of {name}{_suggest(key, eff.params)}")
        v = config_number(f"{loc} {key}", value)
        lo, hi = eff.params[key].bounds
        if not lo <= v <= hi:
            raise ConfigError(f"{loc} {key} = {value!r}: outside the bounds [{lo:g}, {hi:g}] "
                              f"{eff.params[key].unit}")
        params[key] = v
    return params


def joint_from_dict(raw: dict[str, Any], path: Path | None = None, extra_plugins=()) -> Joint:
    """Validate a parsed TOML document (merged over Table 1) into a :class:`Joint`."""
    where = f"{path}: " if path else ""
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}the document must be a table")
    for section, body in raw.items():
        if section not in SECTIONS:
            raise ConfigError(f"{where}unknown section [{section}]{_suggest(section, SECTIONS)}")
        if not isinstance(body, dict):
            raise ConfigError(f"{where}[{section}] must be a section (table), not a {type(body).__name__}")

    inputs = dict(TABLE1)
    defaulted = set(TABLE1) | {"name"}
    text = {"name": TABLE1_NAME, "arrangement": "DB", "grade": None, "lubrication": None}
    section_keys = {s: {k for k, spec in INPUTS.items() if spec.section == s} for s in INPUT_SECTIONS}
    for section, key in TEXT_KEYS:
        section_keys[section].add(key)
    for section, keys in section_keys.items():
        for key, value in raw.get(section, {}).items():
            if key not in keys:
                others = [s for s, ks in section_keys.items() if key in ks]
                hint = f"; {key!r} belongs in [{others[0]}]" if others else _suggest(key, keys)
                raise ConfigError(f"{where}[{section}] {key}: unknown key{hint}")
            if (section, key) in TEXT_KEYS:
                text[TEXT_KEYS[section, key]] = _text_option(where, section, key, value)
            else:
                inputs[key] = check_input(key, value, where)
            defaulted.discard(key)
    name = text["name"]
    geometry = geometry_error(inputs, where)  # "check the unit", grooves, balls around the pitch circle
    if geometry:
        raise ConfigError(geometry)
    if inputs["sliding_mu"] == 0 and inputs["hysteresis_loss_factor"] == 0:
        # the frictionless limit: refused rather than answered (see docs/errors.md, "The zero-friction limit")
        raise ConfigError(f"{where}[friction] sliding_mu = 0 with [material] hysteresis_loss_factor = 0 is a "
                          f"frictionless joint: the spin and conformity torques scale with sliding_mu (Eq. 35, terms "
                          f"1 and 2) and the hysteresis torque with hysteresis_loss_factor (term 3), so the model's "
                          f"torque is exactly 0 at every preload and angle, and no optimum angle, breakaway angle, "
                          f"margin ratio or sensitivity is defined; give at least one of them a value > 0 (the paper's "
                          f"Table 1: sliding_mu = 0.3, hysteresis_loss_factor = 5e-4)")

    options = {"kinematics": "cage", "hertz": "circular", "contact_angle": "nominal"}
    for key, value in raw.get("model", {}).items():
        if key not in MODEL_OPTIONS:
            raise ConfigError(f"{where}[model] {key}: unknown option{_suggest(key, MODEL_OPTIONS)}")
        if value not in MODEL_OPTIONS[key]:
            raise ConfigError(f"{where}[model] {key} = {value!r}: choose one of {', '.join(MODEL_OPTIONS[key])}")
        options[key] = value

    plugin_files: list[Path] = []
    plugins = raw.get("plugins", {})
    for key in plugins:
        if key != "files":
            raise ConfigError(f"{where}[plugins] {key}: unknown key; did you mean 'files'?")
    files = plugins.get("files", [])
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise ConfigError(f"{where}[plugins] files must be a list of file names")
    for i, f in enumerate(files):
        if not f.strip():
            raise ConfigError(f"{where}[plugins] files: item {i + 1} of {len(files)} is an empty file name "
                              f"({f!r}); give the path of a Python file of effects, or remove the item")
    base = path.parent if path else Path.cwd()
    plugin_files = [(base / f) for f in files] + [Path(f) for f in extra_plugins]
    registry = build_registry(plugin_files)

    effects: list[EffectSetting] = []
    for ename, table in raw.get("effects", {}).items():
        if ename not in registry:
            raise ConfigError(f"{where}[effects.{ename}]: unknown effect{_suggest(ename, registry)}")
        effects.append(EffectSetting(registry[ename], _check_effect_params(ename, registry[ename], table, where)))

    known_conditions = set(CONDITIONS) | {n for s in effects for n in s.effect.needs} | \
        {n for e in registry.values() for n in e.needs}
    conditions: dict[str, float] = {}
    ranges: dict[str, Any] = {}
    for key, value in raw.get("conditions", {}).items():
        if key not in known_conditions:
            raise ConfigError(f"{where}[conditions] {key}: unknown condition{_suggest(key, known_conditions)}")
        conditions[key], rng = study_config.condition_value(key, value, where)
        if rng is not None:
            ranges[key] = rng

    limits = (limits_from_table(raw["limits"], text["grade"], where, inputs.get("bearing_spacing_m") is not None)
              if raw.get("limits") else None)
    fit_record = parse_fit_record(raw["fit"], where, path.parent if path else None) if raw.get("fit") else None
    uncertainty = study_config.parse_uncertainty(raw.get("uncertainty", {}), inputs, effects, registry, fit_record,
                                                 sorted(known_conditions), where)
    uncertainty.update(ranges)
    drive = study_config.validate_drive(raw["drive"], where) if "drive" in raw else None
    measurement = declared_from_table(raw["measurement"], where) if raw.get("measurement") else None
    return Joint(name=name, inputs=inputs, **options, effects=effects, conditions=conditions,
                 uncertainty=uncertainty, measurement=measurement, plugin_files=plugin_files, registry=registry, path=path,
                 defaulted=defaulted, fit_record=fit_record, drive=drive, arrangement=text["arrangement"],
                 grade=text["grade"], limits=limits, lubrication=text["lubrication"])


def parse_fit_record(table: Mapping[str, Any], where: str = "", base: Path | None = None) -> dict[str, Any]:
    """Validate the ``[fit]`` provenance record (``fit --write`` writes it; the uncertainty study reads it).

    ``data`` is relative to the TOML's folder ``base`` (as ``fit --write`` writes it); the record
    also keeps it resolved, as ``data_resolved``, so ``compare`` can tell whether the joint was
    fitted to the data it is compared with, from any working directory.
    """
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key not in FIT_KEYS:
            raise ConfigError(f"{where}[fit] {key}: unknown key{_suggest(key, FIT_KEYS)}")
        want = FIT_KEYS[key]
        ok = isinstance(value, want) or (want is float and isinstance(value, int) and not isinstance(value, bool))
        if not ok:
            raise ConfigError(f"{where}[fit] {key} must be a {want.__name__}, not {type(value).__name__}")
        out[key] = value
    names = out.get("parameters", [])
    for key in ("values", "stderr"):
        if key in out and len(out[key]) != len(names):
            raise ConfigError(f"{where}[fit] {key} has {len(out[key])} entries for {len(names)} parameters")
    if "covariance" in out and (len(out["covariance"]) != len(names)
                                or any(not isinstance(r, list) or len(r) != len(names) for r in out["covariance"])):
        raise ConfigError(f"{where}[fit] covariance must be a {len(names)} x {len(names)} table of numbers")
    _check_fit_numbers(out, names, f"{where}[fit]")
    if "data" in out:
        data = Path(out["data"])
        out["data_resolved"] = str(data if data.is_absolute() or base is None else (base / data).resolve())
    return out


def _check_fit_numbers(rec: Mapping[str, Any], names: list, loc: str) -> None:
    """The numbers of a ``[fit]`` record must be a fit's: whole rows, finite values, positive standard errors
    (NaN where the fit could not determine one), a covariance of numbers (checked where it is used:
    :mod:`bearingtrade.io.study_config`)."""
    def num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)
    if "rows" in rec and rec["rows"] < 1:
        raise ConfigError(f"{loc} rows = {rec['rows']}: a fit uses at least one row")
    for key in ("values", "stderr"):
        for name, v in zip(names, rec.get(key, [])):
            if not num(v):
                raise ConfigError(f"{loc} {key}: the entry of {name} is {v!r}, not a number")
    for name, v in zip(names, rec.get("values", [])):
        if not math.isfinite(v):
            raise ConfigError(f"{loc} values: {name} = {v!r} is not a finite value")
    for name, v in zip(names, rec.get("stderr", [])):
        if not (math.isnan(v) or (math.isfinite(v) and v > 0)):
            raise ConfigError(f"{loc} stderr: {name} = {v!r}: a standard error must be > 0 (nan where the fit "
                              f"could not determine it)")
    cov = rec.get("covariance", [])
    for i, row in enumerate(cov):
        for j, v in enumerate(row):
            if not num(v):
                raise ConfigError(f"{loc} covariance[{i}][{j}] = {v!r}: not a number")


def load_joint(path: str | Path | None = None, plugins=(), overrides=()) -> Joint:
    """Load and validate a joint TOML; ``None`` gives the paper's Table 1.

    ``overrides`` are ``KEY=VALUE`` strings (the CLI's ``--set``), applied on top of the file and
    validated exactly like it (:func:`apply_overrides`).
    """
    p = None if path is None else Path(path)
    raw = {} if p is None else read_toml(p)
    overrides = tuple(overrides)
    raw, set_inputs = apply_overrides(raw, overrides)
    try:
        joint = joint_from_dict(raw, p, plugins)
    except ConfigError as exc:
        raise _blame_override(exc, p, overrides) from None
    if overrides:
        joint = joint.replace(overrides=overrides, overridden=set_inputs)
    return joint


def _blame_override(exc: ConfigError, path: Path | None, overrides) -> ConfigError:
    """A refusal of a value that --set gave names --set, not the file (whose value it replaced)."""
    msg = str(exc)
    prefix = f"{path}: " if path is not None else ""
    for text in overrides:
        key = text.split("=", 1)[0].strip()
        try:
            parts = _key_path(key, text)
        except ConfigError:
            continue
        if len(parts) >= 2 and (f"[{'.'.join(parts[:-1])}] {parts[-1]}" in msg
                                or (f"[{parts[0]}" in msg and all(pt in msg for pt in parts[1:]))):
            body = msg[len(prefix):] if prefix and msg.startswith(prefix) else msg
            return ConfigError(f"--set {body}")
    return exc


def _override_value(text: str):
    """A --set value as TOML reads it (``20``, ``2e5``, ``"exact"``, ``true``), else the bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError, ValueError):
        return text.strip()


def _key_path(key: str, text: str) -> list[str]:
    """The parts of a --set KEY, as TOML reads a dotted key: ``a.b.c``, or with quoted parts such as
    ``uncertainty."seal_drag.torque_Nm"`` (a key that itself holds a dot)."""
    if '"' not in key and "'" not in key:
        return key.split(".")
    try:
        doc = tomllib.loads(f"{key} = 0")
    except (tomllib.TOMLDecodeError, ValueError):
        raise ConfigError(f"--set {text!r}: {key!r} is not a TOML key; quote a part that holds a dot, e.g. "
                          f"--set 'uncertainty.\"seal_drag.torque_Nm\"=\"fit\"'") from None
    parts = []
    while isinstance(doc, dict) and len(doc) == 1:
        (part, doc), = doc.items()
        parts.append(part)
    return parts


def apply_overrides(raw: dict[str, Any], overrides) -> tuple[dict[str, Any], frozenset[str]]:
    """Apply ``KEY=VALUE`` overrides to a parsed TOML document; returns it and the model inputs set.

    KEY is a TOML path (``bearing.contact_angle_deg``, ``effects.seal_drag.torque_Nm``,
    ``model.hertz``, ``uncertainty."seal_drag.torque_Nm"`` with a quoted part that holds a dot) or a
    bare input or ``[model]`` option name (input names are unique). An input's
    value is checked by its spec here, so the message names ``--set``.
    """
    import copy
    doc = copy.deepcopy(raw)
    set_inputs = set()
    for text in overrides:
        if "=" not in text:
            raise ConfigError(f"--set {text!r}: give KEY=VALUE, e.g. --set bearing.contact_angle_deg=20")
        key, value_text = (part.strip() for part in text.split("=", 1))
        if not key or not value_text:
            raise ConfigError(f"--set {text!r}: give KEY=VALUE, e.g. --set bearing.contact_angle_deg=20")
        path = _key_path(key, text)
        if len(path) == 1:
            if key in INPUTS:
                path = [INPUTS[key].section, key]
            elif key in MODEL_OPTIONS:
                path = ["model", key]
            elif key in ("uncertainty", "drive", "limits", "measurement", "conditions", "effects", "model", "fit",
                         "plugins") or key in INPUT_SECTIONS:
                raise ConfigError(f"--set {key}: a whole section cannot be set; give a key inside it, e.g. "
                                  + {"uncertainty": 'uncertainty.sliding_mu="10%"', "drive": "drive.travel_deg=[0, 90]",
                                     "limits": "limits.min_axial_stiffness_N_per_m=2e7",
                                     "conditions": "conditions.temperature_C=40",
                                     "effects": "effects.seal_drag.torque_Nm=1e-4"}.get(key, f"{key}.KEY=VALUE"))
            else:
                raise ConfigError(f"--set {key}: unknown key{_suggest(key, list(INPUTS) + list(MODEL_OPTIONS))}; "
                                  f"give an input name or a TOML path such as effects.seal_drag.torque_Nm")
        value = _override_value(value_text)
        name = path[-1]
        if len(path) == 2 and name in INPUTS and path[0] != "uncertainty":  # [uncertainty] keys are input names
            if path[0] != INPUTS[name].section:
                raise ConfigError(f"--set {key}: {name!r} belongs in [{INPUTS[name].section}]")
            try:
                value = INPUTS[name].check(value, "--set ")
            except InputError as exc:
                raise ConfigError(str(exc)) from None
            set_inputs.add(name)
        table = doc
        for part in path[:-1]:
            nxt = table.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ConfigError(f"--set {key}: {part!r} is a value, not a section")
            table = nxt
        table[name] = value
    return doc, frozenset(set_inputs)


def joint_to_toml(joint: Joint, out_path: str | Path | None = None) -> dict[str, Any]:
    """The joint as a TOML document (plug-in paths made relative to ``out_path``'s folder).

    An input the joint took from the built-in default (:attr:`Joint.defaulted`) and still holds at that
    value is not written: the written file then labels it ``default (Table 1)`` too, as its source did.
    A default that was changed (fitted with ``--free``, or set by ``optimize-beta --write``) is written.
    """
    doc: dict[str, Any] = {"joint": {"name": joint.name}}
    for key, spec in INPUTS.items():
        val = joint.inputs.get(key)
        if val is None:
            continue
        if key in joint.defaulted and key in TABLE1 and val == TABLE1[key]:
            continue  # a default stays a default: written, it would read back as configured (source "config")
        doc.setdefault(spec.section, {})[key] = int(val) if spec.integer else float(val)
    if joint.arrangement != "DB" or joint.inputs.get("bearing_spacing_m") is not None:
        doc.setdefault("bearing", {})["arrangement"] = joint.arrangement
    if joint.grade is not None:
        doc.setdefault("material", {})["grade"] = joint.grade
    if joint.lubrication is not None:
        doc.setdefault("friction", {})["lubrication"] = joint.lubrication
    doc["model"] = dict(joint.model_options)
    unc, ranged = study_config.uncertainty_to_toml(joint.uncertainty, joint.fit_record)
    if joint.limits is not None and not joint.limits.empty:
        doc["limits"] = joint.limits.as_table()
    if joint.conditions:
        doc["conditions"] = {**joint.conditions, **ranged}
    if unc:
        doc["uncertainty"] = unc
    if joint.measurement is not None and (not joint.measurement.empty or joint.measurement.resolution_Nm):
        doc["measurement"] = joint.measurement.as_table()
    if joint.effects:
        doc["effects"] = {s.name: {k: float(v) for k, v in s.params.items()} for s in joint.effects}
    if joint.drive:
        doc["drive"] = copy.deepcopy(dict(joint.drive))
    if joint.plugin_files:
        base = Path(out_path).resolve().parent if out_path else Path.cwd()
        doc["plugins"] = {"files": [os.path.relpath(Path(f).resolve(), base) for f in joint.plugin_files]}
    if joint.fit_record:
        doc["fit"] = _fit_table(joint.fit_record, out_path)
    return doc


def _fit_table(record: Mapping[str, Any], out_path: str | Path | None) -> dict[str, Any]:
    """The ``[fit]`` record as written: its data file relative to the TOML (like ``[plugins] files``)."""
    table = {k: v for k, v in record.items() if k in FIT_KEYS and v is not None}
    data = record.get("data_resolved") or record.get("data")
    if data is not None:
        base = Path(out_path).resolve().parent if out_path else Path.cwd()
        table["data"] = Path(os.path.relpath(Path(data).resolve(), base)).as_posix()
    return table


def readable_float(x: float) -> str:
    """A TOML float literal people can read: ``200e9`` rather than ``200000000000.0``; it reads back exactly."""
    import math
    from decimal import Decimal
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    text = repr(float(x))
    if abs(x) < 1e5 or abs(x) >= 1e21 or len(Decimal(text).normalize().as_tuple().digits) > 6:
        return text  # only round numbers are rewritten: 123456.7 stays as it is
    exp = int(math.floor(math.log10(abs(x)) / 3) * 3)
    mantissa = format(Decimal(text).scaleb(-exp).normalize(), "f")
    out = f"{mantissa}e{exp}"
    return out if float(out) == x else text


def _toml_value(value, inline: bool = False):
    """A value ready for tomlkit: floats keep their readable literal, None becomes nan (TOML has no null).

    Tables inside arrays (``[drive] torques = [{name = ...}, ...]``) are written inline, as TOML requires."""
    import tomlkit
    if value is None:
        value = float("nan")
    if isinstance(value, float):
        return tomlkit.parse(f"v = {readable_float(value)}")["v"]
    if isinstance(value, list):
        arr = tomlkit.array()
        for v in value:
            arr.append(_toml_value(v, inline=True))
        return arr
    if isinstance(value, Mapping):
        t = tomlkit.inline_table() if inline else tomlkit.table()
        for k, v in value.items():
            t[k] = _toml_value(v, inline)
        return t
    return value


def _merge(target, doc: Mapping[str, Any]) -> None:
    """Put ``doc`` into a tomlkit document: changed values replaced, unchanged ones (and comments) kept."""
    for key, value in doc.items():
        if isinstance(value, Mapping):
            if key not in target or not isinstance(target[key], Mapping):
                target[key] = _toml_value(dict(value))
            else:
                _merge(target[key], value)
                for old in [k for k in target[key] if k not in value and not isinstance(target[key][k], Mapping)]:
                    del target[key][old]
        else:
            current = target.get(key)
            same = current is not None and not isinstance(current, Mapping) and (
                current == value or (isinstance(value, float) and isinstance(current, (int, float))
                                     and float(current) == value))
            if not same:
                target[key] = _toml_value(value)


def toml_text(doc: Mapping[str, Any], source: str | Path | None = None) -> str:
    """The TOML text of a document; with ``source`` (the joint file it came from), that file's comments,
    order and number formats are kept wherever its values did not change (tomlkit)."""
    import tomlkit
    base = None
    if source is not None:
        try:
            p = Path(source)
            if p.is_file():
                base = tomlkit.parse(decode_text(read_input(p, ConfigError, "a TOML file"), p, ConfigError))
        except Exception:  # noqa: BLE001 - an unreadable source only costs its comments
            base = None
    if base is None:
        base = tomlkit.document()
    _merge(base, doc)
    return tomlkit.dumps(base)


def write_joint(joint: Joint, out: str | Path, source: str | Path | None = None,
                provenance: Mapping[str, Any] | None = None) -> Path:
    """Write the joint as TOML, atomically; ``provenance`` becomes its ``[fit]`` record.

    With ``source`` (the TOML the joint was loaded from) the user's comments and layout are kept
    where the values did not change. Floats are written readably (``200e9``). The file reloads to
    the same joint.
    """
    from .outputs import write_text
    doc = joint_to_toml(joint, out)
    if provenance is not None:
        doc["fit"] = _fit_table(provenance, out)
    return write_text(out, toml_text(doc, source))
