"""Hand-written numpy kernels of the structure tests: levels, ranks, normal scores, group codes, GLS sums.

Kept by design rather than ``np.unique``, ``scipy.stats.rankdata``/``kruskal`` or
``scipy.signal.lombscargle``: they are faster on the million-row data sets of ``make bench``
(one sort gives the levels, the ranks and the ties; a stable sort on 16-bit codes is a radix
sort; the GLS sums serve both the FFT grid and the direct refinement), and
tests/test_residuals.py and tests/test_proposals.py check the tests built on them against
scipy (``stats.kruskal``, ``stats.spearmanr``, ``stats.rankdata``, ``signal.lombscargle``).

numpy at import; scipy inside the functions that need it.
"""

from __future__ import annotations

import math

import numpy as np

from .constants import INTERACTION_LEVELS, MAD_TO_SD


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

