"""Fits on large tables start from a subsample's answer: the optimum must be the full data's.

Above ``WARM_START_ROWS`` rows ``fit`` first solves on a seeded 2^15-row subsample and starts the
full least squares there. The full problem is unchanged, so the answer must agree with a cold
start to well inside the standard error, whatever the effect and the seed.
"""
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.fitting import fit as F
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.problem import Problem
from bearingtrade.fitting.synthetic import planted, simulate
from bearingtrade.io.config import load_joint
from bearingtrade.model import DeclaredNoise

JOINT = load_joint()
ROWS = F.WARM_START_ROWS + 20_000


def _problem(seed, effect, params):
    rng = np.random.default_rng(seed)
    design = {"axial_preload_N": rng.uniform(20, 400, ROWS), "speed_deg_s": rng.uniform(0.1, 10, ROWS)}
    # absolute noise (5e-5 N*m, 1 sd) declared as such: the estimate is unbiased, so it must also land
    # within a few standard errors of the planted value
    cols = simulate(JOINT, design, [planted(JOINT, effect, **params)], 0.0, 5e-5, seed=seed)
    y = cols.pop("torque_Nm")
    data = Measurements(Path("big"), y, "torque_Nm", None, {"axial_preload_N": cols.pop("axial_preload_N")}, cols,
                        {}, list(range(2, 2 + ROWS)))
    return Problem(JOINT, data, declared=DeclaredNoise(absolute_Nm=5e-5))


@pytest.mark.parametrize("seed,effect,params", [(1, "seal_drag", {"torque_Nm": 3e-4}),
                                                (2, "viscous_drag", {"coefficient_Nms_per_rad": 2e-4}),
                                                (3, "preload_error", {"fraction": 0.15})])
def test_warm_start_finds_the_cold_start_optimum(seed, effect, params, monkeypatch):
    p = _problem(seed, effect, params)
    eff = JOINT.registry[effect]
    warm = F.fit(p, [eff])
    assert getattr(p, "_warm_start_problem", None) is not None and p._warm_start_problem.n == F.WARM_START_SUBSAMPLE
    monkeypatch.setattr(F, "WARM_START_ROWS", 10 ** 9)
    cold = F.fit(Problem(p.joint, p.data, declared=p.declared), [eff])
    assert warm.values[0] == pytest.approx(cold.values[0], abs=0.01 * cold.stderr[0])
    assert warm.rss == pytest.approx(cold.rss, rel=1e-7)  # least squares stops at a 1e-8 relative change of the cost
    planted_value = next(iter(params.values()))
    assert abs(warm.values[0] - planted_value) < 4 * warm.stderr[0]
