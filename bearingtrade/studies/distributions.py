"""Input distributions for uncertainty and sensitivity studies, parsed from plain values.

One ``[uncertainty]`` value (as :mod:`tomllib` gives it) becomes one :class:`Distribution`:

=========================================  ====================================================
value                                      distribution
=========================================  ====================================================
``"10%"``                                  uniform on nominal +/- 10 % of abs(nominal)
``0.5``                                    uniform on nominal +/- 0.5 (in the key's unit)
``{dist="normal", sd=X}``                  normal, mean = nominal (or ``mean``); X or "X%"
``{dist="uniform", low=a, high=b}``        uniform on [a, b]
``{dist="uniform", half_width=X}``         uniform on nominal +/- X; X or "X%"
``{dist="triangular", low, mode, high}``   triangular; ``mode`` defaults to the nominal
``{dist="lognormal", sigma_log=s}``        lognormal, median = nominal (or ``median``), sd of
                                           ln x = s; or ``gsd=g`` (s = ln g, g > 1), or
                                           ``cv="X%"`` (s = sqrt(ln(1 + cv^2)))
=========================================  ====================================================

Any table form also takes ``min`` and ``max`` (closed bounds of the user's own), which are
intersected with the input's valid range.

**Today's two forms** (a percentage and a bare number) are half-widths of a tolerance band.
As a distribution they mean *uniform over the band*: the GUM's rectangular distribution for a
quantity known only to lie within bounds (JCGM 100:2008, section 4.3.7), sd = h/sqrt(3). The
half-width stays available (:attr:`Distribution.half_width`, :meth:`Distribution.band`) so the
worst-case and root-sum-square bands are computed from it as before. A zero half-width is a
fixed value.

**Truncation.** Every distribution is truncated to the valid range of its input, given as
``(low, high, low_inclusive, high_inclusive)``: preload (0, inf), contact angle (0, 90), mu
[0, inf). Draws come from the inverse CDF of the truncated distribution,
``x = F^-1(F(L) + u (F(H) - F(L)))``, evaluated from the smaller tail for precision (a normal
cut at both ends keeps its shape inside). The mass cut below and above is reported per input
(:attr:`Distribution.truncation`). A band that crosses the valid range is truncated the same way
and says so. A distribution with less than :data:`MIN_KEPT_MASS` of its probability inside the
range is an error. A draw that lands on an open bound by rounding is moved to the next float
inside.

**Correlated parameters.** Fitted effect parameters with standard errors and a correlation or
covariance matrix become one :class:`CorrelatedNormal` (multivariate normal through a Cholesky
factor), truncated to the parameters' bounds by rejection (see :class:`CorrelatedNormal`).

All errors are :class:`bearingtrade.errors.ConfigError` and name the key.

References
----------
JCGM 100:2008, *Evaluation of measurement data: Guide to the expression of uncertainty in
measurement* (GUM), sections 4.3.7-4.3.9 (rectangular and triangular distributions).
Johnson, Kotz and Balakrishnan, *Continuous Univariate Distributions*, vol. 1, 2nd ed., Wiley
1994, ch. 13 (normal, truncated normal) and ch. 14 (lognormal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ConfigError, config_number, did_you_mean

INF = math.inf

#: Below this probability inside the valid range a distribution is "entirely outside" (an error).
MIN_KEPT_MASS = 1e-9

#: The distribution names a table form may give as ``dist``.
DISTRIBUTIONS = ("normal", "uniform", "triangular", "lognormal")

_KEYS = {
    "normal": ("dist", "sd", "mean", "min", "max"),
    "uniform": ("dist", "low", "high", "half_width", "min", "max"),
    "triangular": ("dist", "low", "mode", "high", "min", "max"),
    "lognormal": ("dist", "median", "sigma_log", "gsd", "cv", "min", "max"),
}

# Uniform numbers strictly inside (0, 1): ndtri(0) = -inf must never be evaluated.
_U_TINY = 2.0 ** -53


@dataclass(frozen=True)
class ValidRange:
    """The values an input may take: ``low``/``high`` [the input's unit] and whether each end is included."""

    low: float = -INF
    high: float = INF
    low_inclusive: bool = True
    high_inclusive: bool = True

    @classmethod
    def of(cls, value: "ValidRange | Sequence | None") -> "ValidRange":
        """Coerce ``None``, a :class:`ValidRange` or a tuple ``(low, high[, low_inc, high_inc])``."""
        if value is None:
            return cls()
        if isinstance(value, ValidRange):
            return value
        v = tuple(value)
        if len(v) == 2:
            return cls(float(v[0]), float(v[1]))
        if len(v) == 4:
            return cls(float(v[0]), float(v[1]), bool(v[2]), bool(v[3]))
        raise ValueError(f"valid range must be (low, high) or (low, high, low_inclusive, high_inclusive), "
                         f"not {value!r}")

    def contains(self, x: ArrayLike) -> np.ndarray:
        """Boolean mask of the values inside the range."""
        x = np.asarray(x, dtype=float)
        lo = x >= self.low if self.low_inclusive else x > self.low
        hi = x <= self.high if self.high_inclusive else x < self.high
        return lo & hi

    def clip(self, x: np.ndarray) -> np.ndarray:
        """Clip into the range; an open end clips to the next float inside it."""
        lo = self.low if self.low_inclusive else np.nextafter(self.low, INF)
        hi = self.high if self.high_inclusive else np.nextafter(self.high, -INF)
        return np.clip(x, lo, hi)

    def text(self) -> str:
        """Interval notation, e.g. ``(0, 90)`` or ``[0, inf)``."""
        return f"{'[' if self.low_inclusive else '('}{self.low:g}, {self.high:g}{']' if self.high_inclusive else ')'}"


#: Valid ranges of the config's input rules (the rule names of ``bearingtrade.config.INPUT_SPEC``).
def input_range(name: str) -> ValidRange:
    """The valid range of a model input, from its spec (:data:`bearingtrade.spec.INPUTS`).

    Counts (balls, bearings) have no continuous distribution and are refused.
    """
    from ..errors import ConfigError
    from ..spec import INPUTS
    spec = INPUTS[name]
    if spec.integer:
        raise ConfigError(f"[uncertainty] {name}: a count has no continuous distribution; leave it out of "
                          f"[uncertainty] (it stays at its value)")
    lo, hi, lo_inc, hi_inc = spec.low, spec.high, spec.low_inclusive, spec.high_inclusive
    if spec.computable is not None:  # the largest magnitude the model computes with (spec.valid refuses beyond)
        c_hi = spec.computable[1]
        if hi > c_hi:
            hi, hi_inc = c_hi, True
        if lo < -c_hi:
            lo, lo_inc = -c_hi, True
    return ValidRange(lo, hi, lo_inc, hi_inc)


#: Valid range of a temperature in degrees Celsius (above absolute zero).
TEMPERATURE_RANGE_C = ValidRange(-273.15, INF, False, False)


# ----------------------------------------------------------------------------- parsing helpers

def _suggest(name: str, valid: Sequence[str]) -> str:
    """A close valid name (a looser match than the joint sections'), else all of them."""
    return did_you_mean(name, valid, cutoff=0.4)


def _percent(loc: str, text: str) -> float:
    s = text.strip()
    if not s.endswith("%"):
        raise ConfigError(f"{loc} = {text!r}: give a percentage like \"10%\" or a number")
    try:
        v = float(s[:-1])
    except ValueError:
        raise ConfigError(f"{loc} = {text!r}: not a percentage") from None
    if not math.isfinite(v):
        raise ConfigError(f"{loc} = {text!r}: must be a finite percentage")
    return v / 100.0


def _amount(loc: str, value: Any, nominal: float | None) -> float:
    """An absolute amount, or ``"X%"`` of abs(nominal)."""
    if isinstance(value, str):
        frac = _percent(loc, value)
        if nominal is None:
            raise ConfigError(f"{loc} = {value!r}: a percentage needs a nominal value; give an absolute amount")
        if nominal == 0:
            raise ConfigError(f"{loc} = {value!r}: a percentage of a zero nominal is zero; give an absolute amount")
        return frac * abs(nominal)
    return config_number(loc, value)


# ----------------------------------------------------------------------------- distributions

@dataclass(frozen=True)
class Distribution:
    """One input's distribution, truncated to its valid range.

    Attributes
    ----------
    name : the input key (``axial_preload_N``...)
    kind : ``"uniform"``, ``"normal"``, ``"triangular"``, ``"lognormal"`` or ``"fixed"``
    params : the untruncated distribution's parameters [the input's unit; ``sigma_log`` in ln units]
    nominal : the nominal value [the input's unit], or None when none was given
    valid : the valid range it is truncated to (after any ``min``/``max``)
    half_width : the +/- half-width of today's band forms [the input's unit], else None
    source : the value it was parsed from, for the report
    """

    name: str
    kind: str
    params: Mapping[str, float]
    nominal: float | None = None
    valid: ValidRange = field(default_factory=ValidRange)
    half_width: float | None = None
    source: Any = None

    def __post_init__(self) -> None:
        lo, hi = self._support()
        L, H = max(lo, self.valid.low), min(hi, self.valid.high)
        below = float(self._cdf(np.array(self.valid.low))) if self.valid.low > lo else 0.0
        above = float(self._sf(np.array(self.valid.high))) if self.valid.high < hi else 0.0
        object.__setattr__(self, "_below", below)
        object.__setattr__(self, "_above", above)
        object.__setattr__(self, "_range", (L, H))
        c_lo = L if (self.valid.low_inclusive or L > self.valid.low) else float(np.nextafter(L, INF))
        c_hi = H if (self.valid.high_inclusive or H < self.valid.high) else float(np.nextafter(H, -INF))
        object.__setattr__(self, "_clip", (c_lo, c_hi))

    # ---- the untruncated distribution (vectorised)
    def _support(self) -> tuple[float, float]:
        p = self.params
        if self.kind == "uniform":
            return p["low"], p["high"]
        if self.kind == "triangular":
            return p["low"], p["high"]
        if self.kind == "lognormal":
            return 0.0, INF
        if self.kind == "fixed":
            return p["value"], p["value"]
        return -INF, INF

    def _cdf(self, x: np.ndarray) -> np.ndarray:
        from scipy.special import ndtr
        p, k = self.params, self.kind
        if k == "normal":
            return ndtr((x - p["mean"]) / p["sd"])
        if k == "lognormal":
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.where(x > 0, ndtr(np.log(np.maximum(x, 1e-300) / p["median"]) / p["sigma_log"]), 0.0)
        if k == "uniform":
            return np.clip((x - p["low"]) / (p["high"] - p["low"]), 0.0, 1.0)
        if k == "triangular":
            a, c, b = p["low"], p["mode"], p["high"]
            xc = np.clip(x, a, b)
            left = (xc - a) ** 2 / ((b - a) * (c - a)) if c > a else np.zeros_like(xc)
            right = 1.0 - (b - xc) ** 2 / ((b - a) * (b - c)) if b > c else np.ones_like(xc)
            return np.where(xc <= c, left, right)
        return np.where(x >= p["value"], 1.0, 0.0)

    def _sf(self, x: np.ndarray) -> np.ndarray:
        from scipy.special import ndtr
        p, k = self.params, self.kind
        if k == "normal":
            return ndtr(-(x - p["mean"]) / p["sd"])
        if k == "lognormal":
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.where(x > 0, ndtr(-np.log(np.maximum(x, 1e-300) / p["median"]) / p["sigma_log"]), 1.0)
        return 1.0 - self._cdf(x)

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        from scipy.special import ndtri
        p, k = self.params, self.kind
        if k == "normal":
            return p["mean"] + p["sd"] * ndtri(q)
        if k == "lognormal":
            return p["median"] * np.exp(p["sigma_log"] * ndtri(q))
        if k == "uniform":
            return p["low"] + q * (p["high"] - p["low"])
        if k == "triangular":
            a, c, b = p["low"], p["mode"], p["high"]
            f = (c - a) / (b - a)
            return np.where(q < f, a + np.sqrt(q * (b - a) * (c - a)), b - np.sqrt((1.0 - q) * (b - a) * (b - c)))
        return np.full_like(q, p["value"])

    def _isf(self, s: np.ndarray) -> np.ndarray:
        from scipy.special import ndtri
        p, k = self.params, self.kind
        if k == "normal":
            return p["mean"] - p["sd"] * ndtri(s)
        if k == "lognormal":
            return p["median"] * np.exp(-p["sigma_log"] * ndtri(s))
        return self._ppf(1.0 - s)

    # ---- the truncated distribution
    @property
    def kept_mass(self) -> float:
        """Probability of the untruncated distribution inside the valid range [-]."""
        return max(0.0, 1.0 - self._below - self._above)

    @property
    def truncation(self) -> dict[str, Any]:
        """Mass cut below and above the valid range [-], and a sentence saying so (empty if none)."""
        return {"below": self._below, "above": self._above, "kept": self.kept_mass, "text": self._truncation_text()}

    def _truncation_text(self) -> str:
        parts = []
        what = "band" if self.half_width is not None else self.kind
        for mass, side, bound in ((self._below, "below", self.valid.low), (self._above, "above", self.valid.high)):
            if mass > MIN_KEPT_MASS:
                parts.append(f"{_pct(mass)} of the {what} lies {side} {bound:g} and was cut")
        lo, hi = self._support()
        for bound, inc, edge, side in ((self.valid.low, self.valid.low_inclusive, lo, "lower"),
                                       (self.valid.high, self.valid.high_inclusive, hi, "upper")):
            if edge == bound and not inc and self.kind in ("uniform", "triangular"):
                parts.append(f"its {side} end {bound:g} is outside the open range, so draws and band stop just "
                             f"inside it")
        if not parts:
            return ""
        lead = ""
        if self.half_width is not None and self.nominal is not None:
            lead = (f"the band {self.nominal:g} +/- {self.half_width:g} crosses the valid range "
                    f"{self.valid.text()}: ")
        return f"{self.name}: {lead}{' and '.join(parts)}"

    @property
    def ndim(self) -> int:
        return 1

    @property
    def names(self) -> tuple[str, ...]:
        return (self.name,)

    def ppf(self, q: ArrayLike) -> np.ndarray:
        """Inverse CDF of the truncated distribution [the input's unit].

        Parameters
        ----------
        q : probabilities in [0, 1] [-]; clipped to [2^-53, 1 - 2^-53] so no draw is infinite.

        Notes
        -----
        ``F^-1(F(L) + q (F(H) - F(L)))``, evaluated through the survival function when the upper
        tail is the smaller one so that q near 1 keeps its precision.
        """
        q = np.clip(np.asarray(q, dtype=float), _U_TINY, 1.0 - _U_TINY)
        kept = self.kept_mass
        lower = q * kept + self._below if self._below else (q if kept == 1.0 else q * kept)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.asarray(self._ppf(lower), dtype=float)
            # the upper tail from the survival function, where 1 - lower has lost digits
            upper = self._above + (1.0 - q) * kept
            sel = upper < 1e-3
            if np.any(sel):
                x = np.array(x, copy=True)
                x[sel] = self._isf(upper[sel])
        return np.clip(x, *self._clip)

    def cdf(self, x: ArrayLike) -> np.ndarray:
        """CDF of the truncated distribution [-] at ``x`` [the input's unit]."""
        x = np.asarray(x, dtype=float)
        c = (self._cdf(x) - self._below) / self.kept_mass
        return np.clip(c, 0.0, 1.0)

    def transform(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Map uniform numbers ``u`` of shape (n, 1) to draws {name: (n,)} [the input's unit]."""
        return {self.name: self.ppf(np.asarray(u)[:, 0])}

    def inside(self, values: Mapping[str, np.ndarray]) -> np.ndarray | None:
        """Rejection mask (None: every draw of an inverse-CDF transform is valid)."""
        return None

    def mean(self) -> float:
        """Mean of the truncated distribution [the input's unit]."""
        return self._moments()[0]

    def sd(self) -> float:
        """Standard deviation of the truncated distribution [the input's unit]."""
        return self._moments()[1]

    def _moments(self) -> tuple[float, float]:
        p, k = self.params, self.kind
        if self._below + self._above <= 1e-14:
            if k == "normal":
                return p["mean"], p["sd"]
            if k == "uniform":
                return 0.5 * (p["low"] + p["high"]), (p["high"] - p["low"]) / math.sqrt(12.0)
            if k == "triangular":
                a, c, b = p["low"], p["mode"], p["high"]
                return (a + b + c) / 3.0, math.sqrt((a * a + b * b + c * c - a * b - a * c - b * c) / 18.0)
            if k == "lognormal":
                s2 = p["sigma_log"] ** 2
                m = p["median"] * math.exp(0.5 * s2)
                return m, m * math.sqrt(math.expm1(s2))
            return p["value"], 0.0
        # truncated: integrate the quantile function, E[g(X)] = int_0^1 g(ppf(q)) dq
        from scipy.integrate import quad
        m = quad(lambda q: float(self.ppf(q)), 0.0, 1.0, limit=200)[0]
        v = quad(lambda q: (float(self.ppf(q)) - m) ** 2, 0.0, 1.0, limit=200)[0]
        return m, math.sqrt(max(v, 0.0))

    def interval(self, low_q: float = 0.05, high_q: float = 0.95) -> tuple[float, float]:
        """The ``low_q`` and ``high_q`` quantiles of the truncated distribution [the input's unit]."""
        lo, hi = self.ppf(np.array([low_q, high_q]))
        return float(lo), float(hi)

    def band(self) -> tuple[float, float]:
        """Worst-case band limits [the input's unit]: nominal +/- half-width, truncated to the valid range.

        For a form without a half-width the band is the ends of a bounded distribution (a
        uniform or triangular table, a condition range) and the 0.135 % and 99.865 % quantiles
        of an unbounded one (+/- 3 sd of a normal), each truncated to the valid range. Open ends
        of the valid range are moved to the next float inside.
        """
        if self.half_width is not None and self.nominal is not None:
            lo, hi = self.nominal - self.half_width, self.nominal + self.half_width
            return float(self.valid.clip(np.array(lo))), float(self.valid.clip(np.array(hi)))
        if self.kind in ("uniform", "triangular"):
            lo, hi = self._range
            return float(self.valid.clip(np.array(lo))), float(self.valid.clip(np.array(hi)))
        return self.interval(0.00135, 0.99865)

    def describe(self, truncated: bool = True) -> str:
        """A one-line description (units are those of the key), with the truncation unless ``truncated=False``."""
        p = self.params
        body = {
            "uniform": lambda: f"uniform on [{p['low']:g}, {p['high']:g}]",
            "normal": lambda: f"normal(mean {p['mean']:g}, sd {p['sd']:g})",
            "triangular": lambda: f"triangular({p['low']:g}, mode {p['mode']:g}, {p['high']:g})",
            "lognormal": lambda: f"lognormal(median {p['median']:g}, sigma_log {p['sigma_log']:g})",
            "fixed": lambda: f"fixed at {p['value']:g}",
        }[self.kind]()
        cut = self._below + self._above
        return body + (f", truncated to {self.valid.text()} ({_pct(cut)} cut)" if truncated and cut > MIN_KEPT_MASS
                       else "")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (finite numbers only)."""
        mean, sd = self._moments()
        return {"name": self.name, "kind": self.kind, "params": dict(self.params), "nominal": self.nominal,
                "half_width": self.half_width, "valid": self.valid.text(), "mean": mean, "sd": sd,
                "truncation": self.truncation, "text": self.describe()}


def _pct(mass: float) -> str:
    return f"{100.0 * mass:.2g} %"


def _finish(dist: Distribution, loc: str) -> Distribution:
    if dist.kept_mass < MIN_KEPT_MASS:
        raise ConfigError(f"{loc}: {dist.describe(truncated=False)} lies entirely outside the valid range "
                          f"{dist.valid.text()} (a share {dist.kept_mass:.3g} of it inside); check the value and "
                          f"its unit")
    return dist


def fixed(name: str, value: float, source: Any = None) -> Distribution:
    """A fixed value: a zero half-width, every draw equal to it.

    Parameters
    ----------
    name : the input key
    value : the value [the input's unit]
    source : the value it was parsed from (``"0%"``, ``0``), kept so the TOML round-trips

    Returns
    -------
    :class:`Distribution` of kind ``"fixed"``.
    """
    return Distribution(name, "fixed", {"value": float(value)}, nominal=float(value), half_width=0.0, source=source)


def uniform(name: str, low: float, high: float, valid=None, nominal: float | None = None,
            half_width: float | None = None) -> Distribution:
    """Uniform distribution, truncated to the valid range.

    Parameters
    ----------
    name : the input key
    low, high : the ends [the input's unit], low < high
    valid : the valid range ``(low, high[, low_inclusive, high_inclusive])`` (default: all reals)
    nominal : the nominal value [the input's unit], for the report
    half_width : set for a +/- band form [the input's unit]

    Returns
    -------
    :class:`Distribution`

    References
    ----------
    JCGM 100:2008 (GUM), section 4.3.7: the rectangular distribution, sd = (high - low)/sqrt(12).
    """
    return _finish(Distribution(name, "uniform", {"low": float(low), "high": float(high)}, nominal,
                                ValidRange.of(valid), half_width), name)


def normal(name: str, mean: float, sd: float, valid=None) -> Distribution:
    """Normal distribution, truncated to the valid range.

    Parameters
    ----------
    name : the input key
    mean : its mean before truncation [the input's unit]
    sd : its standard deviation before truncation [the input's unit], > 0
    valid : the valid range ``(low, high[, low_inclusive, high_inclusive])`` (default: all reals)

    Returns
    -------
    :class:`Distribution`

    References
    ----------
    Johnson, Kotz and Balakrishnan (1994), vol. 1, ch. 13 (the truncated normal).
    """
    return _finish(Distribution(name, "normal", {"mean": float(mean), "sd": float(sd)}, float(mean),
                                ValidRange.of(valid)), name)


def parse_distribution(key: str, value: Any, nominal: float | None, valid=None, where: str = "",
                       section: str = "uncertainty") -> Distribution:
    """Parse one ``[uncertainty]`` value into a truncated :class:`Distribution`.

    Parameters
    ----------
    key : the input name, used in every message
    value : ``"10%"``, a number (half-width), or a table with ``dist`` (see the module docstring)
    nominal : the input's nominal value [the input's unit]; None where there is none (a
        condition range), then the table must give its own centre
    valid : the input's valid range, ``(low, high, low_inclusive, high_inclusive)``
    where : prefix for messages (the file name and ": ")
    section : the TOML section named in messages

    Returns
    -------
    :class:`Distribution`

    Raises
    ------
    ConfigError
        unknown distribution or key (with the nearest valid name), sd <= 0, low >= high, mode
        outside [low, high], NaN or inf, or a distribution entirely outside the valid range.
    """
    loc = f"{where}[{section}] {key}"
    rng = ValidRange.of(valid)
    if isinstance(value, (str, int, float)) and not isinstance(value, bool):
        if nominal is None:
            raise ConfigError(f"{loc} = {value!r}: a +/- half-width needs a nominal value; give a table like "
                              f"{{dist = \"uniform\", low = ..., high = ...}}")
        h = _amount(loc, value, nominal) if isinstance(value, str) else config_number(loc, value)
        if h < 0:
            raise ConfigError(f"{loc} = {value!r}: a half-width must be >= 0")
        if h == 0:
            return fixed(key, nominal, value)
        return _finish(Distribution(key, "uniform", {"low": nominal - h, "high": nominal + h}, nominal, rng, h, value),
                       loc)
    if isinstance(value, list) and section != "uncertainty":
        return parse_condition_range(key, value, valid, where, section)
    if not isinstance(value, Mapping):
        raise ConfigError(f"{loc} = {value!r}: give a percentage like \"10%\", a half-width, or a table like "
                          f"{{dist = \"normal\", sd = \"5%\"}}")
    if "dist" not in value:
        raise ConfigError(f"{loc}: the table needs dist = one of {', '.join(DISTRIBUTIONS)}")
    kind = value["dist"]
    if not isinstance(kind, str) or kind not in DISTRIBUTIONS:
        raise ConfigError(f"{loc} dist = {kind!r}: unknown distribution{_suggest(str(kind), DISTRIBUTIONS)}")
    for k in value:
        if k not in _KEYS[kind]:
            raise ConfigError(f"{loc} {k}: unknown key for a {kind} distribution{_suggest(k, _KEYS[kind][1:])}")
    sub = lambda k: f"{loc} {k}"  # noqa: E731
    rng = _user_bounds(loc, value, rng)

    if kind == "normal":
        if "sd" not in value:
            raise ConfigError(f"{loc}: a normal needs sd (absolute or \"X%\" of the nominal)")
        mean = config_number(sub("mean"), value["mean"]) if "mean" in value else _need_nominal(loc, nominal, "mean")
        sd = _amount(sub("sd"), value["sd"], nominal if nominal is not None else mean)
        if sd <= 0:
            raise ConfigError(f"{sub('sd')} = {value['sd']!r}: must be > 0")
        return _finish(Distribution(key, "normal", {"mean": mean, "sd": sd}, nominal, rng, None, dict(value)), loc)

    if kind == "uniform":
        has_lh = "low" in value or "high" in value
        if has_lh and "half_width" in value:
            raise ConfigError(f"{loc}: give either low and high or half_width, not both")
        if "half_width" in value:
            centre = _need_nominal(loc, nominal, "low and high")
            h = _amount(sub("half_width"), value["half_width"], centre)
            if h <= 0:
                raise ConfigError(f"{sub('half_width')} = {value['half_width']!r}: must be > 0")
            low, high = centre - h, centre + h
        else:
            if "low" not in value or "high" not in value:
                raise ConfigError(f"{loc}: a uniform needs low and high (or half_width)")
            low, high = config_number(sub("low"), value["low"]), config_number(sub("high"), value["high"])
            _ordered(loc, low, high)
        return _finish(Distribution(key, "uniform", {"low": low, "high": high}, nominal, rng, None, dict(value)), loc)

    if kind == "triangular":
        if "low" not in value or "high" not in value:
            raise ConfigError(f"{loc}: a triangular needs low and high (and mode, default the nominal)")
        low, high = config_number(sub("low"), value["low"]), config_number(sub("high"), value["high"])
        _ordered(loc, low, high)
        mode = config_number(sub("mode"), value["mode"]) if "mode" in value else \
            (nominal if nominal is not None else 0.5 * (low + high))
        if not low <= mode <= high:
            raise ConfigError(f"{sub('mode')} = {mode:g}: must lie in [low, high] = [{low:g}, {high:g}]")
        return _finish(Distribution(key, "triangular", {"low": low, "mode": mode, "high": high}, nominal, rng, None,
                                    dict(value)), loc)

    # lognormal
    median = (config_number(sub("median"), value["median"]) if "median" in value
              else _need_nominal(loc, nominal, "median"))
    if median <= 0:
        raise ConfigError(f"{loc}: a lognormal needs a median > 0 (got {median:g}); its values are positive")
    given = [k for k in ("sigma_log", "gsd", "cv") if k in value]
    if len(given) != 1:
        raise ConfigError(f"{loc}: a lognormal needs exactly one of sigma_log, gsd or cv (got "
                          f"{', '.join(given) or 'none'})")
    k = given[0]
    if k == "sigma_log":
        s = config_number(sub(k), value[k])
        if s <= 0:
            raise ConfigError(f"{sub(k)} = {value[k]!r}: must be > 0")
    elif k == "gsd":
        g = config_number(sub(k), value[k])
        if g <= 1:
            raise ConfigError(f"{sub(k)} = {value[k]!r}: the geometric sd must be > 1")
        s = math.log(g)
    else:
        cv = _percent(sub(k), value[k]) if isinstance(value[k], str) else config_number(sub(k), value[k])
        if cv <= 0:
            raise ConfigError(f"{sub(k)} = {value[k]!r}: must be > 0")
        s = math.sqrt(math.log1p(cv * cv))
    if s > MAX_SIGMA_LOG:
        raise ConfigError(f"{sub(k)} = {value[k]!r}: a lognormal this wide (sigma_log = {s:.3g}) is no tolerance; "
                          f"the widest accepted is sigma_log = {MAX_SIGMA_LOG:g} (gsd = {math.exp(MAX_SIGMA_LOG):.3g}, "
                          f"cv = {100 * math.sqrt(math.expm1(MAX_SIGMA_LOG ** 2)):.3g} %, a factor "
                          f"{math.exp(3 * MAX_SIGMA_LOG):.3g} at 3 sd)")
    return _finish(Distribution(key, "lognormal", {"median": median, "sigma_log": s}, nominal, rng, None,
                                dict(value)), loc)


#: Widest lognormal accepted [ln units]: 3 sd either way already span a factor e^9 = 8100.
MAX_SIGMA_LOG = 3.0


def parse_condition_range(key: str, value: Any, valid=None, where: str = "", section: str = "conditions") -> Distribution:
    """A condition range: ``[low, high]`` (uniform), a number (fixed), or a distribution table.

    Parameters
    ----------
    key : the condition name (``temperature_C``...)
    value : ``[low, high]`` [the condition's unit], a number, or a table as in
        :func:`parse_distribution` that gives its own centre (``mean``, ``median``, ``low``/``high``)
    valid : the condition's valid range (:data:`TEMPERATURE_RANGE_C` for a temperature)

    Returns
    -------
    :class:`Distribution` whose nominal is the midpoint (a range) or the value (a number).
    """
    loc = f"{where}[{section}] {key}"
    if isinstance(value, list):
        if len(value) != 2:
            raise ConfigError(f"{loc} = {value!r}: a range is [low, high]")
        low, high = config_number(f"{loc}[0]", value[0]), config_number(f"{loc}[1]", value[1])
        _ordered(loc, low, high)
        return _finish(Distribution(key, "uniform", {"low": low, "high": high}, 0.5 * (low + high),
                                    ValidRange.of(valid), None, value), loc)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = config_number(loc, value)
        if not ValidRange.of(valid).contains(v):
            raise ConfigError(f"{loc} = {v:g}: outside the valid range {ValidRange.of(valid).text()}")
        return fixed(key, v)
    if isinstance(value, Mapping):
        return parse_distribution(key, value, None, valid, where, section)
    raise ConfigError(f"{loc} = {value!r}: give a number, a range [low, high], or a distribution table")


def _need_nominal(loc: str, nominal: float | None, what: str) -> float:
    if nominal is None:
        raise ConfigError(f"{loc}: there is no nominal value here; give {what} in the table")
    return nominal


def _ordered(loc: str, low: float, high: float) -> None:
    if low > high:
        raise ConfigError(f"{loc}: low = {low:g} > high = {high:g}; swap them")
    if low == high:
        raise ConfigError(f"{loc}: low = high = {low:g} is a fixed value, not a distribution; give a width")


def _user_bounds(loc: str, value: Mapping, rng: ValidRange) -> ValidRange:
    if "min" not in value and "max" not in value:
        return rng
    lo = config_number(f"{loc} min", value["min"]) if "min" in value else -INF
    hi = config_number(f"{loc} max", value["max"]) if "max" in value else INF
    if lo >= hi:
        raise ConfigError(f"{loc}: min = {lo:g} must be < max = {hi:g}")
    new_lo, lo_inc = (lo, True) if lo > rng.low else (rng.low, rng.low_inclusive)
    new_hi, hi_inc = (hi, True) if hi < rng.high else (rng.high, rng.high_inclusive)
    if new_lo >= new_hi:
        raise ConfigError(f"{loc}: min/max [{lo:g}, {hi:g}] do not overlap the valid range {rng.text()}")
    return ValidRange(new_lo, new_hi, lo_inc, hi_inc)


# ----------------------------------------------------------------------------- correlated parameters

@dataclass(frozen=True)
class CorrelatedNormal:
    """Correlated parameters: a multivariate normal, truncated to each parameter's bounds.

    Attributes
    ----------
    names : the parameter keys (``effect.param``)
    mean : fitted values [each parameter's unit]
    cov : covariance matrix [unit_i * unit_j]
    bounds : closed bounds ``(low, high)`` per parameter [its unit], +/-inf allowed
    label : a name for the group in reports and grouped Sobol indices

    Notes
    -----
    Draws are ``x = mean + L z`` with ``L L^T = cov`` (Cholesky; an eigen-factor when the
    matrix is only semi-definite, e.g. a perfect correlation) and ``z`` the standard normal
    quantiles of the uniform numbers. **Truncation is by rejection**: a draw with any parameter
    outside its bounds is dropped together with its whole row and replaced by a further draw
    from the same generator (:func:`bearingtrade.studies.uncertainty.sample`), so the accepted
    draws follow the truncated multivariate normal exactly. The rejected share is reported. The
    cap: fewer than :data:`MIN_ACCEPTANCE` of the draws accepted is an error, as the bounds then
    cut away nearly all of the fitted normal (the normal is not a fair summary of that fit).
    Clipping was not chosen because it piles probability onto the bounds.
    """

    names: tuple[str, ...]
    mean: np.ndarray
    cov: np.ndarray
    bounds: tuple[tuple[float, float], ...]
    label: str = "fitted"

    def __post_init__(self) -> None:
        cov = np.asarray(self.cov, dtype=float)
        try:
            factor = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            w, v = np.linalg.eigh(cov)
            factor = v * np.sqrt(np.clip(w, 0.0, None))
        object.__setattr__(self, "_factor", factor)
        object.__setattr__(self, "_lo", np.array([b[0] for b in self.bounds], dtype=float))
        object.__setattr__(self, "_hi", np.array([b[1] for b in self.bounds], dtype=float))

    @property
    def ndim(self) -> int:
        return len(self.names)

    @property
    def sd(self) -> np.ndarray:
        """Standard errors of the untruncated normal [each parameter's unit]."""
        return np.sqrt(np.diag(self.cov))

    def transform(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Map uniform numbers of shape (n, m) to draws {name: (n,)} (before rejection)."""
        from scipy.special import ndtri
        z = ndtri(np.clip(np.asarray(u, dtype=float), _U_TINY, 1.0 - _U_TINY))
        x = self.mean + z @ self._factor.T
        return {name: x[:, i] for i, name in enumerate(self.names)}

    def inside(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """Mask of the draws with every parameter inside its closed bounds."""
        ok = None
        for i, name in enumerate(self.names):
            m = (values[name] >= self._lo[i]) & (values[name] <= self._hi[i])
            ok = m if ok is None else ok & m
        return ok

    def marginal(self, name: str) -> Distribution:
        """The normal marginal of one parameter truncated to its bounds (used by the tornado)."""
        i = self.names.index(name)
        return normal(name, float(self.mean[i]), float(self.sd[i]),
                      ValidRange(float(self._lo[i]), float(self._hi[i]), True, True))

    def describe(self) -> str:
        """One line for the report."""
        return (f"{self.label}: multivariate normal of {', '.join(self.names)} (fitted values, standard errors "
                f"and correlations), truncated to the parameter bounds by rejection")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description: fitted values, standard errors, correlation matrix, bounds."""
        sd = self.sd
        corr = self.cov / np.outer(sd, sd)
        return {"label": self.label, "kind": "multivariate_normal", "names": list(self.names),
                "mean": self.mean.tolist(), "stderr": sd.tolist(), "correlation": corr.tolist(),
                "bounds": [list(b) for b in self.bounds], "text": self.describe()}


#: Rejection cap of :class:`CorrelatedNormal`: the least acceptable share of draws inside the bounds.
MIN_ACCEPTANCE = 1e-3


def parse_fitted(values: Mapping[str, float], stderr: Mapping[str, Any] | None = None,
                 correlation: Mapping[str, float] | Sequence[Sequence[float]] | None = None,
                 covariance: Sequence[Sequence[float]] | None = None,
                 bounds: Mapping[str, tuple[float, float]] | None = None, where: str = "",
                 section: str = "uncertainty", label: str = "fitted") -> CorrelatedNormal:
    """Fitted parameters with their standard errors and correlations as one :class:`CorrelatedNormal`.

    Parameters
    ----------
    values : ``{"effect.param": fitted value}`` [each parameter's unit], in the order of the matrix
    stderr : ``{"effect.param": standard error}`` [same unit]; each > 0 and finite (an
        undetermined error, None, is refused: the fit could not determine that parameter)
    correlation : the fit's pairs ``{"a.p ~ b.q": r}`` (missing pairs are uncorrelated), or a
        square matrix in the order of ``values`` [-]
    covariance : instead of ``stderr`` and ``correlation``: a square matrix [unit_i * unit_j]
    bounds : closed bounds per parameter [its unit] (the effect's ``Param.bounds``)
    where, section, label : message prefix, TOML section, group label

    Returns
    -------
    :class:`CorrelatedNormal`

    Raises
    ------
    ConfigError
        a missing or non-positive standard error, a correlation outside [-1, 1], an asymmetric
        or non-positive-semi-definite matrix, a fitted value outside its bounds.
    """
    loc = f"{where}[{section}]"
    names = tuple(values)
    if not names:
        raise ConfigError(f"{loc}: no fitted parameters given")
    m = len(names)
    mean = np.array([config_number(f"{loc} {n}", values[n]) for n in names])
    if covariance is not None:
        if stderr is not None or correlation is not None:
            raise ConfigError(f"{loc}: give either a covariance or standard errors with correlations, not both")
        cov = _matrix(f"{loc} covariance", covariance, m)
        if np.any(np.diag(cov) <= 0):
            bad = names[int(np.argmin(np.diag(cov)))]
            raise ConfigError(f"{loc} covariance: the variance of {bad} must be > 0")
    else:
        if stderr is None:
            raise ConfigError(f"{loc}: fitted parameters need their standard errors (stderr) or a covariance")
        sd = np.empty(m)
        for i, n in enumerate(names):
            if n not in stderr or stderr[n] is None:
                raise ConfigError(f"{loc} {n}: no standard error (the fit could not determine it); fix the "
                                  f"parameter or refit with data that determine it")
            sd[i] = config_number(f"{loc} {n} stderr", stderr[n])
            if sd[i] <= 0:
                raise ConfigError(f"{loc} {n} stderr = {stderr[n]!r}: must be > 0")
        corr = np.eye(m)
        if isinstance(correlation, Mapping):
            for pair, r in correlation.items():
                a, _, b = str(pair).partition("~")
                a, b = a.strip(), b.strip()
                for x in (a, b):
                    if x not in names:
                        raise ConfigError(f"{loc} correlation {pair!r}: {x!r} is not a fitted parameter"
                                          f"{_suggest(x, names)}")
                rv = config_number(f"{loc} correlation {pair!r}", r)
                i, j = names.index(a), names.index(b)
                if i == j:
                    raise ConfigError(f"{loc} correlation {pair!r}: a parameter with itself")
                corr[i, j] = corr[j, i] = rv
        elif correlation is not None:
            corr = _matrix(f"{loc} correlation", correlation, m)
            if not np.allclose(np.diag(corr), 1.0):
                raise ConfigError(f"{loc} correlation: the diagonal must be 1")
        if np.any(np.abs(corr) > 1.0 + 1e-12):
            raise ConfigError(f"{loc} correlation: every correlation must lie in [-1, 1]")
        cov = corr * np.outer(sd, sd)
    w = np.linalg.eigvalsh(cov)
    if w.min() < -1e-10 * max(w.max(), 0.0):
        raise ConfigError(f"{loc}: the correlation/covariance matrix is not positive semi-definite (smallest "
                          f"eigenvalue {w.min():.3g}); it cannot come from one fit")
    bnds = []
    for i, n in enumerate(names):
        lo, hi = (bounds or {}).get(n, (-INF, INF))
        lo, hi = float(lo), float(hi)
        if not lo <= mean[i] <= hi:
            raise ConfigError(f"{loc} {n} = {mean[i]:g}: outside its bounds [{lo:g}, {hi:g}]")
        bnds.append((lo, hi))
    return CorrelatedNormal(names, mean, cov, tuple(bnds), label)


def _matrix(loc: str, value: Any, m: int) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{loc}: must be a square matrix of numbers") from None
    if a.shape != (m, m):
        raise ConfigError(f"{loc}: must be {m} x {m} (one row per fitted parameter), not {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{loc}: NaN and inf are not allowed")
    if not np.allclose(a, a.T, rtol=1e-9, atol=1e-300):
        raise ConfigError(f"{loc}: must be symmetric")
    return a
