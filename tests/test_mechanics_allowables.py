"""Contact-stress allowables (mechanics.allowables): the tabulated data, its kind, and like-with-like margins."""
import numpy as np
import pytest
from numpy.testing import assert_allclose

from bearingtrade.mechanics import allowables, geometry

GEOM = geometry.bearing_geometry(0.78e-3, 8.9e-3, 24, 200e9, 0.3, groove_radius=0.86e-3)
B15 = np.deg2rad(15.0)


@pytest.mark.parametrize("grade, quiet, non_quiet", [
    ("440C", 2310e6, 2760e6), ("52100", 2480e6, 2960e6), ("M50", 2480e6, 2960e6), ("M62", 3790e6, 4070e6)])
def test_nasa_std_5017b_table3_figures(grade, quiet, non_quiet):
    # NASA-STD-5017B Table 3 as transcribed (guards against typos in the data); kept as MEAN
    # Hertz stress, flagged unverified against the standard's own text
    q = allowables.contact_stress_allowable(grade, "quiet")
    n = allowables.contact_stress_allowable(grade.lower(), "non-quiet")
    assert (q.stress_Pa, n.stress_Pa) == (quiet, non_quiet)
    assert q.kind == n.kind == "mean" and not q.verified
    assert "NASA-STD-5017B" in q.source and "Table 3" in q.source


def test_iso76_is_a_peak_pressure():
    iso = allowables.contact_stress_allowable("ISO 76")
    assert iso.stress_Pa == 4200e6 and iso.kind == "peak" and iso.verified
    assert allowables.contact_stress_allowable("ISO 76 self-aligning").stress_Pa == 4600e6


def test_the_mean_reading_is_consistent_with_the_standards_own_rationale():
    # the transcription says non-quiet limits correspond to ~1e-4 D of brinelling, which is
    # ISO 76's definition of its 4200 MPa PEAK. As a mean, 52100's 2960 MPa is a 4440 MPa peak
    # (+6 % on ISO 76); as a peak it would sit 30 % below it (~1e-5 D, p0^6 scaling). A failure
    # means the data or the kind changed.
    iso = allowables.contact_stress_allowable("ISO 76").stress_Pa
    nq = allowables.contact_stress_allowable("52100", "non-quiet")
    assert_allclose(allowables.peak_pressure_limit(nq) / iso, 1.057, atol=0.005)
    assert nq.stress_Pa / iso < 0.71
    assert ((nq.stress_Pa / iso) ** 6) < 0.13  # ~1e-5 D under the peak reading, not 1e-4 D


def test_table1_margin_compares_like_with_like():
    # Table 1 at 110 N, 15 deg, exact contact: p0 = 2.201 GPa, mean = 1.467 GPa. Against 440C
    # quiet (2310 MPa, mean): margin +57.4 %; the 95 % use (+4.9 %) is the peak reading.
    inner, outer = geometry.ball_contacts(GEOM, B15, 110.0 / (24 * np.sin(B15)))
    p0 = max(float(inner.peak_pressure_Pa), float(outer.peak_pressure_Pa))
    q = allowables.contact_stress_allowable("440C", "quiet")
    assert_allclose(allowables.contact_stress_margin(p0, q), 2310e6 / (p0 * 2 / 3) - 1, rtol=1e-15)
    assert_allclose(allowables.contact_stress_margin(p0, q), 0.574, atol=0.002)
    assert_allclose(allowables.contact_stress_margin(p0, 2310e6, "peak"), 0.049, atol=0.002)
    assert_allclose(allowables.contact_stress_margin(p0, 2310e6, "mean"), allowables.contact_stress_margin(p0, q))
    # preload at which the quiet 440C allowable is reached at a fixed 15 deg (p0 ~ F^(1/3)):
    # 429 N under the mean reading, 127 N under the peak reading
    per = p0 / 110.0 ** (1 / 3)
    assert_allclose((allowables.peak_pressure_limit(q) / per) ** 3, 429.5, rtol=2e-3)
    assert_allclose((2310e6 / per) ** 3, 127.2, rtol=2e-3)


def test_unknown_grade_condition_or_kind():
    with pytest.raises(ValueError, match="440C"):
        allowables.contact_stress_allowable("17-4PH")
    with pytest.raises(ValueError, match="condition"):
        allowables.contact_stress_allowable("440C", "silent")
    with pytest.raises(ValueError, match="kind"):
        allowables.contact_stress_margin(2e9, 2.3e9, "average")
    with pytest.raises(ValueError, match="mean"):
        allowables.contact_stress_margin(2e9, allowables.contact_stress_allowable("440C"), "peak")
