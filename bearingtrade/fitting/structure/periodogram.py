"""Periodicity of the residual along an angle: generalised Lomb-Scargle periodogram and its false-alarm probability.

Baluev, R. V. (2008). Assessing the statistical significance of periodogram peaks.
    MNRAS 385, 1279-1285 (Eq. 6 and Table 1: the alias-free false-alarm approximation).
Press, W. H. & Rybicki, G. B. (1989). Fast algorithm for spectral analysis of unevenly
    sampled data. ApJ 338, 277-280 (FFT evaluation of the periodogram sums).
VanderPlas, J. T. (2018). Understanding the Lomb-Scargle periodogram. ApJS 236, 16
    (frequency grid: spacing 1/(5 x span)).
Zechmeister, M. & Kuerster, M. (2009). The generalised Lomb-Scargle periodogram.
    A&A 496, 577-584 (Eqs. 4-20: floating mean, normalized power).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .constants import (MAX_ANGLE_BINS, OVERSAMPLING, PERIODOGRAM_CHECK_CYCLES, PERIODOGRAM_MIN_ANGLES,
                        PERIODOGRAM_MIN_CYCLES, PERIODOGRAM_MIN_DOF, PERIODOGRAM_TREND_DEGREE)
from .kernels import _dense, _gls_direct, _gls_power, _normal_scores, _robust_sd


def periodogram_test(angle: ArrayLike, resid: ArrayLike, groups: ArrayLike | None = None, *,
                     unit: str = "deg", sigma_known: bool = False,
                     oversampling: int = OVERSAMPLING) -> dict[str, Any] | str:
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
    g = np.zeros(r.size, dtype=np.int64) if groups is None else _dense(groups)[0]
    return _periodogram(a, r, g, np.unique(a), unit=unit, sigma_known=sigma_known, oversampling=oversampling)


def _periodogram(a: np.ndarray, r: np.ndarray, g: np.ndarray, ua: np.ndarray, scores: np.ndarray | None = None, *,
                 unit: str, sigma_known: bool, oversampling: int = OVERSAMPLING) -> dict[str, Any] | str:
    """:func:`periodogram_test` on dense sweep codes ``g``, the distinct angles ``ua`` and, when the caller has
    them, the within-sweep normal scores of r."""
    resid = r
    n = r.size
    n_sweeps = int(g.max()) + 1 if n else 0
    if ua.size < PERIODOGRAM_MIN_ANGLES:
        return f"only {ua.size} distinct angles (the periodogram needs {PERIODOGRAM_MIN_ANGLES})"
    n_h = n - n_sweeps
    if n_h < PERIODOGRAM_MIN_DOF:
        return f"only {n_h} degrees of freedom after the sweep offsets (the periodogram needs {PERIODOGRAM_MIN_DOF})"
    s = scores if scores is not None else _normal_scores(r, g)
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
    from scipy import special  # fdtrc is what scipy.stats.f.sf calls; scipy.stats itself imports in ~0.5 s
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
        p = float(special.fdtrc(PERIODOGRAM_TREND_DEGREE, dof, f))  # F survival function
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

