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
    Analysis*, 3rd ed. 1998, sec. 2.1). Every row counts, also rows whose readings are equal:
    a gauge that reads in steps gives equal readings at one setting, and they are data. A
    gauge's reading step ``q`` (declared, or detected when every reading is a multiple of one
    step) adds its rounding variance ``q^2/12`` (a uniform error of +/- q/2; Sheppard, 1898) to
    the floor, so a group whose readings are all equal never makes the pure error zero.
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
#: A slope k of measured on predicted is a unit question only beyond this factor from 1 (either way).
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
    hs = np.sort(h)  # values only first: ~7x faster than an argsort of 10^6 uint64
    if n < 2 or np.all(hs[1:] != hs[:-1]):  # distinct hashes are distinct rows: every row is its own setting
        return np.arange(n, dtype=np.int64)
    order = np.argsort(h, kind="stable")
    hs = h[order]
    new = np.ones(n, dtype=bool)
    new[1:] = hs[1:] != hs[:-1]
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


@dataclass(frozen=True)
class PureError:
    """Pure-error sum of squares of weighted residuals over replicate groups."""

    ss: float
    dof: int
    groups: int
    #: a robust sd of the within-group deviations (a gross reading inflates ``variance``, not this)
    robust_sd: float | None = None
    #: the part of ``ss`` that the gauge's reading step adds (its q^2/12 over the replicate dof)
    resolution_ss: float = 0.0
    #: when replicate readings mostly coincide, the rounding is shared by a setting's rows and does not
    #: average out in its mean: the lack-of-fit mean square expects mean_g(n_g q_g^2/12) more (else 0)
    shared_lof: float = 0.0

    @property
    def variance(self) -> float | None:
        return self.ss / self.dof if self.dof > 0 else None


def pure_error(weighted_readings: np.ndarray, groups: np.ndarray,
               step_variance: np.ndarray | float = 0.0, shared: bool = False) -> PureError:
    """``SS_pe = sum_g sum_i (w_i - mean_g w)^2`` and its ``n - m`` degrees of freedom.

    ``weighted_readings`` are the readings divided by the row's noise scale, which is constant
    within a group, so the decomposition ``SS_resid = SS_pe + SS_lof`` is exact.
    ``step_variance`` (per row or one value, in the same weighted units) is the gauge's
    rounding variance q^2/12: its expected share of SS_pe, ``sum_i (1 - 1/n_g) q_i^2/12`` over
    the replicate rows, is added, so readings that round to one value still leave a floor.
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
    sv = np.broadcast_to(np.asarray(step_variance, dtype=float), (n,))
    res_ss = float(np.sum((1.0 - 1.0 / counts[groups][rep]) * sv[rep])) if n else 0.0
    if rsd is not None and res_ss > 0:
        rsd = math.sqrt(rsd**2 + float(np.mean(sv[rep])))
    shared_lof = 0.0
    if shared and res_ss > 0:
        per_group = np.bincount(groups, weights=sv, minlength=m)  # n_g q_g^2/12 per setting
        shared_lof = float(np.mean(per_group[counts > 0]))
    return PureError(ss=ss + res_ss, dof=int(n - np.count_nonzero(counts)), groups=int(np.count_nonzero(counts)),
                     robust_sd=rsd or None, resolution_ss=res_ss, shared_lof=shared_lof)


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
                f"of freedom, p = {fmt_p(special.chdtrc(pe.dof, pe.ss))}): the stated uncertainty is too small")
    if special.chdtr(pe.dof, pe.ss) < LACK_OF_FIT_ALPHA:
        return (f"the replicates scatter only {ratio:.2f} times the stated uncertainty (p = "
                f"{fmt_p(special.chdtr(pe.dof, pe.ss))}): the stated uncertainty is larger than the noise, so "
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
    ss_lof = max(rss - (pe.ss - pe.resolution_ss), 0.0)  # the decomposition is of the observed scatter
    if pe.ss <= 0:
        return Fitness(None, None, None, None, None, None, "the replicates agree exactly: no pure-error estimate")
    # the lack-of-fit mean square's expectation under the model: the scatter, plus the rounding a setting's
    # rows share when the gauge's step is coarse for the noise (it does not average out in their mean)
    denom = ((pe.ss - pe.resolution_ss) / pe.dof + pe.shared_lof) if pe.shared_lof else pe.ss / pe.dof
    f_stat = (ss_lof / dof_lof) / denom
    p = float(special.fdtrc(dof_lof, pe.dof, f_stat))
    ratio = math.sqrt((rss / max(n - k, 1)) / (pe.ss / pe.dof))
    return Fitness("pure_error_F", float(f_stat), (dof_lof, pe.dof), p, p >= LACK_OF_FIT_ALPHA, ratio,
                   f"lack-of-fit F = {f_stat:.3g} on ({dof_lof}, {pe.dof}) dof, p {_p_eq(p)}",
                   detectable_ratio((dof_lof, pe.dof), n))


# ----------------------------------------------------------------------------- scale and outliers

def scale_check(measured: np.ndarray, predicted: np.ndarray, sd: np.ndarray | float = 1.0) -> dict[str, Any]:
    """How measured and predicted relate row by row: the weighted straight line ``measured = k predicted + b``.

    A unit slip scales every row by one factor and adds nothing; an offset (a rig's zero, a
    constant torque the model lacks) adds the same torque to every row; a joint that is simply
    not the one modelled does neither exactly. So ``k`` and ``b`` are fitted together (weighted
    least squares, weights ``1/sd``; the standard error of ``b`` from the line's own scatter, so
    a stated noise that is wrong does not change it), and :func:`unit_factor_hint` names a unit
    only when ``k`` is within :data:`UNIT_TOLERANCE` of a unit factor and ``b`` is consistent with
    zero (within 2.5 standard errors, or below 5 % of the median ``|measured|``, which a factor 5 %
    off could not be told from). When the predictions do not vary (one setting), ``k`` and
    ``b`` cannot be told apart: ``k`` is then the ratio of the weighted means and ``b`` is taken as 0
    (``separable`` False).

    Returns a dict: ``k`` [-], ``b_Nm`` and ``b_se_Nm`` [N*m] (None when not separable),
    ``separable``, ``b_consistent_with_zero``, ``n``, and ``spread``: the rms of ``measured - k
    predicted`` over the rms of ``k predicted`` [-] (how well one factor alone fits every row).
    """
    y = np.asarray(measured, dtype=float)
    x = np.asarray(predicted, dtype=float)
    w = 1.0 / np.broadcast_to(np.asarray(sd, dtype=float), y.shape)
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(w) & (w > 0)
    x, y, w = x[ok], y[ok], w[ok]
    n = int(x.size)
    out: dict[str, Any] = {"k": None, "b_Nm": None, "b_se_Nm": None, "separable": False,
                           "b_consistent_with_zero": None, "n": n}
    if n == 0:
        return out
    ww = w ** 2
    xm = float(np.sum(ww * x) / np.sum(ww))
    spread = float(np.sqrt(np.sum(ww * (x - xm) ** 2) / np.sum(ww)))
    if n >= 3 and spread > 1e-9 * max(float(np.max(np.abs(x))), 1e-300):
        A = np.column_stack([x, np.ones(n)]) * w[:, None]
        coef, *_ = np.linalg.lstsq(A, y * w, rcond=None)
        k, b = float(coef[0]), float(coef[1])
        r = (y - k * x - b) * w
        s2 = float(np.sum(r ** 2) / (n - 2)) if n > 2 else 0.0
        cov = np.linalg.pinv(A.T @ A) * s2
        b_se = float(math.sqrt(max(cov[1, 1], 0.0)))
        # "consistent with zero": within 2.5 standard errors, or smaller than the factor's own tolerance of
        # the typical reading (an offset of < 5 % of |y| cannot be told from a factor 5 % off)
        tol = max(2.5 * b_se, UNIT_TOLERANCE * float(np.median(np.abs(y))))
        out.update(k=k, b_Nm=b, b_se_Nm=b_se, separable=True, b_consistent_with_zero=bool(abs(b) <= tol))
    else:
        sx = float(np.sum(ww * x))
        k = float(np.sum(ww * y) / sx) if sx != 0 else None
        out.update(k=k)
    if out["k"] is not None:
        fitted = out["k"] * x
        size = float(np.sqrt(np.mean(fitted ** 2)))
        out["spread"] = float(np.sqrt(np.mean((y - fitted) ** 2)) / size) if size > 0 else math.inf
    return out


#: A slope counts as a unit factor within this relative distance (either way).
UNIT_TOLERANCE = 0.05
#: One factor "fits every row" when the rows scatter about ``k x predicted`` by at most this fraction of
#: its rms (a few % of noise passes; a model of another shape does not).
UNIT_SPREAD = 0.15


def unit_factor_hint(measured: np.ndarray, predicted: np.ndarray, sd: np.ndarray | float = 1.0,
                     check: dict[str, Any] | None = None) -> dict[str, Any] | None:
    """A unit slip, if one factor fits every row: ``measured = k predicted + b`` (:func:`scale_check`) with
    ``k`` within 5 % of a unit factor (141.6 oz-in per N*m, ...; or its inverse), far from 1, ``b``
    consistent with zero, and the rows within :data:`UNIT_SPREAD` of ``k x predicted``. Otherwise None: a large ``k`` that is no unit factor, or a line with an offset,
    says that the model does not describe the data (:func:`model_mismatch`), not that a unit slipped.
    """
    check = check if check is not None else scale_check(measured, predicted, sd)
    k = check["k"]
    if k is None or not k > 0 or 1.0 / UNIT_FAR_FROM_ONE < k < UNIT_FAR_FROM_ONE:
        return None
    if check["separable"] and not check["b_consistent_with_zero"]:
        return None
    if not check.get("spread", math.inf) <= UNIT_SPREAD:
        return None  # no one factor fits every row: the rows differ from the model by more than a scale
    best = None
    for name, f in UNIT_FACTORS.items():
        for factor, label, inverse in ((f, name, False), (1.0 / f, name, True)):
            d = abs(math.log(k / factor))
            if d < math.log1p(UNIT_TOLERANCE) and (best is None or d < best[0]):
                best = (d, factor, label, inverse)
    if best is None:
        return None
    _, factor, label, inverse = best
    direction = ("the data may be in a smaller unit than the column name says" if not inverse else
                 "the data may be in a larger unit than the column name says")
    how = ("one factor fits every row (measured = k x predicted, with no offset: "
           f"b = {check['b_Nm']:.3g} +/- {check['b_se_Nm']:.2g} N*m)" if check["separable"] else
           "the predictions do not vary, so a factor cannot be told from an offset")
    return {"ratio": k, "factor": factor, "unit": label, "inverse": inverse, "offset_Nm": check["b_Nm"],
            "offset_se_Nm": check["b_se_Nm"],
            "message": f"measured/predicted = {k:.4g}, within {100 * UNIT_TOLERANCE:g} % of {'1/' if inverse else ''}"
                       f"{(1 / factor if inverse else factor):.4g} ({label}), and {how}: {direction}. Check the "
                       f"column's unit before reading any verdict"}


def model_mismatch(check: dict[str, Any]) -> dict[str, Any] | None:
    """When measured and predicted differ by a large factor that is not a unit slip: say so, withhold nothing.

    Returns None when the line's slope ``k`` (:func:`scale_check`) lies within a factor
    :data:`UNIT_FAR_FROM_ONE` of 1; else ``{"factor", "offset_Nm", "message"}``.
    """
    k = check.get("k")
    if k is None or (k > 0 and 1.0 / UNIT_FAR_FROM_ONE < k < UNIT_FAR_FROM_ONE):
        return None
    off = (f", offset {check['b_Nm']:.3g} +/- {check['b_se_Nm']:.2g} N*m" if check["separable"] else "")
    return {"factor": k, "offset_Nm": check["b_Nm"],
            "message": f"the model does not describe these data (factor {k:.3g} between measured and predicted"
                       f"{off}): no unit factor fits every row, so this is not a unit slip; the verdicts below "
                       f"stand, on a model that is far from these data"}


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
