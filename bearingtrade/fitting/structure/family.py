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

Layout: this module runs the family (and holds the report and the Holm adjustment); each test
lives in its own module (``kruskal``, ``serial``, ``periodogram``, ``interaction``, ``labels``),
the shared numpy kernels in ``kernels``, the thresholds in ``constants`` and the English in
``sentences``.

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
The periodogram's own references (Baluev 2008, Press & Rybicki 1989, VanderPlas 2018, Zechmeister &
Kuerster 2009) are given, with the equations used, in :mod:`bearingtrade.fitting.structure.periodogram`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from .constants import CONSTANT_RTOL, STATISTIC_CAP, TESTS
from .interaction import _interaction
from .kernels import _dense, _levels, _normal_scores, _reduced, _robust_sd
from .kruskal import _kruskal, rank_data
from .labels import label_codes, label_interaction, label_kruskal, usable_label
from .periodogram import _periodogram
from .sentences import method_text, sentence
from .serial import _serial, sweep_groups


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
        :mod:`bearingtrade.fitting.structure.labels`), in the same Holm family.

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
        report.method = method_text(family_alpha, {})
        return report

    # the levels of every column, the ranks of r and the normal scores of each grouping are computed once
    # here and handed to the tests' cores (the public test functions compute their own)
    levels = {name: _levels(x) for name, x in cols.items()}
    r_rank_data = rank_data(r)
    findings: list[dict[str, Any]] = []

    for name, x in cols.items():
        got = _kruskal(x, r, levels[name], r_rank_data)
        _collect(findings, skip, "kruskal", [name], got)

    for name, x in cols.items():
        others = [(o, levels[o]) for o in cols if o != name]
        groups, group_names = sweep_groups(levels[name], others)
        scores = _normal_scores(r, groups)
        got = _serial(x, r, np.asarray(groups).astype(np.int64).ravel(), levels[name], scores)
        if isinstance(got, dict):
            got["grouped_by"] = group_names
        _collect(findings, skip, "serial", [name], got)
        if name in periodic:
            unit = units.get(name) or _unit_from_name(name)
            got = _periodogram(x, r, _dense(groups)[0], levels[name][0], scores, unit=unit,
                               sigma_known=sigma_known)
            if isinstance(got, dict):
                got["grouped_by"] = group_names
            _collect(findings, skip, "periodogram", [name], got)

    names = list(cols)
    reduced = {name: _reduced(x, levels[name]) for name, x in cols.items()}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            got = _interaction(cols[a], cols[b], r, (levels[a], levels[b]), (reduced[a], reduced[b]),
                               sigma_known=sigma_known)
            _collect(findings, skip, "interaction", [a, b], got)

    _label_findings(labels, keep, n_all, cols, r, sigma_known, findings, skip)
    p_adj = holm_adjust([f["p_value"] for f in findings])
    for f, pa in zip(findings, p_adj):
        f["p_adjusted"] = float(pa)
        f["significant"] = bool(pa <= family_alpha)
    alone = {f["columns"][0] for f in findings if f["test"] == "kruskal" and f["significant"]}
    for f in findings:
        f["sentence"] = sentence(f, alone)
    order = {t: i for i, t in enumerate(TESTS)}
    findings.sort(key=lambda f: (f["p_adjusted"], f["p_value"], order[f["test"]]))
    report.findings = [_jsonable(f) for f in findings]
    counts = {t: sum(f["test"] == t for f in findings) for t in TESTS}
    report.method = method_text(family_alpha, counts)
    return report


def _label_findings(labels, keep, n_all, cols, r, sigma_known, findings, skip) -> None:
    """Label columns as groups: Kruskal-Wallis over the labels, and label x numeric-column slopes."""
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

