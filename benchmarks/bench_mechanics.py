"""Benchmarks of the exact-Hertz friction model, through the model itself (``[model] hertz = "exact"``).

``model.torque(inputs, hertz="exact")`` is the whole evaluation a sweep or a map runs: input
validation, exact Hertz contacts from the complete elliptic integrals (one ellipticity solve per
geometry: on a (beta x preload) grid, one per angle), the Eq. 5 spin split by safeguarded
Newton (mechanics.spin), the strip-theory coefficients and Eq. 35. Points per second on 10^6
points; timings are rates on this shared machine, figures to read, never pass/fail.
Run alone: ``python benchmarks/bench_mechanics.py`` (prints one JSON line per case).
"""
from __future__ import annotations

import json

import numpy as np

from timing import best_of

from bearingtrade import model
from bearingtrade.io.config import load_joint
from bearingtrade.mechanics import geometry
from bearingtrade.model import design


def exact_torque(inputs, **kwargs) -> np.ndarray:
    """The model's total torque with exact Hertz contacts  [N*m]."""
    return model.torque(inputs, hertz="exact", **kwargs)




def cases() -> list[dict]:
    """One dict per JSON line: the Table 1 check, then rates on 10^6 points (torque grid, scattered
    points, the free-angle solve)."""
    joint = load_joint()
    base = {k: np.asarray(v, dtype=float) for k, v in joint.inputs.items()}
    out = []
    t_exact = float(exact_torque(base))
    t_paper = float(model.torque(base))
    t_ell = float(model.torque(base, hertz="elliptical"))
    t_free = float(model.torque(base, contact_angle="free"))
    out.append({"name": "mechanics_table1_exact_torque", "torque_Nm": t_exact, "expected_Nm": 6.649e-3,
                "relative_error": t_exact / 6.649e-3 - 1, "circular_torque_Nm": t_paper,
                "elliptical_torque_Nm": t_ell, "free_angle_torque_change": t_free / t_paper - 1})

    n_side = 1000
    grid = dict(base, contact_angle_deg=np.linspace(1, 89, n_side)[:, None],
                axial_preload_N=np.geomspace(1, 1e4, n_side)[None, :])
    pts = n_side * n_side
    secs = best_of(lambda: exact_torque(grid))
    out.append({"name": "mechanics_exact_grid_1e6", "points": pts, "seconds": secs, "points_per_s": pts / secs,
                "target_points_per_s": 1e6, "through": "model.torque(inputs, hertz='exact')"})
    secs_e = best_of(lambda: model.torque(grid, hertz="elliptical"), 2)
    out.append({"name": "elliptical_grid_1e6", "points": pts, "seconds": secs_e, "points_per_s": pts / secs_e,
                "note": "Hamrock-Brewe contacts, the same Newton split"})
    secs_c = best_of(lambda: model.torque(grid), 2)
    out.append({"name": "circular_grid_1e6", "points": pts, "seconds": secs_c, "points_per_s": pts / secs_c,
                "note": "the paper's model (default)"})
    small = dict(base, contact_angle_deg=np.linspace(5, 45, 161)[None, :],
                 axial_preload_N=np.linspace(20, 440, 85)[:, None])
    secs_d = best_of(lambda: design.design_state(small), 3)
    out.append({"name": "design_state_map_161x85", "points": small["contact_angle_deg"].size * 85,
                "seconds": secs_d, "points_per_s": 161 * 85 / secs_d,
                "note": "exact contacts, stiffness and gapping of the pair at every map point"})

    secs_fm = best_of(lambda: model.torque(grid, contact_angle="free", hertz="exact"), 1)
    out.append({"name": "mechanics_exact_free_angle_model_grid_1e6", "points": pts, "seconds": secs_fm,
                "points_per_s": pts / secs_fm,
                "note": "[model] hertz = exact, contact_angle = free: a loaded-angle solve at every point"})

    rng = np.random.default_rng(0)
    scattered = dict(base, contact_angle_deg=rng.uniform(1, 89, pts), axial_preload_N=rng.uniform(1, 1e4, pts))
    secs_s = best_of(lambda: exact_torque(scattered), 2)
    out.append({"name": "mechanics_exact_scattered_1e6", "points": pts, "seconds": secs_s,
                "points_per_s": pts / secs_s,
                "note": "every point its own geometry: 2e6 ellipticity solves"})

    geom = geometry.bearing_geometry(base["ball_radius_m"], base["inner_race_radius_m"], base["balls_per_bearing"],
                                    base["youngs_modulus_Pa"], base["poisson_ratio"],
                                    groove_radius=base["groove_radius_m"])
    free = np.deg2rad(np.linspace(1, 60, n_side))[:, None]
    preload = np.geomspace(1, 1e4, n_side)[None, :]
    secs_f = best_of(lambda: geometry.operating_contact_angle(geom, free, preload), 2)
    beta = geometry.operating_contact_angle(geom, np.deg2rad(15.0), np.array([110.0, 440.0]))
    out.append({"name": "mechanics_free_angle_grid_1e6", "points": pts, "seconds": secs_f,
                "points_per_s": pts / secs_f, "table1_loaded_angle_deg_110N_440N": np.rad2deg(beta).tolist()})
    return out


if __name__ == "__main__":
    for case in cases():
        print(json.dumps(case))
