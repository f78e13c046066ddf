"""Torque margin of a mechanism over its travel, NASA-STD-5017B Eq. 4-1.

    TM(theta) = T_avail(theta) / (sum FS_f T_f + sum FS_v T_v + sum FS_a T_a) - 1,    TM >= 0 required

* ``T_avail``: the minimum available driving torque (spring or motor), net of its own losses;
  for a deployment spring a function of the joint angle over the travel.
* ``T_f``: fixed resisting torques, little influenced by environment and cycles (the standard
  lists bearing drag, return springs...); ``T_v``: variable resisting torques that change with
  environment and cycles (friction, viscous drag, wire-harness torque); ``T_a``: the torque
  to accelerate the inertia, ``J alpha``.
* The factors depend on the source of each torque's data (:data:`FACTORS`, the standard's
  Table 1). The required reserve is in the factors, so the requirement is TM >= 0.

**The bearing friction** (:func:`bearing_friction`) is a *variable* torque by default: the
model predicts friction, which the standard lists among the variable torques (its "bearing
drag" among the fixed ones is the drag of a bearing that is not the subject of the analysis).
Treating it as fixed is an explicit user override, shown in the output. Its data source is
"analysis" by default: the torque comes from the model. **A fit to measurements never
upgrades the factor by itself**: the fitted model is still an analysis. Only the user can
declare that the torque was measured in a development, qualification or acceptance test of
this hardware, and which; the output shows that declaration and the factor it earned.

**Over the travel** every torque is a number, a table over the angle (linear interpolation,
no extrapolation) or, for the spring, a preload and a rate. The margin is evaluated on the
travel grid together with every table breakpoint inside it. Between breakpoints both
T_avail and the factored sum are linear in the angle, and a ratio of two linear functions
(positive denominator) is monotone, so the minimum over this grid is the exact minimum over
the travel.

The factors are data (:data:`FACTORS`), overridable per source; an override below the
standard's value is flagged.

References
----------
NASA-STD-5017B, *Design and Development Requirements for Mechanisms*, NASA, approved
2022-12-06: Eq. 4-1 (torque margin) and Table 1 (minimum safety factors by source of the
torque data). The equation, the definitions and the table rows here follow a public
transcription of the standard; the factors were not checked against the standard's own PDF.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ConfigError, config_number, did_you_mean

STANDARD = "NASA-STD-5017B (2022), Eq. 4-1 and Table 1"
KINDS = ("fixed", "variable", "acceleration")
_SYMBOL = {"fixed": "FS_f", "variable": "FS_v", "acceleration": "FS_a"}


@dataclass(frozen=True)
class FactorRow:
    """Minimum safety factors for one source of torque data (NASA-STD-5017B Table 1) [-]."""

    label: str
    variable: float
    fixed: float
    acceleration: float

    def factor(self, kind: str) -> float:
        """The factor [-] for ``kind`` (``"variable"``, ``"fixed"`` or ``"acceleration"``)."""
        return {"variable": self.variable, "fixed": self.fixed, "acceleration": self.acceleration}[kind]


#: NASA-STD-5017B Table 1: FS_v, FS_f, FS_a by source of the torque data.
FACTORS: dict[str, FactorRow] = {
    "analysis": FactorRow("theory or analysis", 3.00, 1.50, 1.25),
    "development_test": FactorRow("development test at expected environmental extremes", 2.50, 1.35, 1.15),
    "qualification_test": FactorRow("qualification test", 2.50, 1.35, 1.15),
    "lot_acceptance_test": FactorRow("lot acceptance test at expected environmental extremes", 2.50, 1.35, 1.15),
    "acceptance_test_ambient": FactorRow("acceptance test of flight hardware at ambient conditions",
                                         2.50, 1.35, 1.15),
    "acceptance_test_extremes": FactorRow("acceptance test of flight hardware at expected environmental extremes",
                                          2.00, 1.25, 1.10),
    "one_spring_out": FactorRow("test evaluation of the one-spring-out case (parallel redundant springs, one "
                                "failed; only for that case)", 1.00, 1.00, 1.00),
}
#: Test sources a user may declare for a torque's data (all rows but "analysis" and the one-spring-out case).
TEST_SOURCES = tuple(k for k in FACTORS if k not in ("analysis", "one_spring_out"))
#: Words that mean "fitted to data": refused as a source, because a fit never upgrades the factor.
_FIT_WORDS = ("fit", "fitted", "fitting", "measured", "measurement", "measurements", "data", "calibrated")


def _suggest(name: str, valid: Sequence[str]) -> str:
    """A close valid name (a looser match than the joint sections'), else all of them."""
    return did_you_mean(name, valid, cutoff=0.4)


#: Largest magnitudes accepted in [drive] (a value beyond is a unit slip, and would overflow the margin):
#: torques [N*m], angles [deg], spring rates [N*m/deg], inertia [kg*m^2], acceleration [rad/s^2], factors.
LIMITS = {"torque": 1e6, "angle": 1e6, "rate": 1e6, "inertia": 1e6, "acceleration": 1e6, "factor": 100.0}
_UNITS = {"torque": "N*m", "angle": "deg", "rate": "N*m/deg", "inertia": "kg*m^2", "acceleration": "rad/s^2",
          "factor": ""}
#: Most points of the travel grid.
MAX_POINTS = 100_001


def _number(loc: str, value: Any, what: str | None = None) -> float:
    """A finite number (numpy scalars too, since the margin functions also take values from Python).

    ``what`` names a :data:`LIMITS` entry: a magnitude above it is refused with the accepted range.
    """
    v = config_number(loc, value, (int, float, np.floating, np.integer))
    if what is not None and abs(v) > LIMITS[what]:
        raise ConfigError(f"{loc} = {v:g}: outside the accepted range (|value| <= {LIMITS[what]:g} "
                          f"{_UNITS[what]}".rstrip() + "); check the unit")
    return v


# ----------------------------------------------------------------------------- torque curves

@dataclass(frozen=True)
class Curve:
    """A torque as a function of the joint angle: constant, a table, or a linear spring.

    Attributes
    ----------
    angles_deg : table breakpoints [deg] (empty for a constant or a spring)
    torques_Nm : table values [N*m]
    constant_Nm : the value of a constant torque [N*m]
    spring : ``(torque_at_start_Nm, rate_Nm_per_deg, start_deg)`` of a spring,
        T = T_start - rate (theta - start): a positive rate loses torque over the travel
    """

    angles_deg: tuple[float, ...] = ()
    torques_Nm: tuple[float, ...] = ()
    constant_Nm: float | None = None
    spring: tuple[float, float, float] | None = None

    def __call__(self, angle_deg: ArrayLike) -> np.ndarray:
        """The torque at ``angle_deg`` [deg]  [N*m]."""
        th = np.asarray(angle_deg, dtype=float)
        if self.spring is not None:
            t0, rate, start = self.spring
            return t0 - rate * (th - start)
        if self.constant_Nm is not None:
            return np.full_like(th, self.constant_Nm)
        return np.interp(th, self.angles_deg, self.torques_Nm)

    def breakpoints(self) -> tuple[float, ...]:
        """The table's angles [deg] (where the curve may change slope)."""
        return self.angles_deg

    def covers(self, lo: float, hi: float) -> bool:
        """Whether the curve is defined over [lo, hi] [deg] without extrapolation."""
        if not self.angles_deg:
            return True
        tol = 1e-9 * max(1.0, abs(lo), abs(hi))
        return self.angles_deg[0] <= lo + tol and self.angles_deg[-1] >= hi - tol

    def describe(self) -> str:
        """One line for the report."""
        if self.spring is not None:
            t0, rate, start = self.spring
            return f"spring: {t0:.4g} N*m at {start:g} deg, rate {rate:.4g} N*m/deg"
        if self.constant_Nm is not None:
            return f"{self.constant_Nm:.4g} N*m"
        return f"table of {len(self.angles_deg)} points over {self.angles_deg[0]:g}..{self.angles_deg[-1]:g} deg"


def parse_curve(loc: str, value: Any, start_deg: float = 0.0, allow_spring: bool = False) -> Curve:
    """A torque curve from plain data.

    Parameters
    ----------
    loc : the key, for messages
    value : a number [N*m]; ``{angles_deg = [...], torque_Nm = [...]}`` (increasing angles
        [deg], torques [N*m]); or, where ``allow_spring``, ``{preload_Nm = T0, rate_Nm_per_deg = k}``
        with optional ``start_deg`` (default the start of the travel)
    start_deg : the start of the travel [deg]

    Returns
    -------
    :class:`Curve`
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Curve(constant_Nm=_number(loc, value, "torque"))
    if not isinstance(value, Mapping):
        raise ConfigError(f"{loc}: give a torque in N*m, a table {{angles_deg = [...], torque_Nm = [...]}}"
                          + (", or a spring {preload_Nm = ..., rate_Nm_per_deg = ...}" if allow_spring else ""))
    keys = set(value)
    if allow_spring and keys & {"preload_Nm", "rate_Nm_per_deg"}:
        allowed = {"preload_Nm", "rate_Nm_per_deg", "start_deg"}
        for k in keys - allowed:
            raise ConfigError(f"{loc} {k}: unknown key for a spring{_suggest(k, sorted(allowed))}")
        if "preload_Nm" not in value or "rate_Nm_per_deg" not in value:
            raise ConfigError(f"{loc}: a spring needs preload_Nm (torque at the start of travel) and rate_Nm_per_deg")
        t0 = _number(f"{loc} preload_Nm", value["preload_Nm"], "torque")
        rate = _number(f"{loc} rate_Nm_per_deg", value["rate_Nm_per_deg"], "rate")
        start = _number(f"{loc} start_deg", value["start_deg"], "angle") if "start_deg" in value else float(start_deg)
        if t0 <= 0:
            raise ConfigError(f"{loc} preload_Nm = {t0:g}: the spring's torque at the start must be > 0")
        return Curve(spring=(t0, rate, start))
    allowed = {"angles_deg", "torque_Nm"}
    for k in keys - allowed:
        raise ConfigError(f"{loc} {k}: unknown key for a torque table{_suggest(k, sorted(allowed))}")
    if keys != allowed:
        raise ConfigError(f"{loc}: a torque table needs angles_deg and torque_Nm")
    a, t = value["angles_deg"], value["torque_Nm"]
    if not isinstance(a, (list, tuple)) or not isinstance(t, (list, tuple)) or len(a) != len(t) or len(a) < 2:
        raise ConfigError(f"{loc}: angles_deg and torque_Nm must be lists of the same length (>= 2)")
    aa = [_number(f"{loc} angles_deg[{i}]", v, "angle") for i, v in enumerate(a)]
    tt = [_number(f"{loc} torque_Nm[{i}]", v, "torque") for i, v in enumerate(t)]
    if any(y <= x for x, y in zip(aa, aa[1:])):
        raise ConfigError(f"{loc} angles_deg: must be strictly increasing")
    return Curve(tuple(aa), tuple(tt))


# ----------------------------------------------------------------------------- torques

@dataclass(frozen=True)
class Torque:
    """One resisting torque of the margin equation.

    Attributes
    ----------
    name : label in the output
    kind : ``"fixed"``, ``"variable"`` or ``"acceleration"``
    source : key of :data:`FACTORS` (the source of the torque data)
    curve : its value over the travel [N*m]
    notes : declarations and overrides to show with it
    """

    name: str
    kind: str
    source: str
    curve: Curve
    notes: tuple[str, ...] = ()


def _check_kind_source(loc: str, kind: str, source: str, factors: Mapping[str, FactorRow]) -> None:
    if kind not in KINDS:
        raise ConfigError(f"{loc} kind = {kind!r}: choose one of {', '.join(KINDS)}{_suggest(str(kind), KINDS)}")
    if str(source).lower() in _FIT_WORDS:
        raise ConfigError(f"{loc} source = {source!r}: a fit to measurements does not change the factor (the fitted "
                          f"model is still an analysis); declare the test this hardware passed instead, one of "
                          f"{', '.join(TEST_SOURCES)}, or use 'analysis'")
    if source == "one_spring_out":
        raise ConfigError(f"{loc} source = 'one_spring_out': that row of Table 1 is a case of the whole mechanism "
                          f"(parallel redundant springs, one failed), not a source of one torque's data; evaluate "
                          f"that case with the factors overridden to 1.00")
    if source not in factors:
        raise ConfigError(f"{loc} source = {source!r}: unknown source of torque data"
                          f"{_suggest(str(source), list(factors))}")


def resistive_torque(name: str, torque: Any, kind: str, source: str = "analysis", start_deg: float = 0.0,
                     factors: Mapping[str, FactorRow] | None = None) -> Torque:
    """A resisting torque (harness, latch, damper...) from plain data.

    Parameters
    ----------
    name : its label
    torque : a number [N*m] or a table ``{angles_deg, torque_Nm}`` over the travel; >= 0
        (a torque that helps belongs in the available torque)
    kind : ``"fixed"``, ``"variable"`` or ``"acceleration"`` (no default: the user decides)
    source : the source of its data, a key of :data:`FACTORS` (default ``"analysis"``)
    start_deg : start of the travel [deg]
    factors : the factor table in use (for checking ``source``)

    Returns
    -------
    :class:`Torque`
    """
    loc = f"[drive.torques] {name}"
    _check_kind_source(loc, kind, source, factors or FACTORS)
    curve = parse_curve(loc, torque, start_deg)
    vals = [curve.constant_Nm] if curve.constant_Nm is not None else list(curve.torques_Nm)
    if min(vals) < 0:
        raise ConfigError(f"{loc}: a resisting torque must be >= 0 (got {min(vals):g} N*m); a torque that helps "
                          f"belongs in the available torque")
    return Torque(name, kind, source, curve)


def inertia_torque(inertia_kgm2: float, angular_acceleration_rad_s2: float, source: str = "analysis",
                   factors: Mapping[str, FactorRow] | None = None) -> Torque:
    """``T_a = J alpha``, the torque to give the required angular acceleration  [N*m].

    Parameters
    ----------
    inertia_kgm2 : moment of inertia J of the moving parts about the joint axis [kg*m^2]
    angular_acceleration_rad_s2 : the specified angular acceleration alpha [rad/s^2]
    source : source of the inertia data (default ``"analysis"``)
    """
    loc = "[drive] inertia"
    j = _number("[drive] inertia_kgm2", inertia_kgm2, "inertia")
    a = _number("[drive] angular_acceleration_rad_s2", angular_acceleration_rad_s2, "acceleration")
    if j < 0 or a < 0:
        raise ConfigError(f"{loc}: inertia_kgm2 and angular_acceleration_rad_s2 must be >= 0")
    _check_kind_source(loc, "acceleration", source, factors or FACTORS)
    return Torque("inertia (J alpha)", "acceleration", source, Curve(constant_Nm=j * a),
                  (f"J = {j:g} kg*m^2, alpha = {a:g} rad/s^2",))


def bearing_friction(torque: Any, kind: str | None = None, source: str | None = None, start_deg: float = 0.0,
                     factors: Mapping[str, FactorRow] | None = None, name: str = "bearing friction") -> Torque:
    """The model's bearing friction torque as a term of the margin.

    Parameters
    ----------
    torque : the friction torque [N*m] (e.g. the P99.865 of the uncertainty study, the worst
        over the temperature range), or a table over the travel
    kind : None (default: ``"variable"``, as the standard lists friction) or ``"fixed"``, an
        explicit user override that the output shows
    source : None (default: ``"analysis"``, the torque comes from the model) or a test the
        user declares this hardware's friction was measured in (one of :data:`TEST_SOURCES`);
        "fit"/"measured" are refused: a fit never upgrades the factor by itself
    start_deg : start of the travel [deg]
    factors : the factor table in use

    Returns
    -------
    :class:`Torque` whose notes record the defaults, override and declaration.
    """
    table = factors or FACTORS
    notes = []
    k = "variable" if kind is None else kind
    if kind is None:
        notes.append("variable torque (NASA-STD-5017B lists friction among the variable torques)")
    elif kind == "fixed":
        notes.append("USER OVERRIDE: treated as a fixed torque (FS_f); the standard lists friction as variable (FS_v)")
    elif kind != "variable":
        raise ConfigError(f"[drive.bearing] kind = {kind!r}: the bearing friction is 'variable' (default) or, as an "
                          f"explicit override, 'fixed'")
    src = "analysis" if source is None else source
    _check_kind_source("[drive.bearing]", k, src, table)
    if source is None:
        notes.append("source: analysis (the bearingtrade model); a fit to measurements does not change this")
    elif src != "analysis":
        row = table[src]
        notes.append(f"USER DECLARATION: measured in a {row.label} of this hardware, earning "
                     f"{_SYMBOL[k]} = {row.factor(k):.2f}")
    t = resistive_torque(name, torque, k, src, start_deg, table)
    return Torque(t.name, t.kind, t.source, t.curve, tuple(notes))


# ----------------------------------------------------------------------------- factors

def factor_table(overrides: Mapping[str, Mapping[str, Any]] | None = None) -> tuple[dict[str, FactorRow], list[str]]:
    """The factor table with user overrides merged in, and notes on every override.

    Parameters
    ----------
    overrides : {source: {"variable": FS_v, "fixed": FS_f, "acceleration": FS_a}} [-]; a known
        source may override some factors, a new source must give all three (and may give a
        ``label``)

    Returns
    -------
    (table, notes): notes name each overridden factor and flag those below the standard's.
    """
    table = dict(FACTORS)
    notes = []
    for src, row in (overrides or {}).items():
        loc = f"[drive.factors.{src}]"
        if not isinstance(row, Mapping):
            raise ConfigError(f"{loc} must be a table of variable / fixed / acceleration factors")
        for k in row:
            if k not in (*KINDS, "label"):
                raise ConfigError(f"{loc} {k}: unknown key{_suggest(k, [*KINDS, 'label'])}")
        base = FACTORS.get(src)
        if base is None and not all(k in row for k in KINDS):
            raise ConfigError(f"{loc}: not a source of the standard's table{_suggest(src, list(FACTORS))}; a new "
                              f"source needs all of variable, fixed and acceleration")
        vals = {}
        for k in KINDS:
            if k in row:
                v = _number(f"{loc} {k}", row[k], "factor")
                if v <= 0:
                    raise ConfigError(f"{loc} {k} = {v:g}: a factor must be > 0")
                vals[k] = v
                std = base.factor(k) if base else None
                flag = f" (BELOW the standard's {std:.2f})" if std is not None and v < std else \
                    (f" (standard: {std:.2f})" if std is not None else "")
                notes.append(f"factor override: {src} {_SYMBOL[k]} = {v:.2f}{flag}")
            else:
                vals[k] = base.factor(k)
        label = str(row.get("label", base.label if base else src))
        table[src] = FactorRow(label, vals["variable"], vals["fixed"], vals["acceleration"])
    return table, notes


# ----------------------------------------------------------------------------- the margin

@dataclass
class Drive:
    """Everything the margin needs, validated.

    Attributes
    ----------
    available : available driving torque over the travel [N*m]
    available_source : where the available torque comes from (shown, not factored)
    torques : the resisting torques
    travel_deg : (start, end) of the travel [deg]
    points : number of evenly spaced grid angles (table breakpoints are added)
    factors : the factor table in use
    notes : override notes
    """

    available: Curve
    available_source: str
    torques: list[Torque]
    travel_deg: tuple[float, float]
    points: int = 181
    factors: dict[str, FactorRow] = field(default_factory=lambda: dict(FACTORS))
    notes: list[str] = field(default_factory=list)


def parse_drive(raw: Mapping[str, Any], bearing_torque_Nm: Any, where: str = "") -> Drive:
    """Validate a ``[drive]`` table (plain data) and add the bearing friction.

    Parameters
    ----------
    raw : ``available`` (number, table or spring ``{preload_Nm, rate_Nm_per_deg}`` [N*m,
        N*m/deg]), ``available_source``, ``travel_deg = [start, end]`` [deg], ``points``,
        ``torques = [{name, torque_Nm | {angles_deg, torque_Nm}, kind, source}, ...]``,
        ``inertia_kgm2`` and ``angular_acceleration_rad_s2`` (with ``inertia_source``),
        ``bearing = {kind, source}`` (the user's override and declaration) and
        ``factors = {source: {variable, fixed, acceleration}}``
    bearing_torque_Nm : the bearing friction to use [N*m] (a number or a table over the travel)
    where : message prefix

    Returns
    -------
    :class:`Drive`
    """
    try:
        return _parse_drive(raw, bearing_torque_Nm, where)
    except ConfigError as exc:  # every message names the file, also those of the torque builders
        if where and not str(exc).startswith(where):
            raise ConfigError(where + str(exc)) from None
        raise


def _parse_drive(raw: Mapping[str, Any], bearing_torque_Nm: Any, where: str) -> Drive:
    loc = f"{where}[drive]"
    allowed = ("available", "available_source", "travel_deg", "points", "torques", "inertia_kgm2",
               "angular_acceleration_rad_s2", "inertia_source", "bearing", "factors")
    for k in raw:
        if k not in allowed:
            raise ConfigError(f"{loc} {k}: unknown key{_suggest(k, allowed)}")
    if "available" not in raw:
        raise ConfigError(f"{loc}: give the available torque, available = N*m, a table, or a spring "
                          f"{{preload_Nm = ..., rate_Nm_per_deg = ...}}")
    tr = raw.get("travel_deg")
    if not isinstance(tr, (list, tuple)) or len(tr) != 2:
        raise ConfigError(f"{loc} travel_deg: give the travel as [start, end] in deg")
    start, end = _number(f"{loc} travel_deg[0]", tr[0], "angle"), _number(f"{loc} travel_deg[1]", tr[1], "angle")
    if end <= start:
        raise ConfigError(f"{loc} travel_deg = [{start:g}, {end:g}]: end must exceed start")
    points = raw.get("points", 181)
    if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= MAX_POINTS:
        raise ConfigError(f"{loc} points = {points!r}: must be a whole number in [2, {MAX_POINTS}]")
    if "factors" in raw and not isinstance(raw["factors"], Mapping):
        raise ConfigError(f"{loc} factors: must be a table of sources, e.g. [drive.factors.analysis] variable = 2.0")
    if "torques" in raw and not isinstance(raw["torques"], (list, tuple)):
        raise ConfigError(f"{loc} torques: must be a list of tables, e.g. torques = [{{name = \"harness\", "
                          f"torque_Nm = 0.002, kind = \"variable\"}}] (or [[drive.torques]] blocks)")
    if "available_source" in raw and not isinstance(raw["available_source"], str):
        raise ConfigError(f"{loc} available_source = {raw['available_source']!r}: give the source as text, e.g. "
                          f"\"analysis\"")
    table, notes = factor_table(raw.get("factors"))
    avail = parse_curve(f"{loc} available", raw["available"], start, allow_spring=True)
    given = (avail.constant_Nm,) if not avail.angles_deg and avail.spring is None else avail.torques_Nm
    bad = next((i for i, v in enumerate(given) if not v > 0), None)
    if bad is not None:
        key = f"{loc} available" + (f" torque_Nm[{bad}]" if avail.angles_deg else "")
        raise ConfigError(f"{key} = {given[bad]:g}: the available driving torque must be > 0 N*m (it is what the "
                          f"spring or motor delivers, net of its own losses; the resisting torques go in "
                          f"[drive] torques)")
    torques = []
    for i, t in enumerate(raw.get("torques", [])):
        if not isinstance(t, Mapping):
            raise ConfigError(f"{loc} torques[{i}]: must be a table {{name, torque_Nm, kind, source}}")
        keys = ["name", "torque_Nm", "kind", "source"]
        for k in t:
            if k not in keys:
                raise ConfigError(f"{loc} torques[{i}] {k}: unknown key{_suggest(k, keys)}")
        for k in ("name", "torque_Nm", "kind"):
            if k not in t:
                raise ConfigError(f"{loc} torques[{i}]: needs {k}")
        torques.append(resistive_torque(str(t["name"]), t["torque_Nm"], t["kind"], t.get("source", "analysis"),
                                        start, table))
    if ("inertia_kgm2" in raw) != ("angular_acceleration_rad_s2" in raw):
        raise ConfigError(f"{loc}: give both inertia_kgm2 and angular_acceleration_rad_s2, or neither")
    if "inertia_kgm2" in raw:
        torques.append(inertia_torque(raw["inertia_kgm2"], raw["angular_acceleration_rad_s2"],
                                      raw.get("inertia_source", "analysis"), table))
    b = raw.get("bearing", {})
    if not isinstance(b, Mapping) or set(b) - {"kind", "source"}:
        raise ConfigError(f"{loc} bearing: only kind (variable/fixed) and source (a declared test) may be given")
    torques.insert(0, bearing_friction(bearing_torque_Nm, b.get("kind"), b.get("source"), start, table))
    return Drive(avail, str(raw.get("available_source", "analysis")), torques, (start, end), points, table, notes)


def torque_margin(drive: Drive) -> dict[str, Any]:
    """NASA-STD-5017B torque margin over the travel; minimum, where, and every factored torque.

    Parameters
    ----------
    drive : a validated :class:`Drive` (:func:`parse_drive`, or built in code)

    Returns
    -------
    JSON-ready dict: ``standard``; ``angles_deg`` [deg], ``available_Nm``,
    ``factored_resistive_Nm`` [N*m] and ``margin`` [-] over the grid; ``min_margin`` [-],
    ``angle_at_min_deg`` [deg], ``passed`` (min_margin >= 0); ``rows``: per torque ``name``,
    ``kind``, ``source``, ``source_label``, ``factor_symbol``, ``factor``, ``torque_Nm`` and
    ``factored_Nm`` at the critical angle, ``max_torque_Nm`` over the travel, ``curve`` and
    ``notes``; ``available`` at the critical angle; ``factors`` (the table used) and ``notes``.

    Raises
    ------
    ConfigError
        a table does not cover the travel, or the factored resisting torque is zero somewhere
        (the margin would be unbounded).

    Notes
    -----
    Eq. 4-1 of NASA-STD-5017B; the grid is the ``points`` evenly spaced angles plus every table
    breakpoint inside the travel, which makes the grid minimum exact (module docstring).
    """
    lo, hi = drive.travel_deg
    curves = [("available", drive.available)] + [(t.name, t.curve) for t in drive.torques]
    for name, c in curves:
        if not c.covers(lo, hi):
            raise ConfigError(f"[drive] {name}: its table covers {c.angles_deg[0]:g}..{c.angles_deg[-1]:g} deg, not "
                              f"the whole travel {lo:g}..{hi:g} deg (no extrapolation)")
    grid = np.linspace(lo, hi, drive.points)
    extra = [a for _, c in curves for a in c.breakpoints() if lo < a < hi]
    grid = np.unique(np.concatenate([grid, np.asarray(extra, dtype=float)])) if extra else grid
    avail = drive.available(grid)
    factors = np.array([drive.factors[t.source].factor(t.kind) for t in drive.torques])
    raw = np.array([t.curve(grid) for t in drive.torques]) if drive.torques else np.zeros((0, grid.size))
    factored = factors[:, None] * raw
    total = factored.sum(axis=0)
    if np.any(total <= 0):
        at = float(grid[np.argmax(total <= 0)])
        raise ConfigError(f"[drive]: the factored resisting torque is zero at {at:g} deg, so the margin is unbounded; "
                          f"give the resisting torques")
    margin = avail / total - 1.0
    i = int(np.argmin(margin))
    rows = []
    for j, t in enumerate(drive.torques):
        row = drive.factors[t.source]
        rows.append({"name": t.name, "kind": t.kind, "source": t.source, "source_label": row.label,
                     "factor_symbol": _SYMBOL[t.kind], "factor": float(factors[j]),
                     "torque_Nm": float(raw[j, i]), "factored_Nm": float(factored[j, i]),
                     "max_torque_Nm": float(raw[j].max()), "curve": t.curve.describe(), "notes": list(t.notes)})
    m = float(margin[i])
    verdict = (f"torque margin {m:+.3f} at {grid[i]:g} deg (minimum over {lo:g}..{hi:g} deg): "
               + ("meets TM >= 0" if m >= 0 else "FAILS TM >= 0") + f" ({STANDARD})")
    return {
        "standard": STANDARD, "requirement": "TM >= 0",
        "angles_deg": grid, "available_Nm": avail, "factored_resistive_Nm": total, "margin": margin,
        "min_margin": m, "angle_at_min_deg": float(grid[i]), "passed": m >= 0, "verdict": verdict,
        "available": {"torque_Nm": float(avail[i]), "source": drive.available_source,
                      "curve": drive.available.describe()},
        "factored_total_Nm": float(total[i]), "rows": rows,
        "factors": {k: {"label": r.label, "variable": r.variable, "fixed": r.fixed, "acceleration": r.acceleration}
                    for k, r in drive.factors.items()},
        "notes": list(drive.notes),
    }
