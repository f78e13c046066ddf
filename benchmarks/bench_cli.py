"""The command line as users run it: each command a separate process, paired against a reference.

Cases and targets (issue 19), each figure the median over runs, each ratio the median of the
pair-by-pair ratios (the command, then its reference, back to back: a drift of the machine's
speed moves both):

* ``cli_compare_1e6_{json,csv,table}``: ``compare configs/hinge.toml`` on a 10^6-row CSV
  (a random preload, speed, temperature and rotation per row), ``--json`` to a file, ``--csv FILE``,
  and the tables: <= 5x ``numpy.loadtxt`` of the same file, <= 400 MiB peak RSS;
* ``cli_diagnose_1e6_json``: ``diagnose --json`` on it: <= 25x loadtxt, <= 1 GiB;
* ``cli_loop_1e6_json``: ``loop --json`` on a 10^6-sample rig trace: <= 10x loadtxt of the trace;
* ``cli_startup_torque_json``: ``torque configs/hinge.toml --json`` against ``python -c "import numpy"``,
  median of 7: <= 1.5x;
* ``cli_version``: ``bearingtrade --version`` against the same: <= 1.2x;
* ``cli_wide_{compare,diagnose}``: the two model columns plus 3000 logged channels, 40 rows:
  <= 15 s, exit 0 (the structure tests screen the channels, with a note).

Wall time is a monotonic clock around each child; CPU time and peak RSS are the child's own, from GNU
``/usr/bin/time`` where it is installed (else ``os.wait4``, whose peak counts this process's pages
copied into the child before its exec). Start-up runs with bytecode caching (``PYTHONDONTWRITEBYTECODE`` unset for the
child, one warm-up run writes the caches), as an installed package runs.

Run alone: ``python benchmarks/bench_cli.py`` (3-6 minutes on 2 shared cores). ``BENCH_RUNS`` sets the
runs of the 10^6-row cases (default 3).
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_traces import _write_table as write_table  # noqa: E402  (the same 10^6-row table)
from bench_traces import _write_trace  # noqa: E402  (the same 10^6-sample trace)

ROOT = Path(__file__).resolve().parents[1]
HINGE = str(ROOT / "configs" / "hinge.toml")
ROWS = 1_000_000
RUNS = int(os.environ.get("BENCH_RUNS", "3"))
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
ENV.setdefault("COLUMNS", "80")


#: GNU time reports the peak RSS of the command alone. ``ru_maxrss`` of a child forked from this (large)
#: process counts the parent's pages copied before the exec, so without it the peak reads too high.
GNU_TIME = "/usr/bin/time" if Path("/usr/bin/time").exists() else None


def run(cmd: list[str], stdout=None) -> dict:
    """One child process: wall [s], cpu [s] (user + system), peak RSS [MiB], exit status."""
    out = open(stdout, "wb") if stdout else subprocess.DEVNULL
    with tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
        full = [GNU_TIME, "-q", "-o", tf.name, "-f", "%M %U %S", *cmd] if GNU_TIME else cmd
        try:
            t0 = time.perf_counter()
            proc = subprocess.Popen(full, stdout=out, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, env=ENV,
                                    cwd=ROOT)
            _, status, ru = os.wait4(proc.pid, 0)
            wall = time.perf_counter() - t0
            rc = os.waitstatus_to_exitcode(status)
        finally:
            if stdout:
                out.close()
        fields = tf.read().split() if GNU_TIME else []
    if len(fields) >= 3:
        kib, user, system = float(fields[-3]), float(fields[-2]), float(fields[-1])
        return {"wall": wall, "cpu": user + system, "peak_MiB": kib / 1024, "rc": rc}
    return {"wall": wall, "cpu": ru.ru_utime + ru.ru_stime, "peak_MiB": ru.ru_maxrss / 1024, "rc": rc}


def paired(cmd: list[str], ref: list[str], runs: int, stdout=None, warmup: bool = False) -> dict:
    """``cmd`` and ``ref`` in turn, ``runs`` times: medians of each, and the median of the pair ratios."""
    if warmup:
        run(cmd, stdout)
        run(ref)
    a, b = [], []
    for _ in range(runs):
        a.append(run(cmd, stdout))
        b.append(run(ref))
    med = statistics.median
    return {"seconds": med(r["wall"] for r in a), "cpu_seconds": med(r["cpu"] for r in a),
            "peak_MiB": max(r["peak_MiB"] for r in a), "ref_seconds": med(r["wall"] for r in b),
            "ratio": med(x["wall"] / y["wall"] for x, y in zip(a, b)),
            "cpu_ratio": med(x["cpu"] / y["cpu"] for x, y in zip(a, b)),
            "exit": sorted({r["rc"] for r in a}), "runs": runs}


def write_wide(path: Path, rows: int = 40, channels: int = 3000) -> None:
    rng = np.random.default_rng(3)
    p = rng.uniform(20, 400, rows)
    t = 3.8e-3 * (p / 110) ** 0.75 * (1 + rng.normal(0, 0.02, rows))
    with open(path, "w") as fh:
        fh.write(",".join(["axial_preload_N", "torque_Nm"] + [f"ch{i}" for i in range(channels)]) + "\n")
        np.savetxt(fh, np.column_stack([p, t, rng.normal(size=(rows, channels))]), fmt="%.6g", delimiter=",")


class _Progress(list):
    """The cases so far; each one is also printed to stderr as it finishes (a run takes minutes)."""

    def append(self, case: dict) -> None:
        super().append(case)
        print(json.dumps(case), file=sys.stderr, flush=True)


def cases(rows: int = ROWS) -> list[dict]:
    exe = str(Path(sys.executable).with_name("bearingtrade"))
    py = sys.executable
    numpy_ref = [py, "-c", "import numpy"]
    out: list[dict] = _Progress()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        table, trace, wide = tmp / "table.csv", tmp / "trace.csv", tmp / "wide.csv"
        write_table(table, rows)
        _write_trace(trace, rows)
        write_wide(wide)
        load_table = [py, "-c", f"import numpy; numpy.loadtxt({str(table)!r}, delimiter=',', skiprows=1)"]
        load_trace = [py, "-c", f"import numpy; numpy.loadtxt({str(trace)!r}, delimiter=',', skiprows=2)"]

        got = paired([exe, "torque", HINGE, "--json"], numpy_ref, 7, warmup=True)
        out.append({"name": "cli_startup_torque_json", **got, "target_ratio": 1.5, "reference": "import numpy"})
        got = paired([exe, "--version"], numpy_ref, 7, warmup=True)
        out.append({"name": "cli_version", **got, "target_ratio": 1.2, "reference": "import numpy"})

        base = [exe, "compare", HINGE, str(table)]
        for name, extra, stdout in (("json", ["--json"], tmp / "c.json"), ("csv", ["--csv", str(tmp / "c.csv")], None),
                                    ("table", [], tmp / "c.txt")):
            got = paired(base + extra, load_table, RUNS, stdout=stdout)
            out.append({"name": f"cli_compare_1e6_{name}", "rows": rows, **got, "target_ratio": 5.0,
                        "target_MiB": 400, "reference": "numpy.loadtxt"})
        doc = json.loads((tmp / "c.json").read_text())
        out[-3]["json_bytes"] = (tmp / "c.json").stat().st_size
        out[-3]["rows_in_json"] = len(doc["rows"]["line"])
        del doc
        got = paired([exe, "diagnose", HINGE, str(table), "--json"], load_table, max(1, RUNS - 2),
                     stdout=tmp / "d.json")
        out.append({"name": "cli_diagnose_1e6_json", "rows": rows, **got, "target_ratio": 25.0, "target_MiB": 1024,
                    "reference": "numpy.loadtxt"})
        got = paired([exe, "loop", HINGE, str(trace), "--json"], load_trace, RUNS, stdout=tmp / "l.json")
        out.append({"name": "cli_loop_1e6_json", "rows": rows, **got, "target_ratio": 10.0,
                    "reference": "numpy.loadtxt"})
        for cmd in ("compare", "diagnose"):
            r = [run([exe, cmd, HINGE, str(wide), "--sigma", "2%"], tmp / "w.txt") for _ in range(RUNS)]
            note = any("were not tested" in line for line in (tmp / "w.txt").read_text().splitlines())
            out.append({"name": f"cli_wide_{cmd}", "columns": 3002, "rows": 40,
                        "seconds": statistics.median(x["wall"] for x in r),
                        "cpu_seconds": statistics.median(x["cpu"] for x in r),
                        "peak_MiB": max(x["peak_MiB"] for x in r), "exit": sorted({x["rc"] for x in r}),
                        "screen_note": note, "target_seconds": 15.0, "target_exit": 0})
    return out


if __name__ == "__main__":
    for case in cases():
        print(json.dumps(case), flush=True)
