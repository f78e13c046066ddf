"""Which rows are replicates: a gauge's reading step, index columns, near-repeats and copy-paste blocks.

Every row of a measurement set counts (docs/rows-and-resolution.md). These functions say what makes
rows replicates and what to tell the user about them: the step every reading is a multiple of
(:func:`reading_step`), a column that numbers trials rather than setting a condition
(:func:`index_like`), the column that keeps near-repeats apart (:func:`blocking_columns`) and the
user's tolerance grouping (:func:`within_tolerance`), how often replicate readings coincide
(:func:`equal_reading_share`), and blocks of lines pasted twice (:func:`repeated_blocks`).
"""

from __future__ import annotations

import math
import re
from typing import Mapping

import numpy as np

from .noise import setting_groups

#: Replicate readings that coincide at least this often share their rounding (a step coarse for the noise).
TIED_SHARE = 0.5

#: Reading steps tried, per decade: the gauge steps instruments use (1, 2 or 5 units of a digit).
STEP_MANTISSAS = (5.0, 2.0, 1.0)
#: Steps below this fraction of the largest reading are print precision, not a gauge's step.
STEP_MIN_RELATIVE = 1e-6
#: A reading is a multiple of a step when reading/step is within this of an integer (float error).
STEP_FLOAT_TOL = 1e-6


def reading_step(readings: np.ndarray) -> float | None:
    """The step every reading is a multiple of (1, 2 or 5 x 10^k, the largest that fits), else None.

    Readings parsed from text are multiples of their last printed digit only to float error
    (0.0123 / 1e-4 = 122.99999999999999), so "a multiple" means within :data:`STEP_FLOAT_TOL` of
    an integer. Steps finer than :data:`STEP_MIN_RELATIVE` of the largest reading are print
    precision, not a gauge: None. Fewer than 3 distinct readings cannot show a step: None.
    """
    v = np.abs(np.asarray(readings, dtype=float))
    v = v[np.isfinite(v)]
    top = float(v.max()) if v.size else 0.0
    if top <= 0 or np.unique(v[: 10000]).size < 3:
        return None
    k_hi = math.floor(math.log10(top))
    floor = STEP_MIN_RELATIVE * top
    head = v[:10000]  # a step that misses one of the first readings misses the file: try those first

    def multiple(x: np.ndarray, step: float) -> bool:
        q = x / step
        return bool(np.all(np.abs(q - np.rint(q)) <= STEP_FLOAT_TOL * np.maximum(q, 1.0)))
    for k in range(k_hi, k_hi - 12, -1):
        for m in STEP_MANTISSAS:
            step = m * 10.0 ** k
            if step < floor:
                return None
            if multiple(head, step) and multiple(v, step):
                return step if np.unique(np.rint(head / step)).size >= 3 else None
    return None


def index_like(name: str, values: np.ndarray) -> bool:
    """A column that numbers trials, runs or samples: integers that never decrease in file order.

    Its name says so (``trial``, ``run``, ``sample``, ``index``, ``id``, ``seq``, ``no``, ``number``,
    ``rep``, ``cycle`` ..., alone or as a word of the name), or it counts 1, 2, ..., n (or from 0) and
    its name has no unit suffix (a condition's name carries its unit: ``rotation_deg`` stepping by
    whole degrees is a condition). Such a column orders the rows in time: it is tested for drift,
    and it does not make repeated settings distinct.
    """
    x = np.asarray(values, dtype=float)
    if x.size < 3 or not np.all(np.isfinite(x)) or np.any(x != np.rint(x)):
        return False
    d = np.diff(x)
    if np.any(d < 0) or not np.any(d > 0):
        return False
    if _INDEX_NAME.search(name.lower()):
        return True
    return "_" not in name and bool(np.all(d == 1)) and x[0] in (0.0, 1.0)


_INDEX_NAME = re.compile(r"(^|_)(trial|trials|run|runs|sample|samples|index|idx|id|seq|sequence|no|nr|num|number|"
                         r"rep|repeat|replicate|cycle)(_|$|\d)")


def within_tolerance(values: np.ndarray, tol: float) -> np.ndarray:
    """Values grouped within ``tol``: sorted values split where a gap exceeds ``tol``; each gets its group's mean.

    The user's explicit choice (``--replicate-tol``) for a condition logged with more digits than it varies.
    """
    x = np.asarray(values, dtype=float)
    order = np.argsort(x, kind="stable")
    xs = x[order]
    cut = np.concatenate([[True], np.diff(xs) > tol])
    code = np.cumsum(cut) - 1
    means = np.bincount(code, weights=xs) / np.bincount(code)
    out = np.empty_like(x)
    out[order] = means[code]
    return out


#: A column "differs slightly" between otherwise identical rows when its spread there is at most this
#: share of its largest magnitude (a temperature logged to 0.1 degC at each reading near 22 degC).
SLIGHT_SHARE = 0.05
#: With more candidate columns than this (a wide file of logged channels) only the conditions the model and
#: its effects know are tried: each try groups the rows by every other column, so all of 3000 would cost
#: 3000 x 3000 column passes (98 s for compare on a 40-row file).
BLOCKING_MAX_CANDIDATES = 20


def blocking_columns(columns: Mapping[str, np.ndarray], n: int, candidates=None) -> list[str]:
    """With no setting repeated: the columns that differ only slightly between otherwise identical rows."""
    out = []
    for name in (candidates if candidates is not None else list(columns)):
        rest = {k: v for k, v in columns.items() if k != name}
        g = setting_groups(rest, n) if rest else np.zeros(n, dtype=np.int64)
        m = int(g.max()) + 1
        if m == n:
            continue
        x = np.asarray(columns[name], dtype=float)
        hi = np.full(m, -np.inf)
        lo = np.full(m, np.inf)
        np.maximum.at(hi, g, x)
        np.minimum.at(lo, g, x)
        spread = float(np.max(hi - lo))
        if spread <= SLIGHT_SHARE * float(np.max(np.abs(x))):
            out.append(name)
    return out


def equal_reading_share(groups: np.ndarray, readings: np.ndarray, skip: np.ndarray | None = None) -> float | None:
    """Share of replicate readings equal to the one before them at the same setting (None: no replicates).

    How often a gauge's replicates coincide by themselves: near 1 for a coarse step, near 0 for
    readings with many digits. ``skip`` marks rows not counted (the blocks being judged).
    """
    g = np.asarray(groups, dtype=np.int64)
    y = np.asarray(readings, dtype=float)
    use = np.ones(g.size, dtype=bool) if skip is None else ~skip
    g, y = g[use], y[use]
    order = np.argsort(g, kind="stable")
    same_group = g[order[1:]] == g[order[:-1]]
    if not np.any(same_group):
        return None
    eq = y[order[1:]] == y[order[:-1]]
    return float(np.mean(eq[same_group]))


def repeated_blocks(columns: Mapping[str, np.ndarray], readings: np.ndarray, min_rows: int = 3) -> list[tuple[int, int, int]]:
    """Blocks of at least ``min_rows`` consecutive rows equal, in order, to an earlier block (a copy-paste slip).

    Returns ``(start, length, source_start)`` row indices, in file order. Rows equal in every
    column and in the reading are found by one hash sort; a block is a run of rows each of which
    repeats the row after the one the previous row repeats.
    """
    y = np.asarray(readings, dtype=float)
    n = y.size
    if n < 2 * min_rows:
        return []
    g = setting_groups({**columns, "\0reading": y}, n)
    # the most recent earlier row with the same code: sort by (code, index)
    order = np.argsort(g, kind="stable")  # by code, file order within a code
    prev = np.full(n, -1, dtype=np.int64)
    same = g[order[1:]] == g[order[:-1]]
    prev[order[1:][same]] = order[:-1][same]
    if not np.any(prev >= 0):
        return []
    # row i continues a block when row i-1 repeats row prev[i]-1, i.e. prev[i] == prev[i-1] + 1
    cont = np.zeros(n, dtype=bool)
    cont[1:] = (prev[1:] >= 0) & (prev[:-1] >= 0) & (prev[1:] == prev[:-1] + 1)
    out = []
    i = 0
    starts = np.flatnonzero((prev >= 0) & ~cont)
    for s0 in starts.tolist():
        if s0 < i:
            continue
        e = s0 + 1
        while e < n and cont[e]:
            e += 1
        src = int(prev[s0])
        k = min(e - s0, s0 - src)  # the copy starts after its source ends: rows that repeat the row
        if k >= min_rows:          # just before them are replicates read one after another, not a block
            out.append((s0, k, src))
        i = e
    return out
