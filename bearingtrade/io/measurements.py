"""Measurement CSV files: torques (or breakaway angles) with per-row inputs and test conditions.

Columns, each with its unit in the name:

* the measured quantity, one of ``torque_Nm``, ``torque_ozin``, ``breakaway_deg``
  (converted to torque by Eq. 41 with the joint's mass and cg radius);
* optional, each row's measurement uncertainty (1 sd) in the data's own unit:
  ``torque_sigma_Nm``, ``torque_sigma_ozin`` or, for breakaway data, ``breakaway_sigma_deg``
  (propagated through Eq. 41: ``sigma_T = r_cg m_j g cos(theta) sigma_theta``);
* any model input key (``axial_preload_N``, ``contact_angle_deg``, ``sliding_mu`` ...),
  which overrides the config for that row;
* any other numeric column: a test *condition*, carried along for effects and
  diagnostics (``speed_deg_s``, ``temperature_C``, ``rotation_deg`` ...).
  A column with no numbers at all (run labels) is kept as a label only.

Any of these may be written with its unit instead (``torque [mN*m]``, ``preload_lbf``,
``angle [rad]``, ``temperature_degF``): :mod:`bearingtrade.io.columns` reads it as the model column and
converts it, and a note says what was read as what.

A file with a time and an angle column is a **trace** (:mod:`bearingtrade.io.traces`): its
torque is signed and the direction, reversals, ``rotation_deg`` and ``speed_deg_s`` are derived.
A file with time and torque but no angle looks like a trace and is refused naming the missing angle.

Reading is vectorised (:func:`bearingtrade.io.table.read_table`: numpy's C parser on clean files),
so 10^6 rows take about a second. Comma-, semicolon- and tab-delimited files and decimal commas are
read, or refused with the dialect named and the fix; a UTF-8 BOM, Windows line endings, ``#``
comment lines and pipes are accepted. Every refusal names the file, line and column.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import DataError
from ..fitting.data import Measurements
from ..mechanics.friction import breakaway_torque, breakaway_torque_sigma, gravity_torque_capacity
from ..spec import (INPUTS, ball_fit_errors, ball_fit_message, breakaway_angle_error, cross_rule_errors,
                    unit_slip_lengths)
from ..units import NM_PER_OZIN, torque_magnitude_error
from .columns import read_headers, read_units_table
from .outputs import write_text
from .table import Table, show_cell
from .traces import TORQUE_SIGMA_COLUMNS, check_sigma, is_trace, looks_like_trace_error, read_trace

MEASURED_COLUMNS = ("torque_Nm", "torque_ozin", "breakaway_deg")
#: Uncertainty columns and their factor to N*m (None: an angle, propagated through Eq. 41).
SIGMA_COLUMNS = {**TORQUE_SIGMA_COLUMNS, "breakaway_sigma_deg": None}
#: Two measured columns in one row must agree to this relative tolerance (rounding of the data).
AGREEMENT_RTOL = 0.01
#: Largest magnitude a numeric cell may have (1e308 would overflow the model): refused with the range.
MAX_MAGNITUDE = 1e100


def _numbers(table: Table, name: str) -> np.ndarray:
    """A column that must be numeric; a text column fails at its first row."""
    if name in table.text:
        raise DataError(f"{table.path}: line {int(table.lines[0])}, column {table.label(name)}: "
                        f"{show_cell(str(table.text[name][0]))} is not a number")
    return table.numeric[name]


def _first(mask) -> int | None:
    bad = np.flatnonzero(np.asarray(mask))
    return int(bad[0]) if bad.size else None


def _check_breakaway(path, lines, angles, column: str = "'breakaway_deg'") -> None:
    i = _first(~((angles > 0) & (angles <= 90)))
    if i is not None:
        raise DataError(f"{path}: line {int(lines[i])}, column {column}: {breakaway_angle_error(float(angles[i]))}")


def read_measurements(path: str | Path, joint, *, delimiter: str | None = None,
                      decimal: str | None = None) -> Measurements:
    """Read and validate a measurement CSV against a joint (Eq. 41 for breakaway angles, input checks).

    Parameters
    ----------
    path : str or Path
        The CSV (pipes and ``/dev/fd/N`` too).
    joint : Joint
        For Eq. 41 (mass, cg radius) and the inputs a column does not override.
    delimiter, decimal : str, optional
        Dialect overrides (:func:`bearingtrade.io.table.read_table`).

    Returns
    -------
    Measurements

    Raises
    ------
    DataError
        Naming the file, line and column.
    """
    p = Path(path)
    table = read_units_table(p, delimiter=delimiter, decimal=decimal, first=list(MEASURED_COLUMNS),
                             max_magnitude=MAX_MAGNITUDE)
    if is_trace(table.header):
        return _from_trace(p, delimiter, decimal)
    header, lines, n = table.header, table.lines, table.n
    notes = list(table.notes)
    shape = looks_like_trace_error(table)
    if shape:  # a time and a torque, no angle: a trace missing its angle, or a table with a time condition
        signed = any(np.any(table.numeric[c] < 0) for c in ("torque_Nm", "torque_ozin") if c in table.numeric)
        if signed:  # a signed torque is a trace's: say what it lacks, never "a negative torque is not physical"
            raise DataError(shape)
        notes.append("read as a table of independent rows (time_s is a test condition): it has a time and a "
                     "torque but no angle column; for a rig trace add angle_deg (or e.g. 'angle [rad]')")
    measured = [c for c in MEASURED_COLUMNS if c in header]
    if not measured:
        lower = {h.lower(): h for h in header}
        hint = next((f"; column {lower[c.lower()]!r} differs from {c!r} only in case (names are case-sensitive)"
                     for c in MEASURED_COLUMNS if c.lower() in lower), "")
        misread = [h for h, u in read_headers(header).not_units.items() if h.startswith(("torque_", "breakaway_"))]
        if misread and not hint:
            hint = f"; {misread[0]!r} looks like a measured column, but its suffix is not a unit"
        raise DataError(f"{p}: no measured column; give one of {', '.join(MEASURED_COLUMNS)} "
                        f"(columns are {', '.join(header)}){hint} (or a torque with its unit, e.g. "
                        f"'torque [mN*m]' or torque_gfcm)")
    torques = {}
    for name in measured:
        v = _numbers(table, name)
        if name == "breakaway_deg":
            _check_breakaway(p, lines, v, table.label(name))
        else:
            i = _first(v < 0)
            if i is not None:
                raise DataError(f"{p}: line {int(lines[i])}, column {table.label(name)}: a negative torque "
                                f"({v[i]:g}) is not physical")
        torques[name] = v
    overrides: dict[str, np.ndarray] = {}
    conditions: dict[str, np.ndarray] = {}
    labels: dict[str, list[str]] = {}
    for name in header:
        if name in MEASURED_COLUMNS or name in SIGMA_COLUMNS:
            continue
        if name in INPUTS:
            v = _numbers(table, name)
            i = _first(~INPUTS[name].valid(v))
            if i is not None:
                raise DataError(f"{p}: line {int(lines[i])}, column {table.label(name)}: "
                                f"{INPUTS[name].message(float(v[i]))}")
            overrides[name] = v
        elif name in table.text:
            labels[name] = table.text[name].tolist()
        else:
            conditions[name] = table.numeric[name]
            close = difflib.get_close_matches(name, list(INPUTS) + list(MEASURED_COLUMNS) + list(SIGMA_COLUMNS),
                                              n=1, cutoff=0.8)
            if close:
                notes.append(f"column {name!r} is taken as a test condition; did you mean {close[0]!r}?")
    if "groove_radius_m" in overrides or "ball_radius_m" in overrides:
        geometry = {k: np.broadcast_to(overrides.get(k, joint.inputs[k]), (n,)) for k in ("groove_radius_m",
                                                                                          "ball_radius_m")}
        i = _first(cross_rule_errors(geometry))
        if i is not None:
            slip = unit_slip_lengths({k: v[i] for k, v in geometry.items()})
            raise DataError(f"{p}: line {int(lines[i])}: " + (f"{slip}; as given, " if slip else "")
                            + "groove_radius_m must exceed ball_radius_m")
    fit_keys = ("balls_per_bearing", "ball_radius_m", "inner_race_radius_m", "contact_angle_deg")
    if any(k in overrides for k in fit_keys):
        geometry = {k: np.broadcast_to(overrides.get(k, joint.inputs[k]), (n,)) for k in fit_keys}
        i = _first(ball_fit_errors(geometry))
        if i is not None:
            row = {k: v[i] for k, v in geometry.items()}
            slip = unit_slip_lengths(row)
            raise DataError(f"{p}: line {int(lines[i])}: " + (f"{slip}; as given, " if slip else "")
                            + ball_fit_message(row).replace("[bearing] ", ""))

    mass = overrides.get("moving_mass_kg", joint.inputs["moving_mass_kg"])
    arm = overrides.get("cg_radius_m", joint.inputs["cg_radius_m"])

    def as_torque(name):
        if name == "torque_Nm":
            return torques[name]
        if name == "torque_ozin":
            return torques[name] * NM_PER_OZIN
        return breakaway_torque(np.deg2rad(torques[name]), arm, mass) * np.ones(n)

    primary = measured[0]
    torque = as_torque(primary)
    bad = torque_magnitude_error(torque)
    if bad is not None:
        raise DataError(f"{p}: line {int(lines[bad[0]])}, column {table.label(primary)}: {bad[1]}")
    for other in measured[1:]:
        t2 = as_torque(other)
        i = _first(np.abs(t2 - torque) > AGREEMENT_RTOL * np.maximum(np.abs(torque), 1e-300))
        if i is not None:
            raise DataError(f"{p}: line {int(lines[i])}: measured columns {table.label(primary)} and "
                            f"{table.label(other)} disagree "
                            f"({torque[i]:.4g} vs {t2[i]:.4g} N*m); keep one of them")
    capacity = angle = None
    if "breakaway_deg" in torques:
        capacity = np.broadcast_to(gravity_torque_capacity(arm, mass), (n,)).astype(float)
        angle = torques["breakaway_deg"]
    given = [c for c in SIGMA_COLUMNS if c in header]
    if len(given) > 1:
        raise DataError(f"{p}: give one uncertainty column, not {' and '.join(given)}")
    sigma = None
    sigma_column = given[0] if given else None
    if sigma_column:
        s = check_sigma(p, lines, sigma_column, _numbers(table, sigma_column), SIGMA_COLUMNS[sigma_column])
        if sigma_column == "breakaway_sigma_deg":
            if angle is None:
                raise DataError(f"{p}: column 'breakaway_sigma_deg' needs a 'breakaway_deg' column; for torques "
                                f"give torque_sigma_Nm or torque_sigma_ozin")
            sigma = breakaway_torque_sigma(capacity, angle, s)
            bad = torque_magnitude_error(sigma, allow_zero=False)
            if bad is not None:
                raise DataError(f"{p}: line {int(lines[bad[0]])}, column {sigma_column!r}: the uncertainty {bad[1]}")
        else:
            sigma = s
    return Measurements(path=p, torque_Nm=torque, measured_column=primary, sigma_Nm=sigma, overrides=overrides,
                        conditions=conditions, labels=labels, lines=lines, notes=notes, sigma_column=sigma_column,
                        angle_deg=angle, gravity_capacity_Nm=capacity, columns_read=list(table.columns_read))


def _from_trace(p: Path, delimiter: str | None, decimal: str | None) -> Measurements:
    trace = read_trace(p, delimiter=delimiter, decimal=decimal)
    overrides = {k: v for k, v in trace.columns.items() if k in INPUTS}
    conditions = {k: v for k, v in trace.columns.items() if k not in INPUTS and k not in SIGMA_COLUMNS}
    conditions.update(trace.conditions())
    given = [c for c in SIGMA_COLUMNS if c in trace.columns and SIGMA_COLUMNS[c] is not None]
    sigma = trace.columns[given[0]] * SIGMA_COLUMNS[given[0]] if given else None
    notes = trace.notes + [f"read as a trace ({trace.n} samples, {trace.kinematics.reversals.size} reversals): "
                           f"the torque is signed, and samples of a trace are not independent rows"]
    return Measurements(path=p, torque_Nm=trace.torque_Nm, measured_column=trace.measured_column, sigma_Nm=sigma,
                        overrides=overrides, conditions=conditions,
                        labels={k: v.tolist() for k, v in trace.labels.items()}, lines=trace.lines, notes=notes,
                        sigma_column=given[0] if given else None, trace=trace, columns_read=list(trace.columns_read))


def read_column(path: str | Path, column: str, *, delimiter: str | None = None,
                decimal: str | None = None) -> np.ndarray:
    """One numeric column of a CSV (``breakaway_deg`` for the breakaway command).

    Parameters
    ----------
    path : str or Path
        The CSV.
    column : str
        The column; ``breakaway_deg`` values must lie in (0, 90] [deg].
    delimiter, decimal : str, optional
        Dialect overrides.

    Returns
    -------
    ndarray
        The column [its unit].
    """
    table = read_units_table(path, delimiter=delimiter, decimal=decimal, first=[column], max_magnitude=MAX_MAGNITUDE)
    if column not in table.header:
        raise DataError(f"{table.path}: no column {column!r}; columns are {', '.join(table.header)}")
    v = _numbers(table, column)
    if column == "breakaway_deg":
        _check_breakaway(table.path, table.lines, v, table.label(column))
    return v


def write_dataset(path: str | Path, columns: Mapping[str, np.ndarray], comment: str) -> Path:
    """Write a measurement CSV whose every comment line says SYNTHETIC DATA (atomically)."""
    names = list(columns)
    lines = [f"# SYNTHETIC DATA: {line}" for line in comment.splitlines()]
    lines.append(",".join(names))
    n = len(columns[names[0]])
    for i in range(n):
        lines.append(",".join(f"{float(columns[c][i]):.8g}" for c in names))
    return write_text(path, "\n".join(lines) + "\n")
