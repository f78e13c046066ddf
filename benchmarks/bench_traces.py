"""Benchmarks of 10^6-row measurement files and rig traces (issue 13, item 5): one JSON line per case.

Cases (targets from the issue):

* ``read_1e6``: the CSV reader against ``numpy.loadtxt`` on the same 10^6 x 5 table;
* ``read_compare_1e6``: load + ``compare`` (library) on it: <= 5x loadtxt and <= 400 MiB peak;
* ``diagnose_1e6``: ``diagnose`` (library) on it: <= 10 s;
* ``loop_cli_1e6``: the ``loop`` command on a 10^6-row trace, JSON + PNG + CSV, whole process: <= 5 s;
* the trace pipeline's parts on that trace (read, kinematics, loop statistics, stateful Dahl, Dahl fit),
  and ``compare`` / ``diagnose`` on the trace (its bins).

The table is the worst case for the model: a random preload, speed, temperature and rotation on
every row (10^6 distinct settings, so nothing is evaluated once for many rows). Times are the
best of a few interleaved runs where cheap, one run where not, on a shared machine: compare
ratios within one run. Peak memory is the peak resident set size of a fresh subprocess that does
only that case (``VmHWM`` from ``/proc/self/status`` on Linux, ``ru_maxrss`` elsewhere);
``baseline_MiB`` is the same subprocess doing only its imports. The ``loop`` command is timed as a
whole process (interpreter start, imports, reading, statistics, the free Dahl fit, plot, JSON, CSV).

Run alone: ``python benchmarks/bench_traces.py`` (about four minutes on 2 shared cores).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROWS = 1_000_000
PEAK_SCRIPT = r"""
import resource, sys, time
t_start = time.perf_counter()
import numpy as np
from bearingtrade.io.table import read_table
case, path = sys.argv[1], sys.argv[2]
t0 = time.perf_counter()
extra = ""
if case == "read":
    read_table(path)
elif case in ("read_compare", "read_diagnose", "trace_compare", "trace_diagnose"):
    from bearingtrade.io.config import load_joint
    from bearingtrade.io.measurements import read_measurements
    from bearingtrade.fitting.factory import problem_for
    joint = load_joint()
    if case.startswith("trace"):
        from bearingtrade.effects import BUILTIN_EFFECTS, EffectSetting
        joint = joint.replace(effects=[EffectSetting(BUILTIN_EFFECTS["dahl"], {"rest_slope_Nm_per_rad": 2.0})])
    problem = problem_for(joint, read_measurements(path, joint))
    if case.endswith("compare"):
        from bearingtrade.fitting.compare import compare
        extra = compare(problem)["agreement"]["kind"]
    else:
        from bearingtrade.fitting.diagnose import diagnose
        extra = diagnose(problem)["verdict"]["headline"]
elif case == "cli":
    import subprocess
    cmd = sys.argv[3:]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    secs = time.perf_counter() - t0
    print(secs, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, "")
    raise SystemExit(0)
secs = time.perf_counter() - t0
try:
    kib = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM:"))
except (OSError, StopIteration):
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(secs, kib / 1024, extra.replace(" ", "_") or "-")
"""


def _subprocess(case: str, path: Path, *cmd: str) -> tuple[float, float, str]:
    out = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, case, str(path), *cmd], check=True,
                         capture_output=True, text=True).stdout.split(maxsplit=2)
    return float(out[0]), float(out[1]), out[2].strip().replace("_", " ") if len(out) > 2 else ""


def _best(fn, repeat=3) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _write_table(path: Path, rows: int) -> None:
    rng = np.random.default_rng(0)
    cols = {"axial_preload_N": rng.uniform(20, 400, rows), "speed_deg_s": rng.uniform(0.1, 10, rows),
            "temperature_C": rng.uniform(-10, 50, rows), "rotation_deg": rng.uniform(0.001, 5, rows),
            "torque_Nm": rng.uniform(1e-3, 5e-3, rows)}
    with open(path, "w") as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, np.column_stack(list(cols.values())), fmt="%.8g", delimiter=",")


def _write_trace(path: Path, rows: int):
    from bearingtrade.fitting.rig import synthetic_trace
    tr = synthetic_trace(cycles=max(1, round(rows / 2000)), frequency_Hz=0.5, sample_rate_Hz=1000.0,
                         steady_torque_Nm=3.825e-3, torque_noise_Nm=4e-5, angle_noise_deg=3e-4,
                         encoder_step_deg=360 / 2**20)
    with open(path, "w") as fh:
        fh.write("# SYNTHETIC rig trace\ntime_s,angle_deg,torque_Nm\n")
        np.savetxt(fh, np.column_stack([tr.time_s, tr.angle_deg, tr.torque_Nm]), fmt="%.10g", delimiter=",")
    return tr


def cases(rows: int = ROWS) -> list[dict]:
    from bearingtrade.fitting import rig as F
    from bearingtrade.io.table import read_table
    from bearingtrade.io.traces import read_trace
    from bearingtrade.mechanics.dahl import dahl_torque

    out: list[dict] = []
    exe = str(Path(sys.executable).with_name("bearingtrade"))
    hinge = str(ROOT / "configs" / "hinge.toml")
    with tempfile.TemporaryDirectory() as tmp:
        table = Path(tmp) / "table.csv"
        _write_table(table, rows)
        lt, rd = float("inf"), float("inf")
        for _ in range(3):  # interleaved, best of three each
            lt = min(lt, _best(lambda: np.loadtxt(table, delimiter=",", skiprows=1), 1))
            rd = min(rd, _best(lambda: read_table(table), 1))
        _, base_mib, _ = _subprocess("none", table)
        _, peak, _ = _subprocess("read", table)
        common = {"loadtxt_seconds": lt, "baseline_MiB": base_mib, "peak_method": "subprocess VmHWM"}
        out.append({"name": "read_1e6", "rows": rows, "seconds": rd, "ratio": rd / lt, "peak_MiB": peak,
                    "target_ratio": 5.0, "target_MiB": 400, **common})
        runs = [_subprocess("read_compare", table) for _ in range(2)]
        secs, peak, kind = min(runs)
        out.append({"name": "read_compare_1e6", "rows": rows, "seconds": secs, "ratio": secs / lt, "peak_MiB": peak,
                    "target_ratio": 5.0, "target_MiB": 400, "agreement": kind, **common,
                    "note": "read_measurements + problem_for + compare (library), best of 2 fresh processes"})
        secs, peak, verdict = _subprocess("read_diagnose", table)
        out.append({"name": "diagnose_1e6", "rows": rows, "seconds": secs, "peak_MiB": peak, "target_seconds": 10.0,
                    "verdict": verdict, **common,
                    "note": "read_measurements + problem_for + diagnose (library) on 10^6 distinct random settings"})

        trace_path = Path(tmp) / "trace.csv"
        tr = _write_trace(trace_path, rows)
        n = tr.time_s.size
        t_read = _best(lambda: read_trace(trace_path), 2)
        trace = read_trace(trace_path)
        kin = trace.kinematics
        t_kin = _best(lambda: F.kinematics(tr.time_s, tr.angle_deg), 2)
        t_stats = _best(lambda: F.loop_statistics(kin, trace.torque_Nm).table(), 2)
        theta = np.deg2rad(kin.path_deg)
        t_dahl = _best(lambda: dahl_torque(theta, 2e-3, 2.0), 3)
        t0 = time.perf_counter()
        fit = F.fit_dahl(kin, trace.torque_Nm)
        t_fit = time.perf_counter() - t0
        out.append({"name": "trace_read_1e6", "rows": n, "seconds": t_read, "reversals": int(kin.reversals.size)})
        out.append({"name": "trace_kinematics_1e6", "rows": n, "seconds": t_kin})
        out.append({"name": "trace_loop_statistics_1e6", "rows": n, "seconds": t_stats})
        out.append({"name": "dahl_stateful_1e6", "rows": n, "seconds": t_dahl})
        out.append({"name": "trace_fit_dahl_1e6", "rows": n, "seconds": t_fit, "evaluations": fit.evaluations,
                    "rest_slope_Nm_per_rad": fit.rest_slope_Nm_per_rad, "planted_rest_slope_Nm_per_rad": 2.0})
        files = [str(Path(tmp) / f) for f in ("loop.json", "loop.png", "loop.csv")]
        runs = [_subprocess("cli", trace_path, "sh", "-c", f"{exe} loop {hinge} {trace_path} --json --png {files[1]} "
                            f"--csv {files[2]} > {files[0]}") for _ in range(2)]
        secs, peak, _ = min(runs)
        report = json.loads(Path(files[0]).read_text())
        out.append({"name": "loop_cli_1e6", "rows": n, "seconds": secs, "peak_MiB": peak, "target_seconds": 5.0,
                    "cycles": report["cycles_n"], "peak_method": "ru_maxrss of the command's process",
                    "note": "the whole `loop` command (start-up, read, statistics, model, free Dahl fit, PNG, JSON, "
                            "CSV), best of 2"})
        secs, peak, kind = _subprocess("trace_compare", trace_path)
        out.append({"name": "trace_compare_1e6", "rows": n, "seconds": secs, "peak_MiB": peak, "agreement": kind,
                    "note": "read_measurements + TraceProblem (bins) + compare, joint with dahl"})
        secs, peak, verdict = _subprocess("trace_diagnose", trace_path)
        out.append({"name": "trace_diagnose_1e6", "rows": n, "seconds": secs, "peak_MiB": peak, "verdict": verdict,
                    "note": "read_measurements + TraceProblem (bins) + diagnose, joint with dahl"})
    return out


if __name__ == "__main__":
    os.environ.setdefault("COLUMNS", "80")
    for case in cases():
        print(json.dumps(case), flush=True)
