"""The model inputs, each defined once.

Every input of the friction model is one :class:`InputSpec`: its name (the unit is part of the
name), TOML section, Table 1 default, valid range, whether it is a count, documentation,
paper symbol, fitting bounds and scale, and the range outside which a legal value is
implausible (a warning, not an error). The model, the TOML loader, the measurement loader,
the fitting, the reports and the tests all derive their tables from :data:`INPUTS`.

Table 1 of the paper (the defaults) is read as in ``docs/interpretation.md``: ``r_b`` is the
ball *radius* and ``F_a`` the axial preload of *each* bearing of the matched pair.

Optional inputs (``default=None``: Table 1 does not give them) are in :data:`INPUTS` too, so the
TOML loader, the measurement loader and the reports know them, but not in :data:`INPUT_KEYS` or
:data:`TABLE1`: a joint or an ``inputs`` mapping carries them only when they are given. An
optional input with a ``fallback`` takes that input's value when absent (the separate groove
radii fall back to ``groove_radius_m``); :func:`resolved` reads it either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .errors import InputError

INF = math.inf


@dataclass(frozen=True)
class InputSpec:
    """One model input: what it is, where it lives, what values it may take."""

    name: str
    section: str
    unit: str
    default: float | None
    doc: str
    symbol: str
    low: float = 0.0
    high: float = INF
    low_inclusive: bool = False
    high_inclusive: bool = False
    integer: bool = False
    fit_bounds: tuple[float, float] | None = None
    fit_scale: float = 1.0
    plausible: tuple[float, float] | None = None
    #: the magnitudes the model's arithmetic can handle (outside: overflow or underflow), refused with the range
    computable: tuple[float, float] | None = None
    fallback: str | None = None

    @property
    def optional(self) -> bool:
        """True for an input that Table 1 does not give (``default`` None); see :func:`resolved`."""
        return self.default is None

    @property
    def rule(self) -> str:
        """The validation rule in words, e.g. ``must lie in (0, 90) deg``."""
        if self.integer:
            return "must be a whole number > 0"
        if self.high == INF:
            return f"must be {'>=' if self.low_inclusive else '>'} {self.low:g}"
        lo, hi = "[" if self.low_inclusive else "(", "]" if self.high_inclusive else ")"
        return f"must lie in {lo}{self.low:g}, {self.high:g}{hi}"

    def valid(self, value) -> np.ndarray:
        """Elementwise: is the value inside the valid range (finite, a whole number where a count, computable)?"""
        v = np.asarray(value, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(v)
            ok &= (v >= self.low) if self.low_inclusive else (v > self.low)
            ok &= (v <= self.high) if self.high_inclusive else (v < self.high)
            if self.integer:
                ok &= v == np.round(v)
            if self.computable is not None:
                ok &= (v == 0) | ((np.abs(v) >= self.computable[0]) & (np.abs(v) <= self.computable[1]))
        return ok

    def implausible(self, value) -> bool:
        """A legal value outside the range real bearings use (a warning, never an error)."""
        if self.plausible is None:
            return False
        v = np.asarray(value, dtype=float)
        return bool(np.any((v < self.plausible[0]) | (v > self.plausible[1])))

    def message(self, value, where: str = "") -> str:
        """Why ``value`` is refused, naming the parameter (and its TOML section when ``where`` is given)."""
        loc = f"{where}[{self.section}] {self.name}" if where else self.name
        try:
            v = float(np.asarray(value, dtype=float).reshape(-1)[0]) if np.size(value) else math.nan
        except OverflowError:  # a 400-digit integer
            return f"{loc}: a number of {len(str(abs(int(value))))} digits is far outside {self.rule} ({self.unit})"
        shown = repr(value) if isinstance(value, (int, float, str)) else f"{v:g}"  # not "array(-1.)"
        if not math.isfinite(v):
            return f"{loc} = {shown}: must be finite (NaN and inf are not allowed)"
        if self.integer and v > 0 and v != round(v):
            return f"{loc} = {shown}: a count must be a whole number"
        physical = (v >= self.low if self.low_inclusive else v > self.low) and \
            (v <= self.high if self.high_inclusive else v < self.high)
        if physical and self.computable is not None:
            lo, hi = self.computable
            return (f"{loc} = {shown}: outside the range the model can compute, {lo:g} to {hi:g} {self.unit}"
                    + (" (is a unit missing? e.g. GPa for Pa)" if v < lo else ""))
        return f"{loc} = {shown}: {self.rule} ({self.unit})"

    def check(self, value: Any, where: str = "") -> float:
        """Validate one scalar value; return it as a float or raise :class:`InputError` naming the input."""
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            loc = f"{where}[{self.section}] {self.name}" if where else self.name
            raise InputError(f"{loc} must be a number, not {type(value).__name__} {value!r}")
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
        if not bool(self.valid(v)):
            raise InputError(self.message(value, where))
        return v


def _spec(name, section, unit, default, doc, symbol, **kw) -> InputSpec:
    return InputSpec(name, section, unit, default, doc, symbol, **kw)


#: Every model input, in the order the tables and the TOML show them.
INPUTS: dict[str, InputSpec] = {s.name: s for s in (
    _spec("moving_mass_kg", "joint", "kg", 0.034, "mass of the moving joint half (breakaway test, Eq. 41)", "m_j", computable=(1e-9, 1e6), plausible=(0.0, 1e3)),
    _spec("cg_radius_m", "joint", "m", 0.0118, "rotation axis to the centre of gravity (Eq. 41)", "r_cg", computable=(1e-9, 1e3), plausible=(0.0, 10.0)),
    _spec("bearings", "bearing", "-", 2, "bearings in the set; each carries the full axial preload", "-",
          integer=True, computable=(1, 1000)),
    _spec("balls_per_bearing", "bearing", "-", 24, "balls in one bearing", "Z", integer=True, computable=(1, 10000)),
    _spec("ball_radius_m", "bearing", "m", 7.8e-4, "ball radius (Table 1 says diameter; it is the radius)", "r_b",
          plausible=(0.0, 0.1), computable=(1e-9, 10.0)),
    _spec("groove_radius_m", "bearing", "m", 8.6e-4, "race groove radius, both races; conformity c = r_g/r_b",
          "r_g", plausible=(0.0, 0.1), computable=(1e-9, 10.0)),
    _spec("inner_race_radius_m", "bearing", "m", 8.9e-3, "radius from the bearing axis to the inner contact",
          "R_i", plausible=(0.0, 1.0), computable=(1e-9, 1e3)),
    _spec("contact_angle_deg", "bearing", "deg", 15.0, "contact angle", "beta", low=0.0, high=90.0,
          fit_bounds=(0.1, 89.9), fit_scale=1.0),
    _spec("youngs_modulus_Pa", "material", "Pa", 200e9, "Young's modulus of balls and races", "E",
          plausible=(1e9, 1e12), computable=(1e3, 1e15)),
    _spec("poisson_ratio", "material", "-", 0.3, "Poisson's ratio of balls and races", "nu", low=-1.0, high=0.5),
    _spec("hysteresis_loss_factor", "material", "-", 5e-4, "material hysteresis loss fraction (0.05 %)", "alpha",
          low_inclusive=True, fit_bounds=(0.0, 0.2), fit_scale=1e-3, plausible=(0.0, 0.2), computable=(0.0, 1.0)),
    _spec("sliding_mu", "friction", "-", 0.3, "sliding friction coefficient in the slip bands", "mu",
          low_inclusive=True, fit_bounds=(0.0, 2.0), fit_scale=0.1, plausible=(0.0, 1.0), computable=(0.0, 1e3)),
    _spec("axial_preload_N", "load", "N", 110.0, "axial preload of each bearing of the pair", "F_a",
          fit_bounds=(1e-6, 1e9), fit_scale=10.0, computable=(1e-9, 1e9)),
    # optional: not in Table 1; absent unless given
    _spec("groove_radius_inner_m", "bearing", "m", None, "inner race groove radius where it differs from the outer "
          "(real bearings: f_i ~ 0.52 of the ball diameter); default groove_radius_m", "r_gi", plausible=(0.0, 0.1),
          computable=(1e-9, 10.0), fallback="groove_radius_m"),
    _spec("groove_radius_outer_m", "bearing", "m", None, "outer race groove radius where it differs from the inner "
          "(f_o ~ 0.53); default groove_radius_m", "r_go", plausible=(0.0, 0.1), computable=(1e-9, 10.0),
          fallback="groove_radius_m"),
    _spec("bearing_spacing_m", "bearing", "m", None, "axial distance between the ball-centre planes of the two "
          "bearings (moment stiffness of the pair); not given: no moment stiffness", "s", low_inclusive=True,
          plausible=(0.0, 1.0), computable=(0.0, 1e3)),
)}

#: The required inputs (Table 1 gives each): every evaluation needs all of them.
INPUT_KEYS = tuple(k for k, s in INPUTS.items() if not s.optional)
#: Inputs that may be given or left out (``default`` None).
OPTIONAL_KEYS = tuple(k for k, s in INPUTS.items() if s.optional)
TABLE1: dict[str, float] = {k: INPUTS[k].default for k in INPUT_KEYS}
TABLE1_NAME = "Precision revolute hinge (Table 1)"
INPUT_SECTIONS = ("joint", "bearing", "material", "friction", "load")
#: Inputs that ``fit --free`` and diagnose may fit: (bounds, typical scale).
FREE_INPUTS: dict[str, tuple[tuple[float, float], float]] = {
    k: (s.fit_bounds, s.fit_scale) for k, s in INPUTS.items() if s.fit_bounds is not None}

#: Measured breakaway angles lie in (0, 90] deg (Eq. 41 gives sin(theta) <= 1).
BREAKAWAY_RANGE_DEG = (0.0, 90.0)
#: The preload an input effect leaves when it takes the whole preload away (thermal_preload clamps to
#: it) [N]: the lowest computable preload. Points at or below it are flagged ``preload_lost``.
PRELOAD_FLOOR_N = 1e-9


def breakaway_angle_error(value: float) -> str | None:
    """Why a measured breakaway angle is impossible, or None. Eq. 41 needs 0 < theta <= 90 deg."""
    if not (math.isfinite(value) and BREAKAWAY_RANGE_DEG[0] < value <= BREAKAWAY_RANGE_DEG[1]):
        return f"{value:g} deg must lie in (0, 90]"
    return None


def unit_of(name: str) -> str:
    """The unit of an input, or the unit suffix of any other column name."""
    if name in INPUTS:
        return INPUTS[name].unit
    return name.rsplit("_", 1)[-1] if "_" in name else "-"


def given(values: Mapping[str, Any], key: str) -> bool:
    """True when ``values`` gives the input ``key`` (an optional input may be absent or None)."""
    return values.get(key) is not None


def resolved(values: Mapping[str, Any], key: str) -> Any:
    """The value of ``key`` in ``values``, or of its fallback when an optional input is absent (None if neither)."""
    if given(values, key):
        return values[key]
    fb = INPUTS[key].fallback
    return values.get(fb) if fb else None


def present_keys(*mappings: Mapping[str, Any]) -> tuple[str, ...]:
    """The required inputs plus the optional ones that any of ``mappings`` gives, in spec order."""
    return INPUT_KEYS + tuple(k for k in OPTIONAL_KEYS if any(given(m, k) for m in mappings))


#: The grooves whose radius must exceed the ball's (the optional ones only where given).
GROOVE_KEYS = ("groove_radius_m", "groove_radius_inner_m", "groove_radius_outer_m")


def _broken_grooves(values: Mapping[str, Any]):
    rb = np.asarray(values["ball_radius_m"], dtype=float)
    for key in GROOVE_KEYS:
        if given(values, key):
            with np.errstate(invalid="ignore"):
                yield key, ~(np.asarray(values[key], dtype=float) > rb)


def cross_rule_errors(values: Mapping[str, Any]) -> np.ndarray:
    """Elementwise rules that involve several inputs: every groove must be larger than the ball (c > 1).

    That is the total conformity ``B = (r_gi + r_go)/(2 r_b) - 1 > 0`` and more: each groove on its
    own (a groove smaller than the ball has no Hertz contact). Returns a boolean array, True where
    a rule is broken.
    """
    out = None
    for _, bad in _broken_grooves(values):
        out = bad if out is None else (out | bad)
    return out


def cross_rule_message(values: Mapping[str, Any], where: str = "") -> str:
    """Why the grooves are impossible, naming the first groove key that is not larger than the ball."""
    rb = float(np.asarray(values["ball_radius_m"]).reshape(-1)[0])
    key = next((k for k, bad in _broken_grooves(values) if np.any(bad)), "groove_radius_m")
    rg = float(np.asarray(values[key]).reshape(-1)[0])
    return (f"{where}[bearing] {key} = {rg:g} must exceed ball_radius_m = {rb:g} "
            f"(conformity r_g/r_b = {rg / rb:.4g} must be > 1: a groove not larger than the ball has no Hertz "
            f"contact, and the total conformity B = (r_gi + r_go)/(2 r_b) - 1 must be > 0)")


def pitch_radius(values: Mapping[str, Any]) -> np.ndarray:
    """Radius of the ball-centre (pitch) circle ``R_p = R_i + r_b cos(beta)`` [m] (the free contact angle).

    The inner contact lies ``r_b`` from the ball centre along the contact line, at ``beta`` to the
    radial plane (the same ``rho`` as :func:`bearingtrade.mechanics.stiffness.pair_stiffness`).
    """
    rb = np.asarray(values["ball_radius_m"], dtype=float)
    return np.asarray(values["inner_race_radius_m"], dtype=float) + rb * np.cos(
        np.deg2rad(np.asarray(values["contact_angle_deg"], dtype=float)))


def max_balls(values: Mapping[str, Any]) -> np.ndarray:
    """Most balls of radius ``r_b`` that fit, touching, around the pitch circle: ``floor(pi / asin(r_b/R_p))``.

    Each ball takes the angle ``2 asin(r_b/R_p)`` of the circle (the chord between neighbouring centres
    is at least ``2 r_b``), so ``Z`` balls need ``Z * 2 asin(r_b/R_p) <= 2 pi``. A real bearing keeps a
    cage bar between the balls and fills well under this; a full-complement bearing comes close to it.
    """
    rb = np.asarray(values["ball_radius_m"], dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = rb / pitch_radius(values)
        return np.where(ratio < 1, np.floor(np.pi / np.arcsin(np.clip(ratio, 1e-300, 1.0)) * (1 + 1e-12)), 0.0)


def ball_fit_errors(values: Mapping[str, Any]) -> np.ndarray:
    """Elementwise: True where the balls do not fit around the pitch circle (``Z > max_balls``)."""
    with np.errstate(invalid="ignore"):
        return ~(np.asarray(values["balls_per_bearing"], dtype=float) <= max_balls(values))


def ball_fit_message(values: Mapping[str, Any], where: str = "") -> str:
    """Why the balls cannot be built into the bearing: the count, the limit and the geometry behind it."""
    def first(key):
        return float(np.asarray(values[key], dtype=float).reshape(-1)[0])
    z, rb = first("balls_per_bearing"), first("ball_radius_m")
    rp = float(np.asarray(pitch_radius(values)).reshape(-1)[0])
    zmax = int(np.asarray(max_balls(values)).reshape(-1)[0])
    return (f"{where}[bearing] balls_per_bearing = {z:g} balls of radius {rb:g} m do not fit around the pitch circle "
            f"of radius {rp:.4g} m (R_p = inner_race_radius_m + ball_radius_m*cos(contact_angle)): Z balls need "
            f"Z * 2*asin(r_b/R_p) <= 2*pi, so at most {zmax} fit, touching")


#: Lengths that a unit slip (millimetres given as metres) would put far above any precision bearing's.
LENGTH_KEYS = ("ball_radius_m", "groove_radius_m", "groove_radius_inner_m", "groove_radius_outer_m",
               "inner_race_radius_m", "bearing_spacing_m", "cg_radius_m")


def unit_slip_lengths(values: Mapping[str, Any], where: str = "") -> str | None:
    """"check the unit" for each length above its plausible range (mm given as m), or None.

    Said *before* any derived-geometry error (a groove smaller than the ball, balls that do not
    fit), which a length 1000 times too large would otherwise cause and which would name the wrong
    problem.
    """
    bad = []
    for key in LENGTH_KEYS:
        spec = INPUTS[key]
        if not given(values, key) or spec.plausible is None:
            continue
        v = float(np.max(np.asarray(values[key], dtype=float)))
        if v > spec.plausible[1]:
            bad.append(f"[{spec.section}] {key} = {v:g} m is above the {spec.plausible[1]:g} m of any precision "
                       f"bearing: check the unit ({v:g} mm would be {v * 1e-3:g} m)")
    return where + "; ".join(bad) if bad else None


def geometry_error(values: Mapping[str, Any], where: str = "") -> str | None:
    """Why a geometry cannot be built, or None: "check the unit" first, then grooves, then the ball count.

    Parameters
    ----------
    values : mapping
        Scalar inputs (a joint's).
    where : str
        Message prefix (the file).
    """
    grooves = bool(np.any(cross_rule_errors(values)))
    balls = bool(np.any(ball_fit_errors(values)))
    if not (grooves or balls):
        return None
    slip = unit_slip_lengths(values, where)
    if slip:
        return slip + "; as given, " + (cross_rule_message(values) if grooves else ball_fit_message(values))
    return cross_rule_message(values, where) if grooves else ball_fit_message(values, where)


def validate(values: Mapping[str, Any]) -> np.ndarray | None:
    """Check every input against its spec, as pvlib does.

    A scalar out of its domain raises :class:`~bearingtrade.errors.InputError` naming the input;
    out-of-domain elements of an array input are returned as a boolean mask (True = invalid), so
    that the caller can set those points to NaN instead of refusing the whole array. Returns None
    when every element is valid.
    """
    bad = None
    for key, spec in INPUTS.items():
        if spec.optional and not given(values, key):
            continue
        v = np.asarray(values[key], dtype=float)
        ok = spec.valid(v)
        if ok.all():
            continue
        if v.ndim == 0:
            raise InputError(spec.message(values[key]))
        bad = ~ok if bad is None else (bad | ~ok)
    cross = cross_rule_errors(values)
    if cross.any():
        if cross.ndim == 0:
            raise InputError(cross_rule_message(values))
        bad = cross if bad is None else (bad | cross)
    return bad


def implausible_warnings(values: Mapping[str, Any]) -> list[str]:
    """Legal inputs outside the range real bearings use: mu > 1, a modulus outside 1e9-1e12 Pa, a ball over 0.1 m."""
    out = []
    for key, spec in INPUTS.items():
        if values.get(key) is not None and spec.implausible(values[key]):
            v = np.asarray(values[key], dtype=float).reshape(-1)
            bad = v[(v < spec.plausible[0]) | (v > spec.plausible[1])]
            out.append(f"{key} = {bad[0]:g} {spec.unit} is outside the usual range [{spec.plausible[0]:g}, "
                       f"{spec.plausible[1]:g}] {spec.unit} of precision bearings: check its value and unit")
    if values.get("groove_radius_inner_m") is not None and values.get("groove_radius_outer_m") is not None:
        out.append("groove_radius_m is not used: groove_radius_inner_m and groove_radius_outer_m are both given")
    return out


def unit_slip_hint(values: Mapping[str, Any]) -> str:
    """A guess at the unit slip behind an impossible contact ('' when none is evident)."""
    def first(key):
        return float(np.asarray(values[key], dtype=float).reshape(-1)[0])
    hints = []
    e = first("youngs_modulus_Pa")
    if e < 1e6:
        scale = "GPa" if e < 1e3 or 10 < e < 1e4 else "MPa"
        hints.append(f"youngs_modulus_Pa = {e:g} looks like {scale}: give it in Pa (e.g. 200e9)")
    radii = [k for k in ("ball_radius_m", "groove_radius_m", "inner_race_radius_m") if first(k) > 0.05]
    if radii:
        hints.append(f"{', '.join(radii)} look like millimetres: give them in metres")
    if first("axial_preload_N") > 1e5:
        hints.append(f"axial_preload_N = {first('axial_preload_N'):g} N is very large")
    return "; ".join(hints)
