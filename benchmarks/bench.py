"""bearingtrade benchmarks: prints a table, then one JSON line per case.

Timings are ratios or rates measured in one run on this machine (shared and noisy);
they are figures to read, never pass/fail tests. Run: make bench
"""
from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from bearingtrade import model
from timing import best_of
from bearingtrade.studies import sweeps
from bearingtrade.io.config import load_joint
from bearingtrade.fitting.diagnose import diagnose
from bearingtrade.fitting.problem import Problem
from bearingtrade.fitting.data import Measurements
from bearingtrade.fitting.synthetic import planted, simulate

ROOT = Path(__file__).resolve().parents[1]
JOINT = load_joint()
results: list[dict] = []


def grid_case(n_side: int, name: str):
    betas = np.linspace(1, 89, n_side)
    loads = np.geomspace(1, 1e4, n_side)
    secs = best_of(lambda: sweeps.torque_map(JOINT, betas, loads))
    pts = n_side * n_side
    row = {"name": name, "points": pts, "seconds": secs, "points_per_s": pts / secs}
    if pts >= 10**6:  # issue 19: never below 6.7 M points/s (the figure before it); 10^7 is the stretch goal
        row.update(target_points_per_s=6.7e6, stretch_points_per_s=1e7,
                   stretch="met" if pts / secs >= 1e7 else "not reached")
    results.append(row)
    return pts / secs


def scalar_case(vector_rate: float):
    rng = np.random.default_rng(0)
    b, f = rng.uniform(1, 89, 1000), rng.uniform(1, 1e4, 1000)
    base = dict(JOINT.inputs)

    from bearingtrade.errors import InputError

    def loop():  # a scalar point outside the model's domain raises (the grid marks it NaN instead)
        for bi, fi in zip(b, f):
            try:
                model.torque(dict(base, contact_angle_deg=float(bi), axial_preload_N=float(fi)))
            except InputError:
                pass
    secs = best_of(loop, 2)
    rate = 1000 / secs
    results.append({"name": "scalar_loop_1e3", "points": 1000, "seconds": secs, "points_per_s": rate})
    results.append({"name": "scalar_vs_vectorised", "speedup": vector_rate / rate})


def diagnose_case(rows: int = 10_000):
    rng = np.random.default_rng(1)
    design = {"axial_preload_N": rng.uniform(20, 400, rows), "speed_deg_s": rng.uniform(0.1, 10, rows),
              "temperature_C": rng.uniform(-10, 50, rows), "rotation_deg": rng.uniform(0.001, 5, rows)}
    cols = simulate(JOINT, design, [planted(JOINT, "seal_drag", torque_Nm=3e-4)], 0.02, seed=2)
    y = cols.pop("torque_Nm")
    data = Measurements(Path("bench"), y, "torque_Nm", None, {"axial_preload_N": cols.pop("axial_preload_N")}, cols,
                        {}, list(range(rows)))
    t0 = time.perf_counter()
    report = diagnose(Problem(JOINT, data))
    secs = time.perf_counter() - t0
    results.append({"name": "diagnose_1e4_rows", "rows": rows, "seconds": secs, "candidates": len(report["candidates"]),
                    "verdict": report["verdict"]["effect"], "target_seconds": 2.0})


def memory_case():
    betas, loads = np.linspace(1, 89, 1000), np.geomspace(1, 1e4, 1000)
    tracemalloc.start()
    sweeps.torque_map(JOINT, betas, loads)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    results.append({"name": "peak_memory_grid_1e6", "points": 10**6, "peak_MB": peak / 1e6, "target_MB": 500,
                    "chunk_points": sweeps.DEFAULT_CHUNK})


def map_cli_case():
    """Peak resident memory of the map command writing a 4e6-point CSV (outputs stream too)."""
    import resource
    import tempfile
    exe = Path(sys.executable).with_name("bearingtrade")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([str(exe), "map", "--beta", "1:89:2000", "--preload", "1:10000:2000", "--csv",
                        str(Path(tmp) / "map.csv")], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        secs = time.perf_counter() - t0
    peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    results.append({"name": "map_cli_4e6_csv", "points": 4_000_000, "seconds": secs, "peak_MB": peak_kb / 1024,
                    "target_MB": 500})


#: Other benchmark modules, each with cases() -> list of dicts (one JSON line each), in run order.
#: ``make bench`` runs this file's library cases and bench_cli (the command line as a separate process,
#: a few minutes); ``python benchmarks/bench.py all`` adds the library modules (about 10 more minutes).
MODULES = ("bench_cli", "bench_mechanics", "bench_studies", "bench_residuals", "bench_outputs", "bench_traces")
DEFAULT_MODULES = ("bench", "bench_cli")

#: Stated targets: figure key -> (target key, sense). "max": the figure must not exceed the target.
TARGETS = (("seconds", "target_seconds", "max"), ("ratio", "target_ratio", "max"),
           ("peak_MB", "target_MB", "max"), ("peak_MiB", "target_MiB", "max"),
           ("points_per_s", "target_points_per_s", "min"), ("exit", "target_exit", "eq"))


def verdicts(r: dict) -> list[str]:
    """'met'/'missed' for each target a case states, with both numbers: words follow the figures."""
    out = []
    for fig, tgt, sense in TARGETS:
        if tgt in r and fig in r and r[fig] is not None:
            if sense == "eq":
                ok = r[fig] == [r[tgt]]
                out.append(f"{fig} {r[fig]} == [{r[tgt]}]: {'met' if ok else 'MISSED'}")
                continue
            ok = r[fig] <= r[tgt] if sense == "max" else r[fig] >= r[tgt]
            sign = "<=" if sense == "max" else ">="
            out.append(f"{fig} {r[fig]:.3g} {sign} {r[tgt]:g}: {'met' if ok else 'MISSED'}")
    return out


def figure(r: dict) -> str:
    """A short reading of one case."""
    if "points_per_s" in r:
        return f"{r['points']:,} pts in {r['seconds']:.3f} s = {r['points_per_s'] / 1e6:.2f} M pts/s"
    if "expected_Nm" in r:
        return f"torque {r['torque_Nm']:.5g} N*m (independent value {r['expected_Nm']:.4g})"
    if "speedup" in r:
        return f"vectorised / scalar = {r['speedup']:,.0f}x"
    if r.get("reference"):
        return (f"{r['seconds']:.3f} s = {r['ratio']:.2f}x {r['reference']} ({r['ref_seconds']:.3f} s; cpu "
                f"{r['cpu_ratio']:.2f}x), peak {r['peak_MiB']:.0f} MiB, median of {r['runs']}")
    if r.get("name") == "startup_torque_json":
        return f"{r['seconds']:.3f} s = {r['ratio']:.2f}x 'import numpy' ({r['numpy_import_seconds']:.3f} s)"
    parts = []
    for key, fmt in (("rows", "{:,} rows"), ("samples", "{:,} draws"), ("seconds", "{:.3g} s"),
                     ("ratio", "{:.2f}x"), ("peak_MB", "peak {:.0f} MB"), ("peak_MiB", "peak {:.0f} MiB")):
        if r.get(key) is not None:
            parts.append(fmt.format(r[key]))
    return ", ".join(parts) or json.dumps({k: v for k, v in r.items() if k != "name"})[:60]


def main(argv: list[str]) -> int:
    only = set(argv) or set(DEFAULT_MODULES)  # names of modules to run (bench, bench_cli, ...), or all
    if "all" in only:
        only = {"bench", *MODULES}
    if "bench" in only:
        rates = [grid_case(100, "grid_1e4"), grid_case(316, "grid_1e5"), grid_case(1000, "grid_1e6")]
        scalar_case(rates[-1])
        diagnose_case()
        memory_case()
        map_cli_case()
    sys.path.insert(0, str(Path(__file__).parent))
    import importlib
    for name in MODULES:
        if name not in only:
            continue
        t0 = time.perf_counter()
        results.extend(importlib.import_module(name).cases())
        print(f"{name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    print(f"bearingtrade benchmark on {platform.node()} ({platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}); best of a few runs on a shared "
          f"machine: figures to read, not pass/fail tests")
    for r in results:
        print(f"  {r['name']:<44} {figure(r)}")
        for v in verdicts(r):
            print(f"  {'':<44} target {v}")
    missed = [r["name"] for r in results if any(v.endswith("MISSED") for v in verdicts(r))]
    stated = sum(len(verdicts(r)) for r in results)
    print("targets: none stated by these cases" if not stated else
          f"targets: {stated} stated, " + ("all met" if not missed else "missed by " + ", ".join(missed)))
    for r in results:
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
