"""diagnose on a large table (more than 2^17 rows): the screened search gives the answer of the full search.

Above PAIR_SCREEN_ROWS rows the pairs and the second effects are ranked on the seeded warm-start
subsample and only those that can still win are fitted on all rows; above BATCH_ROWS rows the
outliers' forward search takes out every row beyond the threshold at once. Each case plants a hidden
library effect (or two, or none) in 2^17 + 2^13 rows of random settings, with 2 % noise and a few
gross rows, and runs diagnose twice: as shipped, and with both thresholds raised above the table's
size (every pair fitted on all rows, the rows taken out one at a time). The verdict, the ranking,
the best pair and the outliers must agree.
"""
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.fitting import outliers as outliers_mod
from bearingtrade.fitting import pairs as pairs_mod
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.diagnose import diagnose
from bearingtrade.fitting.noise import DeclaredNoise
from bearingtrade.fitting.problem import WARM_START_ROWS, Problem
from bearingtrade.fitting.synthetic import planted
from bearingtrade.io.config import load_joint
from bearingtrade.model import evaluate
from bearingtrade.spec import INPUT_KEYS

JOINT = load_joint()
ROWS = 2 ** 17 + 2 ** 13
GROSS = (17, 40_000, 99_999)  # rows read 1.6 times too high


def table(seed: int, effects=(), inputs=None, declared=None) -> Problem:
    rng = np.random.default_rng(seed)
    design = {"axial_preload_N": rng.uniform(20, 400, ROWS), "speed_deg_s": rng.uniform(0.1, 10, ROWS),
              "temperature_C": rng.uniform(-10, 50, ROWS), "rotation_deg": rng.uniform(0.001, 5, ROWS)}
    values = {k: np.broadcast_to(np.asarray(JOINT.inputs[k], dtype=float), (ROWS,)) for k in INPUT_KEYS}
    values["axial_preload_N"] = design["axial_preload_N"]
    values.update(inputs or {})
    conds = {k: v for k, v in design.items() if k != "axial_preload_N"}
    true = np.asarray(evaluate(values, effects=list(effects), conditions=conds).torque_Nm, dtype=float)
    y = true * (1 + 0.02 * rng.standard_normal(ROWS))
    y[list(GROSS)] *= 1.6
    data = Measurements(Path("synthetic"), y, "torque_Nm", None, {"axial_preload_N": design["axial_preload_N"]},
                        conds, {}, list(range(2, 2 + ROWS)))
    return Problem(JOINT, data, declared=declared)


#: seed, planted effects, changed inputs, declared noise, and what the answer must hold (a pair: one of it)
CASES = {
    "preload_error, declared noise": (0, [planted(JOINT, "preload_error", fraction=-0.2)], None,
                                      DeclaredNoise(relative=0.02), "preload_error"),
    "sliding_mu changed, noise unknown": (1, [], {"sliding_mu": np.asarray(0.42)}, None, "sliding_mu"),
    "preload_error and viscous_drag": (2, [planted(JOINT, "preload_error", fraction=0.1),
                                           planted(JOINT, "viscous_drag", coefficient_Nms_per_rad=2e-2)], None,
                                       None, "viscous_drag"),
    "nothing missing, declared noise": (3, [], None, DeclaredNoise(relative=0.02), None),
}


def answer(r: dict) -> dict:
    v = r["verdict"]
    return {"kind": v["kind"], "effect": v["effect"], "also": v.get("also"), "confidence": v["confidence"],
            "ranking": [c["effect"] for c in r["candidates"]],
            "best_pair": None if r["best_pair"] is None else r["best_pair"]["effects"],
            "outliers": [row["line"] for row in r["outliers"]["rows"]]}


@pytest.mark.parametrize("case", list(CASES))
def test_the_screened_search_gives_the_full_searchs_answer(case, monkeypatch):
    seed, effects, inputs, declared, named = CASES[case]
    assert ROWS > WARM_START_ROWS > pairs_mod.PAIR_SCREEN_ROWS and ROWS > outliers_mod.BATCH_ROWS
    screened = diagnose(table(seed, effects, inputs, declared))
    with monkeypatch.context() as m:
        m.setattr(pairs_mod, "PAIR_SCREEN_ROWS", 10 * ROWS)
        m.setattr(outliers_mod, "BATCH_ROWS", 10 * ROWS)
        full = diagnose(table(seed, effects, inputs, declared))
    assert answer(screened) == answer(full)
    v = screened["verdict"]
    if named is None:  # nothing missing: no confident name (gross rows and noise alone)
        assert v["confidence"] in ("low", "none")
    else:
        assert named in [v["effect"], *(v.get("also") or [])]
    # the gross rows are found either way, and the singles are the same fits
    assert {line - 2 for line in answer(screened)["outliers"]} >= set(GROSS)
    for a, b in zip(screened["candidates"], full["candidates"]):
        assert a["bic_vs_none"] == pytest.approx(b["bic_vs_none"], rel=1e-6, abs=1e-3)
    # every pair fitted on all rows after the screen is one of the full search's, with its numbers
    rows = {tuple(p["effects"]): p for p in full["pairs"]}
    assert screened["pairs"] and len(screened["pairs"]) <= len(full["pairs"])
    for p in screened["pairs"]:
        assert p["bic_vs_none"] == pytest.approx(rows[tuple(p["effects"])]["bic_vs_none"], rel=1e-6, abs=1e-2)
    if full["best_pair"] is not None:
        assert screened["best_pair"]["margin_over_best_single"] == pytest.approx(
            full["best_pair"]["margin_over_best_single"], rel=1e-5, abs=1e-2)


def test_a_fit_kept_on_the_subsample_is_the_one_a_fresh_fit_gives():
    # the screen's fit on the warm-start subsample is kept and is then the full fit's start: the full fit
    # is the same, number for number, as one whose subsample fit was never kept
    from bearingtrade.fitting.fit import fit
    eff = JOINT.registry["preload_error"]
    prob = table(5, [planted(JOINT, "preload_error", fraction=0.2)])
    sub = prob.warm_start_problem()
    assert sub is not None and sub.fit_memo == {}
    first = fit(sub, [eff])
    assert fit(sub, [eff]) is first and len(sub.fit_memo) == 1
    kept = fit(prob, [eff])
    again = table(5, [planted(JOINT, "preload_error", fraction=0.2)])
    again.warm_start_problem().fit_memo = None  # nothing kept
    fresh = fit(again, [eff])
    assert np.array_equal(kept.values, fresh.values) and kept.rss == fresh.rss
    assert kept.values[0] == pytest.approx(0.2, abs=5e-3)
