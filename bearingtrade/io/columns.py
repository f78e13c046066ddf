"""Column headers that carry their unit: which model column each one is, and its conversion to SI.

A measurement CSV may name a column in three ways; every measured, input and condition column
is read the same way (tables, rig traces, angle histories, breakaway files):

* the model's own name, unit included: ``torque_Nm``, ``axial_preload_N``, ``time_s``,
  ``angle_deg``, ``temperature_C`` (read as it is, nothing converted);
* a quantity with its unit in brackets or parentheses: ``torque [mN*m]``, ``time (ms)``,
  ``preload [lbf]``, ``angle [rad]``, ``temperature [degF]``;
* a quantity with its unit as a suffix: ``torque_mNm``, ``angle_rad``, ``preload_lbf``,
  ``temperature_degF``, ``torque_gfcm``, ``speed_rad_s`` (in a suffix ``_`` and ``_per_`` mean
  "per", and a unit product may be written run together: ``mNm`` = mN*m, ``gfcm`` = gf*cm).

The quantity is the model name without its unit (``axial_preload``, ``ball_radius``) or a short
name (``preload``, ``torque``, ``angle``, ``time``, ``temperature``, ``speed``, ``mu``: see
:data:`QUANTITIES`). Units are read by pint (``gf*cm``, ``ozf*in``, ``lbf*in``, ``mN*m``, ``degF``,
``rpm`` ...), imported only when a header needs a unit that the fast path (the model's own units,
:attr:`Quantity.same`) does not cover. A unit of mass in a torque or force (``g*cm``, ``kg``) is read
as that mass's weight at standard gravity, as catalogues write gf*cm as "g*cm", and the note says so.

Refused (:class:`~bearingtrade.errors.DataError`, naming the column and the accepted dimension):
a bracketed unit pint does not know; a unit of the wrong dimension (``time [deg]``, or
``temperature_F``, which is the farad); a quantity without a unit where the quantity has one
(``torque``: N*m or oz-in?); two columns read as the same model column; a linear drive's file
(position and force), which this tool does not model (:func:`linear_drive_error`).

A suffix that is not a unit (``angle_cmd_deg``, ``time_index``) leaves the column as it is written:
a test condition, as any other column the model does not know.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..errors import DataError
from ..spec import INPUTS
from .table import Table, read_table

#: Standard gravity [m/s^2] (CGPM 1901): the weight of a mass unit written where a force belongs.
STANDARD_GRAVITY = 9.80665

_TORQUE = ("N*m", "N*m, mN*m, uN*m, N*mm, N*cm, ozf*in (oz-in), lbf*in, lbf*ft, gf*cm, kgf*cm")
_ANGLE = ("deg", "deg, rad, mrad, arcmin, arcsec, revolution")
_LENGTH = ("m", "m, mm, um, cm, in")


@dataclass(frozen=True)
class Quantity:
    """One model column that a header may name with a unit.

    ``unit`` is the pint spelling of the model column's unit; ``same`` the spellings that are that
    unit exactly (read without pint); ``root`` pint's root unit where the dimensionality alone does
    not tell an angle from a plain number (pint takes the radian as dimensionless).
    """

    column: str
    dimension: str
    unit: str
    accepted: str
    same: tuple[str, ...] = ()
    root: str | None = None
    aliases: tuple[str, ...] = ()

    @property
    def base(self) -> str:
        """The column name without its unit: ``torque_Nm`` -> ``torque``."""
        for suffix in ("_deg_s", "_" + self.column.rsplit("_", 1)[-1]):
            if self.column.endswith(suffix) and self.dimension != "a number":
                return self.column[: -len(suffix)]
        return self.column

    def accepted_text(self) -> str:
        return f"{self.dimension} ({self.accepted})"


def _q(column, dimension, unit, accepted, same=(), root=None, aliases=()):
    return Quantity(column, dimension, unit, accepted, tuple(same), root, tuple(aliases))


_NM = ("N*m", "Nm", "N.m", "N m", "N·m", "N-m")
_DEG = ("deg", "degree", "degrees", "°")

#: Every model column a header may name with a unit, with its short names.
QUANTITIES: dict[str, Quantity] = {q.column: q for q in (
    _q("torque_Nm", "a torque", *_TORQUE, _NM, aliases=("torque", "friction_torque", "measured_torque")),
    _q("torque_sigma_Nm", "a torque", *_TORQUE, _NM, aliases=("torque_sigma", "torque_uncertainty", "sigma_torque")),
    _q("breakaway_deg", "an angle", *_ANGLE, _DEG, "radian", aliases=("breakaway", "breakaway_angle")),
    _q("breakaway_sigma_deg", "an angle", *_ANGLE, _DEG, "radian", aliases=("breakaway_sigma",)),
    _q("time_s", "a time", "s", "s, ms, us, min, h", ("s", "sec"), aliases=("time",)),
    _q("angle_deg", "an angle", *_ANGLE, _DEG, "radian", aliases=("angle", "joint_angle")),
    _q("rotation_deg", "an angle", *_ANGLE, _DEG, "radian", aliases=("rotation",)),
    _q("speed_deg_s", "an angular speed", "deg/s", "deg/s, rad/s, rpm, revolution/s", ("deg/s", "deg_s", "°/s"),
       "radian / second", aliases=("speed", "angular_speed")),
    _q("temperature_C", "a temperature", "degC", "degC, degF, K", ("degC", "C", "°C", "celsius"),
       aliases=("temperature", "temp")),
    _q("axial_preload_N", "a force", "N", "N, kN, lbf, kgf, ozf", ("N",), aliases=("preload", "axial_load")),
    _q("moving_mass_kg", "a mass", "kg", "kg, g, lb", ("kg",), aliases=("mass",)),
    _q("contact_angle_deg", "an angle", *_ANGLE, _DEG, "radian"),
    _q("youngs_modulus_Pa", "a pressure", "Pa", "Pa, MPa, GPa, psi", ("Pa",), aliases=("modulus", "youngs_modulus")),
    *(_q(k, "a length", *_LENGTH, ("m",)) for k, s in INPUTS.items() if s.unit == "m"),
    *(_q(k, "a number", "dimensionless", "a plain number, e.g. '-', '1', '%'", ("-", "1", ""), "dimensionless",
         aliases=(("mu", "friction_coefficient") if k == "sliding_mu" else ("balls",) if k == "balls_per_bearing"
                  else ()))
      for k, s in INPUTS.items() if s.unit == "-"),
)}

#: Column names the model reads as they are (nothing to convert).
CANONICAL = frozenset(QUANTITIES) | frozenset(INPUTS) | {"torque_ozin", "torque_sigma_ozin"}

#: Quantity names of a linear drive (refused: the tool models revolute joints).
LINEAR_POSITION = ("position", "displacement", "stroke", "travel", "x", "linear_position", "extension")
LINEAR_FORCE = ("force", "thrust", "drive_force", "friction_force", "axial_force")

_BRACKET = re.compile(r"^\s*(?P<q>.*?)\s*(?:\[(?P<u1>[^\[\]]*)\]|\((?P<u2>[^()]*)\))\s*$")


def _stem(text: str) -> str:
    """A quantity name as the tables spell it: lower case, words joined by ``_``."""
    return re.sub(r"[\s\-]+", "_", text.strip().lower()).strip("_")


#: Quantity name (model base or short name) -> model column.
_BY_NAME: dict[str, str] = {}
for _col, _qq in QUANTITIES.items():
    for _name in (_qq.base, *_qq.aliases):
        _BY_NAME.setdefault(_name, _col)
_BASES = sorted(_BY_NAME, key=len, reverse=True)


@dataclass
class ColumnReading:
    """How one header was read: the model column, the unit it was given in, the factor applied."""

    header: str
    column: str
    unit: str
    converted: bool
    factor: float = 1.0
    note: str = ""
    #: pint's spelling of ``unit`` (an offset scale such as degF is converted through it)
    pint_unit: str = ""

    def text(self) -> str:
        shown = f"{self.header!r} as {self.column}"
        if not self.converted:
            return shown + f" ({self.unit}, no conversion)" if self.unit else shown
        target = QUANTITIES[self.column].unit
        how = "offset scale" if _offset(QUANTITIES[self.column]) else f"x {self.factor:.6g}"
        return shown + f", converted {self.unit} -> {target} ({how})" + (f"; {self.note}" if self.note else "")

    def to_dict(self) -> dict:
        return {"header": self.header, "column": self.column, "unit": self.unit,
                "model_unit": QUANTITIES[self.column].unit, "converted": self.converted,
                "factor": None if _offset(QUANTITIES[self.column]) and self.converted else self.factor,
                "note": self.note}


@dataclass
class Reading:
    """The result of :func:`read_headers`: header -> model column, and what was converted."""

    names: dict[str, str] = field(default_factory=dict)
    readings: list[ColumnReading] = field(default_factory=list)
    #: header -> unit text of a suffix that is not a unit (kept as a condition, said in a note)
    not_units: dict[str, str] = field(default_factory=dict)

    def note(self) -> str | None:
        """One line for the output: which header was read as which model column, and what was converted."""
        done = [r for r in self.readings if r.header != r.column]
        if not done:
            return None
        return "columns read: " + "; ".join(r.text() for r in done)


def _clean_unit(text: str) -> str:
    u = text.strip().replace("·", "*").replace("⋅", "*").replace("µ", "u").replace("μ", "u")
    u = u.replace("°C", "degC").replace("°F", "degF").replace("°", "deg").replace("²", "**2")
    u = re.sub(r"(?<=[A-Za-z])-(?=[A-Za-z])", "*", u)  # oz-in, lbf-in: a product
    return u


def _suffix_unit(text: str) -> str:
    """A suffix as a unit expression: ``rad_s`` -> ``rad/s``, ``N_per_K`` -> ``N/K``."""
    return re.sub(r"_per_|_", "/", text)


def _candidates(ureg, text: str) -> list:
    """pint units the text may mean: as written, and (for a run-together product) each split in two."""
    out = []
    try:
        out.append(ureg.parse_units(text))
    except Exception:  # pint's parser raises many types (UndefinedUnitError, ValueError, TypeError ...)
        pass
    if re.fullmatch(r"[A-Za-z]+", text):
        for i in range(1, len(text)):
            try:
                out.append(ureg.parse_units(text[:i]) * ureg.parse_units(text[i:]))
            except Exception:
                pass
    return out


def _match(ureg, q: Quantity, text: str):
    """(factor, unit shown, note) of ``text`` as quantity ``q``; or (None, reason) when it is not."""
    cands = _candidates(ureg, text)
    if not cands:
        return None, "unknown"
    target = ureg.Quantity(1.0, q.unit)
    found = []
    for unit in cands:
        one = ureg.Quantity(1.0, unit)
        note = ""
        if one.dimensionality != target.dimensionality and q.dimension in ("a torque", "a force"):
            weight = one * ureg.Quantity(STANDARD_GRAVITY, "m/s**2")
            if weight.dimensionality == target.dimensionality:
                one, note = weight, (f"{text} has a mass unit: read as that mass's weight at standard gravity "
                                     f"({STANDARD_GRAVITY} m/s^2), e.g. g as gf")
        if one.dimensionality != target.dimensionality:
            continue
        if q.root is not None and str(one.to_root_units().units) != str(ureg.Quantity(1.0, q.root).to_root_units().units):
            continue
        found.append((one, unit, note))
    if not found:
        return None, _dimension_words(ureg, cands[0])
    # a force unit where one is written (lbf*in) beats a mass read as its weight (lb * femto-inch)
    found = [f for f in found if not f[2]] or found
    factors = {round(float(one.to(q.unit).magnitude), 12) if not _offset(q) else 0.0 for one, _, _ in found}
    if len(factors) > 1:
        return None, "ambiguous"
    one, unit, note = found[0]
    return (unit, note), ""


#: Words for the dimension of a wrong unit, in the order tried.
_DIMENSIONS = (("a torque", "N*m", None), ("a force", "N", None), ("a length", "m", None), ("a mass", "kg", None),
               ("a time", "s", None), ("a temperature", "K", None), ("a pressure", "Pa", None),
               ("an angle", "rad", "radian"), ("an angular speed", "rad/s", "radian / second"),
               ("a frequency", "1/s", None), ("a plain number", "dimensionless", "dimensionless"))


def _dimension_words(ureg, unit) -> str:
    """``'kg' (kilogram) is a mass`` for a refusal."""
    one = ureg.Quantity(1.0, unit)
    root = str(one.to_root_units().units)
    for words, ref, ref_root in _DIMENSIONS:
        r = ureg.Quantity(1.0, ref)
        if one.dimensionality == r.dimensionality and (ref_root is None or root == str(r.to_root_units().units)):
            return f"a unit of {words[words.index(' ') + 1:]} ({unit})"
    return f"a unit of {one.dimensionality} ({unit})"


def _offset(q: Quantity) -> bool:
    return q.unit == "degC"


def _why_not(header: str, q: Quantity, unit_text: str, reason: str) -> str:
    where = f"column {header!r}: "
    if reason == "unknown":
        msg = f"{unit_text!r} is not a unit pint knows"
    elif reason == "ambiguous":
        msg = f"{unit_text!r} can be read as more than one unit; write the product with '*' (e.g. mN*m)"
    else:
        msg = f"{unit_text!r} is {reason}, not {q.dimension}"
        if q.column == "temperature_C" and unit_text in ("F", "f"):
            msg += " (F is the farad; for Fahrenheit write degF)"
    return where + f"{msg}; {q.base} accepts {q.accepted_text()}"


def read_headers(header: Sequence[str], where: str = "") -> Reading:
    """Read every header: which model column it names, and in which unit.

    Parameters
    ----------
    header : sequence of str
        The header of a measurement CSV, as written.
    where : str
        Message prefix (the file).

    Returns
    -------
    Reading
        ``names`` maps each header naming a model column to that column (others keep their name);
        ``readings`` says how (pint's unit, the factor) for each.

    Raises
    ------
    DataError
        an unknown or wrongly dimensioned unit, a quantity without its unit, two headers read as one
        model column, naming the column and the accepted dimension.
    """
    out = Reading()
    pending: list[tuple[str, Quantity, str, str]] = []  # header, quantity, unit text, form
    for h in header:
        if h in CANONICAL:
            continue
        m = _BRACKET.match(h)
        if m:
            col = _BY_NAME.get(_stem(m["q"])) or (_stem(m["q"]) if _stem(m["q"]) in QUANTITIES else None)
            if col is None:
                continue  # an unknown quantity with a unit: a condition under its own name
            pending.append((h, QUANTITIES[col], (m["u1"] if m["u1"] is not None else m["u2"]).strip(), "brackets"))
            continue
        s = _stem(h)
        if s in _BY_NAME:
            q = QUANTITIES[_BY_NAME[s]]
            if q.dimension == "a number":
                pending.append((h, q, "", "name"))
                continue
            raise DataError(f"{where}column {h!r} has no unit: write it as '{h} [{q.unit}]' or {q.column} "
                            f"({q.base} accepts {q.accepted_text()})")
        for base in _BASES:  # model names are case-sensitive (Torque_Nm is refused with a hint elsewhere)
            if h.startswith(base + "_") and len(h) > len(base) + 1:
                pending.append((h, QUANTITIES[_BY_NAME[base]], h[len(base) + 1:], "suffix"))
                break
    ureg = None
    for h, q, text, form in pending:
        unit_text = _clean_unit(text) if form != "suffix" else _suffix_unit(text)
        if unit_text in q.same:
            out.names[h] = q.column
            out.readings.append(ColumnReading(h, q.column, text, False))
            continue
        if ureg is None:
            from ..units import unit_registry
            ureg = unit_registry()
        got, reason = _match(ureg, q, unit_text)
        if got is None:
            if form == "suffix" and reason == "unknown":
                out.not_units[h] = text  # angle_cmd_deg: not a unit, so not this quantity
                continue
            raise DataError(where + _why_not(h, q, text, reason))
        unit, note = got
        if _offset(q):
            factor = 1.0 if str(unit) == "degree_Celsius" else float("nan")
        else:
            one = ureg.Quantity(1.0, unit)
            if note:
                one = one * ureg.Quantity(STANDARD_GRAVITY, "m/s**2")
            factor = float(one.to(q.unit).magnitude)
        out.names[h] = q.column
        out.readings.append(ColumnReading(h, q.column, text, not factor == 1.0, factor, note, str(unit)))
    seen: dict[str, str] = {}
    for h in header:
        col = out.names.get(h, h)
        if col in seen:
            raise DataError(f"{where}columns {seen[col]!r} and {h!r} are both read as {col}; keep one of them")
        seen[col] = h
    return out


def convert(reading: ColumnReading, values: np.ndarray) -> np.ndarray:
    """A column's values in its model unit (pint for an offset scale such as degF)."""
    if not reading.converted:
        return values
    if _offset(QUANTITIES[reading.column]):
        from ..units import unit_registry
        ureg = unit_registry()
        return np.asarray(ureg.Quantity(np.asarray(values, dtype=float), reading.pint_unit).to("degC").magnitude)
    return values * reading.factor


def linear_drive_error(header: Sequence[str], where: str = "") -> str | None:
    """The refusal of a linear drive's file (a position and a force, no torque), or None."""
    stems = {}
    for h in header:
        m = _BRACKET.match(h)
        s = _stem(m["q"]) if m else _stem(h)
        for name in LINEAR_POSITION + LINEAR_FORCE:
            if s == name or (not m and s.startswith(name + "_")):
                stems.setdefault("position" if name in LINEAR_POSITION else "force", h)
    if "position" not in stems or "force" not in stems:
        return None
    return (f"{where}this looks like a linear drive (position {stems['position']!r}, force {stems['force']!r}): "
            f"bearingtrade models revolute joints (torque against angle). For a lead screw of lead L (travel per "
            f"turn) and efficiency eta, convert each row: torque = F*L/(2*pi*eta) and angle = 360 deg * x/L, and "
            f"write them as torque_Nm and angle_deg (or with units, e.g. 'torque [N*m]', 'angle [deg]')")


MEASURED = ("torque_Nm", "torque_ozin", "breakaway_deg")


def with_units(table: Table) -> Table:
    """The table with every header read (:func:`read_headers`): model names, values in model units.

    Columns named with a unit are renamed to their model column and converted; ``table.source``
    maps each renamed column to its header as written (for messages), and one note says what was
    read as what. A linear drive's file (position and force, no torque) is refused.

    Raises
    ------
    DataError
        see :func:`read_headers` and :func:`linear_drive_error`.
    """
    where = f"{table.path}: "
    r = read_headers(table.header, where)
    names = [r.names.get(h, h) for h in table.header]
    if not any(n in MEASURED for n in names):
        linear = linear_drive_error(table.header, where)
        if linear:
            raise DataError(linear)
    kept = [f"column {h!r} is taken as a test condition ({u!r} is not a unit of {_stem(h)[:-len(u) - 1] or h})"
            for h, u in r.not_units.items()]
    if not r.names:
        return replace(table, notes=list(table.notes) + kept) if kept else table
    by_header = {x.header: x for x in r.readings}
    numeric = {r.names.get(h, h): (convert(by_header[h], v) if h in by_header else v) for h, v in table.numeric.items()}
    text = {r.names.get(h, h): v for h, v in table.text.items()}
    source = {c: h for h, c in r.names.items() if c != h}
    note = r.note()
    return replace(table, header=names, numeric=numeric, text=text, source=source,
                   columns_read=[x.to_dict() for x in r.readings],
                   notes=list(table.notes) + ([note] if note else []) + kept)


def read_units_table(path, **kw) -> Table:
    """:func:`~bearingtrade.io.table.read_table`, then :func:`with_units`."""
    return with_units(read_table(path, **kw))
