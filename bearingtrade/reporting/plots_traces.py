"""Plots of rig traces: the measured loop with the model's (``loop``) and a simulated loop (``simulate``).

matplotlib is imported inside the functions (headless Agg); figures are written with
:func:`bearingtrade.io.outputs.save_figure`, so the format follows the suffix. Long traces are
thinned for the full views (every k-th sample, at most :data:`MAX_POINTS`); the zoom on a reversal
uses every sample.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..io.outputs import save_figure
from .plots import _plt

MAX_POINTS = 20_000


def _thin(n: int, limit: int = MAX_POINTS) -> slice:
    return slice(None, None, max(1, int(math.ceil(n / limit))))


def _zoom_window(kin, half_width_deg: float) -> tuple[int, np.ndarray]:
    """The reversal nearest the middle of the record, and the samples within ``half_width_deg`` of rotation
    after it (and of its end before it)."""
    k = kin.reversals[kin.reversals.size // 2]
    s = int(np.searchsorted(kin.stroke_start, k))
    lo = kin.stroke_start[s - 1]
    hi = kin.stroke_start[s + 1] if s + 1 < kin.stroke_start.size else kin.n
    idx = np.arange(lo, hi)
    near = np.abs(kin.angle_deg[idx] - kin.angle_deg[k]) <= half_width_deg
    return int(k), idx[near]


def plot_loop(report: dict[str, Any], path: str | Path, kin, measured_Nm: np.ndarray, model_Nm: np.ndarray) -> Path:
    """The ``loop`` figure: torque vs angle (measured, model), a reversal close up, torque vs time, widths."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    (ax1, ax2), (ax3, ax4) = axes
    th = _thin(kin.n)
    ang, y, m = kin.angle_deg, np.asarray(measured_Nm) * 1e3, np.asarray(model_Nm) * 1e3
    ax1.plot(ang[th], y[th], "-", color="C0", lw=0.5, alpha=0.7, label="measured")
    ax1.plot(ang[th], m[th], "-", color="C3", lw=1.2, label=f"model ({report['model']['form']})")
    ax1.set_xlabel("joint angle, as measured [deg]")
    ax1.set_ylabel("torque [mN*m]")
    ax1.set_title("Torque against angle (positive while the angle increases)")
    ax1.legend(fontsize=8, loc="best", framealpha=0.9)
    if kin.reversals.size:
        pre = report["model"].get("prerolling_angle_deg")
        fit = report.get("dahl_fit") or {}
        if pre is None and fit.get("params"):
            p = fit["params"]
            pre = math.degrees(abs(p.get("steady_torque_Nm", 0.0)) / p["rest_slope_Nm_per_rad"])
        span = float(np.ptp(ang))
        half = min(max(8 * (pre or 0.0), 20 * kin.threshold_deg, 1e-3 * span), 0.5 * span)
        k, idx = _zoom_window(kin, half)
        x = ang[idx] - ang[k]
        ax2.plot(x, y[idx], ".", color="C0", ms=3, label="measured samples")
        ax2.plot(x, m[idx], "-", color="C3", lw=1.4, label="model")
        line = report["strokes"][int(kin.stroke[k])]["start_line"]
        ax2.set_title(f"Pre-rolling at the reversal on line {line}")
        ax2.set_xlabel("angle from the reversal [deg]")
        ax2.set_ylabel("torque [mN*m]")
        ax2.legend(fontsize=8)
        t0 = kin.time_s[kin.stroke_start[max(kin.n_strokes - 5, 0)]]
    else:
        ax2.axis("off")
        ax2.text(0.5, 0.5, "no reversal: no pre-rolling to show", ha="center", va="center", transform=ax2.transAxes)
        t0 = kin.time_s[0]
    sel = kin.time_s >= t0
    tt = _thin(int(sel.sum()))
    ax3.plot(kin.time_s[sel][tt], y[sel][tt], "-", color="C0", lw=0.5, alpha=0.7, label="measured")
    ax3.plot(kin.time_s[sel][tt], m[sel][tt], "-", color="C3", lw=1.2, label="model")
    ax3.set_xlabel("time [s]")
    ax3.set_ylabel("torque [mN*m]")
    ax3.set_title("The last strokes against time")
    ax3.legend(fontsize=8)
    cyc = report["cycles"]
    if cyc:
        amp = np.array([c["amplitude_deg"] for c in cyc], dtype=float)
        w = np.array([c["loop_width_Nm"] if c["loop_width_Nm"] is not None else np.nan for c in cyc]) * 1e3
        wm = np.array([c["model_loop_width_Nm"] if c["model_loop_width_Nm"] is not None else np.nan
                       for c in cyc]) * 1e3
        e = np.array([c["energy_J"] if c["energy_J"] is not None else np.nan for c in cyc]) * 1e3
        em = np.array([c["model_energy_J"] if c["model_energy_J"] is not None else np.nan for c in cyc]) * 1e3
        # one axis, one quantity: measured - model in % of the model, for the width and the energy (the sign of
        # the report's percentages); two y-axes over the same markers would let either scale hide the other
        with np.errstate(divide="ignore", invalid="ignore"):
            dw = 100 * (w - wm) / np.abs(wm)
            de = 100 * (e - em) / np.abs(em)
        ax4.axhline(0.0, color="0.5", lw=0.8)
        ax4.plot(amp, dw, "o", color="C0", ms=5, label="loop width")
        ax4.plot(amp, de, "s", color="C2", ms=6, mfc="none", label="energy per cycle")
        ax4.set_xlabel("cycle amplitude [deg]")
        ax4.set_ylabel("measured - model [% of model]")
        if np.nanmax(amp) / max(np.nanmin(amp), 1e-300) > 5:
            ax4.set_xscale("log")
        else:
            ax4.ticklabel_format(axis="x", useOffset=False)
            if np.ptp(amp) < 1e-3 * np.nanmax(amp):  # one amplitude: centre it
                ax4.set_xlim(np.nanmean(amp) * 0.9, np.nanmean(amp) * 1.1)
        ax4.ticklabel_format(axis="y", useOffset=False)
        ax4.legend(fontsize=7, loc="best")
        ax4.set_title("Per cycle: measured - model, loop width and energy")
    else:
        ax4.axis("off")
        ax4.text(0.5, 0.5, "no complete cycle:\nno loop width or energy per cycle", ha="center", va="center",
                 transform=ax4.transAxes)
    head = {"agrees": "the model's loop matches within the noise", "differs": "measured and model loops differ",
            "untested": "noise unknown", "no_cycle": "no complete cycle"}[report["agreement"]["kind"]]
    fig.suptitle(f"{report['joint']}: loop of {Path(report['data']).name}: {head}", fontweight="bold")
    a = report["agreement"]
    if "measured_width_Nm" in a:
        tail = (f"; {a['width_differs']} widths, {a.get('level_differs', 0)} running levels and "
                f"{a['energy_differs']} energies differ beyond {a['threshold_z']:.2f} noise sd"
                if "threshold_z" in a else "")
        import textwrap
        foot = (f"means over {a['cycles']} cycles: loop width measured {a['measured_width_Nm']:.4g} N*m, "
                f"model {a['model_width_Nm']:.4g} N*m; energy per cycle measured "
                f"{a['measured_energy_J']:.4g} J, model {a['model_energy_J']:.4g} J{tail}")
        fig.text(0.01, 0.005, "\n".join(textwrap.wrap(foot, 150)), fontsize=8, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def plot_simulate(report: dict[str, Any], path: str | Path, kin, torque_Nm: np.ndarray) -> Path:
    """The ``simulate`` figure: the loop (torque vs angle), torque vs time, and a reversal close up."""
    plt = _plt()
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(13, 4.4))
    th = _thin(kin.n)
    y = np.asarray(torque_Nm) * 1e3
    ax1.plot(kin.angle_deg[th], y[th], "-", color="C3", lw=1.2)
    ax1.set_xlabel("joint angle [deg]")
    ax1.set_ylabel("torque [mN*m]")
    ax1.set_title("Hysteresis loop")
    ax2.plot(kin.time_s[th], y[th], "-", color="C3", lw=1.0)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("torque [mN*m]")
    ax2.set_title("Torque against time (from rest)")
    if kin.reversals.size:
        pre = report["model"].get("prerolling_angle_deg") or 0.0
        span = float(np.ptp(kin.angle_deg))
        k, idx = _zoom_window(kin, min(max(8 * pre, 1e-3 * span), 0.5 * span))
        ax3.plot(kin.angle_deg[idx] - kin.angle_deg[k], y[idx], "-", color="C3", lw=1.4)
        ax3.set_xlabel("angle from the reversal [deg]")
        ax3.set_ylabel("torque [mN*m]")
        ax3.set_title("At a reversal")
    else:
        ax3.axis("off")
        ax3.text(0.5, 0.5, "no reversal", ha="center", va="center", transform=ax3.transAxes)
    mo, s = report["motion"], report["summary"]
    what = (f"{mo['motion']} +/-{mo['amplitude_deg']:g} deg at {mo['frequency_Hz']:g} Hz" if mo.get("kind") == "sinusoid"
            else f"the angle history of {Path(mo.get('file', '')).name}")
    width = (f"loop width {s['loop_width_at_reversals_Nm']:.3g} N*m at the reversals"
             if s["loop_width_at_reversals_Nm"] is not None else "no complete cycle")
    energy = f", {s['energy_J']:.3g} J per cycle" if s["energy_J"] is not None else ""
    fig.suptitle(f"{report['joint']}: simulated torque for {what}\n{report['model']['form']} model: {width}{energy}",
                 fontweight="bold", fontsize=10)
    fig.tight_layout()
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)
