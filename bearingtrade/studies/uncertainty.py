"""Monte Carlo propagation of input distributions through a vectorised model, and its summary.

The model is any callable ``f(draws) -> y`` where ``draws`` maps input names to arrays of N
draws and ``y`` is an array of N outputs (or a dict of such arrays). It never sees a loop
over draws: :func:`propagate` feeds it blocks of :data:`CHUNK` rows, which keeps temporaries
in cache (about twice as fast as one call with 10^6 rows) and memory bounded.

Sampling (:func:`sample`)
    ``"sobol"``: scrambled Sobol' points (Owen scrambling with a digital shift,
    :class:`scipy.stats.qmc.Sobol`). Their balance properties hold for n a power of 2, so a
    block of the next power of 2 is drawn and its first n points used (a prefix of a scrambled
    Sobol' sequence is still an unbiased randomised QMC design, only without the full balance);
    the report says so and names the nearest powers of 2. ``"lhs"``: Latin hypercube
    (:class:`scipy.stats.qmc.LatinHypercube`). ``"random"``: independent uniforms. The uniform
    numbers are mapped through each input's truncated inverse CDF; correlated groups are
    truncated by rejection (rows outside are replaced by further points of the same stream).

Summary (:func:`summarize`)
    Mean and sd with normal-theory standard errors (the sd's from the sample kurtosis); the
    percentiles P0.135, P5, P50, P95, P99.865 (the +/-3 sigma and 90 % points of a normal) with
    distribution-free confidence intervals from order statistics (the count of draws below the
    true p-quantile is Binomial(n, p); Conover 1999, section 3.2); exceedance probabilities and
    shares of failed checks with Clopper-Pearson intervals (Clopper and Pearson 1934).

    **Tail rule**: a percentile p is flagged when fewer than :data:`TAIL_DRAWS` = 10 draws lie
    beyond it, n min(p, 1-p) < 10 (P99.865 then needs n >= 7408). When the binomial interval
    runs past the sample's extremes its open end is ``None`` and the flag says so.

    **QMC and the intervals**: both intervals assume independent draws. Scrambled Sobol' and
    LHS points are not independent; for smooth integrands their estimates vary less than
    Monte Carlo's (Owen 1997), and for the indicator functions behind percentiles and
    exceedance probabilities the gain is small. The iid intervals are therefore a fair,
    usually conservative statement for them, not an exact one (the tests measure the coverage).

    **Failed draws**: a draw the model cannot evaluate (NaN or inf) is counted, reported and
    excluded from every statistic; it is never averaged in, and no statistic is NaN.

References
----------
Owen, A. B. (1997), "Monte Carlo variance of scrambled net quadrature", SIAM J. Numer. Anal. 34(5).
McKay, M. D., Beckman, R. J., Conover, W. J. (1979), "A comparison of three methods for
selecting values of input variables in the analysis of output from a computer code",
Technometrics 21(2).
Conover, W. J. (1999), *Practical Nonparametric Statistics*, 3rd ed., Wiley, section 3.2.
Clopper, C. J., Pearson, E. S. (1934), "The use of confidence or fiducial limits illustrated in
the case of the binomial", Biometrika 26(4).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import BearingtradeError, ConfigError
from .distributions import MIN_ACCEPTANCE, CorrelatedNormal, Distribution

METHODS = ("sobol", "lhs", "random")
#: Percentiles reported by default [%]: the 3-sigma points, the 90 % band and the median.
PERCENTILES = (0.135, 5.0, 50.0, 95.0, 99.865)
#: A percentile with fewer draws than this beyond it is flagged.
TAIL_DRAWS = 10
#: Rows per model call in :func:`propagate`.
CHUNK = 2 ** 15

Dist = Distribution | CorrelatedNormal
Model = Callable[[dict[str, np.ndarray]], Any]


@dataclass
class Sample:
    """Draws of every input, with how they were made.

    Attributes
    ----------
    values : {input name: array of n draws} [each input's unit]
    n : number of draws
    method : ``"sobol"``, ``"lhs"`` or ``"random"``
    seed : the seed given (None: fresh entropy, not reproducible)
    notes : sentences for the report (Sobol' n not a power of 2, truncations, rejections)
    truncation : {input: {"below", "above", "kept", "text"}} mass cut per truncated input [-]
    rejected : {group label: {"drawn", "rejected", "share"}} for correlated groups
    """

    values: dict[str, np.ndarray]
    n: int
    method: str
    seed: Any
    notes: list[str] = field(default_factory=list)
    truncation: dict[str, dict[str, Any]] = field(default_factory=dict)
    rejected: dict[str, dict[str, Any]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready metadata (without the draws)."""
        return {"n": self.n, "method": self.method, "seed": self.seed if isinstance(self.seed, int) else None,
                "notes": list(self.notes), "truncation": self.truncation, "rejected": self.rejected}


def _engine(method: str, d: int, rng: np.random.Generator) -> Callable[[int], np.ndarray]:
    """A function drawing k rows of d uniform numbers, continuing one stream."""
    if method == "random":
        return lambda k: rng.random((k, d))
    from scipy.stats import qmc
    cls = qmc.Sobol if method == "sobol" else qmc.LatinHypercube
    try:
        eng = cls(d, rng=rng)
    except TypeError:  # scipy < 1.15 names it seed
        eng = cls(d, seed=rng)
    if method == "lhs":
        return lambda k: eng.random(k)
    buffer: list[np.ndarray] = []

    def sobol(k: int) -> np.ndarray:
        # whole power-of-2 blocks of the one sequence, handed out in order
        have = sum(len(b) for b in buffer)
        while have < k:
            m = max(int(math.ceil(math.log2(max(k - have, 1)))), 1)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # balance warning: blocks are powers of 2, prefixes noted
                buffer.append(eng.random(2 ** m))
            have += 2 ** m
        allrows = np.concatenate(buffer) if len(buffer) > 1 else buffer[0]
        out, rest = allrows[:k], allrows[k:]
        buffer.clear()
        if len(rest):
            buffer.append(rest)
        return out
    return sobol



def _check_items(dists, method: str, n: Any) -> tuple[list, int]:
    items = list(dists.values()) if isinstance(dists, Mapping) else list(dists)
    if not items:
        raise ConfigError("no input has a distribution: give at least one [uncertainty] entry")
    if method not in METHODS:
        raise ConfigError(f"sampling method {method!r}: choose one of {', '.join(METHODS)}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ConfigError(f"number of draws n = {n!r}: must be a whole number >= 2")
    names = [nm for it in items for nm in it.names]
    dup = sorted({nm for nm in names if names.count(nm) > 1})
    if dup:
        raise ConfigError(f"{', '.join(dup)}: given a distribution twice")
    return items, int(n)


def _draw_rows(items: list, n: int, method: str, rng: np.random.Generator, copies: int = 1
               ) -> tuple[list[dict[str, np.ndarray]], dict[str, list[int]]]:
    """``copies`` independent sets of n joint draws from one stream of ``copies * d`` uniform columns.

    A row is kept when every correlated group of every copy lies inside its bounds (rejection);
    the copies are the A and B matrices of the Saltelli design.
    """
    d = sum(it.ndim for it in items)
    draw = _engine(method, d * copies, rng)
    groups = [it for it in items if isinstance(it, CorrelatedNormal)]

    def transform(u: np.ndarray) -> tuple[list[dict[str, np.ndarray]], dict[str, list[np.ndarray]]]:
        outs, masks, col = [], {}, 0
        for _ in range(copies):
            out = {}
            for it in items:
                vals = it.transform(u[:, col:col + it.ndim])
                col += it.ndim
                out.update(vals)
                m = it.inside(vals)
                if m is not None:
                    masks.setdefault(it.label, []).append(m)
            outs.append(out)
        return outs, masks

    parts: list[list[dict[str, np.ndarray]]] = []
    have, drawn = 0, 0
    counts = {g.label: [0, 0] for g in groups}
    batch = n
    while have < n:
        vals, masks = transform(draw(batch))
        drawn += batch
        ok = np.ones(batch, dtype=bool)
        for label, ms in masks.items():
            for m in ms:
                counts[label][0] += batch
                counts[label][1] += int((~m).sum())
                ok &= m
        take = np.flatnonzero(ok)[: n - have]
        have += len(take)
        if groups and drawn >= max(n, 4096) and have / drawn < MIN_ACCEPTANCE:
            worst = max(counts, key=lambda k: counts[k][1])
            raise ConfigError(f"{worst}: only {100 * have / drawn:.2g} % of the draws of the fitted normal lie "
                              f"inside the parameter bounds; the bounds cut away nearly all of it (check the "
                              f"fitted values, standard errors and bounds)")
        parts.append([{k: v[take] for k, v in c.items()} for c in vals])
        if have < n:
            rate = max(have / drawn, MIN_ACCEPTANCE)
            batch = min(int(math.ceil((n - have) / rate * 1.1)) + 16, max(n, 2 ** 20))
    if len(parts) == 1:
        return parts[0], counts
    return [{k: np.concatenate([p[c][k] for p in parts]) for k in parts[0][c]} for c in range(copies)], counts


def _sample_notes(items: list, n: int, method: str, counts: dict[str, list[int]]
                  ) -> tuple[list[str], dict[str, Any], dict[str, Any]]:
    """Sentences on the sampling: Sobol' n, truncated inputs, rejected correlated draws."""
    notes: list[str] = []
    if method == "sobol" and n & (n - 1):
        lo = 2 ** int(math.floor(math.log2(n)))
        notes.append(f"Sobol' points: n = {n} is not a power of 2, so the first {n} points of a {2 * lo}-point "
                     f"scrambled sequence were used (balance properties hold for n = {lo} or {2 * lo})")
    truncation = {}
    for it in items:
        if isinstance(it, Distribution):
            t = it.truncation
            if t["text"]:
                truncation[it.name] = t
                notes.append(t["text"])
    rejected = {}
    for label, (tot, bad) in counts.items():
        rejected[label] = {"drawn": tot, "rejected": bad, "share": bad / tot if tot else 0.0}
        if bad:
            notes.append(f"{label}: {100 * bad / tot:.2g} % of the correlated normal draws fell outside the "
                         f"parameter bounds and were rejected (truncation by rejection)")
    return notes, truncation, rejected


def sample(dists: Sequence[Dist] | Mapping[str, Dist], n: int, method: str = "sobol",
           seed: int | np.random.Generator | None = None) -> Sample:
    """Draw ``n`` joint samples of the inputs.

    Parameters
    ----------
    dists : the inputs' distributions (:class:`Distribution`, :class:`CorrelatedNormal`), in
        column order (a mapping's values are used)
    n : number of draws (>= 2)
    method : ``"sobol"`` (scrambled Sobol'), ``"lhs"`` (Latin hypercube) or ``"random"``
    seed : integer seed for a reproducible run (or a numpy Generator); None draws fresh entropy

    Returns
    -------
    :class:`Sample`

    Notes
    -----
    Each input takes as many uniform columns as it has dimensions; a :class:`Distribution`
    maps its column through the inverse CDF of its truncated distribution, a
    :class:`CorrelatedNormal` through its Cholesky factor, with rows outside its bounds
    rejected and replaced (Sobol': further points of the same sequence; LHS: a further Latin
    hypercube; random: further uniforms). Fewer than ``MIN_ACCEPTANCE`` accepted is a
    :class:`ConfigError`.

    References
    ----------
    Owen (1997); McKay, Beckman and Conover (1979); see the module docstring.
    """
    items, n = _check_items(dists, method, n)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    (values,), counts = _draw_rows(items, n, method, rng)

    notes, truncation, rejected = _sample_notes(items, n, method, counts)
    return Sample(values, n, method, seed, notes, truncation, rejected)


def propagate(f: Model, draws: Sample | Mapping[str, np.ndarray], chunk: int = CHUNK
              ) -> np.ndarray | dict[str, np.ndarray]:
    """Evaluate the model on every draw, in blocks of ``chunk`` rows.

    Parameters
    ----------
    f : ``f(draws: dict[str, ndarray]) -> ndarray`` (or a dict of ndarrays), vectorised over
        the rows it is given
    draws : a :class:`Sample` or {name: array of n draws}
    chunk : rows per call (the answer does not depend on it)

    Returns
    -------
    ndarray of n outputs, or {output name: ndarray of n} when ``f`` returns a dict. Draws the
    model cannot evaluate stay NaN here; :func:`summarize` counts and excludes them.
    """
    values = draws.values if isinstance(draws, Sample) else dict(draws)
    n = len(next(iter(values.values())))
    out: Any = None
    for s in range(0, n, chunk):
        block = {k: v[s:s + chunk] for k, v in values.items()}
        m = min(chunk, n - s)
        y = f(block)
        if isinstance(y, Mapping):
            if out is None:
                out = {k: np.empty(n) for k in y}
            for k, v in y.items():
                out[k][s:s + m] = np.broadcast_to(np.asarray(v, dtype=float), (m,))
        else:
            if out is None:
                out = np.empty(n)
            out[s:s + m] = np.broadcast_to(np.asarray(y, dtype=float), (m,))
    return out


def _z(confidence: float) -> float:
    from scipy.special import ndtri
    return float(ndtri(0.5 + 0.5 * confidence))


def share(flags: ArrayLike, valid: ArrayLike | None = None, confidence: float = 0.95) -> dict[str, Any]:
    """Share of draws with ``flags`` True, with a Clopper-Pearson interval.

    Parameters
    ----------
    flags : booleans, one per draw (e.g. ``torque > limit``, or a failed check)
    valid : booleans marking the draws that could be evaluated (the others are excluded)
    confidence : two-sided confidence level of the interval [-]

    Returns
    -------
    dict with ``count``, ``n``, ``share`` [-], ``ci_low``, ``ci_high`` [-], ``confidence``.

    References
    ----------
    Clopper and Pearson (1934): the exact binomial interval from beta quantiles.
    """
    from scipy.stats import beta
    f = np.asarray(flags, dtype=bool).ravel()
    if valid is not None:
        f = f[np.asarray(valid, dtype=bool).ravel()]
    n, k = f.size, int(f.sum())
    if n == 0:
        raise BearingtradeError("no draw could be evaluated, so no share can be given")
    a = 1.0 - confidence
    lo = float(beta.ppf(a / 2, k, n - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(1 - a / 2, k + 1, n - k)) if k < n else 1.0
    return {"count": k, "n": n, "share": k / n, "ci_low": lo, "ci_high": hi, "confidence": confidence}


def exceedance(y: ArrayLike, threshold: float, confidence: float = 0.95) -> dict[str, Any]:
    """Probability that the output exceeds ``threshold`` (strictly), with a Clopper-Pearson interval.

    Parameters
    ----------
    y : model outputs [the output's unit]; non-finite draws are excluded
    threshold : the value [the output's unit]
    confidence : two-sided confidence level [-]

    Returns
    -------
    :func:`share` of ``y > threshold`` with ``threshold`` added.
    """
    y = np.asarray(y, dtype=float).ravel()
    out = share(y > threshold, np.isfinite(y), confidence)
    out["threshold"] = float(threshold)
    return out


def percentile_ci(n: int, p: float, confidence: float = 0.95) -> tuple[int, int, float]:
    """Order-statistic ranks bracketing the p-quantile, distribution-free.

    Parameters
    ----------
    n : number of (independent) draws
    p : the quantile's probability [-], in (0, 1)
    confidence : requested two-sided level [-]

    Returns
    -------
    ``(l, u, coverage)``: 1-based ranks with P(x_(l) <= xi_p <= x_(u)) = coverage >= confidence
    (l = 0 or u = n + 1 means that end is open), from B ~ Binomial(n, p) draws below xi_p:
    coverage = P(l <= B <= u - 1).

    References
    ----------
    Conover (1999), section 3.2, confidence interval for a quantile.
    """
    from scipy.stats import binom
    a = 1.0 - confidence
    lo = int(binom.ppf(a / 2, n, p))
    hi = int(binom.ppf(1 - a / 2, n, p)) + 1
    cov = float(binom.cdf(hi - 1, n, p) - (binom.cdf(lo - 1, n, p) if lo >= 1 else 0.0))
    return lo, hi, cov


def summarize(y: ArrayLike, percentiles: Sequence[float] = PERCENTILES, confidence: float = 0.95,
              exceed: Sequence[float] = (), unit: str = "") -> dict[str, Any]:
    """Mean, sd and percentiles of a model output, each with its sampling uncertainty.

    Parameters
    ----------
    y : model outputs, one per draw [the output's unit]; non-finite values are failed draws
    percentiles : the percentiles to report [%], each in (0, 100)
    confidence : two-sided level of every interval [-]
    exceed : values [the output's unit] whose exceedance probability to report
    unit : the output's unit, for the report only

    Returns
    -------
    JSON-ready dict: ``n_draws``, ``n_evaluated``, ``n_failed`` and a ``failed_note``;
    ``mean`` and ``sd`` with ``*_ci``; ``percentiles``: a list of {``percent``, ``value``,
    ``ci_low``, ``ci_high``, ``ci_coverage``, ``draws_beyond``, ``flag``}; ``exceedance``: a
    list of :func:`exceedance` results. No value is NaN; an unavailable interval end is None.

    Raises
    ------
    BearingtradeError
        fewer than 2 draws could be evaluated.

    Notes
    -----
    Percentiles use linear interpolation between order statistics (Hyndman and Fan type 7,
    numpy's default); their intervals are order statistics (:func:`percentile_ci`). The
    standard error of the sd is ``sqrt(m4 - s^4) / (2 s sqrt(n))`` with m4 the fourth central
    moment (delta method on s^2), and below 30 draws at least the normal-theory ``s/sqrt(2(n - 1))``. See the module docstring for the tail rule and QMC.
    """
    y = np.asarray(y, dtype=float).ravel()
    ok = np.isfinite(y)
    n_all = y.size
    v = y[ok] if not ok.all() else y
    n = v.size
    if n < 2:
        raise BearingtradeError(f"only {n} of {n_all} draws could be evaluated by the model; no statistic can be "
                                f"given (check the input distributions against the model's valid range)")
    z = _z(confidence)
    mean = float(v.mean())
    dev = v - mean
    var = float(dev @ dev) / (n - 1)
    sd = math.sqrt(var)
    m4 = float(np.mean(dev ** 4))
    se_mean = sd / math.sqrt(n)
    se_sd = math.sqrt(max(m4 - var * var, 0.0)) / (2.0 * sd * math.sqrt(n)) if sd > 0 else 0.0
    # few draws estimate m4 badly (two draws give m4 = s^4 and a zero-width interval): never narrower than
    # the normal-theory sd / sqrt(2 (n - 1))
    se_sd = max(se_sd, sd / math.sqrt(2.0 * (n - 1)) if n < 30 else 0.0)

    ps = [float(p) for p in percentiles]
    for p in ps:
        if not 0 < p < 100:
            raise ValueError(f"percentile {p}: must lie in (0, 100)")
    ranks = []
    plan = []
    for p in ps:
        q = p / 100.0
        h = (n - 1) * q
        i0 = int(math.floor(h))
        i1 = min(i0 + 1, n - 1)
        lo, hi, cov = percentile_ci(n, q, confidence)
        plan.append((p, q, h, i0, i1, lo, hi, cov))
        ranks += [i0, i1] + ([lo - 1] if lo >= 1 else []) + ([hi - 1] if hi <= n else [])
    part = np.partition(v, sorted(set(ranks)))
    rows = []
    for p, q, h, i0, i1, lo, hi, cov in plan:
        value = float(part[i0] + (h - i0) * (part[i1] - part[i0]))
        beyond = n * min(q, 1.0 - q)
        flags = []
        if beyond < TAIL_DRAWS:
            need = int(math.ceil(TAIL_DRAWS / min(q, 1.0 - q)))
            flags.append(f"P{p:.10g} rests on {beyond:.3g} draws beyond it (fewer than {TAIL_DRAWS}); use at least "
                         f"{need} draws")
        # order-statistic ends, widened to hold the interpolated estimate (with very few draws they may not)
        ci_lo = min(float(part[lo - 1]), value) if lo >= 1 else None
        ci_hi = max(float(part[hi - 1]), value) if hi <= n else None
        if ci_lo is None or ci_hi is None:
            flags.append(f"the {100 * confidence:g} % interval of P{p:.10g} runs past the sample's "
                         f"{'lowest' if ci_lo is None else 'highest'} draw (that end is left open)")
        rows.append({"percent": p, "value": value, "ci_low": ci_lo, "ci_high": ci_hi, "ci_coverage": cov,
                     "draws_beyond": beyond, "flag": "; ".join(flags) or None})
    n_bad = n_all - n
    return {
        "unit": unit, "n_draws": n_all, "n_evaluated": n, "n_failed": n_bad,
        "failed_note": (f"{n_bad} of {n_all} draws ({100 * n_bad / n_all:.3g} %) could not be evaluated by the model "
                        f"(NaN or inf) and are excluded from every statistic") if n_bad else None,
        "confidence": confidence,
        "mean": mean, "mean_ci": [mean - z * se_mean, mean + z * se_mean],
        "sd": sd, "sd_ci": [max(sd - z * se_sd, 0.0), sd + z * se_sd],
        "min": float(v.min()), "max": float(v.max()),
        "percentiles": rows,
        "exceedance": [exceedance(v, t, confidence) for t in exceed],
    }


def monte_carlo(f: Model, dists: Sequence[Dist] | Mapping[str, Dist], n: int, method: str = "sobol",
                seed: int | None = None, exceed: Mapping[str, Sequence[float]] | None = None,
                checks: Mapping[str, Callable[[dict[str, np.ndarray]], np.ndarray]] | None = None,
                confidence: float = 0.95, units: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Sample, propagate and summarise in one call (the ``uncertainty`` command's core).

    Parameters
    ----------
    f : the model, ``f(draws) -> ndarray`` or ``-> {output: ndarray}``
    dists : the inputs' distributions
    n, method, seed : as :func:`sample`
    exceed : {output: values [its unit]} whose exceedance probabilities to report
    checks : {check name: g(outputs) -> bool array, True where the draw passes}; the share of
        failing draws among those the model evaluated is reported per check
    confidence : level of every interval [-]
    units : {output: unit}, for the report only

    Returns
    -------
    JSON-ready dict: ``sample`` (metadata and notes), ``outputs`` ({name: :func:`summarize`}),
    ``checks`` ({name: :func:`share` of failures}); plus ``draws`` and ``values`` (arrays, for
    plots and CSV; drop them before writing JSON).
    """
    s = sample(dists, n, method, seed)
    y = propagate(f, s)
    outputs = y if isinstance(y, dict) else {"output": y}
    exceed = exceed or {}
    units = units or {}
    summaries = {k: summarize(v, confidence=confidence, exceed=exceed.get(k, ()), unit=units.get(k, ""))
                 for k, v in outputs.items()}
    finite = np.logical_and.reduce([np.isfinite(v) for v in outputs.values()])
    check_rows = {}
    for name, g in (checks or {}).items():
        passed = np.asarray(g(outputs), dtype=bool)
        check_rows[name] = share(~passed, finite, confidence)
    return {"sample": s.to_dict(), "outputs": summaries, "checks": check_rows, "draws": s.values, "values": outputs}
