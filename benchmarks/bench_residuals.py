"""Benchmarks of the residual-structure tests (bearingtrade.fitting.structure).

Each case times ``residual_structure`` on white noise over a realistic design with four
columns, one of them periodic (``rotation_deg``): a temperature grid, preload levels and a
continuous speed. Timings are best of a few runs on this (shared, noisy) machine: read them
as figures, never as pass/fail. Run alone: ``python benchmarks/bench_residuals.py``.
"""
from __future__ import annotations

import json

import numpy as np

from bearingtrade.fitting.structure import residual_structure
from timing import best_of


def design(n: int, seed: int = 0) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Four columns and a white-noise residual of n rows: rotation over 3 turns, 10 temperatures,
    4 preloads, a continuous speed."""
    rng = np.random.default_rng(seed)
    cols = {"rotation_deg": rng.uniform(0.0, 1080.0, n),
            "temperature_C": rng.choice(np.linspace(-40.0, 60.0, 10), n),
            "axial_preload_N": rng.choice([60.0, 110.0, 160.0, 210.0], n),
            "speed_deg_s": rng.uniform(0.1, 10.0, n)}
    return cols, rng.standard_normal(n)


def cases() -> list[dict]:
    out = []
    warm, r_warm = design(200)
    residual_structure(warm, r_warm)                  # scipy imports and caches out of the timing
    for n, name, repeat in ((10_000, "residual_structure_1e4", 3), (1_000_000, "residual_structure_1e6", 1)):
        cols, r = design(n)
        reports = []
        secs = best_of(lambda: reports.append(residual_structure(cols, r)), repeat)
        rep = reports[-1]
        out.append({"name": name, "rows": n, "columns": len(cols), "seconds": secs, "rows_per_s": n / secs,
                    "tests_run": len(rep.findings), "false_alarm": rep.any_significant})
    return out


if __name__ == "__main__":
    for row in cases():
        print(json.dumps(row))
