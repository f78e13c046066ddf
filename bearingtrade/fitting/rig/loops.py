"""Loop statistics of a rig trace: steady torque per direction, loop width, hysteresis energy, noise, ripple.

Works on the :class:`~bearingtrade.fitting.rig.kinematics.Kinematics` of a trace and its torque [N*m];
raises :class:`bearingtrade.errors.DataError` on a torque that does not match the kinematics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ...errors import DataError
from .kinematics import Kinematics, _group_mean, _steady_medians, _stroke_travel, group_median, moving_average

#: Default moving-average window for the torque noise [samples].
NOISE_WINDOW = 15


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
