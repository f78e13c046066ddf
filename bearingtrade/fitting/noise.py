"""The noise floor of a measurement set, and the lack-of-fit tests that need one.

A verdict such as "the model agrees with these data within their noise" needs to know
how large that noise is. It can come from four places, stated in every report:

``sigma_column``
    the data give each row's uncertainty: ``torque_sigma_Nm``, ``torque_sigma_ozin`` or,
    for breakaway angles, ``breakaway_sigma_deg`` (propagated through Eq. 41).
``declared``
    the user declares the rig's measurement uncertainty: a ``[measurement]`` table in the
    joint TOML or ``--sigma`` on the command line, absolute (N*m, oz-in) and/or relative
    (% of reading), and for breakaway data an angle uncertainty in degrees.
``replicates``
    rows with identical inputs and conditions but their own readings give a pure-error
    variance with ``sum(n_g - 1)`` degrees of freedom (Draper & Smith, *Applied Regression
    Analysis*, 3rd ed. 1998, sec. 2.1). Rows identical in their reading too are flagged as
    likely duplicated entries and counted once, not as replicates.
``none``
    nothing says how large the noise is: it can only be estimated from the misfit of the
    model itself, so no goodness-of-fit test is possible and no report may say "within noise".

Lack of fit: against a known sigma, ``chi^2 = sum(r_i^2)`` on ``n - k`` degrees of freedom; with
replicates, the pure-error F test ``F = (SS_lof/(m - k)) / (SS_pe/(n - m))`` with ``m`` distinct
settings. A model fails at :data:`LACK_OF_FIT_ALPHA` = 0.01: a correct model fails one data set in
a hundred, so on 20 data sets it fails none with probability 0.82 and at most one with 0.98.

A pass is only as good as the test's power. Few rows, or few replicate degrees of freedom, make
a test that passes a model missing by far more than the noise (4 settings x 2 readings: a misfit
of 3.6 times the noise passes one time in five). Each :class:`Fitness` therefore states the
misfit it *detects*: the rms residual, in units of the noise, that it rejects with probability
:data:`DETECT_POWER` (noncentral chi-square or F; Cohen, *Statistical Power Analysis*, 1988,
ch. 8-9). "Agrees within noise" needs that figure at or below :data:`DETECT_RATIO` = 1.5, the
level this project calls a false reassurance (a model leaving 1.5 times the noise); otherwise a
pass reads "no misfit detected, but the test is weak", with the figure.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..errors import ConfigError
from ..formats import fmt_p  # noqa: F401  (one p format for every layer; the CLI imports it from here too)
from ..model.joint import DeclaredNoise
from ..units import NM_PER_LBFIN, NM_PER_OZIN, torque_magnitude_error

#: Significance level of every lack-of-fit test (chi-square or pure-error F).
LACK_OF_FIT_ALPHA = 0.01
#: Power at which a lack-of-fit test's detectable misfit is stated (4 times in 5).
DETECT_POWER = 0.8
#: A pass says "within noise" only if the test detects, at DETECT_POWER, a model leaving this many times the noise.
DETECT_RATIO = 1.5
#: Family-wise level for flagging outlier rows (Bonferroni over the rows, normal tails).
OUTLIER_FAMILY_ALPHA = 0.05
#: Smallest outlier threshold, in robust standard deviations, whatever the number of rows.
OUTLIER_MIN_Z = 3.5
#: Unit factors a measured/predicted ratio is checked against (value per N*m).
UNIT_FACTORS = {
    "oz-in per N*m": 1.0 / NM_PER_OZIN,                # 141.6
    "lbf*in per N*m": 1.0 / NM_PER_LBFIN,             # 8.851
    "mN*m (or N*mm) per N*m": 1000.0,
    "N*cm per N*m": 100.0,
    "kgf*cm per N*m": 100.0 / 9.80665,                # 10.20
}
#: A ratio counts as "near" a unit factor within this factor either way, if it is also far from 1.
UNIT_NEAR = 1.5
UNIT_FAR_FROM_ONE = 3.0
#: Smallest cos(theta) used for breakaway-angle weights (an angle of 90 deg would give zero scatter).
MIN_COS_BREAKAWAY = math.sin(math.radians(1.0))


# ----------------------------------------------------------------------------- declared uncertainty

_SIGMA_PART = re.compile(r"^\s*([0-9.eE+-]+)\s*(%|nm|n\*m|ozin|oz-in|deg)?\s*$", re.IGNORECASE)


def declared_from_text(text: str) -> DeclaredNoise:
    """Parse ``--sigma``: comma-separated parts ``2%``, ``1e-5`` or ``1e-5Nm``, ``0.01ozin``, ``0.5deg``."""
    values = {"absolute_Nm": 0.0, "relative": 0.0, "angle_deg": 0.0}
    seen: set[str] = set()
    for part in text.split(","):
        if not part.strip():
            raise ConfigError(f"--sigma {text!r}: an empty part; give e.g. 2% or 2%,1e-5Nm")
        m = _SIGMA_PART.match(part)
        try:
            v = float(m.group(1)) if m else math.nan
        except ValueError:
            v = math.nan
        if not m or not math.isfinite(v) or v < 0:
            raise ConfigError(f"--sigma {text!r}: {part.strip()!r} is not an uncertainty; give e.g. 2% (of reading), "
                              f"1e-5Nm, 0.01ozin or 0.5deg (breakaway angle), comma-separated")
        unit = (m.group(2) or "nm").lower()
        kind = {"%": "relative", "deg": "angle"}.get(unit, "absolute")
        if kind in seen and kind != "absolute":
            raise ConfigError(f"--sigma {text!r}: two {kind} uncertainties; give one (absolute parts combine "
                              f"in quadrature)")
        seen.add(kind)
        if kind == "absolute" and v > 0:
            bad = torque_magnitude_error(v * (NM_PER_OZIN if "oz" in unit else 1.0), allow_zero=False)
            if bad is not None:
                raise ConfigError(f"--sigma {text!r}: {part.strip()!r}: {bad[1]}")
        if unit == "%":
            if v >= 100:
                raise ConfigError(f"--sigma {text!r}: a relative uncertainty must be below 100 %")
            values["relative"] = v / 100.0
        elif unit == "deg":
            values["angle_deg"] = v
        else:
            values["absolute_Nm"] = math.hypot(values["absolute_Nm"], v * (NM_PER_OZIN if "oz" in unit else 1.0))
    noise = DeclaredNoise(**values, origin="--sigma")
    if noise.empty:
        raise ConfigError(f"--sigma {text!r}: give a non-zero uncertainty")
    return noise


# ----------------------------------------------------------------------------- replicates

def _codes(values: np.ndarray) -> tuple[np.ndarray, int]:
    """Dense codes 0..k-1 of a 1-D array (equal values share one), and k."""
    u, inv = np.unique(values, return_inverse=True)
    return np.asarray(inv, dtype=np.int64).reshape(-1), int(u.size)


def _combined_codes(columns: list[np.ndarray], n: int) -> np.ndarray:
    """One integer code per row, equal exactly when every column is equal (the numbering is arbitrary)."""
    code, k = np.zeros(n, dtype=np.int64), 1
    for col in columns:
        c, kc = _codes(col)
        if kc == n:  # this column alone tells every row apart
            return c
        if k * kc >= 2**62:  # re-densify before the product could overflow
            code, k = _codes(code)
        code, k = code * kc + c, k * kc
    return code


def _hashed_groups(cols: list[np.ndarray], n: int) -> np.ndarray | None:
    """Dense group ids from a 64-bit hash of each row's values, verified exactly (None on a collision)."""
    h = np.zeros(n, dtype=np.uint64)
    for i, c in enumerate(cols):
        bits = np.ascontiguousarray(c + 0.0).view(np.uint64)  # + 0.0 makes -0.0 equal to 0.0
        h = (h ^ bits) * np.uint64(0x9E3779B97F4A7C15 + 2 * i)
        h ^= h >> np.uint64(31)
    order = np.argsort(h, kind="stable")
    hs = h[order]
    new = np.ones(n, dtype=bool)
    new[1:] = hs[1:] != hs[:-1]
    if new.all():  # distinct hashes are distinct rows: every row is its own setting
        return np.arange(n, dtype=np.int64)
    code = np.empty(n, dtype=np.int64)
    code[order] = np.cumsum(new) - 1
    first = order[new]
    for c in cols:  # a hash collision would put different settings together: check every value
        if not np.array_equal(c, c[first[code]]):
            return None
    return code


def setting_groups(columns: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """Group id of each row: rows with identical values in every input and condition column share one.

    With no column at all every row is the same setting (one group). Ids are dense (0..m-1); their
    order carries no meaning (every use sums within groups). Rows are grouped by a 64-bit hash of
    their values, checked value by value (a collision, never seen, falls back to coding the columns
    one at a time): one sort of 10^6 numbers, not a lexicographic sort of whole rows.
    """
    if not columns or n == 0:
        return np.zeros(n, dtype=int)
    cols = [np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in columns.values()]
    with np.errstate(over="ignore"):
        got = _hashed_groups(cols, n)
    return got if got is not None else _codes(_combined_codes(cols, n))[0]


def duplicate_rows(groups: np.ndarray, readings: np.ndarray) -> np.ndarray:
    """Index of the first identical row for each row that repeats an earlier one exactly, else -1.

    "Identical" means the same setting (group) and the same reading: such rows are most likely
    an entry copied twice, and they carry no information about the noise.
    """
    n = readings.size
    out = np.full(n, -1)
    if n == 0:
        return out
    groups = np.asarray(groups, dtype=np.int64)
    if int(groups.max()) + 1 == n:  # every setting is distinct: nothing can repeat
        return out
    key = _combined_codes([groups, np.asarray(readings, dtype=float)], n)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    new = np.ones(n, dtype=bool)
    new[1:] = ks[1:] != ks[:-1]
    first_of_run = order[np.maximum.accumulate(np.where(new, np.arange(n), 0))]
    firsts = np.empty(n, dtype=np.int64)
    firsts[order] = first_of_run
    dup = firsts != np.arange(n)
    out[dup] = firsts[dup]
    return out


@dataclass(frozen=True)
class PureError:
    """Pure-error sum of squares of weighted residuals over replicate groups."""

    ss: float
    dof: int
    groups: int
    #: a robust sd of the within-group deviations (a gross reading inflates ``variance``, not this)
    robust_sd: float | None = None

    @property
    def variance(self) -> float | None:
        return self.ss / self.dof if self.dof > 0 else None


def pure_error(weighted_readings: np.ndarray, groups: np.ndarray) -> PureError:
    """``SS_pe = sum_g sum_i (w_i - mean_g w)^2`` and its ``n - m`` degrees of freedom.

    ``weighted_readings`` are the readings divided by the row's noise scale, which is constant
    within a group, so the decomposition ``SS_resid = SS_pe + SS_lof`` is exact.
    """
    n = weighted_readings.size
    m = int(groups.max()) + 1 if n else 0
    counts = np.bincount(groups, minlength=m)
    sums = np.bincount(groups, weights=weighted_readings, minlength=m)
    means = sums / np.maximum(counts, 1)
    dev = weighted_readings - means[groups]
    ss = float(np.sum(dev ** 2))
    rep = counts[groups] >= 2
    # var(w_i - mean_g) = sigma^2 (1 - 1/n_g): rescaled, the deviations of every replicate share one sd
    scaled = dev[rep] / np.sqrt(1.0 - 1.0 / counts[groups][rep])
    rsd = robust_scale(scaled) if scaled.size >= 4 else None
    return PureError(ss=ss, dof=int(n - np.count_nonzero(counts)), groups=int(np.count_nonzero(counts)),
                     robust_sd=rsd or None)


# ----------------------------------------------------------------------------- the floor

@dataclass(frozen=True)
class NoiseFloor:
    """Where the noise level of a data set comes from, and how large it is.

    ``known``: the per-row sigma is known (a sigma column or a declaration), so residuals
    divided by it are standard normal if the model is right. ``pure``: the replicates'
    pure error (in the weighted units of the error model), possibly alongside a known sigma.
    """

    source: str
    text: str
    known: bool
    pure: PureError | None = None
    level: dict[str, float] = field(default_factory=dict)
    findings: tuple[str, ...] = ()

    @property
    def exists(self) -> bool:
        return self.source != "none"

    @property
    def dof(self) -> float | None:
        if self.known:
            return None  # known exactly: infinite degrees of freedom
        return self.pure.dof if self.pure else None

    def to_dict(self) -> dict[str, Any]:
        return {"source": self.source, "text": self.text, "known_sigma": self.known,
                "dof": "infinite" if self.known else self.dof, "level": dict(self.level),
                "replicate_groups": self.pure.groups if self.pure else None,
                "replicate_dof": self.pure.dof if self.pure else 0, "findings": list(self.findings)}


def check_declared_against_replicates(pe: PureError) -> str | None:
    """With a known sigma and replicates: is the stated sigma consistent with the replicate scatter?

    ``SS_pe`` (in units of the stated sigma) is chi-square on ``dof`` degrees of freedom if the
    stated sigma is right. Returns a finding, or None when they agree at :data:`LACK_OF_FIT_ALPHA`.
    """
    from scipy import special  # chdtrc/chdtr: what scipy's chi2 distribution calls (its stats module imports in ~1 s)
    if pe.dof < 2:
        return None
    ratio = math.sqrt(pe.ss / pe.dof)
    if special.chdtrc(pe.dof, pe.ss) < LACK_OF_FIT_ALPHA:
        return (f"the replicates scatter {ratio:.2f} times the stated uncertainty (pure error on {pe.dof} degrees "
                f"of freedom, p = {special.chdtrc(pe.dof, pe.ss):.2g}): the stated uncertainty is too small")
    if special.chdtr(pe.dof, pe.ss) < LACK_OF_FIT_ALPHA:
        return (f"the replicates scatter only {ratio:.2f} times the stated uncertainty (p = "
                f"{special.chdtr(pe.dof, pe.ss):.2g}): the stated uncertainty is larger than the noise, so "
                f"goodness-of-fit tests against it are weak")
    return None


# ----------------------------------------------------------------------------- lack of fit

@dataclass(frozen=True)
class Fitness:
    """Goodness of fit of one model: a chi-square or pure-error F test, when a floor exists."""

    test: str | None
    statistic: float | None
    dof: tuple[int, ...] | None
    p_value: float | None
    passes: bool | None
    ratio_to_noise: float | None
    text: str
    #: rms residual over the noise that this test rejects with probability DETECT_POWER (None: no test).
    detects_ratio: float | None = None

    @property
    def weak(self) -> bool:
        """A pass from this test cannot say "within noise": it misses models leaving DETECT_RATIO x the noise."""
        return self.detects_ratio is not None and self.detects_ratio > DETECT_RATIO

    @property
    def agrees(self) -> bool:
        """The test passes and is strong enough to say "within noise"."""
        return bool(self.passes) and not self.weak

    @property
    def weakness(self) -> str:
        """The sentence that says how weak a passing test is ("" when it is not weak)."""
        if not self.weak:
            return ""
        return (f"this test is weak: it catches a model that leaves {self.detects_ratio:.2g} times the noise only "
                f"{DETECT_POWER:.0%} of the time (it needs {DETECT_RATIO:g} times or less to say \"within noise\"), "
                f"so a real misfit may be hiding; more rows, or more repeated settings, would settle it")

    def to_dict(self) -> dict[str, Any]:
        return {"test": self.test, "statistic": self.statistic, "dof": list(self.dof) if self.dof else None,
                "p_value": self.p_value, "passes": self.passes, "rms_over_noise": self.ratio_to_noise,
                "alpha": LACK_OF_FIT_ALPHA, "detects_rms_over_noise": self.detects_ratio,
                "detect_power": DETECT_POWER, "weak": self.weak, "text": self.text}


def detectable_ratio(dof: tuple[int, ...], n: int) -> float:
    """The rms residual over the noise that a lack-of-fit test rejects with probability :data:`DETECT_POWER`.

    Parameters
    ----------
    dof : tuple of int
        ``(n - k,)`` for the chi-square test against a known sigma; ``(m - k, n - m)`` for the
        pure-error F test.
    n : int
        Rows in the fit [-]. A model off by ``d`` noise sd (rms over the rows) gives a
        noncentrality ``lambda = n d^2``; its residual is then ``sqrt(1 + d^2)`` times the noise.

    Returns
    -------
    float
        ``sqrt(1 + lambda_80/n)`` [-], where ``lambda_80`` is the noncentrality at which the test
        at :data:`LACK_OF_FIT_ALPHA` has power :data:`DETECT_POWER` (``scipy.special.chndtrinc``
        / ``ncfdtrinc``). A misfit absorbed by the ``k`` fitted parameters is not counted, so
        this is an optimistic (small) figure.
    """
    from scipy import special
    miss = 1.0 - DETECT_POWER
    with np.errstate(all="ignore"):
        if len(dof) == 1:
            crit = float(special.chdtri(dof[0], LACK_OF_FIT_ALPHA))
            lam = float(special.chndtrinc(crit, dof[0], miss))
        else:
            crit = float(special.fdtri(dof[0], dof[1], 1.0 - LACK_OF_FIT_ALPHA))
            lam = float(special.ncfdtrinc(dof[0], dof[1], miss, crit))
    if not math.isfinite(lam) or lam < 0:
        return math.inf
    return math.sqrt(1.0 + lam / max(n, 1))


def _p_eq(p: float) -> str:
    text = fmt_p(p)
    return text if text.startswith("<") else f"= {text}"


def lack_of_fit(rss: float, n: int, k: int, floor: NoiseFloor) -> Fitness:
    """The goodness-of-fit test the floor allows, at :data:`LACK_OF_FIT_ALPHA`.

    ``rss`` is the weighted residual sum of squares of a model with ``k`` fitted parameters on
    ``n`` rows. Known sigma: chi-square on ``n - k`` dof. Replicates: ``F = (SS_lof/(m - k)) /
    (SS_pe/(n - m))``. ``ratio_to_noise`` is the model's rms misfit over the noise rms (1 = at the
    noise).
    """
    from scipy import special  # chdtrc, fdtrc: what scipy's chi2 and f distributions call
    if floor.known:
        dof = n - k
        if dof <= 0:
            return Fitness(None, None, None, None, None, None,
                           f"no degrees of freedom left ({n} rows, {k} parameters): no goodness-of-fit test")
        p = float(special.chdtrc(dof, rss))
        ratio = math.sqrt(rss / dof)
        return Fitness("chi2", float(rss), (dof,), p, p >= LACK_OF_FIT_ALPHA, ratio,
                       f"chi^2 = {rss:.4g} on {dof} dof, p {_p_eq(p)}", detectable_ratio((dof,), n))
    pe = floor.pure
    if pe is None or pe.dof <= 0:
        return Fitness(None, None, None, None, None, None, "no noise floor: no goodness-of-fit test")
    dof_lof = pe.groups - k
    if dof_lof <= 0:
        return Fitness(None, None, None, None, None, None,
                       f"{pe.groups} distinct settings for {k} parameters: no lack-of-fit degrees of freedom left")
    ss_lof = max(rss - pe.ss, 0.0)
    if pe.ss <= 0:
        return Fitness(None, None, None, None, None, None, "the replicates agree exactly: no pure-error estimate")
    f_stat = (ss_lof / dof_lof) / (pe.ss / pe.dof)
    p = float(special.fdtrc(dof_lof, pe.dof, f_stat))
    ratio = math.sqrt((rss / max(n - k, 1)) / (pe.ss / pe.dof))
    return Fitness("pure_error_F", float(f_stat), (dof_lof, pe.dof), p, p >= LACK_OF_FIT_ALPHA, ratio,
                   f"lack-of-fit F = {f_stat:.3g} on ({dof_lof}, {pe.dof}) dof, p {_p_eq(p)}",
                   detectable_ratio((dof_lof, pe.dof), n))


# ----------------------------------------------------------------------------- scale and outliers

def unit_factor_hint(measured: np.ndarray, predicted: np.ndarray) -> dict[str, Any] | None:
    """If measured/predicted sits near a unit factor (141.6 oz-in per N*m, ...) and far from 1, say so."""
    ok = (measured > 0) & (predicted > 0)
    if not np.any(ok):
        return None
    ratio = float(np.median(measured[ok] / predicted[ok]))
    if 1.0 / UNIT_FAR_FROM_ONE < ratio < UNIT_FAR_FROM_ONE:
        return None
    best = None
    for name, f in UNIT_FACTORS.items():
        for factor, label, inverse in ((f, name, False), (1.0 / f, name, True)):
            d = abs(math.log(ratio / factor))
            if d < math.log(UNIT_NEAR) and (best is None or d < best[0]):
                best = (d, factor, label, inverse)
    if best is None:
        return {"ratio": ratio, "factor": None, "message":
                f"measured/predicted = {ratio:.3g}: the data and the model differ by a large factor; check the "
                f"column's unit and the joint's inputs before reading any verdict"}
    _, factor, label, inverse = best
    direction = ("the data may be in a smaller unit than the column name says" if not inverse else
                 "the data may be in a larger unit than the column name says")
    return {"ratio": ratio, "factor": factor, "unit": label, "inverse": inverse,
            "message": f"measured/predicted = {ratio:.4g}, close to {'1/' if inverse else ''}"
                       f"{(1 / factor if inverse else factor):.4g} ({label}): {direction}. Check the column's unit "
                       f"before reading any verdict"}


def outlier_threshold(n: int, dof: float | None = None) -> float:
    """|z| above which a row is listed as an outlier: Bonferroni at 5 % over n rows, and at least 3.5 sd.

    With a known sigma the tail is normal. When the scale is estimated (``dof`` degrees of
    freedom), the same tail probabilities are taken from Student's t, since an estimated scale
    is sometimes low and would otherwise make ordinary rows look extreme.
    """
    from scipy import special  # the functions scipy's norm and t distributions call
    if n <= 0:
        return OUTLIER_MIN_Z
    tail = min(OUTLIER_FAMILY_ALPHA / (2 * n), float(special.ndtr(-OUTLIER_MIN_Z)))
    if dof is None or not math.isfinite(dof):
        return float(-special.ndtri(tail))
    return float(-special.stdtrit(max(dof, 1.0), tail))


def max_outliers(n: int) -> int:
    """Most rows that can be called outliers: a few gross rows, at most 10 % (at least 2).

    When more rows than that lie beyond the threshold, the model misfits broadly (a missing
    effect, or noise larger than stated); calling them outliers would hide that.
    """
    return max(2, int(math.ceil(0.1 * n)))


def robust_scale(values: np.ndarray) -> float:
    """A robust, efficient noise sd: the normal-consistent MAD, refined by a trimmed rms.

    The MAD alone is robust but noisy (37 % efficiency: on 36 rows it is often 25 % low, which
    makes ordinary rows look like outliers). Two refinements follow: the rms of the values
    within 3 current sds of the median, corrected for the truncation of a normal at +/-3 sd
    (variance factor 0.97334), as in a one-step reweighted scale estimator.
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return 0.0
    centre = float(np.median(v))
    s = float(1.4826 * np.median(np.abs(v - centre)))
    for _ in range(2):
        if s <= 0:
            break
        inside = np.abs(v - centre) < 3.0 * s
        if inside.sum() < 3:
            break
        s = float(np.sqrt(np.mean((v[inside] - centre) ** 2) / 0.97334))
    return s
