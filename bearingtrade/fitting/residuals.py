"""Residual structure that no bin can hide: trends, serial correlation, periodicity, interactions.

Given the standardized residual of a fitted model, ``r_i = (measured_i - predicted_i) / s_i``,
and every numeric input or condition column of the data, :func:`residual_structure` runs a
family of tests of "the residual does not depend on the columns" and controls the
family-wise error over all of them (Holm 1979):

``kruskal``
    Kruskal-Wallis H test of r grouped by one column (its distinct values when at most
    10, else up to 10 quantile bins), with Spearman's rho for the direction. This is the
    Kruskal-Wallis test of the first release, kept as it was (except that it is not run when
    every group holds a single row, where H = n - 1 whatever the residual).
``serial``
    Pooled lag-1 autocorrelation of r ordered by one column, within the sweeps formed by
    the other columns where they repeat, with replicate rows collapsed to weighted means.
    It sees structure finer than any bin (a ripple of 24 periods per turn).
``periodogram``
    For angle columns: generalised Lomb-Scargle periodogram with a floating mean
    (Zechmeister & Kuerster 2009) on uneven sampling, the dominant period, its amplitude
    and the false-alarm probability of the highest peak (Baluev 2008).
``interaction``
    For each pair of columns: F test of the linear-by-linear interaction term
    ``z_a z_b`` in ``r ~ 1 + f(a) + g(b) + z_a z_b``, where f and g absorb any main effect.
    It sees structure that cancels in every one-column test.

Scale. Every test is studentized: its null distribution does not involve the noise scale,
so a common unknown scale (or a declared sigma that is wrong by a constant factor) can
neither fake nor hide structure; whether the scale itself is right is the job of a
lack-of-fit test, not of these. ``sigma_known`` only sets the unit in which amplitudes are
quoted: with a known sigma, one unit of r is one noise standard deviation; without it the
noise standard deviation is estimated robustly (1.4826 x median absolute deviation) from
the residual left after the structure that the finding describes.

Robustness. The serial and periodogram tests use the normal scores of r within each sweep,
Phi^-1((rank - 3/8)/(size + 1/4)) (Blom 1958), not r itself: under the null of
exchangeable noise they are exactly exchangeable and nearly Gaussian whatever the noise
distribution, so heavy tails and single gross rows neither fake nor mask a ripple, and
the Gaussian-theory p-values below hold. The interaction test uses r itself, because a
non-linear transform of r would turn additive main effects into a spurious interaction.

Nothing here raises on small or degenerate data: a test that would be meaningless (too
few rows, a column that does not vary, a constant residual, a design that confounds an
interaction with the main effects) is not run and is listed in ``skipped`` with the reason.
No output is NaN or infinite.

numpy only at import; scipy is imported inside the functions that need it.

References
----------
Baluev, R. V. (2008). Assessing the statistical significance of periodogram peaks.
    MNRAS 385, 1279-1285 (Eq. 6 and Table 1: the alias-free false-alarm approximation).
Blom, G. (1958). Statistical Estimates and Transformed Beta-Variables. Wiley (normal scores).
Durbin, J. & Watson, G. S. (1950). Testing for serial correlation in least squares
    regression I. Biometrika 37, 409-428 (moments of a ratio of quadratic forms in
    regression residuals).
Holm, S. (1979). A simple sequentially rejective multiple test procedure.
    Scandinavian Journal of Statistics 6, 65-70.
Kruskal, W. H. & Wallis, W. A. (1952). Use of ranks in one-criterion variance analysis.
    JASA 47, 583-621.
Press, W. H. & Rybicki, G. B. (1989). Fast algorithm for spectral analysis of unevenly
    sampled data. ApJ 338, 277-280 (FFT evaluation of the periodogram sums).
VanderPlas, J. T. (2018). Understanding the Lomb-Scargle periodogram. ApJS 236, 16
    (frequency grid: spacing 1/(5 x span)).
Zechmeister, M. & Kuerster, M. (2009). The generalised Lomb-Scargle periodogram.
    A&A 496, 577-584 (Eqs. 4-20: floating mean, normalized power).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

#: Columns with at most this many distinct values are grouped by value (Kruskal-Wallis),
#: and get one dummy per level as main effect in the interaction test; others are binned.
DISCRETE_LEVELS = 10
#: Kruskal-Wallis quantile bins for a column with more distinct values (as in the first release).
KRUSKAL_BINS = 10
#: Serial test: a sweep must hold this many distinct values of the ordering column to count.
SWEEP_MIN_POINTS = 3
#: Serial test: fewest lag-1 pairs, and fewest degrees of freedom, for a p-value to be given.
SERIAL_MIN_PAIRS = 10
SERIAL_MIN_DOF = 8
#: Periodogram: fewest distinct angles and fewest degrees of freedom of the null model.
PERIODOGRAM_MIN_ANGLES = 6
PERIODOGRAM_MIN_DOF = 6
#: Fewest cycles of a period inside the angle span for it to be claimed ("about two": a ripple twice per
#: turn sampled from 5 to 360 deg has 1.97; the search starts there).
PERIODOGRAM_MIN_CYCLES = 1.8
#: Below this many cycles in the span a period must also repeat (the same sinusoid on both halves of the span).
PERIODOGRAM_CHECK_CYCLES = 4.0
#: Degree of the smooth trend in the angle removed (with the sweep offsets) before the periodogram.
PERIODOGRAM_TREND_DEGREE = 2
#: Periodogram frequency grid: samples per peak width 1/span (5, the default of the frequency
#: heuristic of VanderPlas 2018), and the most angle bins used to evaluate it with FFTs.
OVERSAMPLING = 5
MAX_ANGLE_BINS = 2**16
#: Interaction test: columns with more distinct values are reduced to this many quantile bins
#: (each row takes its bin's mean value), so the cost is O(rows) whatever the row count.
INTERACTION_LEVELS = 50
#: Interaction test: fewest residual degrees of freedom of the full model.
INTERACTION_MIN_DOF = 4
#: Residuals whose range is below this fraction of their largest magnitude are constant.
CONSTANT_RTOL = 1e-12
#: 1.4826 x MAD estimates the standard deviation of Gaussian noise.
MAD_TO_SD = 1.482602218505602
#: Cap for statistics that a noise-free structure makes unbounded (JSON has no inf).
STATISTIC_CAP = 1e300

TESTS = ("kruskal", "serial", "periodogram", "interaction")


@dataclass
class StructureReport:
    """What :func:`residual_structure` found.

    Attributes
    ----------
    findings : list of dict
        One JSON-ready dict per test run, most significant first (by adjusted p-value).
        Keys: ``test``, ``columns``, ``statistic``, ``statistic_name``, ``p_value``,
        ``p_adjusted`` (Holm), ``significant``, ``sentence``, plus test-specific figures.
    family_alpha : float
        Family-wise error rate that ``significant`` controls.
    method : str
        One line saying how the family-wise error is controlled.
    skipped : list of dict
        ``{"test", "columns", "reason"}`` for every test not run (``test`` is ``"all"``
        when a column, or the whole residual, is unusable).
    n_rows : int
        Rows used (rows with a non-finite residual are dropped).
    dropped_rows : int
        Rows dropped because their residual was not finite.
    noise_scale : float
        1 when ``sigma_known``; else 1.4826 x MAD of the residual (this includes any
        structure, so per-finding amplitudes use the scale left after that structure).
    sigma_known : bool
    """

    findings: list[dict[str, Any]]
    family_alpha: float
    method: str
    skipped: list[dict[str, Any]] = field(default_factory=list)
    n_rows: int = 0
    dropped_rows: int = 0
    noise_scale: float = 1.0
    sigma_known: bool = False

    @property
    def significant(self) -> list[dict[str, Any]]:
        """The findings significant at ``family_alpha`` after the Holm adjustment."""
        return [f for f in self.findings if f["significant"]]

    @property
    def any_significant(self) -> bool:
        return any(f["significant"] for f in self.findings)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: plain Python numbers, no NaN or inf."""
        return _jsonable({
            "findings": self.findings, "significant": self.significant, "any_significant": self.any_significant,
            "family_alpha": self.family_alpha, "method": self.method, "skipped": self.skipped,
            "n_rows": self.n_rows, "dropped_rows": self.dropped_rows, "noise_scale": self.noise_scale,
            "sigma_known": self.sigma_known, "tests_run": len(self.findings)})


# ----------------------------------------------------------------------------- entry point

def residual_structure(columns: Mapping[str, ArrayLike], resid: ArrayLike, *,
                       periodic: Iterable[str] = ("rotation_deg", "angle_deg"),
                       sigma_known: bool = False, family_alpha: float = 0.01,
                       units: Mapping[str, str] | None = None,
                       labels: Mapping[str, Any] | None = None) -> StructureReport:
    """Test whether a model's standardized residual still depends on the data's columns.

    Parameters
    ----------
    columns : mapping of str to array_like
        Every numeric input and condition column of the data, each of length n (a scalar
        or length-1 column counts as constant). Exact duplicate rows (replicates) are
        welcome. Columns that do not vary, are not numeric, or hold non-finite values are
        skipped with the reason.
    resid : array_like
        Standardized residual per row [noise standard deviations, or a common unknown
        multiple of them], r_i = (measured_i - predicted_i) / s_i. Rows where it is not
        finite are dropped and counted.
    periodic : iterable of str, optional
        Angle columns that also get a periodogram. Their unit (from ``units``, else the
        name's last ``_`` suffix) sets "cycles per turn": 360/period for ``deg``,
        2 pi/period for ``rad``; other units get the period only.
    sigma_known : bool, optional
        True when s_i is a known noise standard deviation. It only changes the unit of
        the amplitudes quoted (see the module notes); every test is studentized.
    family_alpha : float, optional
        Family-wise error rate for ``significant`` (Holm over every test actually run).
    units : mapping of str to str, optional
        Unit of an angle column whose name does not end in it, e.g. ``{"phase": "rad"}``;
        it names the period in the sentence and sets cycles per turn.
    labels : mapping of str to sequence, optional
        Text label columns (lot, build, operator ...), n labels each: tested as groups
        (Kruskal-Wallis over the labels, and label x column slopes;
        :mod:`bearingtrade.fitting.label_tests`), in the same Holm family.

    Returns
    -------
    StructureReport

    Raises
    ------
    ValueError
        When a column's length differs from the residual's, or ``family_alpha`` is not in
        (0, 1): these are programming errors of the caller, not properties of the data.

    Notes
    -----
    Tests run, each on every varying column or pair (see the module docstring):
    Kruskal-Wallis, serial correlation, periodogram (angle columns only), and the
    pairwise interaction F test. Holm's step-down adjustment over the m tests run gives
    ``p_adjusted``; a finding is significant when ``p_adjusted <= family_alpha``. Holm
    controls the family-wise error rate at ``family_alpha`` for any dependence between
    the tests, provided each p-value is valid.
    """
    if not 0.0 < family_alpha < 1.0:
        raise ValueError(f"family_alpha must lie in (0, 1), got {family_alpha!r}")
    units = dict(units or {})
    periodic = set(periodic)
    r_all = np.asarray(resid, dtype=float).ravel()
    n_all = r_all.size
    keep = np.isfinite(r_all)
    r = r_all[keep]
    n = r.size
    skipped: list[dict[str, Any]] = []

    def skip(test: str, cols: list[str], reason: str) -> None:
        skipped.append({"test": test, "columns": cols, "reason": reason})

    cols: dict[str, np.ndarray] = {}
    for name, values in columns.items():
        try:
            x = np.asarray(values, dtype=float).ravel()
        except (TypeError, ValueError):
            skip("all", [name], "the column is not numeric")
            continue
        if x.size == 1:
            x = np.full(n_all, x[0])
        if x.size != n_all:
            raise ValueError(f"column {name!r} has {x.size} values but resid has {n_all}; pass one value per row")
        x = x[keep]
        if not np.all(np.isfinite(x)):
            skip("all", [name], f"the column has {int(np.sum(~np.isfinite(x)))} non-finite values among the "
                                "rows used")
            continue
        if n == 0 or np.ptp(x) <= CONSTANT_RTOL * np.max(np.abs(x)):
            skip("all", [name], "the column does not vary" + (f" (all {x[0]:.6g})" if n else ""))
            continue
        cols[name] = x

    noise_scale = 1.0
    if n >= 2 and not sigma_known:
        noise_scale = _robust_sd(r)
    report = StructureReport([], family_alpha, "", skipped, n, int(n_all - n), noise_scale, sigma_known)
    if n < 2 or np.ptp(r) <= CONSTANT_RTOL * np.max(np.abs(r)):
        reason = ("there are no rows with a finite residual" if n == 0 else
                  "there is a single row: there is no structure to test" if n == 1 else
                  "the residual is constant (within round-off): there is no structure to test")
        skip("all", list(cols), reason)
        report.method = _method_text(family_alpha, {})
        return report

    levels = {name: _levels(x) for name, x in cols.items()}
    r_level = _levels(r)
    r_ranks = _average_ranks(*r_level)
    findings: list[dict[str, Any]] = []

    for name, x in cols.items():
        got = kruskal_test(x, r, _levels_=levels[name], _r_ranks_=(r_ranks, r_level))
        _collect(findings, skip, "kruskal", [name], got)

    for name, x in cols.items():
        others = [(o, levels[o]) for o in cols if o != name]
        groups, group_names = sweep_groups(levels[name], others)
        scores = _normal_scores(r, groups)
        got = serial_correlation(x, r, groups, _levels_=levels[name], _scores_=scores)
        if isinstance(got, dict):
            got["grouped_by"] = group_names
        _collect(findings, skip, "serial", [name], got)
        if name in periodic:
            unit = units.get(name) or _unit_from_name(name)
            got = periodogram_test(x, r, groups, unit=unit, sigma_known=sigma_known, _levels_=levels[name],
                                   _scores_=scores)
            if isinstance(got, dict):
                got["grouped_by"] = group_names
            _collect(findings, skip, "periodogram", [name], got)

    names = list(cols)
    reduced = {name: _reduced(x, levels[name]) for name, x in cols.items()}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            got = interaction_test(cols[a], cols[b], r, sigma_known=sigma_known,
                                   _levels_=(levels[a], levels[b]), _reduced_=(reduced[a], reduced[b]))
            _collect(findings, skip, "interaction", [a, b], got)

    _label_findings(labels, keep, n_all, cols, r, sigma_known, findings, skip)
    p_adj = holm_adjust([f["p_value"] for f in findings])
    for f, pa in zip(findings, p_adj):
        f["p_adjusted"] = float(pa)
        f["significant"] = bool(pa <= family_alpha)
    alone = {f["columns"][0] for f in findings if f["test"] == "kruskal" and f["significant"]}
    for f in findings:
        f["sentence"] = _sentence(f, alone)
    order = {t: i for i, t in enumerate(TESTS)}
    findings.sort(key=lambda f: (f["p_adjusted"], f["p_value"], order[f["test"]]))
    report.findings = [_jsonable(f) for f in findings]
    counts = {t: sum(f["test"] == t for f in findings) for t in TESTS}
    report.method = _method_text(family_alpha, counts)
    return report


def _label_findings(labels, keep, n_all, cols, r, sigma_known, findings, skip) -> None:
    """Label columns as groups: Kruskal-Wallis over the labels, and label x numeric-column slopes."""
    from .label_tests import label_codes, label_interaction, label_kruskal, usable_label
    for name, values in (labels or {}).items():
        if len(values) != n_all:
            raise ValueError(f"label column {name!r} has {len(values)} values but resid has {n_all}")
        codes, _ = label_codes(np.asarray(values, dtype=object)[keep])
        why = usable_label(codes, r.size)
        if why:
            skip("all", [name], why)
            continue
        _collect(findings, skip, "kruskal", [name], label_kruskal(codes, r))
        for other, x in cols.items():
            _collect(findings, skip, "interaction", [name, other], label_interaction(codes, x, r, sigma_known))


def holm_adjust(p_values: ArrayLike) -> np.ndarray:
    """Holm (1979) step-down adjusted p-values.

    Parameters
    ----------
    p_values : array_like
        Unadjusted p-values [-], each in [0, 1].

    Returns
    -------
    ndarray
        Adjusted p-values: the k-th smallest becomes max over j <= k of
        min(1, (m - j + 1) p_(j)). Rejecting those <= alpha controls the family-wise
        error rate at alpha under any dependence.
    """
    p = np.clip(np.asarray(p_values, dtype=float).ravel(), 0.0, 1.0)
    m = p.size
    if m == 0:
        return p
    order = np.argsort(p, kind="stable")
    stepped = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    out = np.empty(m)
    out[order] = stepped
    return out


# ----------------------------------------------------------------------------- the four tests

def kruskal_test(x: ArrayLike, resid: ArrayLike, *, _levels_=None, _r_ranks_=None) -> dict[str, Any] | str:
    """Kruskal-Wallis H test of the residual grouped by one column, with Spearman's rho.

    Parameters
    ----------
    x : array_like
        The grouping column [its own unit], n values.
    resid : array_like
        Standardized residual [-], n values.

    Returns
    -------
    dict or str
        The finding (``statistic`` = H corrected for ties, chi-square with groups - 1
        degrees of freedom; ``groups``, ``binned``, ``spearman_rho``), or the reason the
        test is meaningless here.

    Notes
    -----
    Kruskal & Wallis (1952). Groups as in the first release: the distinct
    values of x when there are at most 10, else ``min(10, max(3, n // 8))`` quantile bins
    (empty bins dropped). Needs n >= 6 and at least one group with two rows (with one
    row per group H is fixed at n - 1 and says nothing). Spearman's rho (Pearson on
    average ranks) gives the direction; it is None when undefined.
    """
    from scipy import special
    x = np.asarray(x, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    n = r.size
    xu, xinv, xcnt = _levels_ if _levels_ is not None else _levels(x)
    if xu.size < 2:
        return "the column does not vary"
    if n < 6:
        return f"only {n} rows (Kruskal-Wallis needs at least 6)"
    if _r_ranks_ is None:
        lev = _levels(r)
        _r_ranks_ = (_average_ranks(*lev), lev)
    r_ranks, (ru, _, rcnt) = _r_ranks_
    if ru.size < 2:
        return "the residual is constant"
    binned = xu.size > DISCRETE_LEVELS
    if binned:
        k = int(min(KRUSKAL_BINS, max(3, n // 8)))
        edges = np.quantile(x, np.linspace(0.0, 1.0, k + 1))
        g = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, k - 1)
    else:
        g = xinv
    counts = np.bincount(g)
    sums = np.bincount(g, weights=r_ranks)
    used = counts > 0
    k_used = int(used.sum())
    if k_used < 2:
        return "the column falls into a single group"
    if k_used >= n:
        return "every group holds a single row"
    tie = 1.0 - float(np.sum(rcnt.astype(float) ** 3 - rcnt)) / (float(n) ** 3 - n)
    h = (12.0 / (n * (n + 1.0)) * float(np.sum(sums[used] ** 2 / counts[used])) - 3.0 * (n + 1)) / tie
    h = max(h, 0.0)
    p = float(special.chdtrc(k_used - 1, h))              # chi-square survival
    x_ranks = _average_ranks(xu, xinv, xcnt)
    rho = _pearson(x_ranks, r_ranks)
    return {"statistic": h, "statistic_name": "Kruskal-Wallis H", "p_value": p, "dof": k_used - 1,
            "groups": k_used, "binned": bool(binned), "spearman_rho": rho}


def sweep_groups(x_levels, others: list[tuple[str, tuple]]) -> tuple[np.ndarray, list[str]]:
    """The sweeps of one column: groups of rows that share the values of the other columns.

    Parameters
    ----------
    x_levels : tuple
        ``(unique values, inverse codes, counts)`` of the ordering column.
    others : list of (name, levels)
        The other varying columns and their levels, as for ``x_levels``.

    Returns
    -------
    groups : ndarray of int
        Group code per row (0 .. G-1).
    names : list of str
        The columns that define the groups (empty: the whole data set is one sweep).

    Notes
    -----
    Rows are grouped by every other column. A grouping is accepted when at least half
    the rows lie in groups holding ``SWEEP_MIN_POINTS`` or more distinct values of the
    ordering column; otherwise the other column with the most distinct values (the one
    least like a set of test conditions, for example a temperature that drifts with
    the rotation) is dropped from the key and the rule applied again. With no column
    left, the whole data set is one sweep. So 3 preloads x 40 temperatures are ordered
    by temperature within each preload, and by preload within each temperature.
    """
    _, xinv, _ = x_levels
    n = xinv.size
    kx = int(xinv.max()) + 1 if n else 1
    keep = sorted(others, key=lambda o: o[1][0].size)
    while keep:
        # G groups leave at most 1.5 (n - G) rows in groups of 3 or more rows: need G <= 2n/3
        if 3 * keep[-1][1][0].size > 2 * n:
            keep.pop()
            continue
        g = _combine([lev[1] for _, lev in keep])
        pair = np.sort(g * kx + xinv)
        first = np.ones(n, dtype=bool)
        first[1:] = pair[1:] != pair[:-1]
        distinct = np.bincount(pair[first] // kx, minlength=int(g.max()) + 1)
        if np.sum(distinct[g] >= SWEEP_MIN_POINTS) * 2 >= n:
            return g, [name for name, _ in keep]
        keep.pop()
    return np.zeros(n, dtype=np.int64), []


def serial_correlation(x: ArrayLike, resid: ArrayLike, groups: ArrayLike | None = None, *,
                       _levels_=None, _scores_=None) -> dict[str, Any] | str:
    """Pooled lag-1 autocorrelation of the residual ordered by a column, within sweeps.

    Parameters
    ----------
    x : array_like
        The column to order the rows by [its own unit], n values.
    resid : array_like
        Standardized residual [-], one per row, in the rows' own order.
    groups : array_like of int, optional
        Sweep code per row (see :func:`sweep_groups`); default one sweep.

    Returns
    -------
    dict or str
        The finding (``statistic`` = ``lag1``, the pooled lag-1 autocorrelation; ``z``,
        its standardized value; ``lag1_null_mean`` and ``lag1_null_sd``; ``pairs``,
        ``points``, ``sweeps``), or the reason the test is meaningless here.

    Notes
    -----
    1. The residual is replaced by its normal scores within each sweep (module notes).
    2. Rows with the same sweep and the same x (replicates) are collapsed to their mean
       score z_j with weight w_j (their count): ties in x then can neither fake
       correlation (replicates next to each other) nor hide it.
    3. With e_j = sqrt(w_j) (z_j - weighted sweep mean), which has equal variance at
       every point under the null, the statistic is rho = sum e_j e_j+1 / sum e_j^2
       over neighbours in x within a sweep: a Durbin-Watson-type ratio of quadratic
       forms e'Ae / e'e, with e = M v the projection that removes the sweep means.
    4. Under Gaussian white noise its exact mean and variance follow from
       E[rho^k] = E[(v'MAMv)^k] / E[(v'Mv)^k] (the ratio is independent of its
       denominator; Durbin & Watson 1950): mean = tr(MA)/nu and
       E[rho^2] = (tr(MA)^2 + 2 tr(MAMA)) / (nu (nu + 2)), nu = points - sweeps.
       The p-value is two-sided from the normal approximation with those moments
       (a smooth residual makes neighbours alike, rho > 0; a ripple near the sampling
       rate makes them alternate, rho < 0). Centering within sweeps gives the
       familiar mean of about -1/points; the moments include it.
    Sweeps with fewer than ``SWEEP_MIN_POINTS`` distinct x are left out (in a sweep of
    two the centred pair is always anti-correlated whatever the residual). Needs at
    least ``SERIAL_MIN_PAIRS`` pairs and ``SERIAL_MIN_DOF`` degrees of freedom.
    """
    from scipy import special
    x = np.asarray(x, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    n = r.size
    g = np.zeros(n, dtype=np.int64) if groups is None else np.asarray(groups).astype(np.int64).ravel()
    xu, xinv, _ = _levels_ if _levels_ is not None else _levels(x)
    if xu.size < SWEEP_MIN_POINTS:
        return f"the column has only {xu.size} distinct values (the serial test needs {SWEEP_MIN_POINTS})"
    kx = xu.size
    ukey, kinv, _ = _levels(g * kx + xinv)
    pg = ukey // kx
    distinct = np.bincount(pg)
    ok_point = distinct[pg] >= SWEEP_MIN_POINTS
    if not np.any(ok_point):
        return f"no sweep holds {SWEEP_MIN_POINTS} distinct values of the column"
    ok_row = ok_point[kinv]
    rows = np.flatnonzero(ok_row)
    # renumber the sweeps and points that are used
    pinv = _dense(kinv[rows])[0]
    psel_u = np.flatnonzero(ok_point)
    # scores within a sweep do not depend on the other sweeps: those of all rows serve here
    scores = (_scores_ if _scores_ is not None else _normal_scores(r, g))[rows]
    w = np.bincount(pinv).astype(float)
    z = np.bincount(pinv, weights=scores) / w
    pgrp = _dense(pg[psel_u])[0]                                 # sweep of each point, sorted
    m, n_sweeps = z.size, int(pgrp.max()) + 1
    wg = np.bincount(pgrp, weights=w)
    mean_g = np.bincount(pgrp, weights=w * z) / wg
    sw = np.sqrt(w)
    e = sw * (z - mean_g[pgrp])
    q = sw / np.sqrt(wg[pgrp])
    same = pgrp[1:] == pgrp[:-1]                                 # neighbours in x within one sweep
    n_pairs = int(same.sum())
    nu = m - n_sweeps
    if n_pairs < SERIAL_MIN_PAIRS or nu < SERIAL_MIN_DOF:
        return (f"only {n_pairs} neighbour pairs and {nu} degrees of freedom after collapsing replicates "
                f"(the serial test needs {SERIAL_MIN_PAIRS} and {SERIAL_MIN_DOF})")
    den = float(e @ e)
    if den <= 0.0:
        return "the residual is constant within every sweep"
    lag = same * (e[1:] * e[:-1])
    rho = float(lag.sum()) / den
    # exact null moments of e'Ae/e'e, A = 1/2 on each neighbour pair, M = I - sum_g q_g q_g'
    qq = same * (q[1:] * q[:-1])
    qaq = np.bincount(pgrp[1:], weights=qq, minlength=n_sweeps)      # q_g' A q_g per sweep
    aq = np.zeros(m)
    aq[:-1] += 0.5 * same * q[1:]
    aq[1:] += 0.5 * same * q[:-1]
    tr_ma = -float(qaq.sum())
    tr_mama = 0.5 * n_pairs - 2.0 * float(aq @ aq) + float(qaq @ qaq)
    mean = tr_ma / nu
    var = (tr_ma**2 + 2.0 * tr_mama) / (nu * (nu + 2.0)) - mean**2
    sd = math.sqrt(max(var, 1e-300))
    zstat = (rho - mean) / sd
    p = float(2.0 * special.ndtr(-abs(zstat)))
    return {"statistic": rho, "statistic_name": "pooled lag-1 autocorrelation of normal scores",
            "p_value": p, "lag1": rho, "z": zstat, "lag1_null_mean": mean, "lag1_null_sd": sd,
            "pairs": n_pairs, "points": m, "sweeps": n_sweeps, "rows_used": int(rows.size)}


def periodogram_test(angle: ArrayLike, resid: ArrayLike, groups: ArrayLike | None = None, *,
                     unit: str = "deg", sigma_known: bool = False,
                     oversampling: int = OVERSAMPLING, _levels_=None, _scores_=None) -> dict[str, Any] | str:
    """Generalised Lomb-Scargle periodogram of the residual along an angle, with a false-alarm probability.

    Parameters
    ----------
    angle : array_like
        Angle per row [``unit``], any sampling (uneven, repeated, several turns).
    resid : array_like
        Standardized residual [-], n values.
    groups : array_like of int, optional
        Sweep code per row (see :func:`sweep_groups`); each sweep's offset is removed.
    unit : str, optional
        ``"deg"`` or ``"rad"`` give cycles per turn; any other unit gives the period only.
    sigma_known : bool, optional
        Whether one unit of r is one noise standard deviation (see the module notes).
    oversampling : int, optional
        Frequency grid spacing is 1/(oversampling x span).

    Returns
    -------
    dict or str
        The finding (``statistic`` = GLS power of the highest peak, the fraction of the
        residual variance a sinusoid at that frequency explains; ``p_value`` = its
        false-alarm probability; ``period``, ``period_unit``, ``period_deg``,
        ``cycles_per_turn``, ``amplitude`` [r units], ``amplitude_noise_sd``, and the
        range searched), or the reason the test is meaningless here.

    Notes
    -----
    Power. The floating-mean generalised Lomb-Scargle power of Zechmeister & Kuerster
    (2009, Eqs. 4-20) of the normal scores of r within each sweep (module notes), with
    equal weight per row. Its sums are evaluated with FFTs (Press & Rybicki 1989): the
    angles are assigned to the nearest of B <= 2^16 equal bins over the span (B = 8 x
    the distinct angles, rounded up to a power of two), the within-bin scatter stays in
    the total variance, so this is the row-level periodogram with each angle moved by
    at most half a bin. The highest grid peak is refined on a fine local grid.

    Grid. From one cycle over the span, 1/span, to the pseudo-Nyquist frequency
    1/(2 x median spacing of the distinct angles), in steps of 1/(oversampling x span).
    The top is capped at 1/(8 x bin width), where the binning attenuates an amplitude by
    at most 2.6 % (sinc(1/8)). It is twice the mean Nyquist frequency (distinct angles /
    (2 x span)), so it only binds for strongly clustered sampling or more than 2^13
    distinct angles; then the shortest period searched is 8 bins, span/8192 (0.044 deg
    on one turn, about 8000 cycles per turn). Periods
    longer than the span are trends, left to the Kruskal-Wallis and serial tests.

    False alarm. Baluev (2008), Eq. 6 with Table 1 for this normalization: the
    probability that white Gaussian noise gives a peak this high anywhere in
    [0, f_max], FAP = 1 - (1 - FAP_single) exp(-tau), FAP_single = (1 - Z)^(N_K/2),
    tau = gamma(N_H) W (1 - Z)^((N_K - 1)/2) sqrt(N_H Z / 2), W = f_max sqrt(4 pi var(t)),
    gamma(N) = sqrt(2/N) Gamma(N/2)/Gamma((N-1)/2), N_H = rows - sweeps and
    N_K = N_H - 2. It is an upper bound tight at small FAP, slightly conservative here
    because the search starts at 1/span, not 0.

    Amplitude. A sinusoid at the peak frequency is fitted by least squares to r itself
    (sweep offsets removed): ``amplitude`` is its semi-amplitude in r units,
    ``amplitude_noise_sd`` the same divided by the noise standard deviation (1 when
    ``sigma_known``, else 1.4826 x MAD of what the sinusoid leaves).
    """
    a = np.asarray(angle, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    n = r.size
    g = np.zeros(n, dtype=np.int64) if groups is None else _dense(groups)[0]
    n_sweeps = int(g.max()) + 1 if n else 0
    ua = _levels_[0] if _levels_ is not None else np.unique(a)
    if ua.size < PERIODOGRAM_MIN_ANGLES:
        return f"only {ua.size} distinct angles (the periodogram needs {PERIODOGRAM_MIN_ANGLES})"
    n_h = n - n_sweeps
    if n_h < PERIODOGRAM_MIN_DOF:
        return f"only {n_h} degrees of freedom after the sweep offsets (the periodogram needs {PERIODOGRAM_MIN_DOF})"
    s = _scores_ if _scores_ is not None else _normal_scores(r, g)
    yy = float(np.mean(s**2)) - float(np.mean(s)) ** 2
    if yy <= 0.0:
        return "the residual is constant within every sweep"
    t = a - ua[0]
    span = float(ua[-1] - ua[0])
    # a smooth dependence (a bump, a parabola) is not a period: remove a low-order trend in the angle from the
    # residual first, then take the normal scores of what is left
    r, trend_p = _remove_trend(r, t / span if span > 0 else t, g, n_sweeps)
    scale_r = float(np.max(np.abs(r - np.mean(r)))) if r.size else 0.0
    if scale_r <= 1e-9 * max(float(np.max(np.abs(np.asarray(resid, dtype=float)))), 1e-300):
        return (f"smooth dependence on the angle; no period resolvable (a degree-{PERIODOGRAM_TREND_DEGREE} trend "
                f"explains the whole residual)")
    s = _normal_scores(r, g)
    yy = float(np.mean(s**2)) - float(np.mean(s)) ** 2
    if yy <= 1e-24:
        return (f"smooth dependence on the angle; no period resolvable (a degree-{PERIODOGRAM_TREND_DEGREE} trend "
                f"explains the whole residual)")
    bins = int(min(MAX_ANGLE_BINS, 1 << int(math.ceil(math.log2(max(8 * ua.size, 64))))))
    width = span / (bins - 1)
    j = np.rint(t / width).astype(np.int64)
    f_nyq = 1.0 / (2.0 * float(np.median(np.diff(ua))))
    f_hi = min(f_nyq, 1.0 / (8.0 * width))
    f_lo = PERIODOGRAM_MIN_CYCLES / span
    if f_lo > f_hi:
        return (f"smooth dependence on the angle; no period resolvable (the span of {span:.3g} holds no "
                f"{PERIODOGRAM_MIN_CYCLES:g} cycles of any period above the sample spacing)")
    from scipy import fft
    n_fft = fft.next_fast_len(int(oversampling * bins), real=True)
    df = 1.0 / (n_fft * width)
    k = np.arange(int(math.ceil(f_lo / df - 1e-9)), int(math.floor(f_hi / df + 1e-9)) + 1)
    if k.size == 0:
        return "the sampling leaves no frequency between one cycle per span and the Nyquist frequency"
    w = np.bincount(j, minlength=bins) / n
    wy = np.bincount(j, weights=s, minlength=bins) / n
    fw = fft.rfft(w, n_fft)
    fy = fft.rfft(wy, n_fft)
    y_mean = float(wy.sum())
    power = _gls_power(fw.real[k], -fw.imag[k], fw.real[2 * k], -fw.imag[2 * k],
                       fy.real[k], -fy.imag[k], y_mean, yy)
    best = int(np.argmax(power))
    # refine the peak on the binned data, directly, between the neighbouring grid points
    occupied = np.flatnonzero(w)
    tb, wb, wyb = occupied * width, w[occupied], wy[occupied]
    f_fine = np.clip(np.linspace(k[max(best - 1, 0)] * df, k[min(best + 1, k.size - 1)] * df, 41), f_lo, f_hi)
    p_fine = _gls_direct(f_fine, tb, wb, wyb, y_mean, yy)
    if p_fine.max() > power[best]:
        f_best, z_best = float(f_fine[np.argmax(p_fine)]), float(p_fine.max())
    else:
        f_best, z_best = float(k[best] * df), float(power[best])
    z_best = min(max(z_best, 0.0), 1.0)
    # a period repeats: fitted on each half of the span alone, the sinusoid at the peak period must have the
    # same amplitude and phase. A smooth bump that the sinusoid happens to fit over the whole span does not
    # (its halves differ by about the amplitude itself); a real ripple does, within the halves' errors.
    # Checked when the span holds few cycles (< PERIODOGRAM_CHECK_CYCLES), where a bump can pass for a period.
    period_t = 1.0 / f_best
    match = None
    if span / period_t < PERIODOGRAM_CHECK_CYCLES:
        halves = []
        for sel in (t < 0.5 * span, t >= 0.5 * span):
            if sel.sum() < 6:
                break
            ph = 2.0 * np.pi * t[sel] / period_t
            X = np.column_stack([np.ones(sel.sum()), np.cos(ph), np.sin(ph)])
            coef_h, *_ = np.linalg.lstsq(X, s[sel], rcond=None)
            left = s[sel] - X @ coef_h
            cov_h = np.linalg.pinv(X.T @ X) * float(left @ left) / max(sel.sum() - 3, 1)
            halves.append((coef_h[1:], float(cov_h[1, 1] + cov_h[2, 2])))
        if len(halves) == 2:
            diff = float(np.hypot(*(halves[0][0] - halves[1][0])))
            size = 0.5 * (float(np.hypot(*halves[0][0])) + float(np.hypot(*halves[1][0])))
            err = math.sqrt(halves[0][1] + halves[1][1])
            match = {"difference": diff, "amplitude": size, "error": err}
    repeats = match is None or match["difference"] <= 0.25 * match["amplitude"] + 3.0 * match["error"]
    fap = baluev_fap(z_best, n_h + 1, f_hi, float(np.var(t)))
    p_period = fap if repeats else 1.0  # no period is claimed for what does not repeat
    # amplitude of the sinusoid in r units, sweep offsets removed
    phase = 2.0 * np.pi * f_best * t
    basis = np.stack([np.cos(phase), np.sin(phase), r])
    sums = np.stack([np.bincount(g, weights=row, minlength=n_sweeps) for row in basis])
    centred = basis - (sums / np.bincount(g, minlength=n_sweeps))[:, g]
    c, sn, rc = centred
    gram = np.array([[c @ c, c @ sn], [c @ sn, sn @ sn]])
    coef = np.linalg.lstsq(gram, np.array([c @ rc, sn @ rc]), rcond=None)[0]
    amplitude = float(math.hypot(*coef))
    noise = 1.0 if sigma_known else _robust_sd(rc - coef[0] * c - coef[1] * sn)
    period = 1.0 / f_best
    turn = {"deg": 360.0, "rad": 2.0 * math.pi}.get(unit)
    return {"statistic": z_best, "statistic_name": "generalised Lomb-Scargle power", "p_value": p_period,
            "false_alarm_probability": fap, "repeats": bool(repeats), "repeat_match": match, "period": period, "period_unit": unit,
            "period_deg": period * 360.0 / turn if turn else None,
            "cycles_per_turn": turn / period if turn else None,
            "amplitude": amplitude, "amplitude_noise_sd": amplitude / noise if noise > 0 else None,
            "shortest_period_searched": 1.0 / f_hi, "longest_period_searched": 1.0 / f_lo,
            "span": span, "cycles_in_span": span / period, "trend_removed_degree": PERIODOGRAM_TREND_DEGREE,
            "trend_p_value": trend_p, "frequencies": int(k.size), "angle_bins": bins}


def _remove_trend(values: np.ndarray, x: np.ndarray, g: np.ndarray, n_sweeps: int) -> tuple[np.ndarray, float]:
    """``values`` less their sweep offsets and a polynomial of degree :data:`PERIODOGRAM_TREND_DEGREE` in ``x``
    (least squares), plus the trend's F-test p-value (1 when it cannot be tested) [-]."""
    from scipy import stats
    v = np.asarray(values, dtype=float)
    n = v.size
    counts = np.maximum(np.bincount(g, minlength=n_sweeps), 1)

    def centred(col):  # within-sweep centring: the same as fitting one offset per sweep (Frisch-Waugh)
        return col - (np.bincount(g, weights=col, minlength=n_sweeps) / counts)[g]
    v0 = centred(v)
    powers = np.column_stack([centred(x ** d) for d in range(1, PERIODOGRAM_TREND_DEGREE + 1)])
    coef, *_ = np.linalg.lstsq(powers, v0, rcond=None)
    out = v0 - powers @ coef
    rss0, rss1 = float(np.sum(v0 ** 2)), float(np.sum(out ** 2))
    dof = n - n_sweeps - PERIODOGRAM_TREND_DEGREE
    p = 1.0
    if dof > 0 and rss1 > 1e-24 * max(rss0, 1e-300) and rss0 > rss1:
        f = ((rss0 - rss1) / PERIODOGRAM_TREND_DEGREE) / (rss1 / dof)
        p = float(stats.f.sf(f, PERIODOGRAM_TREND_DEGREE, dof))
    elif dof > 0 and rss0 > 0:
        p = 0.0
    # the mean of the sweep offsets is put back (the periodogram floats its own mean)
    return out + float(np.mean(v)), p


def baluev_fap(z: float, n: int, f_max: float, t_variance: float) -> float:
    """False-alarm probability of the highest floating-mean Lomb-Scargle peak (Baluev 2008).

    Parameters
    ----------
    z : float
        Normalized power of the highest peak [-], in [0, 1].
    n : int
        Number of data points [-] (N_H = n - 1 degrees of freedom under the null).
    f_max : float
        Highest frequency searched [cycles per unit of t].
    t_variance : float
        Variance of the sampling times t [unit of t squared].

    Returns
    -------
    float
        FAP = 1 - (1 - FAP_single) exp(-tau), Eq. 6 of Baluev (2008) with the "standard"
        normalization of Table 1 (see :func:`periodogram_test`), computed in logs so that
        tiny values keep their precision; in [0, 1].
    """
    from scipy.special import gammaln
    n_h, n_k = n - 1.0, n - 3.0
    if z <= 0.0 or n_k <= 1.0:
        return 1.0
    if z >= 1.0:
        return 0.0
    log1m = math.log1p(-z)
    w = f_max * math.sqrt(4.0 * math.pi * t_variance)
    if w <= 0.0:
        return 1.0
    log_gamma = 0.5 * math.log(2.0 / n_h) + gammaln(n_h / 2.0) - gammaln((n_h - 1.0) / 2.0)
    tau = math.exp(log_gamma + math.log(w) + 0.5 * (n_k - 1.0) * log1m + 0.5 * math.log(0.5 * n_h * z))
    fap = -math.expm1(-tau) + math.exp(0.5 * n_k * log1m - tau)
    return float(min(max(fap, 0.0), 1.0))


def interaction_test(a: ArrayLike, b: ArrayLike, resid: ArrayLike, *, sigma_known: bool = False,
                     _levels_=None, _reduced_=None) -> dict[str, Any] | str:
    """F test of the linear-by-linear interaction of two columns in the residual.

    Parameters
    ----------
    a, b : array_like
        The two columns [their own units], n values each.
    resid : array_like
        Standardized residual [-], n values.
    sigma_known : bool, optional
        Whether one unit of r is one noise standard deviation.

    Returns
    -------
    dict or str
        The finding (``statistic`` = F on (1, ``dof``); ``coefficient``, the change of r
        per standard deviation of a times standard deviation of b; and
        ``coefficient_noise_sd``), or the reason the test is meaningless here.

    Notes
    -----
    Ordinary least squares, r ~ 1 + f(a) + g(b) + z_a z_b, with z the column
    standardized over the rows. Each main effect f, g is one dummy per level for a
    column of at most 10 distinct values (a test-condition grid) and a cubic polynomial
    otherwise, so a curved main effect cannot leak into the product term. The F
    statistic tests the one product term (Frisch-Waugh: the product residualized on the
    main effects); under Gaussian noise it is F(1, n - p) exactly. A product that the
    main effects already span (a design that never crosses a and b) is "not estimable".

    A column with more than 50 distinct values is replaced by the mean of its quantile
    bin (50 bins) before the fit, so the work is a weighted fit on at most 2500 cells
    plus the within-cell scatter: O(n) for any n, at the price of structure finer than
    1/50 of the column's range, which a product term cannot represent anyway.

    This tests the interaction a product represents: a residual like (T - 20)(F - 110).
    It has little power against an interaction of zero linear-by-linear part (for
    example (T - 20)^2 (F - 110) on a symmetric grid). r is used as it is, not ranked,
    because a monotone transform of additive main effects is not additive.
    """
    a = np.asarray(a, dtype=float).ravel()
    b = np.asarray(b, dtype=float).ravel()
    r = np.asarray(resid, dtype=float).ravel()
    n = r.size
    la, lb = _levels_ if _levels_ is not None else (_levels(a), _levels(b))
    if la[0].size < 2 or lb[0].size < 2:
        return "a column does not vary"
    (ca, va), (cb, vb) = _reduced_ if _reduced_ is not None else (_reduced(a, la), _reduced(b, lb))
    kb = vb.size
    cell_all = ca * kb + cb
    count = np.bincount(cell_all, minlength=va.size * kb)
    cells = np.flatnonzero(count)
    index = np.full(count.size, -1, dtype=np.int64)
    index[cells] = np.arange(cells.size)
    ci = index[cell_all]
    w = count[cells].astype(float)
    rc = r - float(np.mean(r))
    sr = np.bincount(ci, weights=rc)
    ybar = sr / w
    within = float(np.sum(rc**2) - np.sum(sr * ybar))
    within = max(within, 0.0)
    xa, xb = va[cells // kb], vb[cells % kb]
    ia, ib = cells // kb, cells % kb
    ma = _main_basis(ia, xa, w, la[0].size <= DISCRETE_LEVELS)
    mb = _main_basis(ib, xb, w, lb[0].size <= DISCRETE_LEVELS)
    sw = np.sqrt(w)
    x0 = np.column_stack([np.ones(cells.size), ma, mb]) * sw[:, None]
    za = (xa - np.average(xa, weights=w)) / math.sqrt(np.average((xa - np.average(xa, weights=w)) ** 2, weights=w))
    zb = (xb - np.average(xb, weights=w)) / math.sqrt(np.average((xb - np.average(xb, weights=w)) ** 2, weights=w))
    prod = za * zb * sw
    y = ybar * sw
    coef0, _, rank0, _ = np.linalg.lstsq(x0, np.column_stack([y, prod]), rcond=None)
    resid0 = np.column_stack([y, prod]) - x0 @ coef0
    yr, pr = resid0[:, 0], resid0[:, 1]
    pp = float(pr @ pr)
    if pp <= 1e-8 * float(prod @ prod):
        return "the design does not cross the two columns: their product is a sum of main effects"
    dof = int(n - rank0 - 1)
    if dof < INTERACTION_MIN_DOF:
        return (f"only {dof} residual degrees of freedom after the main effects and the product "
                f"(the interaction test needs {INTERACTION_MIN_DOF})")
    coef = float(pr @ yr) / pp
    rss0 = within + float(yr @ yr)
    ss_int = coef * coef * pp
    rss1 = max(rss0 - ss_int, 0.0)
    from scipy import special
    if rss1 <= 1e-14 * max(rss0, 1e-300):
        f_stat, p = STATISTIC_CAP, 0.0
    else:
        f_stat = min(ss_int / (rss1 / dof), STATISTIC_CAP)
        p = float(special.fdtrc(1, dof, f_stat))              # F survival
    if sigma_known:
        noise = 1.0
    else:
        fitted = yr - coef * pr                       # cell residual of the full model, weighted
        row_resid = rc - ybar[ci] + (fitted / sw)[ci]
        noise = _robust_sd(row_resid)
    return {"statistic": f_stat, "statistic_name": "interaction F", "p_value": p, "dof": dof,
            "coefficient": coef, "coefficient_noise_sd": coef / noise if noise > 0 else None,
            "cells": int(cells.size)}


# ----------------------------------------------------------------------------- helpers

def _levels(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sorted distinct values, code per row, count per value), as np.unique but faster on 1e6 rows."""
    n = x.size
    order = np.argsort(x)
    xs = x[order]
    first = np.ones(n, dtype=bool)
    first[1:] = xs[1:] != xs[:-1]
    inv = np.empty(n, dtype=np.int64)
    inv[order] = np.cumsum(first) - 1
    starts = np.flatnonzero(first)
    return xs[first], inv, np.diff(np.append(starts, n))


def _average_ranks(u: np.ndarray, inv: np.ndarray, cnt: np.ndarray) -> np.ndarray:
    """Average (mid) ranks, 1-based, from a column's levels."""
    before = np.cumsum(cnt) - cnt
    return (before + (cnt + 1) / 2.0)[inv]


def _pearson(x: np.ndarray, y: np.ndarray) -> float | None:
    xc, yc = x - x.mean(), y - y.mean()
    den = math.sqrt(float(xc @ xc) * float(yc @ yc))
    if den <= 0.0:
        return None
    return float(min(1.0, max(-1.0, float(xc @ yc) / den)))


def _normal_scores(r: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Normal scores within groups: Phi^-1((rank - 3/8)/(size + 1/4)), ties averaged (Blom 1958)."""
    from scipy.special import ndtri
    n = r.size
    by_r = np.argsort(r)
    # a stable sort on 16-bit codes is a radix sort: O(n)
    key = g[by_r].astype(np.int16) if g.size and int(g.max()) < 2**15 else g[by_r]
    order = by_r[np.argsort(key, kind="stable")]
    gs, rs = g[order], r[order]
    idx = np.arange(n)
    new_group = np.ones(n, dtype=bool)
    new_group[1:] = gs[1:] != gs[:-1]
    start = np.maximum.accumulate(np.where(new_group, idx, 0))
    avg = (idx - start + 1).astype(float)
    tied = np.zeros(n, dtype=bool)
    tied[1:] = (rs[1:] == rs[:-1]) & ~new_group[1:]
    if tied.any():
        run = np.cumsum(~tied) - 1
        avg = (np.bincount(run, weights=avg) / np.bincount(run))[run]
    size = np.bincount(gs)[gs]
    out = np.empty(n)
    out[order] = ndtri((avg - 0.375) / (size + 0.25))
    return out


def _combine(codes: list[np.ndarray]) -> np.ndarray:
    g = np.zeros(codes[0].size, dtype=np.int64)
    for c in codes:
        g = _dense(g * (int(c.max()) + 1) + c)[0]
    return g


def _dense(code: np.ndarray) -> tuple[np.ndarray, int]:
    """Renumber non-negative integer codes to 0..k-1 in sorted order; returns (codes, k)."""
    code = np.asarray(code, dtype=np.int64).ravel()
    if code.size == 0:
        return code, 0
    top = int(code.max()) + 1
    if top <= 4 * code.size + 1024:
        present = np.bincount(code, minlength=top) > 0
        remap = np.cumsum(present) - 1
        return remap[code], int(remap[-1]) + 1
    u, inv = np.unique(code, return_inverse=True)   # sort-based (the hash path is slower here)
    return inv.ravel().astype(np.int64), int(u.size)


def _robust_sd(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        return 1.0
    mad = MAD_TO_SD * float(np.median(np.abs(x - np.median(x))))
    if mad > 0.0:
        return mad
    sd = float(np.std(x))
    return sd if sd > 0.0 else 0.0


def _reduced(x: np.ndarray, levels) -> tuple[np.ndarray, np.ndarray]:
    """Level code per row and level values, with at most INTERACTION_LEVELS levels (quantile-bin means)."""
    u, inv, _ = levels
    if u.size <= INTERACTION_LEVELS:
        return inv, u
    edges = np.quantile(x, np.linspace(0.0, 1.0, INTERACTION_LEVELS + 1))
    code = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, INTERACTION_LEVELS - 1)
    cnt = np.bincount(code, minlength=INTERACTION_LEVELS)
    used = np.flatnonzero(cnt)
    remap = np.full(INTERACTION_LEVELS, -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    means = np.bincount(code, weights=x, minlength=INTERACTION_LEVELS)[used] / cnt[used]
    return remap[code], means


def _main_basis(level: np.ndarray, value: np.ndarray, w: np.ndarray, discrete: bool) -> np.ndarray:
    """Main-effect columns on the cells: dummies per level (first dropped) or a weighted cubic."""
    if discrete:
        lv = np.unique(level, return_inverse=True)[1]
        k = int(lv.max()) + 1
        return (lv[:, None] == np.arange(1, k)[None, :]).astype(float)
    mu = np.average(value, weights=w)
    sd = math.sqrt(np.average((value - mu) ** 2, weights=w))
    z = (value - mu) / sd
    degree = min(3, np.unique(value).size - 1)
    return np.column_stack([z**d for d in range(1, degree + 1)])


def _gls_power(c, s, c2, s2, yc, ys, y_mean, yy):
    """Normalized floating-mean GLS power from weighted sums (Zechmeister & Kuerster 2009, Eqs. 5-20).

    Weights sum to 1; c, s = sum w cos, sum w sin; c2, s2 the same at twice the frequency;
    yc, ys = sum w y cos, sum w y sin; y_mean = sum w y; yy = weighted variance of y.
    """
    ych = yc - y_mean * c
    ysh = ys - y_mean * s
    cc = 0.5 * (1.0 + c2) - c * c
    ss = 0.5 * (1.0 - c2) - s * s
    cs = 0.5 * s2 - c * s
    d = cc * ss - cs * cs
    ok = d > 1e-9
    num = ss * ych**2 + cc * ysh**2 - 2.0 * cs * ych * ysh
    p = np.where(ok, num / np.where(ok, d, 1.0) / yy, 0.0)
    return np.clip(p, 0.0, 1.0)


def _gls_direct(freqs, t, w, wy, y_mean, yy):
    ph = 2.0 * np.pi * np.outer(freqs, t)
    cos, sin = np.cos(ph), np.sin(ph)
    cos2, sin2 = 2.0 * cos * cos - 1.0, 2.0 * sin * cos
    return _gls_power(cos @ w, sin @ w, cos2 @ w, sin2 @ w, cos @ wy, sin @ wy, y_mean, yy)


def _collect(findings: list, skip, test: str, cols: list[str], got: dict[str, Any] | str) -> None:
    if isinstance(got, str):
        skip(test, cols, got)
        return
    got = {"test": test, "columns": cols, **got}
    got["statistic"] = float(min(max(got["statistic"], -STATISTIC_CAP), STATISTIC_CAP))
    got["p_value"] = float(min(max(got["p_value"], 0.0), 1.0))
    findings.append(got)


def _unit_from_name(name: str) -> str:
    return name.rsplit("_", 1)[-1] if "_" in name else "-"


def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def _sentence(f: dict[str, Any], alone: set[str]) -> str:
    """Plain English with the numbers; ``alone`` holds the columns with a significant Kruskal-Wallis test."""
    from ..formats import fmt_p
    test, cols, p = f["test"], f["columns"], fmt_p(f["p_value"])
    adj = f" (Holm-adjusted {fmt_p(f['p_adjusted'])})" if f["p_adjusted"] != f["p_value"] else ""
    sig = f["significant"]
    if test == "kruskal":
        rho = f.get("spearman_rho")
        direction = ""
        if rho is not None:
            direction = f"; Spearman rho = {rho:+.2f}"
        groups = f"{f['groups']} {'quantile bins' if f['binned'] else 'labels' if f.get('label') else 'values'}"
        stat = f"Kruskal-Wallis H = {_fmt(f['statistic'])} over {groups}, p = {p}{adj}{direction}"
        return (f"the residual depends on {cols[0]} ({stat})" if sig else
                f"no dependence on {cols[0]} is evident ({stat})")
    if test == "serial":
        within = f" within groups of {', '.join(f['grouped_by'])}" if f.get("grouped_by") else ""
        stat = (f"lag-1 r = {f['lag1']:.2f}, white noise {f['lag1_null_mean']:+.3f} +/- {f['lag1_null_sd']:.3f}, "
                f"p = {p}{adj}")
        if sig:
            kind = "serially correlated" if f["lag1"] > f["lag1_null_mean"] else "alternating (anti-correlated)"
            return f"the residual is {kind} along {cols[0]}{within} ({stat})"
        return f"no serial correlation along {cols[0]}{within} is evident ({stat})"
    if test == "periodogram":
        unit = f["period_unit"]
        num = f"{f['period']:.1f}" if f["period"] >= 1.0 else f"{f['period']:.3g}"
        per = f"{num} {unit}" if unit not in ("-", "") else num
        cpt = f.get("cycles_per_turn")
        turns = ""
        if cpt is not None:
            near = round(cpt)
            whole = near >= 1 and abs(cpt - near) < 0.05
            turns = f", {near:d} times per turn" if whole else f", {cpt:.2f} times per turn"
        amp = f["amplitude_noise_sd"]
        amp_text = f"amplitude {amp:.2g} noise sd, " if amp is not None else ""
        searched = (f"; periods with >= {PERIODOGRAM_MIN_CYCLES:g} cycles in the span, after a "
                    f"degree-{f.get('trend_removed_degree', PERIODOGRAM_TREND_DEGREE)} trend is removed")
        if sig:
            return (f"the residual repeats every {per} of {cols[0]}{turns} "
                    f"({amp_text}{f.get('cycles_in_span', 0):.3g} cycles in the span, false-alarm p = {p}{adj})")
        if f.get("repeats") is False:
            return (f"smooth dependence on {cols[0]}; no period resolvable (the strongest, {per}, does not repeat: "
                    f"fitted on each half of the span its sinusoid differs by "
                    f"{f['repeat_match']['difference'] / max(f['repeat_match']['amplitude'], 1e-300):.0%} of its "
                    f"amplitude)")
        if f.get("trend_p_value") is not None and f["trend_p_value"] < 0.01:
            return (f"smooth dependence on {cols[0]}; no period resolvable (strongest period {per}, false-alarm "
                    f"p = {p}{searched})")
        return (f"no periodicity along {cols[0]} is evident (strongest period {per}{turns}, "
                f"false-alarm p = {p}{searched})")
    a, b = cols
    stat = f"interaction F = {_fmt(f['statistic'])} on ({f.get('dof_num', 1)}, {f['dof']}) dof, p = {p}{adj}"
    if not sig:
        return f"no {a} x {b} interaction is evident ({stat})"
    main = [c for c in cols if c in alone]
    tail = ", not on either alone" if not main else f", beyond its dependence on {' and '.join(main)} alone"
    return f"the residual depends on {a} x {b} jointly ({stat}){tail}"


def _method_text(alpha: float, counts: Mapping[str, int]) -> str:
    m = sum(counts.values())
    parts = ", ".join(f"{t} {c}" for t, c in counts.items() if c)
    return (f"Holm step-down over all {m} tests run ({parts or 'none'}): "
            f"family-wise error rate <= {alpha:g} for any dependence between the tests")


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj
