"""Fits on long traces start from the answer on a window of whole strokes: the optimum must be the full trace's.

Above ``WARM_START_SAMPLES`` samples ``fit`` first solves on about 1/16 of the trace, whole strokes in its
middle, the model run from rest at the start of the window's first stroke and that stroke's bins left out,
then starts the full least squares there. The full problem is unchanged, so the answer must agree with a
cold start to well inside the standard error and still recover the planted values.

Planted (as in test_trace_workflows): the hinge's running torque plus a seal drag, rest slope 2 N*m/rad,
torque noise 1 % of the running torque, angle noise 3e-4 deg, a 20-bit encoder, +/-20 deg at 0.5 Hz, 1 kHz.
"""
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.effects import BUILTIN_EFFECTS, EffectSetting
from bearingtrade.fitting import fit as fit_mod
from bearingtrade.fitting.rig import problem as TP
from bearingtrade.fitting import rig as F
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.factory import problem_for
from bearingtrade.io.config import load_joint
from bearingtrade.io.traces import Trace

ROOT = Path(__file__).parents[1]
JOINT = load_joint(ROOT / "configs" / "hinge.toml")
T_RUN = float(JOINT.evaluate().torque_Nm)
SIGMA = 2.0
CYCLES = 70  # 140 001 samples: above WARM_START_SAMPLES (131 072)


def _problem(seed: int, seal_Nm: float, start_sigma: float) -> TP.TraceProblem:
    tr = F.synthetic_trace(cycles=CYCLES, steady_torque_Nm=T_RUN + seal_Nm, rest_slope_Nm_per_rad=SIGMA,
                           torque_noise_Nm=0.01 * T_RUN, angle_noise_deg=3e-4, encoder_step_deg=360 / 2**20,
                           seed=seed)
    kin = F.kinematics(tr.time_s, tr.angle_deg, lines=np.arange(tr.time_s.size) + 3)
    trace = Trace(Path("rig.csv"), tr.torque_Nm, "torque_Nm", kin, kin.lines)
    data = Measurements(Path("rig.csv"), tr.torque_Nm, "torque_Nm", None, {}, kin.conditions(), {}, kin.lines, [],
                        trace=trace)
    joint = JOINT.replace(effects=[EffectSetting(BUILTIN_EFFECTS["dahl"], {"rest_slope_Nm_per_rad": start_sigma})])
    return problem_for(joint, data)


def _counting(monkeypatch) -> dict:
    """Count model evaluations on the whole trace and on windows."""
    counts = {"full": 0, "window": 0}
    predict = TP.TraceProblem.predict

    def counted(self, *args, **kwargs):
        counts["full" if self._window is None else "window"] += 1
        return predict(self, *args, **kwargs)
    monkeypatch.setattr(TP.TraceProblem, "predict", counted)
    return counts


@pytest.mark.parametrize("seed,seal_Nm,with_seal", [(1, 0.0, False), (2, 2e-4, True), (3, 4e-4, True)])
def test_warm_start_on_a_trace_finds_the_cold_start_optimum(seed, seal_Nm, with_seal, monkeypatch):
    p = _problem(seed, seal_Nm, start_sigma=0.5)
    assert p.kin.n > TP.WARM_START_SAMPLES
    dahl = p.joint.effects[0]
    free = [dahl] + ([BUILTIN_EFFECTS["seal_drag"]] if with_seal else [])
    counts = _counting(monkeypatch)
    warm = fit_mod.fit(p, free)
    warm_full = counts["full"]

    # the window: whole strokes in the middle, about 1/16 of the samples, its first stroke's bins left out
    sub = p._warm_start
    lo, hi = sub._samples
    starts = list(p.kin.stroke_start) + [p.kin.n]
    assert lo in starts and hi in starts  # a failure: the window cuts a stroke, so its bins are not whole
    assert 0.04 < (hi - lo) / p.kin.n < 0.12 and lo > 0.3 * p.kin.n and hi < 0.7 * p.kin.n
    used = set(np.unique(p.bins.stroke[sub.rows]))
    assert min(used) == starts.index(lo) + 1 and counts["window"] > 0

    monkeypatch.setattr(TP, "WARM_START_SAMPLES", 10 ** 9)
    counts["full"] = 0
    cold = fit_mod.fit(problem_for(p.joint, p.data), free)
    # the same optimum: to 1 % of a standard error, the same weighted misfit to 1e-9
    np.testing.assert_allclose(warm.values, cold.values, rtol=0, atol=0.01 * float(np.min(cold.stderr)))
    for j in range(warm.k):
        assert abs(warm.values[j] - cold.values[j]) < 0.01 * cold.stderr[j]
    assert warm.rss == pytest.approx(cold.rss, rel=1e-9)
    # the planted values, within 4 standard errors (the estimate is unbiased)
    assert abs(warm.values[0] - SIGMA) < 4 * warm.stderr[0]
    if with_seal:
        assert abs(warm.values[1] - seal_Nm) < 4 * warm.stderr[1]
    # and the point of it: fewer evaluations of the whole trace (a failure: the warm start does not help)
    assert warm_full < counts["full"]


def test_short_traces_and_windows_get_no_warm_start():
    # Below the threshold, and on a window itself, fit starts cold (no window of a window).
    p = _problem(4, 0.0, start_sigma=SIGMA)
    sub = p.warm_start_problem()
    assert sub is not None and sub.warm_start_problem() is None
    assert fit_mod._subproblem(sub) is None
    short = F.synthetic_trace(cycles=6, steady_torque_Nm=T_RUN, torque_noise_Nm=0.01 * T_RUN, seed=5)
    kin = F.kinematics(short.time_s, short.angle_deg, lines=np.arange(short.time_s.size) + 3)
    trace = Trace(Path("rig.csv"), short.torque_Nm, "torque_Nm", kin, kin.lines)
    data = Measurements(Path("rig.csv"), short.torque_Nm, "torque_Nm", None, {}, kin.conditions(), {}, kin.lines,
                        [], trace=trace)
    assert problem_for(p.joint, data).warm_start_problem() is None
