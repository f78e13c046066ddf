"""Rig-trace kinematics: smoothing, reversals, strokes, rotation, speed, and the checks of time and torque.

A trace is a time series of joint angle and signed torque from a rig that turns the joint
back and forth (:mod:`bearingtrade.io.traces` reads one from a CSV). Everything here works on
arrays and raises :class:`bearingtrade.errors.DataError` (bad traces). The loop statistics are in
:mod:`~bearingtrade.fitting.rig.loops`, the Dahl fit in :mod:`~bearingtrade.fitting.rig.dahl_fit`,
synthetic traces in :mod:`~bearingtrade.fitting.rig.synthetic`.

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

import numpy as np

from ...errors import DataError
from ...units import MIN_TIME_STEP_S

#: Deadband in angle-noise standard deviations (max-to-min of Gaussian noise over 10^6 samples ~ 10 sigma).
NOISE_FACTOR = 12.0
#: Deadband in encoder steps (a dithering encoder toggles by one step).
STEP_FACTOR = 2.0
#: Default speed window, in median sample intervals.
SPEED_WINDOW_SAMPLES = 10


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


def _stroke_travel(kin: Kinematics) -> np.ndarray:
    ends = np.append(kin.stroke_start[1:], kin.n - 1)
    return np.abs(kin.smooth_angle_deg[ends] - kin.smooth_angle_deg[kin.stroke_start])


def _steady_medians(kin: Kinematics, y: np.ndarray, travel: np.ndarray, fraction: float) -> np.ndarray:
    mask = kin.rotation_deg >= fraction * travel[kin.stroke]
    return group_median(y[mask], kin.stroke[mask], kin.n_strokes)
