"""Property-based loader tests, interrupted writes, and extreme but legal sweeps."""
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bearingtrade import BearingtradeError
from bearingtrade.studies import sweeps
from bearingtrade.io.config import joint_from_dict, load_joint
from bearingtrade.model import model_warnings
from bearingtrade.spec import INPUTS as INPUT_SPEC
from bearingtrade.io.measurements import read_measurements
from bearingtrade.io.outputs import atomic_write

JOINT = load_joint()
scalars = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
                    st.text(max_size=6), st.lists(st.integers(), max_size=2))
sections = st.sampled_from(["joint", "bearing", "material", "friction", "load", "model", "effects", "uncertainty",
                            "plugins", "conditions", "bogus"])
keys = st.one_of(st.sampled_from(list(INPUT_SPEC) + ["name", "kinematics", "files", "seal_drag"]), st.text(max_size=8))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(sections, st.one_of(st.dictionaries(keys, scalars, max_size=4), scalars), max_size=4))
def test_random_toml_loads_or_raises_project_error(doc):
    try:
        joint = joint_from_dict(doc)
    except BearingtradeError:
        return
    # a joint that loads must evaluate to a finite, positive torque
    t = float(joint.evaluate().torque_Nm)
    assert np.isfinite(t) and t >= 0


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(header=st.lists(st.sampled_from(["torque_Nm", "torque_ozin", "breakaway_deg", "axial_preload_N",
                                        "speed_deg_s", "torque_sigma_Nm", "x", ""]), min_size=0, max_size=4),
       cells=st.lists(st.lists(st.one_of(st.floats(-1e3, 1e3).map(str), st.sampled_from(["", "nan", "abc", "1e400"])),
                               min_size=0, max_size=5), max_size=4),
       crlf=st.booleans(), bom=st.booleans())
def test_random_csv_loads_or_raises_project_error(tmp_path_factory, header, cells, crlf, bom):
    nl = "\r\n" if crlf else "\n"
    text = nl.join([",".join(header)] + [",".join(r) for r in cells])
    p = tmp_path_factory.mktemp("csv") / "d.csv"
    p.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode())
    try:
        data = read_measurements(p, JOINT)
    except BearingtradeError:
        return
    assert data.n >= 1 and np.all(np.isfinite(data.torque_Nm)) and np.all(data.torque_Nm >= 0)


def test_interrupted_write_leaves_earlier_file_intact(tmp_path):
    target = tmp_path / "plot.png"
    target.write_bytes(b"earlier file")

    def half_then_die(fh):
        fh.write(b"partial png data")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, half_then_die, binary=True)
    assert target.read_bytes() == b"earlier file"
    assert list(tmp_path.iterdir()) == [target]  # no temporary file left behind


def test_interrupted_png_render_leaves_earlier_file(tmp_path, monkeypatch):
    from bearingtrade.reporting import plots, trade_studies
    target = tmp_path / "s.png"
    target.write_bytes(b"old")
    r = trade_studies.sweep_preload_report(JOINT, np.linspace(20, 200, 5))
    import matplotlib.figure
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda self, fh, **kw: (fh.write(b"\x89PNG half"), (_ for _ in ()).throw(KeyboardInterrupt()))[1])
    with pytest.raises(KeyboardInterrupt):
        plots.plot_sweep_preload(r, target)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.png"]


def test_extreme_legal_sweeps_are_finite_or_flagged():
    # every point is a finite positive torque, except those the model refuses (a contact semi-axis beyond the
    # ball radius at 1e4 N and small angles: impossible), which are flagged invalid and never shown as numbers
    from bearingtrade.model import FLAG_BITS
    betas = np.linspace(1, 89, 89)
    loads = np.geomspace(1e-3, 1e4, 50)
    m = sweeps.torque_map(JOINT, betas, loads)
    invalid = (m["flags"] & FLAG_BITS["invalid_input"]) > 0
    assert invalid.sum() > 0 and invalid[:40].sum() == 0  # only the heaviest loads
    assert np.all(np.isfinite(m["torque_Nm"][~invalid])) and np.all(m["torque_Nm"][~invalid] > 0)
    assert np.all(np.isnan(m["torque_Nm"][invalid]))
    assert any("outside its physical domain" in w for w in m["warnings"])


def test_assumption_warnings_for_huge_contact_and_saturated_bands():
    def warnings(joint):
        return model_warnings(joint.evaluate(), joint.inputs["ball_radius_m"])
    big = JOINT.with_inputs(axial_preload_N=1e4)
    w = warnings(big)
    assert any("b/r_b" in s for s in w)
    steep = JOINT.with_inputs(contact_angle_deg=80.0, axial_preload_N=1.0)
    assert any("saturated" in s for s in warnings(steep))
    assert warnings(JOINT) == []


def test_written_toml_round_trips(tmp_path):
    from bearingtrade.io.config import write_joint
    out = tmp_path / "rt.toml"
    write_joint(JOINT, out)
    back = load_joint(out)
    assert back.inputs == JOINT.inputs and back.kinematics == JOINT.kinematics
    assert tomllib.loads(out.read_text())["joint"]["name"] == JOINT.name
