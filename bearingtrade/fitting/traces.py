"""Torque traces: reversals, strokes, rotation, speed, loop statistics, the Dahl fit, synthetic traces.

A trace is a time series of joint angle and signed torque from a rig that turns the joint
back and forth (:mod:`bearingtrade.io.traces` reads one from a CSV). Everything here works on
arrays and raises :class:`bearingtrade.errors.DataError` (bad traces) or ``FitError``.

Kinematics (:func:`kinematics`)
-------------------------------
* **Reversals** come from a hysteresis (deadband) detector: a play operator (backlash)
  of half-width ``h/2`` on the angle. The angle reverses where it has retreated by at
  least ``h`` from its running extreme; the reversal sample is that extreme (its first
  sample, on a plateau). Noise or encoder dither smaller than ``h`` never reverses.
  ``h`` comes from the data (:func:`reversal_threshold_deg`): ``12 sigma + 2 q`` with
  ``sigma`` the angle noise (robust, from second differences) and ``q`` the encoder step
  (when the angles are multiples of one), overridable. A stroke shorter than ``h`` is not
  resolved: it stays part of its neighbours.
* **The start of the record** is not a reversal: the first stroke runs from the first
  sample (its Dahl state is unknown, taken as rest, and fits skip it).
* ``direction`` (+1/-1) is the stroke's; the reversal sample starts the new stroke.
* ``rotation_deg`` is the rotation since the last reversal (or the start), ``>= 0``: the
  running extreme of the angle along the stroke's direction minus the angle at the
  reversal. It is monotone within a stroke, so angle noise cannot make the Dahl state
  chatter. This is the condition the built-in ``dahl`` effect reads.
* ``clean_angle_deg``: the angle at the reversal plus ``direction * rotation``; monotone per
  stroke and continuous: the path the stateful Dahl model is driven with.
* ``path_deg``: the clean angle with each stroke's ends moved to an estimate of the true
  turning point (:func:`turning_points`): what the trace model drives the Dahl state along.
  The noisy extreme at a slow reversal overshoots the true turning point (the largest of the
  few samples near the top), so rotation measured from it leads the truth by about 0.7 noise
  sd through the whole next stroke; a local quadratic through the samples near the extreme
  removes that lead. The path is continuous and monotone within each stroke.
* ``angle_deg`` is kept as measured (an effect periodic in the angle, e.g. race waviness,
  reads it; ``rotation_deg`` would only equal it on a one-way turn from zero).
* ``speed_deg_s`` is ``|d angle / dt| >= 0`` over a centred time window (default 10 median
  sample intervals): the difference of the mean angle of the window's two halves over the
  difference of their mean times. Samples sharing a stamp are averaged first, so repeated
  stamps do not bias it. The sign is in ``direction``.

Odd traces (the behaviour is chosen, stated, and tested)
---------------------------------------------------------
* time going backwards: refused, naming the line (no sorting: a backwards step is a
  concatenated or corrupted record, and sorting would splice it silently);
* repeated timestamps: kept in file order, flagged; the angle history (Dahl, reversals)
  uses the order, the speed a time window, so nothing divides by zero;
* time that never advances: refused;
* gaps (a step > ``gap_factor`` median steps): kept, flagged with their line and length; the
  angle path across a gap is taken as straight, and strokes containing one are flagged;
* angle noise and quantisation: the deadband above; the threshold is reported;
* a constant angle, or motion never exceeding the deadband: refused;
* no reversal: one stroke, flagged; loop statistics then have no cycle, and the Dahl fit
  is refused (it needs a reversal);
* torque all zero, unsigned (positive in both directions) or of the opposite sign to the
  motion in every stroke: refused by :func:`check_torque` with the fix.

References
----------
Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12) (1976)
1675-1682. Play (backlash) operator: Krasnosel'skii & Pokrovskii, Systems with
Hysteresis (Springer, 1989).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import DataError, FitError
from ..mechanics.dahl import dahl_strokes, dahl_torque, stroke_geometry
from ..units import MIN_TIME_STEP_S

#: Deadband in angle-noise standard deviations (max-to-min of Gaussian noise over 10^6 samples ~ 10 sigma).
NOISE_FACTOR = 12.0
#: Deadband in encoder steps (a dithering encoder toggles by one step).
STEP_FACTOR = 2.0
#: Default speed window, in median sample intervals.
SPEED_WINDOW_SAMPLES = 10
#: Default moving-average window for the torque noise [samples].
NOISE_WINDOW = 15


# ----------------------------------------------------------------------------- helpers

def _where(lines: np.ndarray | None, i: int) -> str:
    return f"line {int(lines[i])}" if lines is not None else f"sample {i}"


def group_median(values: np.ndarray, groups: np.ndarray, ngroups: int) -> np.ndarray:
    """Median of ``values`` in each group ``0..ngroups-1``, vectorised by one sort.

    Parameters
    ----------
    values : ndarray
        Samples [any unit].
    groups : ndarray of int
        Group of each sample, in ``0..ngroups-1``.
    ngroups : int

    Returns
    -------
    ndarray
        The median of each group [unit of values]; NaN for an empty group.
    """
    values = np.asarray(values, dtype=float)
    groups = np.asarray(groups, dtype=np.int64)
    out = np.full(ngroups, np.nan)
    if not values.size:
        return out
    order = np.lexsort((values, groups))
    v, g = values[order], groups[order]
    counts = np.bincount(g, minlength=ngroups)
    first = np.concatenate(([0], np.cumsum(counts)[:-1]))
    has = counts > 0
    lo = first[has] + (counts[has] - 1) // 2
    hi = first[has] + counts[has] // 2
    out[has] = 0.5 * (v[lo] + v[hi])
    return out


def _group_mean(values, groups, ngroups):
    counts = np.bincount(groups, minlength=ngroups)
    sums = np.bincount(groups, weights=values, minlength=ngroups)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan), counts


def moving_average(x: np.ndarray, window: int, groups_start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Centred moving average over ``window`` samples (odd), not crossing segment starts.

    Parameters
    ----------
    x : ndarray
        Samples [any unit].
    window : int
        Odd window length [samples].
    groups_start : ndarray of int, optional
        First sample of each segment (strokes); windows are cut at segment bounds.

    Returns
    -------
    average : ndarray
        [unit of x]
    count : ndarray of int
        Samples in each window (fewer at segment ends).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    k = window // 2
    i = np.arange(n)
    if groups_start is None:
        seg_lo, seg_hi = np.zeros(n, np.int64), np.full(n, n, np.int64)
    else:
        bounds = np.append(groups_start, n)
        g = np.repeat(np.arange(bounds.size - 1), np.diff(bounds))
        seg_lo, seg_hi = bounds[:-1][g], bounds[1:][g]
    lo = np.maximum(i - k, seg_lo)
    hi = np.minimum(i + k + 1, seg_hi)
    base = float(np.mean(x)) if n else 0.0
    c = np.concatenate(([0.0], np.cumsum(x - base)))
    m = hi - lo
    return (c[hi] - c[lo]) / m + base, m


# ----------------------------------------------------------------------------- noise and threshold

def angle_noise_deg(angle_deg: np.ndarray) -> float:
    """Robust standard deviation of the angle noise [deg], from second differences.

    For white noise of standard deviation ``s`` on a smooth motion, the second difference
    has standard deviation ``sqrt(6) s``; its MAD (x1.4826) gives ``s`` without being
    moved by the reversals. Smooth motion adds its own curvature, which can only raise
    the estimate (a wider deadband).

    Parameters
    ----------
    angle_deg : ndarray
        Angle samples in time order: a smooth motion plus the noise sought [deg].

    Returns
    -------
    float
        [deg]; 0 for a noise-free (or quantised, slowly moving) angle.
    """
    x = np.asarray(angle_deg, dtype=float)
    if x.size < 5:
        return 0.0
    d2 = x[2:] - 2 * x[1:-1] + x[:-2]
    mad = float(np.median(np.abs(d2 - np.median(d2))))
    return 1.4826 * mad / math.sqrt(6.0)


def encoder_step_deg(angle_deg: np.ndarray) -> float:
    """The encoder step [deg] if the angle moves in multiples of one step, else 0.

    The step is the smallest non-zero change between samples, accepted when at least 99 %
    of the changes are within 1 % of a whole number of steps.

    Parameters
    ----------
    angle_deg : ndarray
        Angle samples as the encoder recorded them [deg].

    Returns
    -------
    float
        [deg]
    """
    d = np.abs(np.diff(np.asarray(angle_deg, dtype=float)))
    d = d[d > 0]
    if d.size < 10:
        return 0.0
    q = float(np.min(d))
    ratio = d / q
    on_grid = np.abs(ratio - np.round(ratio)) < 0.01
    return q if np.mean(on_grid) >= 0.99 else 0.0


def reversal_threshold_deg(angle_deg: np.ndarray) -> tuple[float, float, float]:
    """Deadband of the reversal detector from the data: ``12 sigma + 2 q`` [deg].

    Parameters
    ----------
    angle_deg : ndarray
        Angle samples of the whole trace, in time order [deg].

    Returns
    -------
    threshold, noise, step : float
        The deadband ``h``, the angle noise ``sigma`` and the encoder step ``q`` [deg].
        ``h`` is at least ``1e-9`` of the angle range (noise-free synthetic data).
    """
    x = np.asarray(angle_deg, dtype=float)
    noise = angle_noise_deg(x)
    step = encoder_step_deg(x)
    h = NOISE_FACTOR * noise + STEP_FACTOR * step
    return max(h, 1e-9 * float(np.ptp(x)) if x.size else 0.0, 1e-12), noise, step


def play_operator(x: np.ndarray, half_width: float) -> np.ndarray:
    """Play (backlash) operator: ``p_i = clamp(p_{i-1}, x_i - r, x_i + r)``, ``p_0 = x_0``.

    Vectorised as a prefix scan: the composition of two clamps is a clamp, so the
    ``log2 N`` passes of a Hillis-Steele scan compose every prefix (0.2 s for 10^6 samples).

    Parameters
    ----------
    x : ndarray
        Input history [any unit].
    half_width : float
        ``r >= 0`` [unit of x].

    Returns
    -------
    ndarray
        The operator's output [unit of x].

    References
    ----------
    Krasnosel'skii, M. A. & Pokrovskii, A. V., Systems with Hysteresis (Springer, 1989).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    if n == 0:
        return x.copy()
    lo, hi = x - half_width, x + half_width
    tmp = np.empty(n)
    s = 1
    while s < n:
        m = n - s
        new_lo = np.minimum(np.maximum(lo[:m], lo[s:]), hi[s:])
        np.minimum(np.maximum(hi[:m], lo[s:]), hi[s:], out=tmp[:m])
        lo[s:] = new_lo
        hi[s:] = tmp[:m]
        s *= 2
    return np.minimum(np.maximum(x[0], lo), hi)


def detect_reversals(angle_deg: np.ndarray, threshold_deg: float) -> tuple[np.ndarray, int]:
    """Reversal samples of an angle history, with a deadband: exact count, no chatter.

    A reversal is a running extreme from which the angle then retreats by at least
    ``threshold_deg``; its sample is the first sample of that extreme. The start of the
    record is not a reversal. (The play operator of half-width ``h/2`` moves only when
    the angle leaves its deadband; its turning points are the reversals.)

    Parameters
    ----------
    angle_deg : ndarray
        Angle history [deg].
    threshold_deg : float
        Deadband ``h > 0`` [deg].

    Returns
    -------
    reversals : ndarray of int
        Sample indices, increasing.
    first_direction : int
        Direction of the first stroke (+1, -1; 0 when the angle never leaves the deadband).
    """
    x = np.asarray(angle_deg, dtype=float)
    if not threshold_deg > 0:
        raise ValueError("threshold_deg must be > 0")
    p = play_operator(x, 0.5 * threshold_deg)
    dp = np.diff(p)
    moves = np.flatnonzero(dp != 0)
    if not moves.size:
        return np.zeros(0, dtype=np.int64), 0
    sign = np.sign(dp[moves]).astype(np.int8)
    change = np.flatnonzero(sign[1:] != sign[:-1])
    rev = moves[change] + 1
    first = int(sign[0])
    if rev.size:
        # the first turning point is a reversal only if the first stroke itself spans h
        # (the record may start inside the deadband, on noise)
        seg = x[: rev[0] + 1]
        travel = (x[rev[0]] - seg.min()) if first > 0 else (seg.max() - x[rev[0]])
        if travel < threshold_deg:
            rev = rev[1:]
            first = -first
    return rev.astype(np.int64), first


# ----------------------------------------------------------------------------- kinematics

@dataclass(frozen=True)
class Kinematics:
    """What a trace's time and angle give (see the module docstring for each choice).

    Per sample: ``time_s`` [s], ``angle_deg`` (as measured) [deg], ``smooth_angle_deg``
    [deg], ``clean_angle_deg`` [deg], ``path_deg`` [deg], ``rotation_deg`` [deg], ``direction`` (+1/-1),
    ``speed_deg_s`` [deg/s], ``stroke`` (index). Per stroke: ``stroke_start`` (first
    sample), ``stroke_direction``. ``reversals`` are the sample indices of the reversals
    (``stroke_start[1:]``).
    """

    time_s: np.ndarray
    angle_deg: np.ndarray
    smooth_angle_deg: np.ndarray
    clean_angle_deg: np.ndarray
    rotation_deg: np.ndarray
    direction: np.ndarray
    speed_deg_s: np.ndarray
    stroke: np.ndarray
    stroke_start: np.ndarray
    stroke_direction: np.ndarray
    reversals: np.ndarray
    threshold_deg: float
    noise_deg: float
    encoder_step_deg: float
    gaps: np.ndarray
    repeated_times: int
    lines: np.ndarray | None = None
    flags: list[str] = field(default_factory=list)
    #: the clean angle with its stroke ends at the estimated turning points (None: the clean angle)
    path_deg: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.time_s.size)

    @property
    def n_strokes(self) -> int:
        return int(self.stroke_start.size)

    def conditions(self) -> dict[str, np.ndarray]:
        """The conditions a trace gives the model: ``angle_deg``, ``rotation_deg``, ``speed_deg_s``, ``direction``."""
        return {"angle_deg": self.angle_deg, "rotation_deg": self.rotation_deg, "speed_deg_s": self.speed_deg_s,
                "direction": self.direction.astype(float)}


def check_time(time_s: np.ndarray, lines: np.ndarray | None = None, where: str = "") -> tuple[int, np.ndarray]:
    """Refuse time that goes backwards or never advances; count repeated stamps.

    Parameters
    ----------
    time_s : ndarray
        Sample times [s], finite.
    lines, where
        Source line of each sample and a message prefix (the file).

    Returns
    -------
    repeated : int
        Number of samples whose time equals the previous one.
    dt : ndarray
        The time steps [s].
    """
    t = np.asarray(time_s, dtype=float)
    dt = np.diff(t)
    back = np.flatnonzero(dt < 0)
    if back.size:
        i = int(back[0]) + 1
        raise DataError(f"{where}{_where(lines, i)}: time_s goes backwards ({t[i]:.9g} s after {t[i - 1]:.9g} s on "
                        f"{_where(lines, i - 1)}); a trace must be in time order. If the rows were merely shuffled, "
                        f"sort them by time_s; if runs were concatenated, give each run its own file")
    if dt.size and not np.any(dt > 0):
        raise DataError(f"{where}time_s never advances ({t[0]:g} s on every row); a trace needs sample times")
    tiny = np.flatnonzero((dt > 0) & (dt < MIN_TIME_STEP_S))
    if tiny.size:
        i = int(tiny[0]) + 1
        raise DataError(f"{where}{_where(lines, i)}: time_s advances by {dt[i - 1]:.3g} s, a finer step than any rig "
                        f"samples (the smallest accepted is {MIN_TIME_STEP_S:g} s, a 1 GHz rate); check the column's "
                        f"unit")
    return int(np.count_nonzero(dt == 0)), dt


def _rate(t: np.ndarray, x: np.ndarray, window: float) -> np.ndarray:
    """``|dx/dt|`` over a centred time window on strictly increasing ``t``: the difference of the
    mean of ``x`` over the window's two halves over the difference of their mean times."""
    n = t.size
    if n < 2:
        return np.zeros(n)
    idx = np.arange(n)
    lo = np.searchsorted(t, t - 0.5 * window, side="left")
    hi = np.searchsorted(t, t + 0.5 * window, side="right") - 1
    narrow = hi - lo < 2  # window narrower than the sampling: use the neighbours
    lo[narrow] = np.maximum(idx[narrow] - 1, 0)
    hi[narrow] = np.minimum(idx[narrow] + 1, n - 1)
    ct = np.concatenate(([0.0], np.cumsum(t - t[0])))
    cx = np.concatenate(([0.0], np.cumsum(x - np.mean(x))))
    left, right = idx - lo + 1, hi - idx + 1
    dt_half = (ct[hi + 1] - ct[idx]) / right - (ct[idx + 1] - ct[lo]) / left
    dx_half = (cx[hi + 1] - cx[idx]) / right - (cx[idx + 1] - cx[lo]) / left
    return np.abs(dx_half) / dt_half


#: Turning-point estimate: samples within this many angle-noise sd of the extreme take part ...
TURN_DEPTH = 4.0
#: ... within this many samples of the reversal, and at least TURN_MIN_SAMPLES of them.
TURN_HALF_WINDOW = 20
TURN_MIN_SAMPLES = 5


def turning_points(angle_deg: np.ndarray, reversals: np.ndarray, old_direction: np.ndarray, noise_deg: float,
                   step_deg: float = 0.0) -> np.ndarray:
    """Estimate the true turning angle at each reversal from the samples near the noisy extreme [deg].

    The extreme of noisy samples overshoots a slow, smooth turning point (it is the largest of
    the few samples near the top). Through the samples within ``4 s`` of the extreme (``s`` the
    angle noise with the encoder step's ``q/sqrt(12)``) and 20 samples of the reversal, a
    quadratic in the sample index is fitted by least squares; the turning point is the fitted
    curve's extreme over those samples, kept between the noisy extreme and ``4 s`` inside it.
    With fewer than 5 such samples (a fast or sharp reversal, where one sample stands out and
    the overshoot is only its own noise) or no noise, it is the noisy extreme itself. A
    quadratic is exact for a smooth turn and gives the mean level of a dwell (a plateau).

    Parameters
    ----------
    angle_deg : ndarray
        The angle the reversals were detected on [deg].
    reversals : ndarray of int
        Reversal samples (the first sample of each extreme).
    old_direction : ndarray
        Direction of the stroke that each reversal ends (+1: a maximum, -1: a minimum) [-].
    noise_deg, step_deg : float
        Angle noise sd and encoder step [deg].

    Returns
    -------
    ndarray
        The turning angle at each reversal [deg].
    """
    x = np.asarray(angle_deg, dtype=float)
    rev = np.asarray(reversals, dtype=np.int64)
    extreme = x[rev] if rev.size else np.zeros(0)
    s = math.hypot(noise_deg, step_deg / math.sqrt(12.0))
    if not rev.size or s <= 0:
        return extreme
    d = np.asarray(old_direction, dtype=float)
    w = TURN_HALF_WINDOW
    offs = np.arange(-w, w + 1)
    idx = rev[:, None] + offs[None, :]
    inside = (idx >= 0) & (idx < x.size)
    vals = x[np.clip(idx, 0, x.size - 1)]
    depth = d[:, None] * (extreme[:, None] - vals)
    use = inside & (depth <= TURN_DEPTH * s)
    cnt = use.sum(axis=1)
    t = offs.astype(float)[None, :] * use
    u = np.where(use, vals - extreme[:, None], 0.0)
    S = [np.sum(t ** p * use, axis=1) for p in range(5)]
    A = np.stack([np.stack([S[0], S[1], S[2]], -1), np.stack([S[1], S[2], S[3]], -1),
                  np.stack([S[2], S[3], S[4]], -1)], -2)
    B = np.stack([np.sum(u, axis=1), np.sum(u * t, axis=1), np.sum(u * t * t, axis=1)], -1)
    ok = cnt >= TURN_MIN_SAMPLES
    out = extreme.copy()
    if not ok.any():
        return out
    det = np.linalg.det(A[ok])
    good = np.flatnonzero(ok)[np.abs(det) > 1e-9 * np.maximum(S[4][ok] ** 3, 1.0)]
    if not good.size:
        return out
    c = np.linalg.solve(A[good], B[good][..., None])[..., 0]
    tl = np.where(use[good], offs[None, :], w + 1).min(axis=1).astype(float)
    th = np.where(use[good], offs[None, :], -w - 1).max(axis=1).astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = np.where(c[:, 2] != 0, -c[:, 1] / (2 * c[:, 2]), tl)
    cand = np.stack([tl, th, np.clip(tv, tl, th)], -1)
    fitted = c[:, :1] + c[:, 1:2] * cand + c[:, 2:3] * cand ** 2
    best = np.max(d[good][:, None] * fitted, axis=1)  # the fitted curve's extreme over the window
    shift = np.clip(best, -TURN_DEPTH * s, 0.0)
    out[good] = extreme[good] + d[good] * shift
    return out


def stroke_path(clean_deg: np.ndarray, stroke_start: np.ndarray, stroke_direction: np.ndarray,
                turning_deg: np.ndarray) -> np.ndarray:
    """The clean angle with each stroke running from one turning point to the next [deg].

    Within stroke k (direction ``d``), ``path = X_k + d clip(d (clean - X_k), 0, |X_{k+1} - X_k|)``
    with ``X_k`` the turning point that starts it (the first sample for the first stroke) and
    ``X_{k+1}`` the one that ends it (none for the last). Continuous and monotone per stroke.

    Parameters
    ----------
    clean_deg : ndarray
        The clean angle [deg].
    stroke_start : ndarray of int
        First sample of each stroke.
    stroke_direction : ndarray
        Direction of each stroke [-].
    turning_deg : ndarray
        Turning angle at each reversal, ``stroke_start[1:]`` [deg].

    Returns
    -------
    ndarray
        [deg]
    """
    clean = np.asarray(clean_deg, dtype=float)
    starts = np.asarray(stroke_start, dtype=np.int64)
    d = np.asarray(stroke_direction, dtype=float)
    k = np.repeat(np.arange(starts.size), np.diff(np.append(starts, clean.size)))
    x0 = np.concatenate(([clean[0]], np.asarray(turning_deg, dtype=float)))
    span = np.append(np.abs(np.diff(x0)), np.inf)
    return x0[k] + d[k] * np.clip(d[k] * (clean - x0[k]), 0.0, span[k])


def kinematics(time_s: np.ndarray, angle_deg: np.ndarray, *, threshold_deg: float | None = None,
               smooth_samples: int = 1, speed_window_s: float | None = None, gap_factor: float = 5.0,
               lines: np.ndarray | None = None, where: str = "") -> Kinematics:
    """Derive direction, reversals, strokes, rotation since the last reversal and speed from a trace.

    Parameters
    ----------
    time_s : ndarray
        Sample times [s], non-decreasing (repeats allowed).
    angle_deg : ndarray
        Joint angle [deg].
    threshold_deg : float, optional
        Deadband of the reversal detector [deg]; default from the data
        (:func:`reversal_threshold_deg`).
    smooth_samples : int
        Centred moving average (odd number of samples) applied to the angle before the
        detector and the rotation; 1 (default) uses the raw angle. Smoothing lowers the
        noise in ``rotation_deg`` but rounds sharp (triangular) reversals.
    speed_window_s : float, optional
        Time window of the speed's central difference [s]; default 10 median steps.
    gap_factor : float
        A time step larger than this many median steps is a gap (flagged).
    lines, where
        Source line of each sample and a prefix (the file) for messages.

    Returns
    -------
    Kinematics

    Raises
    ------
    DataError
        time backwards or frozen, a constant angle, or motion inside the deadband.
    """
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(angle_deg, dtype=float)
    n = t.size
    if n < 3 or x.size != n:
        raise DataError(f"{where}a trace needs at least 3 samples of time_s and angle_deg (got {n})")
    repeated, dt = check_time(t, lines, where)
    flags: list[str] = []
    if smooth_samples < 1 or smooth_samples % 2 == 0:
        raise DataError(f"smooth_samples must be an odd number >= 1, not {smooth_samples}")
    xs = moving_average(x, smooth_samples)[0] if smooth_samples > 1 else x
    if threshold_deg is None:
        h, noise, step = reversal_threshold_deg(x)
    else:
        if not threshold_deg > 0:
            raise DataError(f"the reversal threshold must be > 0 deg, not {threshold_deg:g}")
        h, noise, step = float(threshold_deg), angle_noise_deg(x), encoder_step_deg(x)
    span = float(np.ptp(xs))
    if span == 0:
        raise DataError(f"{where}angle_deg is constant ({x[0]:g} deg on every row): a trace needs motion. For a "
                        f"table of breakaway or running torques, drop time_s or angle_deg (table mode)")
    rev, first = detect_reversals(xs, h)
    if first == 0:
        raise DataError(f"{where}angle_deg moves {span:.3g} deg in all, less than the reversal threshold "
                        f"{h:.3g} deg (angle noise {noise:.3g} deg, encoder step {step:.3g} deg): no stroke can be "
                        f"told from noise; give a smaller threshold if the motion is real")
    starts = np.concatenate(([0], rev)).astype(np.int64)
    k = starts.size
    sdir = np.where(np.arange(k) % 2 == 0, first, -first).astype(np.int8)
    lengths = np.diff(np.append(starts, n))
    stroke = np.repeat(np.arange(k, dtype=np.int32), lengths)
    direction = sdir[stroke]
    # rotation: running extreme along the stroke direction, per stroke (offsets keep strokes apart)
    v = direction * (xs - xs[starts][stroke])
    big = 2.0 ** math.ceil(math.log2(4 * span + 1))
    off = stroke * big
    rotation = np.maximum(np.maximum.accumulate(v + off) - off, 0.0)
    clean = xs[starts][stroke] + direction * rotation
    path = stroke_path(clean, starts, sdir, turning_points(xs, rev, sdir[:-1], noise, step))
    pos = dt[dt > 0]
    step_s = float(np.median(pos))
    window = SPEED_WINDOW_SAMPLES * step_s if speed_window_s is None else float(speed_window_s)
    if repeated:  # samples sharing a stamp: their mean angle at that stamp (a constant time shift at worst)
        ut, inv = np.unique(t, return_inverse=True)
        ux = np.bincount(inv, weights=xs) / np.bincount(inv)
        speed = _rate(ut, ux, window)[inv]
    else:
        speed = _rate(t, xs, window)
    gaps = np.flatnonzero(dt > gap_factor * step_s) + 1
    if repeated:
        i = int(np.argmax(dt == 0)) + 1
        flags.append(f"{repeated} repeated time stamp(s) (first on {_where(lines, i)}): kept in file order; the "
                     f"reversals and the Dahl state follow the angle order, the speed a time window")
    if gaps.size:
        g = int(gaps[np.argmax(dt[gaps - 1])])
        flags.append(f"{gaps.size} gap(s) in time longer than {gap_factor:g} sample steps (longest {dt[g - 1]:.3g} s "
                     f"before {_where(lines, g)}): the angle path across a gap is taken as straight; strokes with "
                     f"a gap are flagged")
    if not rev.size:
        flags.append("no reversal: the trace is one stroke, so it has no hysteresis loop (no loop width, no energy "
                     "per cycle, no rest slope)")
    return Kinematics(time_s=t, angle_deg=x, smooth_angle_deg=xs, clean_angle_deg=clean, rotation_deg=rotation,
                      direction=direction, speed_deg_s=speed, stroke=stroke, stroke_start=starts,
                      stroke_direction=sdir, reversals=rev, threshold_deg=h, noise_deg=noise, encoder_step_deg=step,
                      gaps=gaps, repeated_times=repeated, lines=lines, flags=flags, path_deg=path)


def check_torque(kin: Kinematics, torque_Nm: np.ndarray, where: str = "", steady_fraction: float = 0.5) -> list[str]:
    """Refuse a torque column a trace cannot use; return flags for doubtful ones.

    Rules: all zero -> refused; a steady torque (the median below) of exactly zero in every
    stroke, or in every stroke of one direction (a dead channel with a stray sample) -> refused:
    its loop width would be no measurement. The median torque over the second half of each stroke
    (by rotation) must follow the direction (positive while the angle increases). If it
    has the same sign in strokes of both directions the column is unsigned (a magnitude)
    or dominated by a bias -> refused; opposite in every stroke -> the sign convention is
    reversed -> refused; opposite in some strokes only -> flagged.

    Parameters
    ----------
    kin : Kinematics
    torque_Nm : ndarray
        Signed torque [N*m].
    where : str
        Message prefix (the file).
    steady_fraction : float
        Part of each stroke's travel after which its torque counts as steady [-].

    Returns
    -------
    list of str
        Flags (empty when all is well).
    """
    y = np.asarray(torque_Nm, dtype=float)
    if not np.any(y != 0):
        raise DataError(f"{where}the torque is zero on every row: a trace needs the measured friction torque")
    travel = _stroke_travel(kin)
    steady = _steady_medians(kin, y, travel, steady_fraction)
    ok = np.isfinite(steady) & (steady != 0)
    known = np.isfinite(steady)
    sd = kin.stroke_direction
    dead = [d for d in (1, -1) if np.any(known & (sd == d)) and not np.any(ok & (sd == d))]
    if dead:
        nonzero = np.flatnonzero(y != 0)
        side = ("in every stroke" if len(dead) == 2 else
                f"in every stroke with angle_deg {'increasing' if dead[0] > 0 else 'decreasing'}")
        raise DataError(f"{where}the steady torque is exactly zero {side} (the torque is non-zero on "
                        f"{nonzero.size} of {y.size} rows, the first on {_where(kin.lines, int(nonzero[0]))}): a "
                        f"friction torque opposes the motion both ways, so a loop width or steady torque from this "
                        f"column would not be a measurement; check that the torque channel was recording")
    if not ok.any():
        return []
    s, d = np.sign(steady[ok]), kin.stroke_direction[ok]
    both_dirs = np.unique(d).size == 2
    if both_dirs and np.unique(s).size == 1:
        word = "positive" if s[0] > 0 else "negative"
        raise DataError(f"{where}the torque is {word} in both directions of motion: a trace needs the signed torque "
                        f"(positive while angle_deg increases, negative while it decreases). If the column is a "
                        f"magnitude, multiply it by the direction; if a bias torque exceeds the friction, remove it")
    agree = s == d
    if not agree.any():
        raise DataError(f"{where}the torque is opposite to the motion in every stroke: the trace convention is a "
                        f"positive torque while angle_deg increases; negate the torque column")
    if not agree.all():
        return [f"the torque is opposite to the motion in {int((~agree).sum())} of {agree.size} strokes"]
    return []


# ----------------------------------------------------------------------------- loop statistics

def _stroke_travel(kin: Kinematics) -> np.ndarray:
    ends = np.append(kin.stroke_start[1:], kin.n - 1)
    return np.abs(kin.smooth_angle_deg[ends] - kin.smooth_angle_deg[kin.stroke_start])


def _steady_medians(kin: Kinematics, y: np.ndarray, travel: np.ndarray, fraction: float) -> np.ndarray:
    mask = kin.rotation_deg >= fraction * travel[kin.stroke]
    return group_median(y[mask], kin.stroke[mask], kin.n_strokes)


@dataclass
class LoopStats:
    """Per-stroke and per-cycle statistics of a trace (units in the column names).

    ``strokes`` columns: ``stroke``, ``direction``, ``complete`` (bounded by reversals on
    both sides), ``start_line``, ``end_line``, ``start_s``, ``duration_s``, ``travel_deg``,
    ``speed_deg_s`` (travel / duration), ``steady_torque_Nm`` (signed median over the
    stroke's steady part), ``settled``, ``noise_Nm``, ``gap``, ``steady_samples`` and
    ``steady_se_Nm`` (the median's noise standard error, ``sqrt(pi/2) noise / sqrt(n)``).
    ``cycles`` columns (two consecutive complete strokes): ``first_stroke``,
    ``amplitude_deg`` (half peak-to-peak), ``speed_deg_s``, ``steady_positive_Nm``,
    ``steady_negative_Nm``, ``loop_width_Nm``, ``energy_J``, ``closure_deg``, ``noise_Nm``,
    ``settled``, ``gap``, ``loop_width_se_Nm`` and ``energy_se_J`` (noise standard errors of the
    width and of the energy, for white torque noise). In the stroke columns NaN marks a statistic a stroke is too short
    for (e.g. the noise of a stroke shorter than the noise window): reports write it as
    null. The scalar summaries are None when no stroke gives them.
    """

    strokes: dict[str, np.ndarray]
    cycles: dict[str, np.ndarray]
    steady_positive_Nm: float | None
    steady_negative_Nm: float | None
    noise_Nm: float | None
    flags: list[str] = field(default_factory=list)

    def table(self, relative_bin: float = 0.1) -> list[dict[str, Any]]:
        """Cycles grouped by amplitude and speed (log bins ``relative_bin`` wide): means and counts."""
        return loop_table(self, relative_bin)


def loop_statistics(kin: Kinematics, torque_Nm: np.ndarray, *, steady_fraction: float = 0.5,
                    noise_window: int = NOISE_WINDOW) -> LoopStats:
    """Steady torque per direction, loop width, hysteresis energy per cycle and torque noise.

    * steady torque of a stroke: the median torque over the samples whose rotation is at
      least ``steady_fraction`` of the stroke's travel (the pre-rolling transient excluded);
      ``settled`` is False when the medians of the two halves of that part differ by more
      than 10 % (+ 4 noise standard errors): the stroke is too short to reach the steady
      torque, and its width is an underestimate;
    * loop width of a cycle: steady torque of its positive stroke minus that of its
      negative stroke (a Dahl loop after full reversals: ``2 T_ss``);
    * energy per cycle: the closed-loop integral of ``T d theta`` (trapezoid, theta in rad)
      from the reversal that starts the cycle to the one that ends it [J];
    * torque noise: rms of the torque about its centred moving average over
      ``noise_window`` samples inside a stroke's steady part, scaled by
      ``sqrt(w / (w - 1))`` so white noise is estimated without bias.

    Parameters
    ----------
    kin : Kinematics
    torque_Nm : ndarray
        Signed torque [N*m].
    steady_fraction : float
        Fraction of a stroke's travel after which the torque counts as steady [-].
    noise_window : int
        Moving-average window for the noise [samples], odd >= 3.

    Returns
    -------
    LoopStats

    References
    ----------
    Dahl, P. R., AIAA J. 14 (12) (1976) 1675-1682 (the loop of the exponent-1 model).
    """
    y = np.asarray(torque_Nm, dtype=float)
    if y.size != kin.n:
        raise DataError(f"torque has {y.size} samples, the kinematics {kin.n}")
    if noise_window < 3 or noise_window % 2 == 0:
        raise DataError(f"noise_window must be an odd number >= 3, not {noise_window}")
    K = kin.n_strokes
    starts = kin.stroke_start
    ends = np.append(starts[1:], kin.n - 1)
    travel = _stroke_travel(kin)
    t = kin.time_s
    duration = t[ends] - t[starts]
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(duration > 0, travel / duration, np.nan)
    complete = np.zeros(K, dtype=bool)
    complete[1:-1] = True
    frac = np.where(travel[kin.stroke] > 0, kin.rotation_deg / np.where(travel[kin.stroke] > 0,
                                                                          travel[kin.stroke], 1.0), 0.0)
    steady_mask = frac >= steady_fraction
    steady = group_median(y[steady_mask], kin.stroke[steady_mask], K)
    mid = 0.5 * (1 + steady_fraction)
    first_half = steady_mask & (frac < mid)
    second_half = frac >= mid
    m1 = group_median(y[first_half], kin.stroke[first_half], K)
    m2 = group_median(y[second_half], kin.stroke[second_half], K)
    # noise about the moving average, full windows inside the steady part
    avg, count = moving_average(y, noise_window, starts)
    full = steady_mask & (count == noise_window)
    ms, _ = _group_mean(((y - avg) ** 2)[full], kin.stroke[full], K)
    noise = np.sqrt(ms * noise_window / (noise_window - 1))
    n_half = np.bincount(kin.stroke[second_half], minlength=K)
    n_steady = np.bincount(kin.stroke[steady_mask], minlength=K)
    with np.errstate(invalid="ignore", divide="ignore"):
        settled = np.abs(m2 - m1) <= 0.1 * np.abs(steady) + 4 * noise / np.sqrt(np.maximum(n_half, 1))
        # standard error of a median of n samples of Gaussian noise: sqrt(pi/2) sigma / sqrt(n)
        steady_se = np.where(n_steady > 0, math.sqrt(math.pi / 2) * noise / np.sqrt(np.maximum(n_steady, 1)), np.nan)
    gap = np.zeros(K, dtype=bool)
    if kin.gaps.size:
        gap[np.unique(kin.stroke[kin.gaps])] = True
    lines = kin.lines if kin.lines is not None else np.arange(kin.n)
    strokes = {"stroke": np.arange(K), "direction": kin.stroke_direction.astype(int), "complete": complete,
               "start_line": lines[starts], "end_line": lines[ends], "start_s": t[starts], "duration_s": duration,
               "travel_deg": travel, "speed_deg_s": speed, "steady_torque_Nm": steady,
               "settled": np.asarray(settled & np.isfinite(steady)), "noise_Nm": noise, "gap": gap,
               "steady_samples": n_steady, "steady_se_Nm": steady_se}
    # cycles: consecutive complete strokes, non-overlapping
    cand = np.flatnonzero(complete[:-1] & complete[1:])
    firsts = cand[::2] if cand.size else cand
    if firsts.size:
        pos = np.where(kin.stroke_direction[firsts] > 0, firsts, firsts + 1)
        neg = np.where(kin.stroke_direction[firsts] > 0, firsts + 1, firsts)
        theta = np.deg2rad(kin.angle_deg)
        work = np.concatenate(([0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(theta))))
        s0, s2 = starts[firsts], starts[firsts + 2]  # both strokes complete, so stroke firsts + 2 exists
        both = travel[firsts] + travel[firsts + 1]
        cyc = {"first_stroke": firsts, "amplitude_deg": both / 4, "speed_deg_s": both / (duration[firsts] +
                                                                                       duration[firsts + 1]),
               "steady_positive_Nm": steady[pos], "steady_negative_Nm": steady[neg],
               "loop_width_Nm": steady[pos] - steady[neg], "energy_J": work[s2] - work[s0],
               "closure_deg": kin.smooth_angle_deg[s2] - kin.smooth_angle_deg[s0],
               "noise_Nm": np.sqrt(0.5 * (noise[firsts] ** 2 + noise[firsts + 1] ** 2)),
               "settled": settled[firsts] & settled[firsts + 1], "gap": gap[firsts] | gap[firsts + 1]}
        # noise standard errors: the width's from its two medians; the energy's from the trapezoid weights,
        # var(sum w_i e_i) = sigma^2 sum w_i^2 with w_i = (dtheta_{i-1} + dtheta_i) / 2
        cyc["loop_width_se_Nm"] = np.hypot(steady_se[firsts], steady_se[firsts + 1])
        dth = np.abs(np.diff(theta))
        w = 0.5 * (np.concatenate(([0.0], dth)) + np.concatenate((dth, [0.0])))
        cw = np.concatenate(([0.0], np.cumsum(w * w)))
        cyc["energy_se_J"] = cyc["noise_Nm"] * np.sqrt(cw[s2 + 1] - cw[s0])
    else:
        cyc = {k: np.zeros(0) for k in ("first_stroke", "amplitude_deg", "speed_deg_s", "steady_positive_Nm",
                                        "steady_negative_Nm", "loop_width_Nm", "energy_J", "closure_deg", "noise_Nm",
                                        "settled", "gap", "loop_width_se_Nm", "energy_se_J")}
    flags = list(kin.flags)
    sel = complete if complete.any() else np.ones(K, dtype=bool)
    pos_s = steady[sel & (kin.stroke_direction > 0)]
    neg_s = steady[sel & (kin.stroke_direction < 0)]
    unsettled = int(np.count_nonzero(~strokes["settled"][complete]))
    if unsettled:
        flags.append(f"{unsettled} of {int(complete.sum())} complete strokes had not settled at {100 * steady_fraction:.4g} % "
                     f"of their travel: their steady torque and loop width are underestimates (partial loops)")
    if not complete.any():
        flags.append("no complete stroke (between two reversals): the steady torques come from partial strokes")
    finite_noise = noise[sel][np.isfinite(noise[sel])]
    return LoopStats(strokes=strokes, cycles=cyc,
                     steady_positive_Nm=float(np.nanmedian(pos_s)) if np.isfinite(pos_s).any() else None,
                     steady_negative_Nm=float(np.nanmedian(neg_s)) if np.isfinite(neg_s).any() else None,
                     noise_Nm=float(np.median(finite_noise)) if finite_noise.size else None, flags=flags)


def loop_table(stats: LoopStats, relative_bin: float = 0.1) -> list[dict[str, Any]]:
    """Cycle statistics against amplitude and speed: one row per (amplitude, speed) bin.

    Bins are logarithmic, ``relative_bin`` wide (10 % by default), so a trace at one
    amplitude and speed gives one row; a sweep gives one per step.

    Parameters
    ----------
    stats : LoopStats
    relative_bin : float
        Relative bin width [-].

    Returns
    -------
    list of dict
        Keys ``amplitude_deg``, ``speed_deg_s`` (bin means), ``cycles``,
        ``steady_positive_Nm``, ``steady_negative_Nm``, ``loop_width_Nm``, ``energy_J``,
        ``noise_Nm`` (means over the bin's cycles).
    """
    c = stats.cycles
    if not c["amplitude_deg"].size:
        return []
    amp, spd = c["amplitude_deg"], c["speed_deg_s"]
    good = (amp > 0) & (spd > 0)
    width = math.log1p(relative_bin)
    ka = np.where(good, np.round(np.log(np.where(good, amp, 1.0)) / width), 0).astype(np.int64)
    ks = np.where(good, np.round(np.log(np.where(good, spd, 1.0)) / width), 0).astype(np.int64)
    keys, inv = np.unique(np.stack([ka, ks], axis=1)[good], axis=0, return_inverse=True)
    inv = inv.ravel()
    rows = []
    cols = ("amplitude_deg", "speed_deg_s", "steady_positive_Nm", "steady_negative_Nm", "loop_width_Nm", "energy_J",
            "noise_Nm")
    for g in range(keys.shape[0]):  # one per bin (a handful), not per sample
        sel = inv == g
        row: dict[str, Any] = {"cycles": int(sel.sum())}
        for col in cols:
            v = c[col][good][sel]
            v = v[np.isfinite(v)]
            row[col] = float(np.mean(v)) if v.size else None
        rows.append(row)
    rows.sort(key=lambda r: (r["amplitude_deg"], r["speed_deg_s"]))
    return rows


# ----------------------------------------------------------------------------- Dahl fit

@dataclass
class DahlFit:
    """The fitted rest slope (and steady torque, offset, ripple), with standard errors.

    ``params`` and ``stderr`` map names to values (SI units in the names);
    ``predicted_Nm`` covers every sample, ``used`` marks the samples in the fit (from the
    first reversal on).
    """

    params: dict[str, float]
    stderr: dict[str, float | None]
    predicted_Nm: np.ndarray
    used: np.ndarray
    rmse_Nm: float
    success: bool
    message: str
    ripple_order: int | None = None
    evaluations: int = 0
    resolution: dict[str, Any] | None = None
    weighting: str = ""

    @property
    def rest_slope_Nm_per_rad(self) -> float:
        return self.params["rest_slope_Nm_per_rad"]


#: A rest slope counts as resolved only when fixing it at "infinite" (a Coulomb jump at each reversal) worsens
#: the weighted fit by at least this chi-square (2 standard errors of one parameter).
RESOLVED_DELTA_CHI2 = 4.0


def angle_resolution_deg(kin: Kinematics) -> tuple[float, str]:
    """The smallest angle these data resolve near a reversal [deg], and what sets it.

    The largest of the angle noise, the encoder step and the reversal dead band (the threshold below which
    a turn of the angle is not taken as a reversal): a pre-rolling angle below it is not seen.
    """
    parts = {"the angle noise": kin.noise_deg, "the encoder step": kin.encoder_step_deg,
             "the reversal dead band": kin.threshold_deg}
    name = max(parts, key=lambda k: parts[k] or 0.0)
    return float(parts[name] or 0.0), name


def rest_slope_resolution(kin: Kinematics, steady_Nm: float, sigma: float,
                          delta_chi2: float | None = None) -> dict[str, Any]:
    """Is the rest slope resolved by these data? Effect size against resolution, and a profile of the fit.

    The rest slope shows only through the pre-rolling angle ``T_ss / sigma``: when that is below the angle
    resolution (:func:`angle_resolution_deg`), or when fixing ``sigma`` at infinity worsens the weighted fit
    by less than :data:`RESOLVED_DELTA_CHI2` (``delta_chi2``), the data say only ``sigma >= T_ss / resolution``.

    Parameters
    ----------
    kin : Kinematics
    steady_Nm : float
        Running torque ``T_ss`` [N*m].
    sigma : float
        Fitted rest slope [N*m/rad].
    delta_chi2 : float, optional
        Weighted chi-square increase when sigma is fixed at infinity [-].

    Returns
    -------
    dict
        ``resolved``, ``prerolling_angle_deg``, ``resolution_deg``, ``resolution_source``,
        ``lower_bound_Nm_per_rad`` (when not resolved), ``delta_chi2``, ``text``.
    """
    res_deg, source = angle_resolution_deg(kin)
    phi0 = math.degrees(abs(steady_Nm) / sigma) if sigma > 0 else math.inf
    small = phi0 < res_deg
    flat = delta_chi2 is not None and delta_chi2 < RESOLVED_DELTA_CHI2
    out: dict[str, Any] = {"resolved": not (small or flat), "prerolling_angle_deg": phi0, "resolution_deg": res_deg,
                           "resolution_source": source, "delta_chi2": delta_chi2, "lower_bound_Nm_per_rad": None}
    if out["resolved"]:
        out["text"] = (f"resolved: pre-rolling angle T_ss/sigma = {phi0:.3g} deg, above {source} ({res_deg:.3g} deg)"
                       + (f"; an infinite rest slope fits worse by chi^2 {delta_chi2:.3g}" if delta_chi2 is not None
                          else ""))
        return out
    bound = abs(steady_Nm) / math.radians(res_deg) if res_deg > 0 else sigma
    bound = min(bound, sigma) if small else bound
    out["lower_bound_Nm_per_rad"] = float(bound)
    why = (f"the pre-rolling angle T_ss/sigma = {phi0:.3g} deg is below {source} ({res_deg:.3g} deg)" if small else
           f"an infinite rest slope (a Coulomb jump at each reversal) fits as well (chi^2 worse by only "
           f"{delta_chi2:.3g})")
    out["text"] = f"sigma >= {bound:.3g} N*m/rad: not resolved by these data ({why})"
    return out


def _initial_guess(kin: Kinematics, y: np.ndarray, use: np.ndarray) -> tuple[float, float, float]:
    travel = _stroke_travel(kin)
    steady = _steady_medians(kin, y, travel, 0.5)
    d = kin.stroke_direction
    pos, neg = steady[(d > 0) & np.isfinite(steady)], steady[(d < 0) & np.isfinite(steady)]
    if pos.size and neg.size:
        t0 = 0.5 * (np.median(pos) - np.median(neg))
        off = 0.5 * (np.median(pos) + np.median(neg))
    else:
        t0, off = float(np.nanmedian(np.abs(steady))), 0.0
    t0 = t0 if t0 > 0 else float(np.median(np.abs(y))) or 1e-6
    # rest slope from the rotation at which the torque crosses its mid level after a reversal:
    # from -T_ss the Dahl curve crosses zero at phi = (T_ss / sigma) ln 2
    crossed = use & (kin.direction * (y - off) > 0) & (kin.stroke > 0)
    g, first = np.unique(kin.stroke[crossed], return_index=True)
    phi = kin.rotation_deg[np.flatnonzero(crossed)[first]] if g.size else np.zeros(0)
    phi = phi[phi > 0]
    phi0 = np.deg2rad(np.median(phi)) if phi.size else np.deg2rad(max(kin.threshold_deg, 1e-6))
    return t0, t0 * math.log(2) / phi0, off


def fit_dahl(kin: Kinematics, torque_Nm: np.ndarray, *,
             steady_torque_Nm: float | np.ndarray | Callable[[Kinematics], np.ndarray] | None = None,
             offset: bool = True, ripple_order: int | None = None, ripple_follows_direction: bool = True) -> DahlFit:
    """Fit Dahl's rest slope to a trace, with the steady torque given (model) or free.

    The model torque is the stateful Dahl model driven along the trace's clean angle
    (state carried across reversals), plus an optional constant offset (a bias torque)
    and an optional ripple of order n in the joint angle, ``a sin(n theta) + b cos(n theta)``
    (added to the steady torque, so following the direction, by default; or added to the
    torque). Samples before the first reversal are not fitted: the state at the start of
    the record is unknown. ``scipy.optimize.least_squares`` (trust region), on
    ``log sigma`` so the slope stays positive; standard errors from the Jacobian.

    Parameters
    ----------
    kin : Kinematics
    torque_Nm : ndarray
        Signed measured torque [N*m].
    steady_torque_Nm : float, ndarray, callable or None
        ``T_ss`` [N*m]: a value, one per sample, or ``f(kin) -> array`` (e.g. the model's
        running torque at each sample's conditions); None fits one constant.
    offset : bool
        Fit a constant bias torque [N*m].
    ripple_order : int, optional
        Fit a ripple of this order (periods per revolution of the joint angle).
    ripple_follows_direction : bool
        The ripple modulates the friction (True) or adds a torque of fixed sign (False).

    Returns
    -------
    DahlFit

    Raises
    ------
    FitError
        no reversal, or a given steady torque that is not positive.

    References
    ----------
    Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12)
    (1976) 1675-1682.
    """
    from scipy.optimize import least_squares

    y = np.asarray(torque_Nm, dtype=float)
    if not kin.reversals.size:
        raise FitError("the trace has no reversal: the rest slope needs at least one (the Dahl state at the start "
                       "of the record is unknown)")
    use = np.arange(kin.n) >= kin.reversals[0]
    given = None
    if steady_torque_Nm is not None:
        given = steady_torque_Nm(kin) if callable(steady_torque_Nm) else steady_torque_Nm
        given = np.broadcast_to(np.asarray(given, dtype=float), (kin.n,))
        if not np.all(np.isfinite(given)) or np.any(given <= 0):
            raise FitError("the given steady torque must be finite and > 0 at every sample")
    t0, s0, off0 = _initial_guess(kin, y, use)
    theta = np.deg2rad(kin.path_deg if kin.path_deg is not None else kin.clean_angle_deg)
    names, x0, scale = ["log_rest_slope"], [math.log(s0)], [1.0]
    if given is None:
        names += ["steady_torque_Nm"]
        x0 += [t0]
        scale += [t0]
    if offset:
        names += ["offset_Nm"]
        x0 += [off0]
        scale += [t0]
    if ripple_order:
        names += ["ripple_sin_Nm", "ripple_cos_Nm"]
        x0 += [0.0, 0.0]
        scale += [0.05 * t0, 0.05 * t0]
        ang = np.deg2rad(kin.smooth_angle_deg) * ripple_order
        rs, rc = np.sin(ang), np.cos(ang)
    level = float(np.mean(given)) if given is not None else t0
    geometry = stroke_geometry(theta, kin.stroke_start)

    def model(x):
        p = dict(zip(names, x))
        sigma = math.exp(p["log_rest_slope"])
        steady = given if given is not None else p["steady_torque_Nm"]
        extra = 0.0
        if ripple_order:
            wave = p["ripple_sin_Nm"] * rs + p["ripple_cos_Nm"] * rc
            if ripple_follows_direction:
                steady = np.maximum(steady + wave, 1e-6 * level)
            else:
                extra = wave
        if np.ndim(steady) == 0:
            out = dahl_strokes(theta, kin.stroke_start, float(steady), sigma, geometry=geometry)
        else:
            out = dahl_torque(theta, steady, sigma)
        return out + extra + p.get("offset_Nm", 0.0)

    lower = [-np.inf] + [1e-12 if nm == "steady_torque_Nm" else -np.inf for nm in names[1:]]
    bounds = (np.array(lower), np.full(len(names), np.inf))
    with np.errstate(all="ignore"):
        sol = least_squares(lambda x: (y - model(x))[use], np.array(x0), x_scale=np.array(scale),
                            bounds=bounds, method="trf")
    # Effective variance (Orear, Am. J. Phys. 50 (1982) 912), as the binned error model does: a sample's
    # angle error e moves the torque by dT/dtheta e, and near a reversal dT/dtheta = sigma (1 - d T/T_ss)
    # is large, so each sample is weighted by sqrt(s_T^2 + (dT/dtheta s_theta)^2) and the fit is repeated.
    s_theta = math.radians(math.hypot(kin.noise_deg, kin.encoder_step_deg / math.sqrt(12.0)))
    weighting = "unweighted (no angle noise or encoder step measured)"
    w = np.ones(kin.n)
    if s_theta > 0:
        p1 = dict(zip(names, sol.x))
        sigma1 = math.exp(p1["log_rest_slope"])
        t_ss = given if given is not None else p1["steady_torque_Nm"]
        friction = model(sol.x) - p1.get("offset_Nm", 0.0)
        slope = sigma1 * np.abs(1.0 - kin.direction * friction / np.maximum(t_ss, 1e-300))
        stroke_noise = loop_statistics(kin, y).strokes["noise_Nm"]
        finite = stroke_noise[np.isfinite(stroke_noise) & (stroke_noise > 0)]
        s_t = float(np.median(finite)) if finite.size else float(np.std((y - model(sol.x))[use]))
        if s_t > 0:
            sd = np.sqrt(s_t ** 2 + (slope * s_theta) ** 2)
            w = s_t / sd
            with np.errstate(all="ignore"):
                sol = least_squares(lambda x: ((y - model(x)) * w)[use], sol.x, x_scale=np.array(scale),
                                    bounds=bounds, method="trf")
            weighting = (f"each sample weighted by its torque noise ({s_t:.3g} N*m) and the torque error its angle "
                         f"uncertainty ({math.degrees(s_theta):.3g} deg) causes through the model's slope")
    pred = model(sol.x)
    resid = ((y - pred) * w)[use]
    dof = max(int(use.sum()) - len(names), 1)
    s2 = float(resid @ resid) / dof
    se = np.full(len(names), np.nan)
    try:
        J = np.asarray(sol.jac, dtype=float)
        cov = np.linalg.pinv(J.T @ J) * s2
        var = np.diag(cov)
        se = np.sqrt(np.where(var > 0, var, np.nan))  # a zero variance is an undetermined parameter, not SE 0
    except np.linalg.LinAlgError:
        pass
    # the profile in sigma: the fit with sigma fixed at "infinity" (pre-rolling over 1e-3 of the resolution)
    p_fit = dict(zip(names, sol.x))
    t_level = float(np.mean(given)) if given is not None else p_fit.get("steady_torque_Nm", t0)
    res_deg = angle_resolution_deg(kin)[0]
    delta = None
    if res_deg > 0 and s2 > 0:
        big = math.log(abs(t_level) / math.radians(1e-3 * res_deg))
        rest = np.array(sol.x[1:])
        if rest.size:
            with np.errstate(all="ignore"):
                sub = least_squares(lambda x: ((y - model(np.concatenate([[big], x]))) * w)[use], rest,
                                    x_scale=np.array(scale[1:]), bounds=(bounds[0][1:], bounds[1][1:]), method="trf")
            rss_big = float(np.sum(sub.fun ** 2))
        else:
            rss_big = float(np.sum((((y - model(np.array([big]))) * w)[use]) ** 2))
        delta = (rss_big - float(resid @ resid)) / s2
    resolution = rest_slope_resolution(kin, t_level, math.exp(p_fit["log_rest_slope"]), delta)
    if not resolution["resolved"]:
        se[0] = np.nan  # a bound, not a value +/- SE
    params: dict[str, float] = {}
    errs: dict[str, float | None] = {}
    for nm, v, e in zip(names, sol.x, se):
        if nm == "log_rest_slope":
            params["rest_slope_Nm_per_rad"] = math.exp(v)
            errs["rest_slope_Nm_per_rad"] = math.exp(v) * float(e) if np.isfinite(e) else None
        else:
            params[nm] = float(v)
            errs[nm] = float(e) if np.isfinite(e) else None
    if ripple_order:
        a, b = params["ripple_sin_Nm"], params["ripple_cos_Nm"]
        params["ripple_amplitude_Nm"] = math.hypot(a, b)
        params["ripple_phase_deg"] = math.degrees(math.atan2(b, a))
    rmse = float(np.sqrt(np.mean(((y - pred)[use]) ** 2)))
    return DahlFit(params=params, stderr=errs, predicted_Nm=pred, used=use, rmse_Nm=rmse,
                   success=bool(sol.success), message=str(sol.message), ripple_order=ripple_order,
                   evaluations=int(sol.nfev), resolution=resolution, weighting=weighting)


def ripple_spectrum(kin: Kinematics, residual_Nm: np.ndarray, orders: Sequence[int] = range(1, 65), *,
                    follows_direction: bool = True, max_samples: int = 200_000) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude of a ripple ``A sin(n theta + phi)`` in a residual, for each order n [N*m].

    For each order, a least-squares fit of ``c + a sin(n theta) + b cos(n theta)`` to the
    residual (times the direction when the ripple follows it, as a friction ripple does)
    over the samples after the first reversal, evenly thinned to ``max_samples``;
    ``A = hypot(a, b)``. The orders a trace can tell apart are ~ ``360 / range`` apart
    (range: the angle span in deg).

    Parameters
    ----------
    kin : Kinematics
    residual_Nm : ndarray
        Torque residual [N*m] (measured minus a fit without the ripple).
    orders : sequence of int
        Ripple orders (periods per revolution) to test.

    Returns
    -------
    orders, amplitude : ndarray
        The orders and the fitted amplitude of each [N*m].
    """
    r = np.asarray(residual_Nm, dtype=float)
    start = int(kin.reversals[0]) if kin.reversals.size else 0
    idx = np.arange(start, kin.n)
    if idx.size > max_samples:
        idx = idx[:: int(math.ceil(idx.size / max_samples))]
    yv = r[idx] * (kin.direction[idx] if follows_direction else 1.0)
    th = np.deg2rad(kin.smooth_angle_deg[idx])
    orders = np.asarray(list(orders), dtype=int)
    amp = np.empty(orders.size)
    for k, n in enumerate(orders):  # one least-squares per order (a few dozen)
        X = np.stack([np.ones_like(th), np.sin(n * th), np.cos(n * th)], axis=1)
        coef = np.linalg.lstsq(X, yv, rcond=None)[0]
        amp[k] = math.hypot(coef[1], coef[2])
    return orders, amp


# ----------------------------------------------------------------------------- synthetic traces

@dataclass
class SyntheticTrace:
    """A synthetic rig trace: what the rig records, and the truth it was made from.

    Measured: ``time_s``, ``angle_deg`` (noise, then encoder quantisation), ``torque_Nm``
    (noise). Truth: ``true_angle_deg``, ``true_torque_Nm``, ``steady_torque_Nm`` (per
    sample, with the ripple), ``reversals`` (the samples nearest the true turning points),
    ``params``.
    """

    time_s: np.ndarray
    angle_deg: np.ndarray
    torque_Nm: np.ndarray
    true_angle_deg: np.ndarray
    true_torque_Nm: np.ndarray
    steady_torque_Nm: np.ndarray
    reversals: np.ndarray
    params: dict[str, Any]

    def columns(self) -> dict[str, np.ndarray]:
        """The columns a rig file would hold: ``time_s``, ``angle_deg``, ``torque_Nm``."""
        return {"time_s": self.time_s, "angle_deg": self.angle_deg, "torque_Nm": self.torque_Nm}


def synthetic_trace(*, motion: str = "sine", amplitude_deg: float = 20.0, frequency_Hz: float = 0.5,
                    cycles: int = 10, sample_rate_Hz: float = 1000.0, centre_deg: float = 0.0,
                    steady_torque_Nm: float = 2e-3, rest_slope_Nm_per_rad: float = 2.0, offset_Nm: float = 0.0,
                    torque_noise_Nm: float = 0.0, angle_noise_deg: float = 0.0, encoder_step_deg: float = 0.0,
                    ripple_amplitude_Nm: float = 0.0, ripple_order: int = 0, ripple_phase_deg: float = 0.0,
                    ripple_follows_direction: bool = True, seed: int = 0) -> SyntheticTrace:
    """A rig trace with planted friction: stateful Dahl, a running torque, ripple, noise and quantisation.

    Motion ``centre + A s(2 pi f t)``, with ``s`` a sine or a triangle wave of the same phase
    (starting at the centre, moving up), for a whole number of cycles: the true reversals
    are at ``t = (2k + 1) / (4 f)``, ``2 * cycles`` of them. The true torque is the stateful
    Dahl model (:func:`bearingtrade.mechanics.dahl.dahl_torque`) from rest along the true
    angle with ``T_ss(theta) = T_run + A_r sin(n theta + phi)`` (or the ripple added to the
    torque when it does not follow the direction), plus the offset. The rig records
    ``torque + N(0, torque_noise)`` and ``round((theta + N(0, angle_noise)) / q) q``.

    Parameters
    ----------
    motion : {"sine", "triangle"}
    amplitude_deg : float
        Half peak-to-peak angle [deg].
    frequency_Hz : float
        Motion frequency [Hz].
    cycles : int
        Whole cycles recorded.
    sample_rate_Hz : float
        [Hz]
    centre_deg : float
        Mean angle [deg].
    steady_torque_Nm : float
        Running torque ``T_run`` [N*m].
    rest_slope_Nm_per_rad : float
        Dahl rest slope ``sigma`` [N*m/rad].
    offset_Nm : float
        Bias torque added to every sample [N*m].
    torque_noise_Nm, angle_noise_deg : float
        Gaussian noise standard deviations [N*m], [deg].
    encoder_step_deg : float
        Quantisation step of the recorded angle [deg]; 0 for none.
    ripple_amplitude_Nm, ripple_order, ripple_phase_deg
        The hidden ripple ``A_r sin(n theta + phi)`` [N*m], [-], [deg].
    ripple_follows_direction : bool
        Friction ripple (modulates ``T_ss``) or a fixed-sign torque ripple.
    seed : int
        Seed of the noise.

    Returns
    -------
    SyntheticTrace

    References
    ----------
    Dahl, P. R., AIAA J. 14 (12) (1976) 1675-1682.
    """
    t, theta_deg, reversals = angle_history(amplitude_deg, frequency_Hz, cycles, sample_rate_Hz, centre_deg, motion)
    params = dict(motion=motion, amplitude_deg=amplitude_deg, frequency_Hz=frequency_Hz, cycles=cycles,
                  sample_rate_Hz=sample_rate_Hz)
    return synthetic_from_angle(t, theta_deg, reversals, steady_torque_Nm=steady_torque_Nm,
                                rest_slope_Nm_per_rad=rest_slope_Nm_per_rad, offset_Nm=offset_Nm,
                                torque_noise_Nm=torque_noise_Nm, angle_noise_deg=angle_noise_deg,
                                encoder_step_deg=encoder_step_deg, ripple_amplitude_Nm=ripple_amplitude_Nm,
                                ripple_order=ripple_order, ripple_phase_deg=ripple_phase_deg,
                                ripple_follows_direction=ripple_follows_direction, seed=seed, params=params)


def angle_history(amplitude_deg: float | Sequence[float], frequency_Hz: float | Sequence[float],
                  cycles: int | Sequence[int], sample_rate_Hz: float = 1000.0, centre_deg: float = 0.0,
                  motion: str = "sine") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A back-and-forth angle history: ``centre + A s(2 pi f t)``, whole cycles, in one or more blocks.

    ``s`` is a sine or a triangle wave of the same phase (starting at the centre, moving up).
    With sequences, block j runs ``cycles[j]`` cycles at ``amplitude_deg[j]`` and ``frequency_Hz[j]``
    (a scalar applies to every block); each block ends at the centre, so the history is continuous.

    Parameters
    ----------
    amplitude_deg : float or sequence of float
        Half peak-to-peak angle of each block [deg], > 0.
    frequency_Hz : float or sequence of float
        Motion frequency of each block [Hz], > 0.
    cycles : int or sequence of int
        Whole cycles of each block, >= 1.
    sample_rate_Hz : float
        [Hz], > 0.
    centre_deg : float
        Mean angle [deg].
    motion : {"sine", "triangle"}

    Returns
    -------
    time_s, angle_deg : ndarray
        [s], [deg]; the last sample closes the last cycle.
    reversals : ndarray of int
        The samples nearest the true turning points, ``t = (2k + 1) / (4 f)`` in each block.

    Raises
    ------
    ValueError
        a non-positive or non-finite amplitude, frequency or rate, fewer than one cycle, or blocks
        of unequal lengths.
    """
    if motion not in ("sine", "triangle"):
        raise ValueError(f"motion must be 'sine' or 'triangle', not {motion!r}")
    amps, freqs, cycs = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (amplitude_deg, frequency_Hz, cycles))
    m = max(amps.size, freqs.size, cycs.size)
    try:
        amps, freqs, cycs = (np.broadcast_to(v, (m,)) for v in (amps, freqs, cycs))
    except ValueError:
        raise ValueError("amplitude_deg, frequency_Hz and cycles must have one value or one per block") from None
    for name, v in (("amplitude_deg", amps), ("frequency_Hz", freqs), ("sample_rate_Hz", np.array([sample_rate_Hz]))):
        if not (np.all(np.isfinite(v)) and np.all(v > 0)):
            raise ValueError(f"{name} must be finite and > 0")
    if np.any(cycs < 1) or np.any(cycs != np.round(cycs)):
        raise ValueError("cycles must be whole numbers >= 1")
    times, angles, revs = [], [], []
    offset_s, offset_n = 0.0, 0
    for a, f, c in zip(amps, freqs, cycs):
        n = int(round(c * sample_rate_Hz / f))
        tl = np.arange(n + 1) / sample_rate_Hz
        phase = 2 * np.pi * f * tl
        shape = np.sin(phase) if motion == "sine" else 2 / np.pi * np.arcsin(np.sin(phase))
        k = np.arange(2 * int(c))
        revs.append(offset_n + np.round((2 * k + 1) / (4 * f) * sample_rate_Hz).astype(np.int64))
        keep = slice(None) if not times else slice(1, None)  # a block's first sample is the last one's end
        times.append(offset_s + tl[keep])
        angles.append(centre_deg + a * shape[keep])
        offset_s += n / sample_rate_Hz
        offset_n += n
    return np.concatenate(times), np.concatenate(angles), np.concatenate(revs)


def synthetic_from_angle(time_s: np.ndarray, true_angle_deg: np.ndarray, reversals: np.ndarray | None = None, *,
                         steady_torque_Nm: float = 2e-3, rest_slope_Nm_per_rad: float = 2.0, offset_Nm: float = 0.0,
                         torque_noise_Nm: float = 0.0, angle_noise_deg: float = 0.0, encoder_step_deg: float = 0.0,
                         ripple_amplitude_Nm: float = 0.0, ripple_order: int = 0, ripple_phase_deg: float = 0.0,
                         ripple_follows_direction: bool = True, seed: int = 0,
                         params: dict[str, Any] | None = None) -> SyntheticTrace:
    """A rig trace along a given true angle history (see :func:`synthetic_trace` for the planted terms).

    Parameters
    ----------
    time_s, true_angle_deg : ndarray
        The motion [s], [deg].
    reversals : ndarray of int, optional
        The true turning samples (kept in the result for tests).
    steady_torque_Nm, rest_slope_Nm_per_rad, offset_Nm, torque_noise_Nm, angle_noise_deg, encoder_step_deg
        As for :func:`synthetic_trace` [N*m], [N*m/rad], [N*m], [N*m], [deg], [deg].
    ripple_amplitude_Nm, ripple_order, ripple_phase_deg, ripple_follows_direction, seed
        As for :func:`synthetic_trace`.
    params : dict, optional
        Extra entries for ``SyntheticTrace.params`` (the motion's description).

    Returns
    -------
    SyntheticTrace
    """
    for name, v in (("steady_torque_Nm", steady_torque_Nm), ("rest_slope_Nm_per_rad", rest_slope_Nm_per_rad)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0")
    if ripple_follows_direction and abs(ripple_amplitude_Nm) >= steady_torque_Nm:
        raise ValueError("ripple_amplitude_Nm must be smaller than steady_torque_Nm for a friction ripple")
    t = np.asarray(time_s, dtype=float)
    theta_deg = np.asarray(true_angle_deg, dtype=float)
    n = theta_deg.size
    theta = np.deg2rad(theta_deg)
    wave = ripple_amplitude_Nm * np.sin(ripple_order * theta + math.radians(ripple_phase_deg)) if ripple_order \
        else np.zeros(n)
    steady = steady_torque_Nm + (wave if ripple_follows_direction else 0.0)
    true = dahl_torque(theta, steady, rest_slope_Nm_per_rad) + offset_Nm + (0.0 if ripple_follows_direction else wave)
    rng = np.random.default_rng(seed)
    angle = theta_deg + angle_noise_deg * rng.standard_normal(n)
    if encoder_step_deg > 0:
        angle = np.round(angle / encoder_step_deg) * encoder_step_deg
    torque = true + torque_noise_Nm * rng.standard_normal(n)
    out = dict(params or {})
    out.update(steady_torque_Nm=steady_torque_Nm, rest_slope_Nm_per_rad=rest_slope_Nm_per_rad, offset_Nm=offset_Nm,
               torque_noise_Nm=torque_noise_Nm, angle_noise_deg=angle_noise_deg, encoder_step_deg=encoder_step_deg,
               ripple_amplitude_Nm=ripple_amplitude_Nm, ripple_order=ripple_order,
               ripple_phase_deg=ripple_phase_deg, ripple_follows_direction=ripple_follows_direction, seed=seed)
    revs = np.zeros(0, dtype=np.int64) if reversals is None else np.asarray(reversals, dtype=np.int64)
    return SyntheticTrace(time_s=t, angle_deg=angle, torque_Nm=torque, true_angle_deg=theta_deg, true_torque_Nm=true,
                          steady_torque_Nm=np.broadcast_to(steady, (n,)).copy(), reversals=revs, params=out)
