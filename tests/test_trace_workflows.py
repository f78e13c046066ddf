"""Rig traces through the model and the measurement loop: the trace model, the bin reduction, compare,
diagnose and fit on traces, the loop and simulate commands, bad traces, and the speed-ups' exactness.

Planted values (unless a test says otherwise): the Table 1 hinge's running torque T = 3.825e-3 N*m
(the model's own), rest slope sigma = 2 N*m/rad (pre-rolling angle T/sigma = 0.11 deg), torque noise
1 % of T, angle noise 3e-4 deg and a 20-bit encoder (3.43e-4 deg), +/-20 deg at 0.5 Hz, 1 kHz.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bearingtrade.cli import app
from bearingtrade.effects import BUILTIN_EFFECTS, EffectSetting
from bearingtrade.effects.plugins import build_registry
from bearingtrade.errors import DataError
from bearingtrade.fitting import rig as F
from bearingtrade.fitting.compare import STRUCTURE_ROWS, compare, structure
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.diagnose import diagnose
from bearingtrade.fitting.noise import setting_groups
from bearingtrade.fitting.factory import problem_for
from bearingtrade.fitting.problem import Problem
from bearingtrade.fitting.rig.problem import BIN_SAMPLES, TraceProblem
from bearingtrade.fitting.workflow import fit_workflow
from bearingtrade.io.config import load_joint
from bearingtrade.io.measurements import read_measurements
from bearingtrade.io.traces import Trace
from bearingtrade.mechanics.dahl import dahl_cycle_energy, dahl_reversal_torque, dahl_torque
from bearingtrade.model import evaluate
from bearingtrade.model.trace import trace_torque

ROOT = Path(__file__).parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
WAVINESS = ROOT / "examples" / "race_waviness.py"
JOINT = load_joint(Path(HINGE))
T_RUN = float(JOINT.evaluate().torque_Nm)
SIGMA = 2.0
STEP = 360 / 2**20
SEEDS = range(20)
runner = CliRunner()


def rig(**kw):
    base = dict(cycles=6, steady_torque_Nm=T_RUN, rest_slope_Nm_per_rad=SIGMA, torque_noise_Nm=0.01 * T_RUN,
                angle_noise_deg=3e-4, encoder_step_deg=STEP)
    return F.synthetic_trace(**(base | kw))


def data_of(tr) -> Measurements:
    """A trace as read_measurements makes it (lines start at 3: a comment and the header)."""
    kin = F.kinematics(tr.time_s, tr.angle_deg, lines=np.arange(tr.time_s.size) + 3)
    trace = Trace(Path("rig.csv"), tr.torque_Nm, "torque_Nm", kin, kin.lines)
    return Measurements(Path("rig.csv"), tr.torque_Nm, "torque_Nm", None, {}, kin.conditions(), {}, kin.lines, [],
                        trace=trace)


def write_csv(path, tr, header="time_s,angle_deg,torque_Nm"):
    with open(path, "w") as fh:
        fh.write("# SYNTHETIC rig trace\n" + header + "\n")
        np.savetxt(fh, np.column_stack([tr.time_s, tr.angle_deg, tr.torque_Nm]), fmt="%.10g", delimiter=",")
    return path


def with_dahl(joint=JOINT, sigma=SIGMA):
    return joint.replace(effects=[EffectSetting(BUILTIN_EFFECTS["dahl"], {"rest_slope_Nm_per_rad": sigma})])


def strict_json(text):
    def refuse(c):
        raise AssertionError(f"non-JSON constant {c} in the output")
    return json.loads(text, parse_constant=refuse)


# ----------------------------------------------------------------------------- the model on a trace

def test_trace_model_is_the_stateful_dahl_on_the_model_steady_torque():
    # With dahl on, the model along a trace is dahl_torque along the path with T_ss from evaluate() (the
    # paper's model and the other effects); without it, direction x T_ss. A failure means the trace model
    # is not the documented combination.
    tr = rig(cycles=2)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    conds = kin.conditions()
    drag = EffectSetting(BUILTIN_EFFECTS["viscous_drag"], {"coefficient_Nms_per_rad": 1e-4})
    steady = np.asarray(evaluate(JOINT.inputs, effects=[drag], conditions=conds).torque_Nm)
    ev = trace_torque(JOINT.inputs, path_deg=kin.path_deg, direction=kin.direction, conditions=conds,
                      effects=[drag, EffectSetting(BUILTIN_EFFECTS["dahl"], {"rest_slope_Nm_per_rad": SIGMA})])
    np.testing.assert_allclose(ev.torque_Nm, dahl_torque(np.deg2rad(kin.path_deg), steady, SIGMA), rtol=1e-12)
    coulomb = trace_torque(JOINT.inputs, path_deg=kin.path_deg, direction=kin.direction, conditions=conds,
                           effects=[drag])
    np.testing.assert_allclose(coulomb.torque_Nm, kin.direction * steady, rtol=1e-12)
    assert ev.form == "stateful Dahl" and coulomb.form == "Coulomb"


def test_the_from_rest_dahl_would_halve_the_loop_and_the_trace_model_does_not():
    # The known problem: the built-in dahl is the from-rest form, so on a trace each stroke restarts at zero
    # torque and the loop's width at a reversal is T_ss instead of 2 T_ss. The trace model carries the state:
    # at the end of a full stroke and right after the reversal the torque jumps by ~0 (continuity) and the
    # loop is 2 T_ss wide. A failure means the trace model fell back to the per-row form.
    tr = rig(cycles=3, torque_noise_Nm=0.0, angle_noise_deg=0.0, encoder_step_deg=0.0)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    dahl = EffectSetting(BUILTIN_EFFECTS["dahl"], {"rest_slope_Nm_per_rad": SIGMA})
    per_row = np.asarray(evaluate(JOINT.inputs, effects=[dahl], conditions=kin.conditions()).torque_Nm)
    stateful = trace_torque(JOINT.inputs, path_deg=kin.path_deg, direction=kin.direction, effects=[dahl],
                            conditions=kin.conditions()).torque_Nm
    r = kin.reversals[2]
    assert per_row[r] == pytest.approx(0.0, abs=1e-12)                 # restarts from zero: half the jump
    assert abs(stateful[r] - stateful[r - 1]) < 1e-3 * T_RUN            # state carried across the reversal
    st = F.loop_statistics(kin, stateful)
    np.testing.assert_allclose(st.cycles["loop_width_Nm"], 2 * T_RUN, rtol=1e-6)


# ----------------------------------------------------------------------------- the reduction to bins

def test_bins_cover_the_used_samples_once_within_strokes():
    # Every sample from the first reversal on is in exactly one bin of at most 25 consecutive samples of
    # one stroke; earlier samples are in none; the problem's rows are the bin means of the torque and of
    # the model along the trace. A failure breaks the statistics' independent-rows premise.
    tr = rig(seed=3)
    p = problem_for(with_dahl(), data_of(tr))
    assert isinstance(p, TraceProblem) and p.error_model == "stroke" and p.known_scale
    b, kin = p.bins, p.kin
    used = np.arange(kin.n) >= kin.reversals[0]
    assert np.all((b.bin >= 0) == used) and b.counts.sum() == used.sum() and b.counts.max() <= BIN_SAMPLES
    assert np.all(np.diff(b.bin[used]) >= 0)                             # runs of consecutive samples
    assert np.all(kin.stroke[b.first] == kin.stroke[b.last])             # never across a reversal
    np.testing.assert_allclose(p.y, np.bincount(b.bin[used], weights=tr.torque_Nm[used]) / b.counts)
    pred = p.predict(list(p.joint.effects))
    np.testing.assert_allclose(pred.torque_Nm, np.bincount(b.bin[used], weights=pred.sample_torque_Nm[used])
                               / b.counts, rtol=1e-12)


def test_problem_for_builds_the_trace_problem_and_problem_refuses_a_trace():
    # One factory chooses: a trace gives a TraceProblem on bin means, a table a plain Problem; the table class
    # never turns into a trace problem (it refuses a trace, naming the factory). What differs is said by the
    # problem: rows vs steady bins, signed torque, the grammar search, and time blocks for cross-validation.
    tr = rig(cycles=2)
    d = data_of(tr)
    p = problem_for(JOINT, d)
    assert type(p) is TraceProblem and p.is_trace and p.signed_torque and not p.searches_terms
    assert p.unit_of_rows() == "steady bins" and p.n == p.bins.counts.size < tr.time_s.size
    assert p.cv_groups()[1].endswith("(time)")
    with pytest.raises(DataError, match="rig trace.*problem_for"):
        Problem(JOINT, d)
    table = Measurements(Path("t.csv"), np.linspace(1e-3, 2e-3, 12), "torque_Nm", None, {},
                         {"axial_preload_N": np.linspace(40.0, 150.0, 12)}, {}, list(range(2, 14)))
    q = problem_for(JOINT, table)
    assert type(q) is Problem and not q.is_trace and not q.signed_torque and q.searches_terms
    assert q.unit_of_rows() == "rows" and q.n == 12 and q.warm_start_problem() is None
    assert q.cv_groups()[1] == "the 12 levels of axial_preload_N"


def test_error_models_for_signed_torque():
    # The relative model is refused on a trace (the torque changes sign), naming the alternatives; the
    # stroke model is refused on a table; absolute gives no noise floor. A failure means a signed torque
    # would be weighted by its own (sign-changing) reading.
    d = data_of(rig(cycles=2))
    with pytest.raises(DataError, match="relative error model needs positive torques.*signed.*stroke"):
        problem_for(JOINT, d, "relative")
    assert problem_for(JOINT, d, "absolute").floor.source == "none"
    table = Measurements(Path("t.csv"), np.full(5, 1e-3), "torque_Nm", None, {}, {}, {}, list(range(5)))
    with pytest.raises(DataError, match="stroke error model is for rig traces"):
        problem_for(JOINT, table, "stroke")


def test_the_true_model_agrees_within_noise_on_most_seeds():
    # compare of the planted model (dahl at the true rest slope) with 20 noisy, quantised traces: chi-square
    # lack of fit and the structure tests each hold a family-wise level of 1 %, so at most 2 of the 20 may
    # disagree. A failure means the bin sigmas or the path are biased (the noisy reversal extreme led the
    # rotation by 0.7 noise sd before the turning-point estimate; that alone failed 8 of 10 seeds).
    bad = [s for s in SEEDS if compare(problem_for(with_dahl(), data_of(rig(seed=s))))["agreement"]["kind"]
           != "within_noise"]
    assert len(bad) <= 2, bad


def test_turning_points_remove_the_rotation_lead_of_the_noisy_extreme():
    # Over 20 seeds the path's rotation after a reversal matches the true rotation within 0.3 angle-noise
    # sd on average, where the rotation from the noisy extreme leads by about 0.5-1 sd. A failure brings
    # the lead (and a biased rest slope) back.
    lead_path, lead_clean = [], []
    for seed in SEEDS:
        tr = rig(seed=seed)
        kin = F.kinematics(tr.time_s, tr.angle_deg)
        k = np.searchsorted(tr.reversals, np.arange(kin.n), side="right")
        starts = np.concatenate(([0], tr.reversals))
        true = np.abs(tr.true_angle_deg - tr.true_angle_deg[starts[k]])
        sel = (kin.stroke > 0) & (k == kin.stroke)
        path_rot = kin.direction * (kin.path_deg - kin.path_deg[kin.stroke_start][kin.stroke])
        lead_path.append(np.mean((path_rot - true)[sel]))
        lead_clean.append(np.mean((kin.rotation_deg - true)[sel]))
    assert abs(np.mean(lead_path)) < 0.3 * 3e-4 < 0.5 * 3e-4 < np.mean(lead_clean)


# ----------------------------------------------------------------------------- fit, diagnose on traces

def test_fit_dahl_on_a_trace_recovers_the_rest_slope_with_the_model_steady_torque():
    # fit --with dahl on a trace (library workflow): the stateful form on the model's running torque.
    # Over 20 seeds the rest slope is within 2 % of the planted 2 N*m/rad, its standard error covers the
    # error within 4 se, the fit reaches the noise in at least 18 seeds, and the reversal count is exact
    # (12). A failure means the trace fit uses the from-rest form or mis-weights the bins.
    reached = 0
    for seed in SEEDS:
        tr = rig(seed=seed)
        d = data_of(tr)
        assert d.trace.kinematics.reversals.size == tr.reversals.size == 12
        out = fit_workflow(problem_for(JOINT, d), with_=["dahl"]).report
        sigma, se = out["params"]["dahl"]["rest_slope_Nm_per_rad"], out["stderr"]["dahl"]["rest_slope_Nm_per_rad"]
        assert sigma == pytest.approx(SIGMA, rel=0.02) and abs(sigma - SIGMA) < 4 * se, (seed, sigma, se)
        reached += bool(out["fitness_after"]["passes"])
    assert reached >= 18


def test_fit_dahl_with_the_steady_torque_free():
    # A joint whose running torque is 6 % too high: fit --with dahl --free sliding_mu frees the steady
    # torque. Over 20 seeds the rest slope is within 2 % and the fitted model's running torque within
    # 0.3 % of the planted one. A failure means the level and the slope are not separated on a trace.
    joint = JOINT.with_inputs(sliding_mu=JOINT.inputs["sliding_mu"] * 1.06)
    for seed in SEEDS:
        out = fit_workflow(problem_for(joint, data_of(rig(seed=seed))), with_=["dahl"], free=["sliding_mu"])
        sigma = out.report["params"]["dahl"]["rest_slope_Nm_per_rad"]
        assert sigma == pytest.approx(SIGMA, rel=0.02), seed
        assert float(out.joint.evaluate(effects=[]).torque_Nm) == pytest.approx(T_RUN, rel=3e-3), seed


def _ripple_trace(seed, amplitude=0.04 * T_RUN):
    # strokes of three amplitudes and centres, so the joint angle and the rotation since a reversal differ
    t, a, rev = F.angle_history([30, 60, 90], [0.5, 0.35, 0.25], [2, 2, 2], 1000.0, 0.0)
    a = a + np.concatenate([np.full(4000, 10.0), np.linspace(10, 0, a.size - 4000)])  # a slow drift
    return F.synthetic_from_angle(t, a, rev, steady_torque_Nm=T_RUN, rest_slope_Nm_per_rad=SIGMA,
                                  torque_noise_Nm=0.01 * T_RUN, angle_noise_deg=3e-4, encoder_step_deg=STEP,
                                  ripple_amplitude_Nm=amplitude, ripple_order=2, ripple_phase_deg=-40.0, seed=seed)


def test_a_ripple_in_the_joint_angle_is_found_through_angle_deg():
    # A race-waviness ripple A sin(2 theta - 40 deg) (4 % of T) on a back-and-forth trace: with the example
    # plug-in (which reads angle_deg), diagnose names race_waviness and its fit reaches the noise; over 20
    # seeds fit recovers A within 5 % and the phase phi0 = 20 deg within 2 deg. The same plug-in reading
    # rotation_deg (the old example) explains far less: its best fit leaves several times the noise. A
    # failure means the angle condition is not what an angle-periodic effect sees.
    registry = build_registry([WAVINESS])
    joint = with_dahl().replace(registry=registry)
    v = diagnose(problem_for(joint, data_of(_ripple_trace(0))))["verdict"]
    assert v["kind"] == "found" and v["effect"] == "race_waviness", v["message"]
    for seed in SEEDS:
        out = fit_workflow(problem_for(joint, data_of(_ripple_trace(seed))), with_=["race_waviness"]).report
        p = out["params"]["race_waviness"]
        assert p["amplitude_Nm"] == pytest.approx(0.04 * T_RUN, rel=0.05), seed
        assert p["phase_deg"] == pytest.approx(20.0, abs=2.0), seed
    import dataclasses
    wrong = registry["race_waviness"]
    by_rotation = dataclasses.replace(
        wrong, needs=("rotation_deg",),
        func=lambda ctx, amplitude_Nm, phase_deg: amplitude_Nm * np.sin(2 * np.deg2rad(ctx.conditions["rotation_deg"]
                                                                                      - phase_deg)))
    joint_rot = joint.replace(registry=dict(registry, race_waviness=by_rotation))
    right = fit_workflow(problem_for(joint, data_of(_ripple_trace(1))), with_=["race_waviness"]).report
    rot = fit_workflow(problem_for(joint_rot, data_of(_ripple_trace(1))), with_=["race_waviness"]).report
    assert right["fitness_after"]["passes"]
    assert rot["fitness_after"]["rms_over_noise"] > 3 * right["fitness_after"]["rms_over_noise"]


# ----------------------------------------------------------------------------- the loop command

def test_loop_recovers_the_planted_loop_through_the_cli(tmp_path):
    # loop --json over 20 seeds: the reversal count is exact (12), the measured loop width is 2 T within
    # 0.5 %, the energy per cycle the closed form 4TA - 4T^2/sigma tanh(sigma A/T) within 0.5 %, the torque
    # noise within 10 % of the planted 1 %, and the free Dahl fit's rest slope within 3 %; the JSON holds
    # no NaN. A failure means the command misreports what the library measures.
    energy = float(dahl_cycle_energy(math.radians(20), T_RUN, SIGMA))
    for seed in SEEDS:
        path = write_csv(tmp_path / f"t{seed}.csv", rig(seed=seed))
        r = runner.invoke(app, ["loop", HINGE, str(path), "--json"])
        assert r.exit_code == 0, r.output
        d = strict_json(r.stdout)
        assert d["reversals"] == 12 and d["cycles_n"] == 5
        assert d["measured"]["loop_width_Nm"] == pytest.approx(2 * T_RUN, rel=5e-3)
        assert d["measured"]["energy_J"] == pytest.approx(energy, rel=5e-3)
        assert d["measured"]["noise_Nm"] == pytest.approx(0.01 * T_RUN, rel=0.10)
        assert d["dahl_fit"]["params"]["rest_slope_Nm_per_rad"] == pytest.approx(SIGMA, rel=0.03)
    assert d["model"]["form"] == "Coulomb" and any("no dahl effect" in w for w in d["warnings"])


def test_loop_writes_png_csv_and_compares_with_a_dahl_joint(tmp_path):
    # With the planted rest slope in the joint the model's loop matches the measured one within the
    # cycle-to-cycle scatter; the CSV has one row per stroke with blank cells (not 'nan') where a stroke
    # has no cycle, and the PNG is written. A failure means the outputs disagree with the JSON.
    toml = tmp_path / "j.toml"
    toml.write_text(f'[joint]\nname = "dahl hinge"\n[effects.dahl]\nrest_slope_Nm_per_rad = {SIGMA}\n')
    path = write_csv(tmp_path / "t.csv", rig(seed=1))
    r = runner.invoke(app, ["loop", str(toml), str(path), "--json", "--csv", str(tmp_path / "l.csv"),
                            "--png", str(tmp_path / "l.png")])
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert d["agreement"]["kind"] == "agrees", d["agreement"]["message"]
    lines = [ln for ln in (tmp_path / "l.csv").read_text().splitlines() if not ln.startswith("#")]
    assert len(lines) == 1 + d["strokes_n"] and "nan" not in "".join(lines).lower()
    assert (tmp_path / "l.png").read_bytes()[:4] == b"\x89PNG"


# ----------------------------------------------------------------------------- simulate

def test_simulate_matches_the_periodic_closed_forms_and_loop_reads_its_csv(tmp_path):
    # A +/-0.05 deg sinusoid (half a pre-rolling angle: a partial loop): after 8 cycles from rest the torque
    # at the reversal is T tanh(sigma A/T) and the energy per cycle 4TA - 4T^2/sigma tanh(sigma A/T), both
    # within 0.1 %; the CSV is a trace that `loop` reads back with the same energy. A failure means the
    # simulated loop is not the stateful Dahl model's.
    toml = tmp_path / "j.toml"
    toml.write_text(f'[joint]\nname = "dahl hinge"\n[effects.dahl]\nrest_slope_Nm_per_rad = {SIGMA}\n')
    amp = math.radians(0.05)
    r = runner.invoke(app, ["simulate", str(toml), "--amplitude", "0.05", "--cycles", "8", "--json", "--csv",
                            str(tmp_path / "s.csv")])
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert d["summary"]["reversal_torque_Nm"] == pytest.approx(float(dahl_reversal_torque(amp, T_RUN, SIGMA)),
                                                               rel=1e-3)
    assert d["summary"]["energy_J"] == pytest.approx(float(dahl_cycle_energy(amp, T_RUN, SIGMA)), rel=1e-3)
    assert d["expected"]["energy_J"] == pytest.approx(float(dahl_cycle_energy(amp, T_RUN, SIGMA)), rel=1e-12)
    back = runner.invoke(app, ["loop", str(toml), str(tmp_path / "s.csv"), "--json", "--no-fit"])
    assert back.exit_code == 0, back.output
    loop = strict_json(back.stdout)
    assert loop["cycles"][-1]["energy_J"] == pytest.approx(d["summary"]["energy_J"], rel=1e-6)


def test_simulate_without_dahl_is_rectangular_and_says_so(tmp_path):
    # The Table 1 joint has no dahl effect: the simulated loop is Coulomb, width 2T at the reversals and
    # energy 4TA per cycle within 0.5 %, and a warning says the loop is rectangular. An angle CSV works too.
    r = runner.invoke(app, ["simulate", HINGE, "--amplitude", "2", "--json"])
    d = strict_json(r.stdout)
    assert d["model"]["form"] == "Coulomb" and any("rectangular" in w for w in d["warnings"])
    assert d["summary"]["loop_width_at_reversals_Nm"] == pytest.approx(2 * T_RUN, rel=5e-3)
    assert d["summary"]["energy_J"] == pytest.approx(4 * T_RUN * math.radians(2), rel=5e-3)
    t = np.arange(2001) / 1000.0
    p = tmp_path / "angles.csv"
    p.write_text("time_s;angle_deg\n" + "\n".join(f"{a:.6f};{b:.6f}".replace(".", ",") for a, b in
                                                  zip(t, 3 * np.sin(2 * np.pi * t))) + "\n")
    r = runner.invoke(app, ["simulate", HINGE, "--angles", str(p), "--json"])
    assert r.exit_code == 0, r.output
    assert strict_json(r.stdout)["reversals"] == 4


# ----------------------------------------------------------------------------- bad traces

@pytest.mark.parametrize("kind, words", [
    ("constant", ["angle_deg is constant", "5 deg"]),
    ("backwards", ["line 1502", "time_s goes backwards"]),
    ("zero", ["torque is zero on every row"]),
])
@pytest.mark.parametrize("command", ["loop", "compare", "fit"])
def test_bad_traces_exit_2_and_write_nothing(tmp_path, kind, words, command):
    # Each bad trace: exit 2, the message names the file and the fault, no traceback, and neither the CSV
    # nor the plot exists afterwards (nothing half-written).
    t = np.arange(3000) * 1e-3
    angle = {"constant": np.full(t.size, 5.0)}.get(kind, 10 * np.sin(2 * np.pi * t))
    torque = np.zeros(t.size) if kind == "zero" else 3.8e-3 * np.sign(np.cos(2 * np.pi * t))
    if kind == "backwards":
        t = t.copy()
        t[1500] = t[1400]
    p = tmp_path / "bad.csv"
    with open(p, "w") as fh:
        fh.write("time_s,angle_deg,torque_Nm\n")
        np.savetxt(fh, np.column_stack([t, angle, torque]), fmt="%.10g", delimiter=",")
    extra = ["--with", "dahl"] if command == "fit" else []
    r = runner.invoke(app, [command, HINGE, str(p), *extra, "--csv", str(tmp_path / "o.csv"), "--png",
                            str(tmp_path / "o.png")])
    assert r.exit_code == 2, r.output
    for w in words + ["bad.csv"]:
        assert w in r.output
    assert "Traceback" not in r.output
    assert not (tmp_path / "o.csv").exists() and not (tmp_path / "o.png").exists()


def test_a_trace_without_reversal_is_a_flagged_result(tmp_path):
    # A one-way turn: loop exits 0 with no cycle, says why (no reversal) and writes null, never NaN.
    t = np.arange(3000) * 1e-3
    p = tmp_path / "oneway.csv"
    rng = np.random.default_rng(0)
    with open(p, "w") as fh:
        fh.write("time_s,angle_deg,torque_Nm\n")
        np.savetxt(fh, np.column_stack([t, 10 * t, T_RUN + 1e-5 * rng.standard_normal(t.size)]), fmt="%.10g",
                   delimiter=",")
    r = runner.invoke(app, ["loop", HINGE, str(p), "--json"])
    assert r.exit_code == 0, r.output
    d = strict_json(r.stdout)
    assert d["reversals"] == 0 and d["agreement"]["kind"] == "no_cycle" and d["dahl_fit"] is None
    assert any("no reversal" in w for w in d["warnings"]) and d["measured"]["loop_width_Nm"] is None


# ----------------------------------------------------------------------------- the speed-ups change nothing

def test_setting_groups_match_a_row_wise_unique():
    # The hashed grouping gives the same partition as numpy's row-wise unique (signed zeros equal), on 20
    # random designs with many repeats. A failure would change every replicate-based noise floor.
    rng = np.random.default_rng(7)
    for _ in SEEDS:
        n = 400
        cols = {"a": rng.integers(0, 3, n).astype(float), "b": rng.integers(0, 4, n) * 0.5,
                "c": rng.choice([1.0, -0.0, 0.0], n)}
        g = setting_groups(cols, n)
        _, ref = np.unique(np.column_stack(list(cols.values())) + 0.0, axis=0, return_inverse=True)
        ref = ref.ravel()
        assert len(set(zip(g, ref))) == len(set(g)) == len(set(ref)) == g.max() + 1


def test_problem_predictions_equal_the_model_on_full_arrays():
    # Config inputs passed as scalars, the cached contact state and the kept predictions give the numbers
    # of evaluate() on full per-row arrays (to 1e-13), for a torque effect, an input effect and a free
    # input, asked twice. A failure means a speed-up changed a result.
    rng = np.random.default_rng(2)
    n = 300
    d = Measurements(Path("t.csv"), rng.uniform(2e-3, 6e-3, n), "torque_Nm", None,
                     {"axial_preload_N": rng.choice([55.0, 110.0, 220.0], n)},
                     {"speed_deg_s": rng.uniform(0, 5, n), "temperature_C": rng.uniform(0, 40, n)}, {}, list(range(n)))
    p = problem_for(JOINT, d)
    full = {k: np.broadcast_to(np.asarray(d.overrides.get(k, JOINT.inputs[k]), dtype=float), (n,)).copy()
            for k in JOINT.inputs}
    from bearingtrade.effects import free_input_effect
    settings = [[EffectSetting(BUILTIN_EFFECTS["viscous_drag"], {"coefficient_Nms_per_rad": 2e-4})],
                [EffectSetting(BUILTIN_EFFECTS["preload_error"], {"fraction": 0.1})],
                [EffectSetting(free_input_effect("sliding_mu", (0, 1), 0.1, "-", 0.2), {"sliding_mu": 0.3})]]
    for s in settings * 2:
        ref = evaluate(full, effects=s, conditions=p.conditions).torque_Nm
        np.testing.assert_allclose(p.predict(s).torque_Nm, ref, rtol=1e-13)


def test_structure_tests_use_a_stable_subsample_above_the_cap():
    # Above 2^15 rows the structure tests run on a seeded subsample, the same rows on every call, and the
    # method says so; a real trend is still found. A failure means reports on big tables are unstable or
    # silently subsampled.
    n = STRUCTURE_ROWS + 5000
    rng = np.random.default_rng(1)
    temp = rng.uniform(0, 40, n)
    d = Measurements(Path("big.csv"), T_RUN * (1 + 0.002 * (temp - 20) / 20 + 0.01 * rng.standard_normal(n)),
                     "torque_Nm", None, {}, {"temperature_C": temp}, {}, np.arange(n))
    p = problem_for(JOINT, d, "relative")
    pred = np.full(n, T_RUN)
    a, b = structure(p, pred).to_dict(), structure(p, pred).to_dict()
    assert a == b and f"subsample of {STRUCTURE_ROWS} of the {n} rows" in a["method"]
    assert any(f["columns"] == ["temperature_C"] for f in a["significant"])


def test_read_measurements_on_a_trace_file_builds_a_trace_problem(tmp_path):
    # A CSV with time_s and angle_deg read by the measurement reader gives the TraceProblem with the four
    # derived conditions; compare's JSON says how the trace was reduced. A failure means compare on a
    # trace CSV would treat samples as independent rows.
    path = write_csv(tmp_path / "t.csv", rig(seed=0, cycles=3))
    p = problem_for(JOINT, read_measurements(path, JOINT))
    assert isinstance(p, TraceProblem) and {"angle_deg", "rotation_deg", "speed_deg_s", "direction"} <= set(p.columns)
    r = compare(p)
    assert r["trace"]["bins"] == p.bins.n and "not independent rows" in r["trace"]["reduction"]
    assert r["metrics"]["pct_of"] == "the running torque"


# ----------------------------------------------------------------------------- the commands in a real terminal

RIG = str(ROOT / "examples" / "rig_trace.csv")
PTY_CASES = [(argv, cols) for argv in (["loop", HINGE, RIG], ["simulate", HINGE, "--amplitude", "0.5"],
                                       ["compare", HINGE, RIG]) for cols in (40, 80)]


@pytest.mark.parametrize("argv, cols", PTY_CASES, ids=[f"{a[0]}-{c}" for a, c in PTY_CASES])
def test_trace_commands_cut_no_number_in_a_real_pty(argv, cols):
    # issue 10's rule for every command: at 40 and 80 columns of a real terminal no number is cut
    import sys

    from ptyutil import cut_numbers, run_in_pty
    r = run_in_pty([sys.executable, "-m", "bearingtrade", *argv], cols=cols)
    assert r.returncode == 0, r.text
    assert cut_numbers(r.text) == [], r.text


def test_the_readme_trace_is_synthetic_and_reproducible(tmp_path):
    # examples/rig_trace.csv says SYNTHETIC on every comment line, and the script that makes it makes
    # the same file again. A failure means the shipped example no longer matches its recipe.
    import runpy
    import shutil
    text = (ROOT / "examples" / "rig_trace.csv").read_text()
    comments = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert comments and all("SYNTHETIC" in ln for ln in comments)
    script = tmp_path / "examples" / "make_rig_trace.py"
    script.parent.mkdir()
    shutil.copy(ROOT / "examples" / "make_rig_trace.py", script)
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    runpy.run_path(str(script), run_name="__main__")
    assert (tmp_path / "examples" / "rig_trace.csv").read_text() == text


def test_the_contact_cache_is_keyed_on_what_the_contact_reads():
    # evaluate(contact_cache=) reuses a contact state when only FRICTION_KEYS changed: so contact_state must
    # not read them (a change of each leaves every field equal), and a cached evaluation equals a fresh one
    # for both contact-angle readings, including points that an effect makes invalid. A failure means the
    # cache could return a stale contact.
    import dataclasses

    from bearingtrade.model.evaluate import FRICTION_KEYS, contact_state
    inputs = dict(JOINT.inputs, axial_preload_N=np.array([55.0, 110.0, 220.0]))
    base = contact_state(inputs)
    for k in FRICTION_KEYS:
        other = contact_state(dict(inputs, **{k: np.asarray(inputs[k]) * 1.7}))
        for f in dataclasses.fields(base):
            np.testing.assert_array_equal(np.asarray(getattr(base, f.name)), np.asarray(getattr(other, f.name)), f.name)
    for reading in ("nominal", "free"):
        cache: dict = {}
        for mu in (0.3, 0.25, 0.3):
            s = [EffectSetting(BUILTIN_EFFECTS["seal_drag"], {"torque_Nm": 1e-4})]
            got = evaluate(dict(inputs, sliding_mu=mu), effects=s, contact_angle=reading, contact_cache=cache)
            ref = evaluate(dict(inputs, sliding_mu=mu), effects=s, contact_angle=reading)
            np.testing.assert_array_equal(got.torque_Nm, ref.torque_Nm)
            np.testing.assert_array_equal(got.nondimensional_torque, ref.nondimensional_torque)


def test_a_bias_every_cycle_shares_is_not_called_agreement():
    # A running torque 1 % above the model's on a noisy trace (torque noise 30 % of it, 16 cycles): no single
    # cycle's width or energy passes its Bonferroni threshold (each is ~1.5 noise standard errors off), but
    # the bias is the same in all of them, and the pooled z (~6) finds it. The true model on the same design
    # still agrees. A failure means the loop verdict reassures on a systematic miss.
    from bearingtrade.io.traces import Trace
    from bearingtrade.reporting.traces import loop_report

    def verdict(seed, scale):
        tr = rig(seed=seed, cycles=16, torque_noise_Nm=0.3 * T_RUN, steady_torque_Nm=scale * T_RUN)
        kin = F.kinematics(tr.time_s, tr.angle_deg, lines=np.arange(tr.time_s.size) + 3)
        return loop_report(with_dahl(), Trace(Path("rig.csv"), tr.torque_Nm, "torque_Nm", kin, kin.lines),
                           fit=False)[0]["agreement"]
    biased = [verdict(s, 1.01) for s in range(10)]
    assert sum(a["kind"] == "differs" for a in biased) >= 9, [a["message"] for a in biased]
    assert sum("no single cycle does" in a["message"] for a in biased) >= 5  # the pooled test did it
    true = [verdict(s, 1.0)["kind"] for s in range(10)]
    assert true.count("agrees") >= 9, true


def test_a_torque_that_differs_by_direction_is_not_called_agreement():
    # A 3 % offset (the torque +T(1.03) one way, -T(0.97) the other) leaves the loop width and the energy per
    # cycle unchanged, so only the running level (mean of the two directions' steady torques) shows it.
    from bearingtrade.io.traces import Trace
    from bearingtrade.reporting.traces import loop_report
    kinds = []
    for seed in range(10):
        tr = rig(seed=seed, offset_Nm=0.03 * T_RUN)
        kin = F.kinematics(tr.time_s, tr.angle_deg, lines=np.arange(tr.time_s.size) + 3)
        a = loop_report(with_dahl(), Trace(Path("rig.csv"), tr.torque_Nm, "torque_Nm", kin, kin.lines), fit=False)[0]
        kinds.append(a["agreement"]["kind"])
        assert a["agreement"]["kind"] != "differs" or "running level is larger" in a["agreement"]["message"]
        assert a["agreement"]["measured_level_Nm"] == pytest.approx(0.03 * T_RUN, rel=0.1)
    assert kinds.count("differs") == 10, kinds


@pytest.mark.parametrize("design, settles", [
    (dict(amplitude_deg=1.0, frequency_Hz=0.5, cycles=5, torque_noise_Nm=0.003 * T_RUN, encoder_step_deg=360 / 2**16),
     True),
    (dict(amplitude_deg=0.05, frequency_Hz=1.0, cycles=10, torque_noise_Nm=0.01 * T_RUN, encoder_step_deg=360 / 2**16),
     False),
    (dict(amplitude_deg=0.1, frequency_Hz=1.0, cycles=30, torque_noise_Nm=0.003 * T_RUN), False),
])
def test_the_true_model_loop_agrees_on_low_noise_and_small_loops(design, settles):
    # Held-out probe: with torque noise of 0.3 % the per-cycle tests rejected the true model for differences of
    # 0.0-0.1 %, and 0.05 deg loops on a 16-bit encoder for 3 % (the quantised path's own energy error). The
    # resolution floor (0.2 % of the value, plus encoder step and angle noise over the amplitude for the
    # energy) keeps the true model agreeing in >= 9/10 seeds, while a 1 % running-level offset still differs
    # where the strokes settle (loops smaller than the pre-rolling angle never do: there only the energy is
    # tested, and an offset does not change it; compare and diagnose see it).
    from bearingtrade.io.traces import Trace
    from bearingtrade.reporting.traces import loop_report

    def kind(seed, **extra):
        tr = F.synthetic_trace(steady_torque_Nm=T_RUN, rest_slope_Nm_per_rad=SIGMA, angle_noise_deg=3e-4,
                               seed=seed, **{"encoder_step_deg": STEP, **design, **extra})
        kin = F.kinematics(tr.time_s, tr.angle_deg, lines=np.arange(tr.time_s.size) + 3)
        return loop_report(with_dahl(), Trace(Path("rig.csv"), tr.torque_Nm, "torque_Nm", kin, kin.lines),
                           fit=False)[0]["agreement"]["kind"]
    true = [kind(s) for s in range(10)]
    assert true.count("agrees") >= 9, true
    if settles:
        off = [kind(s, offset_Nm=0.01 * T_RUN) for s in range(5)]
        assert off.count("differs") >= 4, off


def test_the_public_analysis_builds_a_trace_problem_on_a_trace():
    # The library's face goes through the one factory: a trace is analysed on its steady bins, not refused
    # as a table (a failure means Analysis builds a table Problem for a trace).
    from bearingtrade.fitting import Analysis
    a = Analysis(JOINT, data_of(rig(cycles=2)))
    assert type(a.problem) is TraceProblem and a.problem.unit_of_rows() == "steady bins"
    assert a.compare().data["agreement"]["kind"]
