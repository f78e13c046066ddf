import pytest

#: Table 1 of the paper in the model's input keys (NOTES reading).
TABLE1 = dict(axial_preload_N=110.0, contact_angle_deg=15.0, sliding_mu=0.3, hysteresis_loss_factor=5e-4,
              ball_radius_m=7.8e-4, groove_radius_m=8.6e-4, inner_race_radius_m=8.9e-3, balls_per_bearing=24,
              bearings=2, youngs_modulus_Pa=200e9, poisson_ratio=0.3, moving_mass_kg=0.034, cg_radius_m=0.0118)


@pytest.fixture
def table1():
    return dict(TABLE1)
