"""JSON-ready reports of rig traces: ``loop`` (the measured loop against the model's) and ``simulate``.

Nothing here imports typer or rich. Every statistic a stroke is too short for is ``None`` in the
report (``null`` in JSON, a blank CSV cell) and counted in a warning; no NaN leaves this module.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..errors import DataError
from ..fitting.traces import Kinematics, LoopStats, fit_dahl, kinematics, loop_statistics, loop_table
from ..mechanics.dahl import dahl_cycle_energy, dahl_reversal_torque
from ..model.trace import TraceEvaluation, trace_torque
from ..model.checks import lost_preload_warning, preload_lost
from ..spec import INPUTS, present_keys
from .reports import identity

#: Most samples one simulated history may have.
MAX_SIMULATE_SAMPLES = 10_000_000

STROKE_COLUMNS = ("stroke", "direction", "complete", "start_line", "end_line", "start_s", "duration_s", "travel_deg",
                  "speed_deg_s", "steady_torque_Nm", "model_steady_torque_Nm", "noise_Nm", "settled", "gap",
                  "cycle", "amplitude_deg", "cycle_speed_deg_s", "loop_width_Nm", "model_loop_width_Nm", "energy_J",
                  "model_energy_J")


def _num(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _plain(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    return _num(v)


def model_along(joint, kin: Kinematics, columns: Mapping[str, np.ndarray] | None = None) -> TraceEvaluation:
    """The joint's model along a trace (:func:`bearingtrade.model.trace.trace_torque`).

    Inputs are the joint's unless the trace has a column for one; conditions are the joint's
    ``[conditions]``, the trace's other columns, and the trace's ``angle_deg``, ``rotation_deg``,
    ``speed_deg_s`` and ``direction``.
    """
    columns = dict(columns or {})
    inputs = {k: (np.asarray(columns[k], dtype=float) if k in columns else joint.inputs.get(k))
              for k in present_keys(joint.inputs, columns)}
    conds: dict[str, Any] = dict(joint.conditions)
    conds.update({k: v for k, v in columns.items() if k not in INPUTS})
    conds.update(kin.conditions())
    path = kin.path_deg if kin.path_deg is not None else kin.clean_angle_deg
    return trace_torque(inputs, path_deg=path, direction=kin.direction, effects=joint.effects, conditions=conds,
                        **joint.model_options)


def _model_warnings(model: TraceEvaluation, coulomb: str, cause: str = "", effects=()) -> list[str]:
    """What a report says of the model's form on a trace: a rectangular loop (no dahl effect; ``coulomb`` says
    what to do), or a steady torque raised to the floor at some samples (``cause``, why it can be negative)."""
    out = []
    if model.rest_slope_Nm_per_rad is None:
        out.append(f"the joint has no dahl effect: the model's loop is rectangular {coulomb}")
    if model.floored:
        out.append(f"the model's steady torque is below zero at {model.floored} samples{cause}: raised to a tiny "
                   f"positive value there for the Dahl model")
    lost = preload_lost(model.steady.inputs)
    if lost.any():
        out.append(lost_preload_warning(int(np.count_nonzero(lost)), int(lost.size), "samples", effects=effects))
    return out


def _model_text(joint, model: TraceEvaluation) -> dict[str, Any]:
    steady = model.steady_Nm
    out = {"form": model.form, "rest_slope_Nm_per_rad": model.rest_slope_Nm_per_rad,
           "steady_torque_Nm": float(np.mean(steady)), "steady_torque_min_Nm": float(np.min(steady)),
           "steady_torque_max_Nm": float(np.max(steady)), "effects": [s.name for s in joint.effects]}
    if model.rest_slope_Nm_per_rad is not None:
        out["prerolling_angle_deg"] = math.degrees(out["steady_torque_Nm"] / model.rest_slope_Nm_per_rad)
        out["text"] = (f"stateful Dahl from each reversal (rest slope {model.rest_slope_Nm_per_rad:.4g} N*m/rad) on "
                       f"the steady torque of the model and its effects ({out['steady_torque_Nm']:.4g} N*m mean)")
    else:
        out["text"] = (f"Coulomb: direction x the steady torque of the model and its effects "
                       f"({out['steady_torque_Nm']:.4g} N*m mean); the joint has no dahl effect, so the model's loop "
                       f"is rectangular (no pre-rolling)")
    return out


def _stroke_labels(kin: Kinematics, labels: dict[str, np.ndarray]) -> dict[str, list[str]]:
    """Each label column per stroke: its first sample's cell, or ``first|last`` where the stroke spans two."""
    starts = np.asarray(kin.stroke_start, dtype=np.int64)
    ends = np.append(starts[1:], kin.n - 1)
    out = {}
    for k, v in labels.items():
        cells = np.asarray(v, dtype=str)
        a, b = cells[starts], cells[ends]
        out[k] = [x if x == y else f"{x}|{y}" for x, y in zip(a.tolist(), b.tolist())]
    return out


def _stroke_rows(kin: Kinematics, ms: LoopStats, md: LoopStats | None,
                 labels: dict[str, np.ndarray] | None = None) -> list[dict[str, Any]]:
    s, c = ms.strokes, ms.cycles
    per_stroke = _stroke_labels(kin, labels or {})
    first = {int(k): j for j, k in enumerate(c["first_stroke"])}
    rows = []
    for i in range(kin.n_strokes):
        row = {k: _plain(s[k][i]) for k in ("stroke", "direction", "complete", "start_line", "end_line", "start_s",
                                               "duration_s", "travel_deg", "speed_deg_s", "steady_torque_Nm",
                                               "noise_Nm", "settled", "gap")}
        row["model_steady_torque_Nm"] = _num(md.strokes["steady_torque_Nm"][i]) if md is not None else None
        j = first.get(i)
        row["cycle"] = j
        row["amplitude_deg"] = _num(c["amplitude_deg"][j]) if j is not None else None
        row["cycle_speed_deg_s"] = _num(c["speed_deg_s"][j]) if j is not None else None
        row["loop_width_Nm"] = _num(c["loop_width_Nm"][j]) if j is not None else None
        row["energy_J"] = _num(c["energy_J"][j]) if j is not None else None
        row["model_loop_width_Nm"] = (_num(md.cycles["loop_width_Nm"][j]) if md is not None and j is not None
                                      else None)
        row["model_energy_J"] = _num(md.cycles["energy_J"][j]) if md is not None and j is not None else None
        rows.append({**{k: row[k] for k in STROKE_COLUMNS},
                     **{k: v[i] for k, v in per_stroke.items() if k not in STROKE_COLUMNS}})
    return rows


def _cycle_rows(ms: LoopStats, md: LoopStats | None) -> list[dict[str, Any]]:
    c = ms.cycles
    rows = []
    for j in range(c["first_stroke"].size):
        row = {k: _plain(c[k][j]) for k in c}
        if md is not None:
            row["model_loop_width_Nm"] = _num(md.cycles["loop_width_Nm"][j])
            row["model_energy_J"] = _num(md.cycles["energy_J"][j])
            row["model_steady_positive_Nm"] = _num(md.cycles["steady_positive_Nm"][j])
            row["model_steady_negative_Nm"] = _num(md.cycles["steady_negative_Nm"][j])
        rows.append(row)
    return rows


def _table(ms: LoopStats, md: LoopStats | None, relative_bin: float) -> list[dict[str, Any]]:
    rows = loop_table(ms, relative_bin)
    if md is not None:
        for r, m in zip(rows, loop_table(md, relative_bin)):
            for k in ("steady_positive_Nm", "steady_negative_Nm", "loop_width_Nm", "energy_J"):
                r[f"model_{k}"] = m[k]
    return rows


def _median(values) -> float | None:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else None


def _short_stroke_warnings(ms: LoopStats) -> list[str]:
    out = []
    noise = np.asarray(ms.strokes["noise_Nm"], dtype=float)
    bad = int(np.count_nonzero(~np.isfinite(noise)))
    if bad:
        out.append(f"{bad} of {noise.size} strokes are too short for a torque-noise estimate (fewer than 15 samples "
                   f"in their steady part): their noise is null")
    steady = np.asarray(ms.strokes["steady_torque_Nm"], dtype=float)
    bad = int(np.count_nonzero(~np.isfinite(steady)))
    if bad:
        out.append(f"{bad} strokes have no steady part to take a running torque from: null")
    return out


#: Family-wise level of the pooled (all-cycle) tests of loop width, running level and energy.
POOLED_ALPHA = 0.01


#: Relative resolution of the loop statistics themselves (steady medians and trapezoid energies of a sampled
#: path): differences below it are not evidence against the model, however small the torque noise.
RESOLUTION_REL = 0.002


def agreement(ms: LoopStats, md: LoopStats, resolution_deg: float = 0.0) -> dict[str, Any]:
    """Measured against model, cycle by cycle: loop width and energy per cycle, in noise standard errors.

    Each cycle's measured width and energy have a noise standard error (from the torque noise of its
    strokes, :func:`~bearingtrade.fitting.traces.loop_statistics`); the model's have none. A cycle
    differs when ``|measured - model|`` exceeds the threshold of
    :func:`bearingtrade.fitting.noise.outlier_threshold` over all the tests (Bonferroni at 5 %, at
    least 3.5 sd). The running level, the mean of the two directions' steady torques, is tested in
    the same way (an offset, or a torque that differs by direction, changes neither the width nor the
    energy; its standard error is half the width's). A bias every cycle shares, each inside its
    threshold, is caught by Stouffer's pooled ``z = sum(z_i)/sqrt(n)`` per quantity, two-sided at
    :data:`POOLED_ALPHA` over the three quantities. The mean relative differences are given too.

    Each standard error carries a resolution floor in quadrature: :data:`RESOLUTION_REL` of the
    model's value, and for the energy also ``resolution_deg / amplitude`` (the encoder step and
    angle noise against the cycle's amplitude: a quantised path changes the closed-loop integral).
    The pooled tests compare the mean difference with the mean floor, which does not shrink with
    the number of cycles. Without the floor a correct model "differed" on low-noise traces by
    0.1 % and on 0.05 deg loops with a 16-bit encoder by 3 %.
    """
    from scipy import special

    from ..fitting.noise import outlier_threshold
    c, cm = ms.cycles, md.cycles
    w, e, wm, em = c["loop_width_Nm"], c["energy_J"], cm["loop_width_Nm"], cm["energy_J"]
    se_w, se_e = c["loop_width_se_Nm"], c["energy_se_J"]
    ok = np.isfinite(w) & np.isfinite(wm) & np.isfinite(e) & np.isfinite(em)
    n = int(ok.sum())
    if n == 0:
        return {"kind": "no_cycle", "cycles": 0,
                "message": "The trace has no complete cycle (two full strokes between reversals): no loop width or "
                           "energy per cycle to compare with the model."}
    out = {"cycles": n, "measured_width_Nm": float(np.mean(w[ok])), "model_width_Nm": float(np.mean(wm[ok])),
           "measured_energy_J": float(np.mean(e[ok])), "model_energy_J": float(np.mean(em[ok]))}
    with np.errstate(divide="ignore", invalid="ignore"):
        # one statistic per quantity, one sign: the mean over the cycles, and (measured - model) / |model| of
        # those means, so the percentage has the sign of the figures beside it
        rel_w = (out["measured_width_Nm"] - out["model_width_Nm"]) / abs(out["model_width_Nm"]) \
            if out["model_width_Nm"] != 0 else None
        rel_e = (out["measured_energy_J"] - out["model_energy_J"]) / abs(out["model_energy_J"]) \
            if out["model_energy_J"] != 0 else None
        amp = np.asarray(c["amplitude_deg"], dtype=float)
        fl_w = RESOLUTION_REL * np.abs(wm)
        fl_l = 0.5 * fl_w
        fl_e = (RESOLUTION_REL + resolution_deg / np.where(amp > 0, amp, np.inf)) * np.abs(em)
        z_w, z_e = (w - wm) / np.hypot(se_w, fl_w), (e - em) / np.hypot(se_e, fl_e)
    out.update(width_difference_pct=None if rel_w is None else 100 * rel_w,
               energy_difference_pct=None if rel_e is None else 100 * rel_e)
    figures = (f"loop width measured {out['measured_width_Nm']:.4g} N*m vs model {out['model_width_Nm']:.4g} N*m"
               + f"; energy per cycle {out['measured_energy_J']:.4g} J vs {out['model_energy_J']:.4g} J (means over "
               f"all {n} cycles, partial loops too" + (f"; measured - model: width {100 * rel_w:+.1f} % and "
                                                      f"energy {100 * rel_e:+.1f} %"
                                                      if rel_w is not None and rel_e is not None else "") + ")")
    # the width is a difference of steady medians: tested where both strokes settled (a partial loop's width
    # is an underestimate by definition); the running level (the mean of the two directions' steady
    # torques: an offset, or a torque that differs by direction, leaves the width and the energy alone) in the
    # same cycles; the energy, a closed-loop integral, in every cycle
    level = 0.5 * (c["steady_positive_Nm"] + c["steady_negative_Nm"])
    level_m = 0.5 * (cm["steady_positive_Nm"] + cm["steady_negative_Nm"])
    with np.errstate(divide="ignore", invalid="ignore"):
        z_l = (level - level_m) / np.hypot(0.5 * se_w, fl_l)
    test_e = ok & np.isfinite(z_e)
    test_w = test_e & np.isfinite(z_w) & np.asarray(c["settled"], dtype=bool)
    test_l = test_w & np.isfinite(z_l)
    if not test_e.any():
        out.update(kind="untested", message=f"{figures}; the torque noise of the strokes is unknown (too short), so "
                                            f"whether the difference exceeds it cannot be said.")
        return out
    out.update(measured_level_Nm=float(np.mean(level[ok])), model_level_Nm=float(np.mean(level_m[ok])))
    quantities = (("loop width", z_w, test_w), ("running level", z_l, test_l), ("energy per cycle", z_e, test_e))
    parts_of = {"loop width": (w - wm, se_w, fl_w), "running level": (level - level_m, 0.5 * se_w, fl_l),
                "energy per cycle": (e - em, se_e, fl_e)}
    thr = outlier_threshold(int(sum(t.sum() for _, _, t in quantities)))
    bad = {label: t & (np.abs(z) > thr) for label, z, t in quantities}
    out.update(threshold_z=thr, cycles_tested=int(test_e.sum()), settled_cycles_tested=int(test_w.sum()),
               width_differs=int(bad["loop width"].sum()), level_differs=int(bad["running level"].sum()),
               energy_differs=int(bad["energy per cycle"].sum()),
               largest_width_z=float(np.max(np.abs(z_w[test_w]))) if test_w.any() else None,
               largest_level_z=float(np.max(np.abs(z_l[test_l]))) if test_l.any() else None,
               largest_energy_z=float(np.max(np.abs(z_e[test_e]))),
               rule=f"a cycle differs when |measured - model| exceeds {thr:.2f} noise standard errors (Bonferroni "
                    f"at 5 % over the tests): the width and the running level (mean of the two directions) in "
                    f"settled cycles, the energy per cycle in all")
    # a bias shared by every cycle, each inside its threshold, adds up: Stouffer's pooled z per quantity
    def pooled_z(label, t):
        d, se, fl = parts_of[label]
        k = int(t.sum())
        return float(np.mean(d[t]) / math.hypot(math.sqrt(np.sum(se[t] ** 2)) / k, float(np.mean(fl[t]))))
    pooled = {label: (pooled_z(label, t) if t.any() else None) for label, _, t in quantities}
    z_pool = float(special.ndtri(1.0 - POOLED_ALPHA / (2.0 * len(quantities))))
    biased = {label: z for label, z in pooled.items() if z is not None and abs(z) > z_pool}
    out.update(pooled_width_z=pooled["loop width"], pooled_level_z=pooled["running level"],
               pooled_energy_z=pooled["energy per cycle"], pooled_threshold_z=z_pool)
    any_bad = any(b.any() for b in bad.values())
    if not any_bad and biased:
        parts = [f"the measured {label} is {'larger' if z > 0 else 'smaller'} on average ({abs(z):.2g} noise standard "
                 f"errors pooled over the cycles, threshold {z_pool:.2f})" for label, z in biased.items()]
        out.update(kind="differs", message="The measured loop differs from the model's beyond the noise: no single "
                                           "cycle does, but " + "; ".join(parts) + f". {figures}.")
        return out
    if not any_bad:
        largest = max(out["largest_width_z"] or 0.0, out["largest_level_z"] or 0.0, out["largest_energy_z"])
        out.update(kind="agrees", message=f"The model's loop matches the measured one within the noise (and the "
                                          f"{100 * RESOLUTION_REL:g} % resolution of the loop statistics): {figures} "
                                          f"(largest difference {largest:.2g} noise standard errors, threshold "
                                          f"{thr:.2f}; widths and levels of {int(test_w.sum())} settled cycles, "
                                          f"energies of {int(test_e.sum())}; pooled over the cycles, all within "
                                          f"{z_pool:.2f}).")
        return out
    parts = []
    for label, z, tested in quantities:
        for side, sel in (("larger", bad[label] & (z > 0)), ("smaller", bad[label] & (z < 0))):
            if sel.any():
                amps = c["amplitude_deg"][sel]
                span = f"{np.min(amps):.3g} deg" if np.ptp(amps) < 1e-3 * np.max(amps) else \
                    f"{np.min(amps):.3g} to {np.max(amps):.3g} deg"
                parts.append(f"the measured {label} is {side} in {int(sel.sum())} of {int(tested.sum())} cycles "
                             f"(amplitude {span}; up to {np.max(np.abs(z[sel])):.3g} noise standard errors)")
    out.update(kind="differs", message=f"The measured loop differs from the model's beyond the noise: "
                                       f"{'; '.join(parts)}. {figures}.")
    return out


def loop_report(joint, trace, *, steady_fraction: float = 0.5, relative_bin: float = 0.1,
                fit: bool = True) -> tuple[dict[str, Any], TraceEvaluation]:
    """The ``loop`` command: the measured loop, per stroke and per cycle, against the model's.

    Parameters
    ----------
    joint : Joint
    trace : bearingtrade.io.traces.Trace
    steady_fraction : float
        Part of a stroke's travel after which its torque counts as steady [-].
    relative_bin : float
        Width of the amplitude and speed bins of the table [-] (log bins).
    fit : bool
        Also fit the trace's own Dahl rest slope and running torque (free, with an offset).

    Returns
    -------
    report : dict
        JSON-ready.
    model : TraceEvaluation
        The model along the trace (for the plot).
    """
    if not 0.0 < steady_fraction < 1.0:
        raise DataError(f"the steady fraction must lie in (0, 1), not {steady_fraction:g}")
    kin, y = trace.kinematics, trace.torque_Nm
    model = model_along(joint, kin, trace.columns)
    ms = loop_statistics(kin, y, steady_fraction=steady_fraction)
    md = loop_statistics(kin, model.torque_Nm, steady_fraction=steady_fraction)
    warnings = list(trace.notes) + [f for f in ms.flags if f not in trace.notes] + _short_stroke_warnings(ms)
    warnings += _model_warnings(model, "(Coulomb); fit the rest slope with `fit --with dahl` on this trace, or set "
                                       "[effects.dahl] rest_slope_Nm_per_rad", " (an effect larger than the friction)",
                                effects=joint.effects)
    dahl = None
    if fit and kin.reversals.size:
        f = fit_dahl(kin, y)
        dahl = {"params": f.params, "stderr": f.stderr, "rmse_Nm": f.rmse_Nm, "success": f.success,
                "samples": int(f.used.sum()), "rest_slope_resolution": f.resolution, "weighting": f.weighting,
                "method": "stateful Dahl along the trace with a free constant running torque and offset "
                          "(least squares on the samples after the first reversal; " + f.weighting + ")"}
        if f.resolution and not f.resolution["resolved"]:
            warnings.append(f"rest slope {f.resolution['text']}")
        if not f.success:
            warnings.append(f"the free Dahl fit did not converge: {f.message}")
    elif fit:
        warnings.append("no reversal: the trace's own rest slope cannot be fitted (the Dahl state at the start of "
                        "the record is unknown)")
    agree = agreement(ms, md, kin.encoder_step_deg + kin.noise_deg)
    report = {
        "joint": joint.name, "config": joint.label, "identity": identity(joint), "data": str(trace.path), "columns_read": list(trace.columns_read),
        "samples": trace.n, "duration_s": float(kin.time_s[-1] - kin.time_s[0]), "measured_column": trace.measured_column,
        "reversals": int(kin.reversals.size), "strokes_n": kin.n_strokes, "cycles_n": int(ms.cycles["first_stroke"].size),
        "kinematics": {"reversal_threshold_deg": kin.threshold_deg, "angle_noise_deg": kin.noise_deg,
                       "encoder_step_deg": kin.encoder_step_deg, "repeated_times": kin.repeated_times,
                       "gaps": int(kin.gaps.size), "angle_range_deg": [float(kin.angle_deg.min()),
                                                                        float(kin.angle_deg.max())]},
        "steady_fraction": steady_fraction, "model": _model_text(joint, model),
        "measured": {"steady_positive_Nm": ms.steady_positive_Nm, "steady_negative_Nm": ms.steady_negative_Nm,
                     "loop_width_Nm": agree.get("measured_width_Nm"), "energy_J": agree.get("measured_energy_J"),
                     "noise_Nm": ms.noise_Nm},
        "model_loop": {"steady_positive_Nm": md.steady_positive_Nm, "steady_negative_Nm": md.steady_negative_Nm,
                       "loop_width_Nm": agree.get("model_width_Nm"), "energy_J": agree.get("model_energy_J")},
        "loop_statistics": "loop width and energy per cycle: means over the complete cycles (as the agreement "
                           "uses); steady torques: medians over the strokes' steady parts",
        "agreement": agree, "dahl_fit": dahl,
        "table": _table(ms, md, relative_bin), "table_bins": f"log bins {100 * relative_bin:g} % wide in amplitude "
                                                             f"and speed; means over the cycles of each bin",
        "cycles": _cycle_rows(ms, md), "strokes": _stroke_rows(kin, ms, md, trace.labels),
        "definitions": {
            "steady torque": f"median torque over the part of a stroke past {100 * steady_fraction:g} % of its travel",
            "loop width": "steady torque of a cycle's positive stroke minus that of its negative stroke",
            "energy per cycle": "closed-loop integral of torque d(angle) over the cycle [J = N*m*rad]",
            "torque noise": "rms of the torque about its centred 15-sample moving average, in the steady part",
            "amplitude": "half the peak-to-peak angle of the cycle", "speed": "travel over duration of the cycle"},
        "warnings": warnings,
    }
    return report, model


def loop_csv(report: dict[str, Any]) -> tuple[list[str], list[list]]:
    """Header and rows of the ``loop`` CSV: one row per stroke, the cycle's figures on its first stroke."""
    strokes = report["strokes"]
    labels = [k for k in (strokes[0] if strokes else {}) if k not in STROKE_COLUMNS]  # the data's label columns
    header = list(STROKE_COLUMNS[:1]) + labels + list(STROKE_COLUMNS[1:])
    rows = [[r[k] for k in header] for r in strokes]
    return header, [[("" if v is None else int(v) if isinstance(v, bool) else v) for v in row]
                                  for row in rows]


# ----------------------------------------------------------------------------- simulate

def simulate_report(joint, time_s: np.ndarray, angle_deg: np.ndarray, *, motion: dict[str, Any],
                    lines: np.ndarray | None = None, where: str = "", relative_bin: float = 0.1
                    ) -> tuple[dict[str, Any], Kinematics, TraceEvaluation]:
    """The ``simulate`` command: the torque the joint's model gives for an angle history.

    Parameters
    ----------
    joint : Joint
    time_s, angle_deg : ndarray
        The history [s], [deg].
    motion : dict
        How the history was made (a sinusoid's amplitude, frequency, cycles, rate; or a file).
    lines, where
        File lines and a message prefix, for a history read from a CSV.
    relative_bin : float
        Width of the amplitude and speed bins of the table [-].

    Returns
    -------
    report : dict
    kin : Kinematics
    model : TraceEvaluation
    """
    t = np.asarray(time_s, dtype=float)
    if t.size > MAX_SIMULATE_SAMPLES:
        raise DataError(f"{where}{t.size} samples exceed the cap of {MAX_SIMULATE_SAMPLES}; use fewer cycles or a "
                        f"lower rate")
    kin = kinematics(t, angle_deg, lines=lines, where=where)
    model = model_along(joint, kin)
    st = loop_statistics(kin, model.torque_Nm)
    coulomb = ("(Coulomb, no pre-rolling); set [effects.dahl] rest_slope_Nm_per_rad, e.g. from `fit --with dahl` "
               "on a rig trace")
    warnings = list(st.flags) + _model_warnings(model, coulomb, effects=joint.effects)
    expected = None
    steady = model.steady_Nm
    constant = float(np.ptp(steady)) <= 1e-9 * float(np.mean(steady))
    if motion.get("kind") == "sinusoid" and constant:
        amp = math.radians(motion["amplitude_deg"])
        t_ss = float(np.mean(steady))
        if model.rest_slope_Nm_per_rad is not None:
            sigma = model.rest_slope_Nm_per_rad
            expected = {"reversal_torque_Nm": float(dahl_reversal_torque(amp, t_ss, sigma)),
                        "loop_width_at_reversals_Nm": 2 * float(dahl_reversal_torque(amp, t_ss, sigma)),
                        "energy_J": float(dahl_cycle_energy(amp, t_ss, sigma)),
                        "formula": "periodic state of a symmetric cycle: T_r = T_ss tanh(sigma A / T_ss), "
                                   "E = 4 T_ss A - 4 T_ss^2/sigma tanh(sigma A / T_ss)"}
        else:
            expected = {"reversal_torque_Nm": t_ss, "loop_width_at_reversals_Nm": 2 * t_ss, "energy_J": 4 * t_ss * amp,
                        "formula": "Coulomb: width 2 T_ss, E = 4 T_ss A"}
    cycles = _cycle_rows(st, None)
    for row in cycles:
        row.pop("noise_Nm", None)
    # the torque each stroke reached at its reversal (the sample before it), last ones first: from rest the
    # loop settles into its periodic state within a few cycles
    reached = np.abs(model.torque_Nm[kin.reversals - 1]) if kin.reversals.size else np.zeros(0)
    energies = st.cycles["energy_J"]
    report = {
        "joint": joint.name, "config": joint.label, "identity": identity(joint), "motion": motion,
        "samples": int(kin.n), "duration_s": float(t[-1] - t[0]), "reversals": int(kin.reversals.size),
        "model": _model_text(joint, model),
        "summary": {"reversal_torque_Nm": float(reached[-1]) if reached.size else None,
                    "loop_width_at_reversals_Nm": float(reached[-1] + reached[-2]) if reached.size > 1 else None,
                    "energy_J": _num(energies[-1]) if energies.size else None,
                    "energy_first_cycle_J": _num(energies[0]) if energies.size else None,
                    "steady_loop_width_Nm": _median(st.cycles["loop_width_Nm"]),
                    "peak_torque_Nm": float(np.max(np.abs(model.torque_Nm))),
                    "steady_positive_Nm": st.steady_positive_Nm, "steady_negative_Nm": st.steady_negative_Nm,
                    "taken_from": "the last reversals and the last complete cycle (the loop settles from rest "
                                  "within a few cycles)"},
        "expected": expected,
        "table": [{k: v for k, v in r.items() if k != "noise_Nm"} for r in loop_table(st, relative_bin)],
        "cycles": cycles,
        "definitions": {"steady loop width": "steady torque of a cycle's positive stroke minus that of its negative "
                                             "stroke (median over the part past half of each stroke's travel), as "
                                             "`loop` reports it",
                        "loop width at the reversals": "the sum of the |torque| the last two strokes reached",
                        "energy per cycle": "closed-loop integral of torque d(angle) over the cycle [J = N*m*rad]",
                        "reversal torque": "|torque| at the sample before the last reversal: what the stroke reached"},
        "warnings": warnings,
    }
    return report, kin, model


def simulate_csv(kin: Kinematics, model: TraceEvaluation) -> tuple[list[str], np.ndarray]:
    """Header and a 2-D array of the simulated trace: ``time_s, angle_deg, torque_Nm`` (a trace ``loop`` reads)."""
    return ["time_s", "angle_deg", "torque_Nm"], np.column_stack([kin.time_s, kin.angle_deg, model.torque_Nm])
