"""Torque traces from a rig: a CSV with time, joint angle and signed torque.

How a trace is marked
---------------------
By its columns, no option needed: a measurement CSV that has **both** ``time_s`` and
``angle_deg`` is a trace (:func:`is_trace`); its measured column is ``torque_Nm`` or
``torque_ozin``, *signed*: positive while ``angle_deg`` increases (the friction torque
the drive applies), negative while it decreases. Each may carry another unit in its header
(``time [ms]``, ``angle_rad``, ``torque [mN*m]``: :mod:`bearingtrade.io.columns`). A file with a
time and a torque but no angle has a trace's shape and is refused naming the missing angle
(:func:`looks_like_trace_error`), never read as a table. A file with neither shape is a table
(one independent measurement per row), where a negative torque stays an error
(:mod:`bearingtrade.measurements`).

What a trace gives the model (:meth:`Trace.conditions`)
------------------------------------------------------
``angle_deg`` (the joint angle as measured, for effects periodic in angle such as race
waviness), ``rotation_deg`` (rotation since the last reversal, what the built-in ``dahl``
reads), ``speed_deg_s`` (``>= 0``) and ``direction`` (+1/-1). These four are derived, so a
trace file that also has a ``rotation_deg``, ``speed_deg_s`` or ``direction`` column is
refused (which one to believe would be a guess). Other numeric columns (a preload, a
temperature) are passed on as they are in ``columns``; text columns in ``labels``.

Every odd case (time backwards, repeated stamps, gaps, noise, no reversal, a constant
angle, a zero, unsigned or reversed torque) is handled as stated in
:mod:`bearingtrade.fitting.traces`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import DataError
from ..fitting.traces import Kinematics, check_torque, kinematics
from ..units import NM_PER_OZIN, torque_magnitude_error
from .columns import QUANTITIES, read_units_table
from .table import Table, show_cell

TRACE_COLUMNS = ("time_s", "angle_deg")
TORQUE_COLUMNS = ("torque_Nm", "torque_ozin")
DERIVED_COLUMNS = ("rotation_deg", "speed_deg_s", "direction")
#: Two torque columns of one row must agree to this relative tolerance (as in tables).
AGREEMENT_RTOL = 0.01


#: Torque-uncertainty columns and their factor to N*m (tables and traces alike).
TORQUE_SIGMA_COLUMNS = {"torque_sigma_Nm": 1.0, "torque_sigma_ozin": NM_PER_OZIN}


def check_sigma(path: Path, lines: np.ndarray, column: str, values: np.ndarray, factor: float | None) -> np.ndarray:
    """An uncertainty column checked as one rule for tables and traces: every value > 0, a torque in range.

    Parameters
    ----------
    path, lines
        The file and the line of each row (for messages).
    column : str
        The column's name.
    values : ndarray
        Its values, in the column's unit.
    factor : float or None
        Factor to N*m, or None for an angle (``breakaway_sigma_deg``: only the sign is checked here).

    Returns
    -------
    ndarray
        The uncertainty [N*m] (``values`` itself for an angle).

    Raises
    ------
    DataError
        naming the file, line and column: a zero, negative or NaN uncertainty, or one outside
        the torques a rig measures.
    """
    bad = np.flatnonzero(~(values > 0))
    if bad.size:
        i = int(bad[0])
        raise DataError(f"{path}: line {int(lines[i])}, column {column!r}: uncertainty must be > 0, not {values[i]:g}")
    if factor is None:
        return values
    sigma = values * factor
    found = torque_magnitude_error(sigma, allow_zero=False)
    if found is not None:
        raise DataError(f"{path}: line {int(lines[found[0]])}, column {column!r}: the uncertainty {found[1]}")
    return sigma


def is_trace(columns: Sequence[str]) -> bool:
    """True when the columns make a trace: both ``time_s`` and ``angle_deg``.

    Parameters
    ----------
    columns : sequence of str
        The header of a measurement CSV.

    Returns
    -------
    bool
    """
    return all(c in columns for c in TRACE_COLUMNS)


def _accepted(column: str) -> str:
    q = QUANTITIES[column]
    return f"{column}, or {q.base} with a unit, e.g. '{q.base} [{q.unit}]' ({q.accepted})"


def looks_like_trace_error(table: Table) -> str | None:
    """The refusal of a file with a trace's shape (a time and a torque) but no angle column, or None.

    Without an angle the reversals, and so the signed torque, cannot be read: as a table the file
    would fail on its first negative torque, which would name the wrong problem.
    """
    torque = next((c for c in TORQUE_COLUMNS if c in table.header), None)
    if "time_s" not in table.header or torque is None or "angle_deg" in table.header:
        return None
    others = [h for h in table.header if h not in ("time_s", torque)]
    return (f"{table.path}: this looks like a trace (time {table.label('time_s')}, torque {table.label(torque)}), "
            f"but it has no angle column; accepted: {_accepted('angle_deg')}"
            + (f" (the other columns are {', '.join(map(repr, others))})" if others else ""))


@dataclass
class Trace:
    """A trace as read: signed torque [N*m] per sample, its kinematics, the other columns.

    ``lines[i]`` is the file line of sample i; ``notes`` are the dialect note and every flag
    raised on the way (repeated stamps, gaps, no reversal ...).
    """

    path: Path
    torque_Nm: np.ndarray
    measured_column: str
    kinematics: Kinematics
    lines: np.ndarray
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    labels: dict[str, np.ndarray] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: how each header with a unit was read (:mod:`bearingtrade.io.columns`)
    columns_read: list[dict] = field(default_factory=list)

    @property
    def n(self) -> int:
        return int(self.torque_Nm.size)

    @property
    def time_s(self) -> np.ndarray:
        return self.kinematics.time_s

    @property
    def angle_deg(self) -> np.ndarray:
        return self.kinematics.angle_deg

    def conditions(self) -> dict[str, np.ndarray]:
        """``angle_deg``, ``rotation_deg``, ``speed_deg_s``, ``direction`` per sample."""
        return self.kinematics.conditions()


def _motion_table(p: Path, delimiter: str | None, decimal: str | None, first: list[str], needs: str,
                  list_columns: bool):
    """Read a CSV that must hold numeric ``time_s`` and ``angle_deg`` columns (a trace, an angle history)."""
    table = read_units_table(p, delimiter=delimiter, decimal=decimal, first=list(TRACE_COLUMNS) + first)
    missing = [c for c in TRACE_COLUMNS if c not in table.header]
    if missing:
        shape = looks_like_trace_error(table)
        if shape:
            raise DataError(shape)
        shown = f"; columns are {', '.join(table.header)}" if list_columns else ""
        raise DataError(f"{p}: {needs} the columns {', '.join(TRACE_COLUMNS)} (missing {', '.join(missing)}{shown}; "
                        f"accepted: " + "; ".join(_accepted(c) for c in missing) + ")")
    for c in TRACE_COLUMNS:
        if c in table.text:
            raise DataError(f"{p}: column {table.label(c)} holds no numbers (first cell {show_cell(str(table.text[c][0]))})")
    angle, note = unwrap_angle(table.numeric["angle_deg"], table.lines, f"{p}: ")
    if note:
        table.numeric["angle_deg"] = angle
        table.notes.append(note)
    return table


#: A step of more than half a turn between two samples cannot be motion (36 000 deg/s at 200 Hz): a wrap.
WRAP_STEP_DEG = 180.0


def unwrap_angle(angle_deg: np.ndarray, lines: np.ndarray, where: str = "") -> tuple[np.ndarray, str]:
    """An angle that wraps at +/-180 deg or 0/360 deg made continuous, with a note; or a refusal.

    An encoder read modulo one turn jumps by about 360 deg where it wraps: read as motion that
    is a reversal pair per wrap (11 reversals where the rig made 3). Rule: a step of more than
    :data:`WRAP_STEP_DEG` between two samples is a wrap when the angle stays within one turn
    (``ptp <= 360 deg``) and, once unwrapped (:func:`numpy.unwrap`, period 360 deg), no step
    left is larger than twice the largest step elsewhere in the trace. Otherwise the jump is no
    wrap and no motion either, and the trace is refused naming its lines.

    Parameters
    ----------
    angle_deg : ndarray
        The joint angle as read [deg].
    lines : ndarray
        File line of each sample (for messages).
    where : str
        Message prefix (the file).

    Returns
    -------
    (ndarray, str)
        The continuous angle [deg] and a note ("" when the angle does not wrap: then the input itself).

    Raises
    ------
    DataError
        A jump of more than half a turn that is not a wrap.
    """
    x = np.asarray(angle_deg, dtype=float)
    if x.size < 2:
        return x, ""
    dx = np.diff(x)
    jump = np.abs(dx) > WRAP_STEP_DEG
    if not jump.any():
        return x, ""
    j = np.flatnonzero(jump)
    first = int(j[0])
    span = f"between line {int(lines[first])} and line {int(lines[first + 1])}"
    u = np.unwrap(x, period=360.0)
    du = np.abs(np.diff(u))
    calm = np.abs(dx[~jump])
    limit = 2.0 * float(calm.max()) if calm.size else 0.0
    if float(np.ptp(x)) > 360.0 * (1 + 1e-9) or np.any(du[j] > limit):
        k = int(j[np.argmax(du[j])]) if np.any(du[j] > limit) else first
        raise DataError(f"{where}angle_deg jumps by {dx[k]:+.4g} deg between line {int(lines[k])} and line "
                        f"{int(lines[k + 1])}: more than half a turn in one sample is no motion a rig makes, and it "
                        f"is no clean wrap at +/-180 or 0/360 deg either (the angle spans {np.ptp(x):.4g} deg); "
                        f"check the encoder column there")
    at = "0/360" if x.min() >= 0 else "+/-180"
    note = (f"angle_deg wraps at {at} deg ({j.size} jump(s) of a full turn, the first {span}): unwrapped to a "
            f"continuous angle ({u.min():.4g} to {u.max():.4g} deg) before the reversals were found")
    return u, note


def read_trace(path: str | Path, *, delimiter: str | None = None, decimal: str | None = None,
               threshold_deg: float | None = None, smooth_samples: int = 1, speed_window_s: float | None = None,
               gap_factor: float = 5.0) -> Trace:
    """Read a rig trace CSV and derive its kinematics.

    Parameters
    ----------
    path : str or Path
        The CSV (any dialect :func:`bearingtrade.io.table.read_table` reads; pipes too).
    delimiter, decimal : str, optional
        Dialect overrides (see :func:`~bearingtrade.io.table.read_table`).
    threshold_deg : float, optional
        Reversal deadband [deg]; default from the angle noise and encoder step.
    smooth_samples : int
        Moving average of the angle before the detector [samples], odd; 1 = raw.
    speed_window_s : float, optional
        Time window of the speed [s]; default 10 median sample steps.
    gap_factor : float
        A time step above this many median steps is flagged as a gap.

    Returns
    -------
    Trace

    Raises
    ------
    DataError
        naming the file (and the line) for every refused case.
    """
    p = Path(path)
    table = _motion_table(p, delimiter, decimal, list(TORQUE_COLUMNS), "not a trace: a trace needs", False)
    where = f"{p}: "
    derived = [c for c in DERIVED_COLUMNS if c in table.header]
    if derived:
        raise DataError(f"{where}a trace derives {', '.join(derived)} from time_s and angle_deg; remove the "
                        f"column(s) {', '.join(map(repr, derived))} (or drop time_s/angle_deg to read it as a table)")
    if "breakaway_deg" in table.header:
        raise DataError(f"{where}a trace measures torque (torque_Nm or torque_ozin), not breakaway_deg; read "
                        f"breakaway angles as a table (without time_s and angle_deg)")
    measured = [c for c in TORQUE_COLUMNS if c in table.numeric]
    if not measured:
        raise DataError(f"{where}no torque column: a trace needs a signed torque_Nm or torque_ozin "
                        f"(columns are {', '.join(table.header)})")
    torques = {c: table.numeric[c] * (NM_PER_OZIN if c == "torque_ozin" else 1.0) for c in measured}
    primary = measured[0]
    torque = torques[primary]
    # a signed trace crosses zero, so single readings may be tiny: its largest magnitude must be a torque
    peak = int(np.argmax(np.abs(torque))) if torque.size else 0
    bad = torque_magnitude_error(torque[peak:peak + 1]) if torque.size else None  # all zeros: check_torque
    if bad is not None:
        raise DataError(f"{where}line {int(table.lines[peak])}, column {table.label(primary)}: the largest torque of the "
                        f"trace, {bad[1]}")
    if len(measured) > 1:
        other = torques[measured[1]]
        bad = np.flatnonzero(np.abs(other - torque) > AGREEMENT_RTOL * np.maximum(np.abs(torque), 1e-300))
        if bad.size:
            i = int(bad[0])
            raise DataError(f"{where}line {int(table.lines[i])}: {table.label(measured[0])} and "
                            f"{table.label(measured[1])} disagree "
                            f"({torque[i]:.4g} vs {other[i]:.4g} N*m); keep one of them")
    sigmas = [c for c in TORQUE_SIGMA_COLUMNS if c in table.header]
    if len(sigmas) > 1:
        raise DataError(f"{where}give one uncertainty column, not {' and '.join(sigmas)}")
    if "breakaway_sigma_deg" in table.header:
        raise DataError(f"{where}a trace measures torque: give its uncertainty as torque_sigma_Nm or "
                        f"torque_sigma_ozin, not breakaway_sigma_deg")
    for c in sigmas:
        if c in table.text:
            raise DataError(f"{where}line {int(table.lines[0])}, column {c!r}: {show_cell(str(table.text[c][0]))} is "
                            f"not a number")
        check_sigma(p, table.lines, c, table.numeric[c], TORQUE_SIGMA_COLUMNS[c])
    kin = kinematics(table.numeric["time_s"], table.numeric["angle_deg"], threshold_deg=threshold_deg,
                     smooth_samples=smooth_samples, speed_window_s=speed_window_s, gap_factor=gap_factor,
                     lines=table.lines, where=where)
    notes = list(table.notes) + list(kin.flags) + check_torque(kin, torque, where)
    rest = {k: v for k, v in table.numeric.items() if k not in TRACE_COLUMNS + TORQUE_COLUMNS}
    return Trace(path=p, torque_Nm=torque, measured_column=primary, kinematics=kin, lines=table.lines,
                 columns=rest, labels=dict(table.text), notes=notes, columns_read=list(table.columns_read))


@dataclass
class AngleHistory:
    """An angle history to simulate: sample times [s], joint angle [deg], file lines, notes."""

    path: Path
    time_s: np.ndarray
    angle_deg: np.ndarray
    lines: np.ndarray
    notes: list[str] = field(default_factory=list)


def read_angle_history(path: str | Path, *, delimiter: str | None = None, decimal: str | None = None) -> AngleHistory:
    """Read an angle history for ``simulate``: a CSV with ``time_s`` and ``angle_deg`` columns.

    Any torque or other column is ignored (said in ``notes``): the torque is what the model will give.

    Parameters
    ----------
    path : str or Path
        The CSV (any dialect :func:`bearingtrade.io.table.read_table` reads).
    delimiter, decimal : str, optional
        Dialect overrides.

    Returns
    -------
    AngleHistory

    Raises
    ------
    DataError
        a missing or non-numeric ``time_s`` / ``angle_deg`` column (time order and motion are
        checked by :func:`bearingtrade.fitting.traces.kinematics`).
    """
    p = Path(path)
    table = _motion_table(p, delimiter, decimal, [], "an angle history needs", True)
    notes = list(table.notes)
    ignored = [c for c in table.header if c not in TRACE_COLUMNS]
    if ignored:
        notes.append(f"columns {', '.join(table.source.get(c, c) for c in ignored)} are ignored: simulate takes "
                     f"the angle history only")
    return AngleHistory(p, table.numeric["time_s"], table.numeric["angle_deg"], table.lines, notes)
