"""Traces: reversal detection, kinematics, odd traces, loop statistics, the Dahl fit, ripple, reading.

Planted values: running torque T = 2e-3 N*m, rest slope sigma = 2 N*m/rad (pre-rolling angle
T/sigma = 1 mrad = 0.057 deg), torque noise 2e-5 N*m (1 % of T), angle noise 3e-4 deg and a
20-bit encoder (3.43e-4 deg), 1 kHz, unless a test says otherwise.
"""
import math

import numpy as np
import pytest

from bearingtrade.errors import DataError, FitError
from bearingtrade.fitting import rig as F
from bearingtrade.io.traces import is_trace, read_trace
from bearingtrade.mechanics.dahl import dahl_cycle_energy, dahl_reversal_torque

T_RUN, SIGMA, T_NOISE = 2e-3, 2.0, 2e-5
STEP = 360 / 2**20
SEEDS = range(20)


def rig(**kw):
    base = dict(cycles=5, torque_noise_Nm=T_NOISE, angle_noise_deg=3e-4, encoder_step_deg=STEP,
                steady_torque_Nm=T_RUN, rest_slope_Nm_per_rad=SIGMA)
    return F.synthetic_trace(**(base | kw))


def dwell_trace(seed, noise_deg=2e-3, dwell=400):
    """Smooth strokes 0 -> 10 -> -10 -> 10 -> -10 -> 10 -> 0 deg with a dwell (noise and encoder
    dither only) at the start, at every turning point and at the end: the case a detector chatters on."""
    rng = np.random.default_rng(seed)
    way = [0, 10, -10, 10, -10, 10, 0]
    parts = [np.zeros(dwell)]
    for a, b in zip(way[:-1], way[1:]):
        s = np.linspace(0, 1, 1000)[1:]
        parts += [a + (b - a) * (1 - np.cos(np.pi * s)) / 2, np.full(dwell, float(b))]
    true = np.concatenate(parts)
    meas = np.round((true + noise_deg * rng.standard_normal(true.size)) / STEP) * STEP
    return np.arange(true.size) / 1000.0, meas, len(way) - 2


# ----------------------------------------------------------------------------- reversals

@pytest.mark.parametrize("motion", ["sine", "triangle"])
def test_reversal_count_is_exact_with_noise_and_quantisation(motion):
    # 20 seeds of noisy, quantised traces: exactly 2 reversals per cycle, each within 10 samples
    # (1 % of a stroke) of the true turning point. A failure means the detector misses or invents one.
    for seed in SEEDS:
        tr = rig(motion=motion, angle_noise_deg=1e-3, seed=seed)
        kin = F.kinematics(tr.time_s, tr.angle_deg)
        assert kin.reversals.size == tr.reversals.size == 10, seed
        assert np.max(np.abs(kin.reversals - tr.reversals)) <= 10, seed


def test_no_chatter_on_dwells_with_dither():
    # The rig dwells at each turning point while the encoder dithers by a few steps: the deadband
    # must count 5 reversals, no more (and the record's noisy start is no reversal); a naive
    # detector (deadband of one encoder step) chatters, which shows the test can fail.
    for seed in SEEDS:
        t, a, true_count = dwell_trace(seed)
        kin = F.kinematics(t, a)
        assert kin.reversals.size == true_count, (seed, kin.reversals.size)
        assert kin.stroke_direction[0] == 1
    naive = F.kinematics(t, a, threshold_deg=STEP)
    assert naive.reversals.size > 50


def test_threshold_comes_from_the_noise_and_the_encoder_step():
    # The angle noise estimate recovers the planted sigma within 10 % (20 seeds, no quantisation),
    # the encoder step is found exactly, and the deadband is 12 sigma + 2 q as documented.
    for seed in SEEDS:
        tr = rig(angle_noise_deg=2e-3, encoder_step_deg=0.0, seed=seed)
        assert F.angle_noise_deg(tr.angle_deg) == pytest.approx(2e-3, rel=0.10)
        assert F.encoder_step_deg(tr.angle_deg) == 0.0
    tr = rig(angle_noise_deg=3e-4, seed=0)
    h, noise, step = F.reversal_threshold_deg(tr.angle_deg)
    assert step == pytest.approx(STEP, rel=1e-9)
    assert h == pytest.approx(12 * noise + 2 * step)


def test_threshold_override_merges_short_strokes():
    # A 0.5 deg back-and-forth inside a 10 deg stroke is two reversals with the default deadband,
    # none with a 1 deg deadband (strokes shorter than the deadband are not resolved, as documented).
    x = np.concatenate([np.linspace(0, 10, 1000), np.linspace(10, 9.5, 50)[1:], np.linspace(9.5, 20, 1000)[1:]])
    t = np.arange(x.size) * 1e-3
    assert F.kinematics(t, x).reversals.size == 2
    assert F.kinematics(t, x, threshold_deg=1.0).reversals.size == 0


# ----------------------------------------------------------------------------- derived columns

def test_rotation_direction_and_clean_angle():
    # rotation_deg is 0 at each reversal, non-decreasing within a stroke, and on a noise-free trace
    # equals |angle - angle at the reversal| exactly; the clean angle is monotone per stroke and
    # continuous at reversals. A failure breaks what the dahl effect reads.
    tr = F.synthetic_trace(cycles=3)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    assert np.all(kin.rotation_deg[kin.stroke_start] == 0)
    same = np.diff(kin.stroke) == 0
    assert np.all(np.diff(kin.rotation_deg)[same] >= 0)
    ref = tr.angle_deg[kin.stroke_start][kin.stroke]
    np.testing.assert_allclose(kin.rotation_deg, np.abs(tr.angle_deg - ref), atol=1e-9)
    assert np.all(kin.direction[same.nonzero()[0]] * np.diff(kin.clean_angle_deg)[same] >= 0)
    assert np.max(np.abs(np.diff(kin.clean_angle_deg))) < 0.2  # no jump at a reversal
    np.testing.assert_array_equal(kin.angle_deg, tr.angle_deg)  # the joint angle is kept as measured
    # noisy trace: rotation within 3 noise-and-step widths of the true rotation from the true turning angle
    tr = rig(seed=4)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    true_rot = np.abs(tr.true_angle_deg - tr.true_angle_deg[kin.stroke_start][kin.stroke])
    assert np.max(np.abs(kin.rotation_deg - true_rot)[kin.stroke > 0]) < 10 * (3e-4 + STEP)


def test_speed_is_the_rate_magnitude():
    # speed_deg_s = |d angle/dt|: at mid-stroke of a 20 deg, 0.5 Hz sine the rate is 2 pi f A =
    # 62.83 deg/s (within 1 % on a noisy trace), and it drops below 2 deg/s at the reversals.
    tr = rig(cycles=2, seed=1)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    mid = np.round(np.arange(4) / (2 * 0.5) * 1000).astype(int)[1:]  # angle crosses the centre
    np.testing.assert_allclose(kin.speed_deg_s[mid], 2 * np.pi * 0.5 * 20, rtol=0.01)
    assert np.all(kin.speed_deg_s[kin.reversals] < 2.0) and np.all(kin.speed_deg_s >= 0)


# ----------------------------------------------------------------------------- odd traces

def test_time_backwards_is_refused_with_the_line():
    # Sample 61 is stamped before sample 60: refused (never sorted), naming its line (63 = sample
    # 61 after a comment and the header), the line before it, and both fixes.
    t = np.arange(100) * 1e-3
    t[61] = t[59]
    lines = np.arange(100) + 2
    with pytest.raises(DataError, match=r"d.csv: line 63: time_s goes backwards .* on line 62.*sort.*own file"):
        F.kinematics(t, np.linspace(0, 5, 100), lines=lines, where="d.csv: ")


def test_repeated_timestamps_are_kept_and_flagged():
    # Duplicated stamps (a logger at 1 ms resolution) are kept in order, flagged with the first
    # line, and the speed stays finite and right.
    tr = rig(cycles=2, seed=0)
    t = (np.arange(tr.time_s.size) // 2) * 2e-3  # a 2 ms clock on 1 ms samples: every stamp twice
    kin = F.kinematics(t, tr.angle_deg, lines=np.arange(t.size) + 2)
    assert kin.repeated_times > 1000 and "repeated time stamp" in kin.flags[0] and "first on line" in kin.flags[0]
    assert np.all(np.isfinite(kin.speed_deg_s)) and kin.reversals.size == 4
    mid = np.round(np.array([1000, 2000, 3000])).astype(int)
    np.testing.assert_allclose(kin.speed_deg_s[mid], 2 * np.pi * 0.5 * 20, rtol=0.02)


def test_gaps_are_flagged_and_marked_on_their_stroke():
    tr = rig(cycles=3, seed=0)
    keep = np.ones(tr.time_s.size, dtype=bool)
    keep[1900:2000] = False  # 0.1 s missing in the middle of stroke 2 (1.5 to 2.5 s): 100 sample steps
    kin = F.kinematics(tr.time_s[keep], tr.angle_deg[keep])
    assert kin.gaps.size == 1 and any("1 gap(s)" in f and "0.101 s" in f for f in kin.flags)
    stats = F.loop_statistics(kin, tr.torque_Nm[keep])
    assert stats.strokes["gap"].tolist() == [False, False, True, False, False, False, False]


@pytest.mark.parametrize("time, angle, words", [
    (np.zeros(50), np.linspace(0, 1, 50), ["never advances"]),
    (np.arange(50.0), np.full(50, 3.0), ["constant", "3 deg", "table mode"]),
    (np.arange(50.0), np.linspace(0, 1e-4, 50) + 1e-3 * np.sin(np.arange(50.0) ** 2),  # noise only
     ["less than the reversal threshold"]),
    (np.arange(2.0), np.arange(2.0), ["at least 3 samples"]),
])
def test_bad_traces_are_refused(time, angle, words):
    # Each bad trace is a clear DataError (exit 2 in the CLI), never a NaN result.
    with pytest.raises(DataError) as exc:
        F.kinematics(time, angle)
    for w in words:
        assert w in str(exc.value)


def test_no_reversal_is_a_flagged_result_and_the_fit_is_refused():
    # A one-way turn: one stroke, flagged; no cycle; the Dahl fit refuses (it needs a reversal).
    t = np.arange(2000) * 1e-3
    kin = F.kinematics(t, 10 * t)
    assert kin.reversals.size == 0 and kin.n_strokes == 1 and "no reversal" in kin.flags[0]
    stats = F.loop_statistics(kin, np.full(t.size, T_RUN))
    assert stats.cycles["energy_J"].size == 0 and stats.table() == []
    assert stats.steady_positive_Nm == pytest.approx(T_RUN) and stats.steady_negative_Nm is None
    with pytest.raises(FitError, match="no reversal"):
        F.fit_dahl(kin, np.full(t.size, T_RUN))


@pytest.mark.parametrize("transform, words", [
    (lambda y: 0 * y, ["zero on every row"]),
    (np.abs, ["positive in both directions", "signed", "multiply it by the direction"]),
    (np.negative, ["opposite to the motion in every stroke", "negate"]),
])
def test_torque_that_a_trace_cannot_use_is_refused(transform, words):
    tr = rig(seed=0)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    with pytest.raises(DataError) as exc:
        F.check_torque(kin, transform(tr.torque_Nm), where="t.csv: ")
    for w in words + ["t.csv"]:
        assert w in str(exc.value)
    assert F.check_torque(kin, tr.torque_Nm) == []


# ----------------------------------------------------------------------------- loop statistics

def test_loop_statistics_recover_the_planted_loop():
    # Over 20 seeds: steady torque +-T within 0.5 %, loop width 2T within 0.5 %, energy per cycle
    # equal to the closed form 4TA - 4T^2/sigma tanh(sigma A/T) within 0.5 %, and the torque noise
    # rms within 10 % of the planted 2e-5 N*m; one table row (one amplitude, one speed).
    energy = float(dahl_cycle_energy(math.radians(20), T_RUN, SIGMA))
    for seed in SEEDS:
        tr = rig(seed=seed)
        kin = F.kinematics(tr.time_s, tr.angle_deg)
        st = F.loop_statistics(kin, tr.torque_Nm)
        assert st.steady_positive_Nm == pytest.approx(T_RUN, rel=5e-3)
        assert st.steady_negative_Nm == pytest.approx(-T_RUN, rel=5e-3)
        np.testing.assert_allclose(st.cycles["loop_width_Nm"], 2 * T_RUN, rtol=5e-3)
        np.testing.assert_allclose(st.cycles["energy_J"], energy, rtol=5e-3)
        assert st.noise_Nm == pytest.approx(T_NOISE, rel=0.10)
        rows = st.table()
        assert len(rows) == 1 and rows[0]["cycles"] == 4
        assert rows[0]["amplitude_deg"] == pytest.approx(20, rel=1e-3)
        assert rows[0]["speed_deg_s"] == pytest.approx(4 * 20 * 0.5, rel=1e-2)  # mean speed 4 A f
        assert st.flags == []


def test_partial_loops_follow_the_periodic_dahl_state_and_are_flagged():
    # Amplitude of 0.5 pre-rolling angles: the loop never reaches T_ss. Reversal level and energy
    # follow the periodic closed forms (T tanh(sigma A/T), within 3 %); the strokes are flagged
    # as not settled and the width is reported as what it is (an underestimate of 2 T_ss).
    amp = math.degrees(0.5 * T_RUN / SIGMA)
    tr = F.synthetic_trace(amplitude_deg=amp, cycles=8, steady_torque_Nm=T_RUN, rest_slope_Nm_per_rad=SIGMA,
                           torque_noise_Nm=1e-6)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    st = F.loop_statistics(kin, tr.torque_Nm, steady_fraction=0.99)
    level = float(dahl_reversal_torque(math.radians(amp), T_RUN, SIGMA))
    np.testing.assert_allclose(st.cycles["energy_J"][1:], float(dahl_cycle_energy(math.radians(amp), T_RUN, SIGMA)),
                               rtol=0.03)
    np.testing.assert_allclose(st.cycles["loop_width_Nm"][1:], 2 * level, rtol=0.03)
    st = F.loop_statistics(kin, tr.torque_Nm)
    assert any("had not settled" in f for f in st.flags)


# ----------------------------------------------------------------------------- Dahl fit, ripple

def test_fit_recovers_rest_slope_and_running_torque():
    # Free steady torque and offset, 20 seeds: T within 0.2 %, sigma within 3 % (the envelope of
    # the noisy angle biases sigma by about -0.5 %), offset within 2 % of T.
    for seed in SEEDS:
        tr = rig(seed=seed, offset_Nm=1e-4)
        kin = F.kinematics(tr.time_s, tr.angle_deg)
        fit = F.fit_dahl(kin, tr.torque_Nm)
        assert fit.params["steady_torque_Nm"] == pytest.approx(T_RUN, rel=2e-3)
        assert fit.rest_slope_Nm_per_rad == pytest.approx(SIGMA, rel=0.03)
        assert fit.params["offset_Nm"] == pytest.approx(1e-4, abs=0.02 * T_RUN)
        assert fit.rmse_Nm == pytest.approx(T_NOISE, rel=0.1)


def test_fit_with_the_steady_torque_given():
    # The model supplies T_ss per sample (here a callable of the kinematics): only sigma (and the
    # offset) are fitted, within 3 % over 20 seeds; a non-positive T_ss is refused.
    for seed in SEEDS:
        tr = rig(seed=seed)
        kin = F.kinematics(tr.time_s, tr.angle_deg)
        fit = F.fit_dahl(kin, tr.torque_Nm, steady_torque_Nm=lambda k: np.full(k.n, T_RUN))
        assert fit.rest_slope_Nm_per_rad == pytest.approx(SIGMA, rel=0.03) and "steady_torque_Nm" not in fit.params
    with pytest.raises(FitError, match="> 0"):
        F.fit_dahl(kin, tr.torque_Nm, steady_torque_Nm=0.0)


def test_ripple_order_and_amplitude_are_recovered():
    # A hidden friction ripple 1e-4 sin(16 theta + 30 deg) (5 % of T) on a +-90 deg trace: over
    # 20 seeds the residual spectrum peaks at order 16 exactly, and the joint fit recovers the
    # amplitude within 5 %, the phase within 5 deg, T within 0.2 % and sigma within 3 %.
    for seed in SEEDS:
        tr = rig(amplitude_deg=90, frequency_Hz=0.25, cycles=3, ripple_amplitude_Nm=1e-4, ripple_order=16,
                 ripple_phase_deg=30, seed=seed)
        kin = F.kinematics(tr.time_s, tr.angle_deg)
        base = F.fit_dahl(kin, tr.torque_Nm)
        orders, amp = F.ripple_spectrum(kin, tr.torque_Nm - base.predicted_Nm)
        assert orders[np.argmax(amp)] == 16, seed
        fit = F.fit_dahl(kin, tr.torque_Nm, ripple_order=16)
        assert fit.params["ripple_amplitude_Nm"] == pytest.approx(1e-4, rel=0.05)
        assert fit.params["ripple_phase_deg"] == pytest.approx(30, abs=5)
        assert fit.params["steady_torque_Nm"] == pytest.approx(T_RUN, rel=2e-3)
        assert fit.rest_slope_Nm_per_rad == pytest.approx(SIGMA, rel=0.03)


def test_no_ripple_gives_a_flat_spectrum():
    # Without a planted ripple no order stands out: the largest amplitude stays below 5 noise
    # standard errors (sqrt(2/m) sigma), so a ripple found above is not an artefact of the fit.
    tr = rig(amplitude_deg=90, frequency_Hz=0.25, cycles=3, seed=3)
    kin = F.kinematics(tr.time_s, tr.angle_deg)
    base = F.fit_dahl(kin, tr.torque_Nm)
    _, amp = F.ripple_spectrum(kin, tr.torque_Nm - base.predicted_Nm)
    m = kin.n - kin.reversals[0]
    assert amp.max() < 5 * T_NOISE * math.sqrt(2 / m)


# ----------------------------------------------------------------------------- reading a trace CSV

def write_trace(path, tr, delim=",", decimal=".", extra=None):
    cols = dict(tr.columns(), **(extra or {}))
    names = list(cols)
    rows = np.column_stack([cols[c] for c in names])
    with open(path, "w") as fh:
        fh.write("# SYNTHETIC rig trace\n" + delim.join(names) + "\n")
        for r in rows:
            fh.write(delim.join(f"{v:.10g}".replace(".", decimal) for v in r) + "\n")
    return path


def test_read_trace_marks_by_columns_and_accepts_signed_torque(tmp_path):
    # time_s + angle_deg make a trace: negative torques are accepted, the reversals are those of
    # the arrays, the lines start after the comment and header, and a European file reads the same.
    tr = rig(cycles=2, seed=2)
    p = write_trace(tmp_path / "t.csv", tr, extra={"temperature_C": np.full(tr.time_s.size, 21.5)})
    trace = read_trace(p)
    assert is_trace(["time_s", "angle_deg", "torque_Nm"]) and not is_trace(["angle_deg", "torque_Nm"])
    assert np.any(trace.torque_Nm < 0) and trace.kinematics.reversals.size == 4
    assert trace.lines[0] == 3 and trace.columns["temperature_C"][0] == 21.5
    assert set(trace.conditions()) == {"angle_deg", "rotation_deg", "speed_deg_s", "direction"}
    eu = read_trace(write_trace(tmp_path / "eu.csv", tr, delim=";", decimal=","))
    np.testing.assert_array_equal(eu.torque_Nm, trace.torque_Nm)
    assert eu.notes[0] == "read as semicolon-delimited, decimal comma"


def test_a_table_still_refuses_negative_torque(tmp_path):
    # Without time_s/angle_deg the file is a table of breakaway torques: negative stays an error.
    from bearingtrade.io.config import load_joint
    from bearingtrade.io.measurements import read_measurements
    p = tmp_path / "d.csv"
    p.write_text("axial_preload_N,torque_Nm\n50,-0.001\n")
    with pytest.raises(DataError, match="negative torque"):
        read_measurements(p, load_joint())


@pytest.mark.parametrize("header, row, words", [
    ("time_s,angle_deg,rotation_deg,torque_Nm", "0,0,0,1", ["derives rotation_deg", "remove"]),
    ("time_s,angle_deg,breakaway_deg", "0,0,1", ["not breakaway_deg"]),
    ("time_s,angle_deg,speed_deg_s", "0,0,1", ["derives speed_deg_s"]),
    ("time_s,angle_deg,x", "0,0,1", ["no torque column", "signed torque_Nm"]),
])
def test_read_trace_refusals(tmp_path, header, row, words):
    p = tmp_path / "t.csv"
    p.write_text(header + "\n" + "\n".join([row] * 5) + "\n")
    with pytest.raises(DataError) as exc:
        read_trace(p)
    for w in words + ["t.csv"]:
        assert w in str(exc.value)


def test_read_trace_names_the_line_where_time_goes_back(tmp_path):
    tr = rig(cycles=1, seed=0)
    t = tr.time_s.copy()
    t[700] = t[698]
    p = write_trace(tmp_path / "t.csv", F.SyntheticTrace(t, tr.angle_deg, tr.torque_Nm, tr.true_angle_deg,
                                                         tr.true_torque_Nm, tr.steady_torque_Nm, tr.reversals, {}))
    with pytest.raises(DataError, match=r"t.csv: line 703: time_s goes backwards"):
        read_trace(p)


def test_torque_in_ozin_is_converted(tmp_path):
    from bearingtrade.units import NM_PER_OZIN
    tr = rig(cycles=1, seed=0)
    p = write_trace(tmp_path / "t.csv", F.SyntheticTrace(tr.time_s, tr.angle_deg, tr.torque_Nm / NM_PER_OZIN,
                                                         tr.true_angle_deg, tr.true_torque_Nm, tr.steady_torque_Nm,
                                                         tr.reversals, {}))
    text = p.read_text().replace("torque_Nm", "torque_ozin")
    p.write_text(text)
    trace = read_trace(p)
    assert trace.measured_column == "torque_ozin"
    np.testing.assert_allclose(trace.torque_Nm, tr.torque_Nm, rtol=1e-9)
