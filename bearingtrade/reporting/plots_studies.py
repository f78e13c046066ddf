"""Plots of the studies: the torque distribution, the sensitivity bars and tornado, the torque margin.

matplotlib is imported lazily (through :func:`bearingtrade.reporting.plots._plt`); figures are
written with :func:`bearingtrade.io.outputs.save_figure`, so the format follows the suffix
(.png, .svg, .pdf) and the bytes are the same every run. Each title says what the text beside it says.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..io.outputs import save_figure
from .headlines import margin_is_flat
from .plots import _plt


def _finish(fig, path) -> Path:
    plt = _plt()
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def _pct_label(p: float) -> str:
    return f"P{p:.10g}"


def plot_uncertainty(report: dict[str, Any], draws: dict[str, np.ndarray], path) -> Path:
    """Histogram and CDF of the torque, and the breakaway angle's histogram, with the reported percentiles."""
    plt = _plt()
    t = np.asarray(draws["torque_Nm"], dtype=float)
    t = t[np.isfinite(t)] * 1e3
    ang = np.asarray(draws["breakaway_deg"], dtype=float)
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.2))
    tor = report["torque"]
    nominal = report["nominal"]["torque_Nm"] * 1e3
    ax = axes[0]
    ax.hist(t, bins=80, density=True, color="C0", alpha=0.75)
    for i, row in enumerate(tor["percentiles"]):
        ax.axvline(row["value"] * 1e3, color="0.3", ls=":", lw=1,
                   label=", ".join(_pct_label(r["percent"]) for r in tor["percentiles"]) if i == 0 else None)
    ax.axvline(nominal, color="C3", lw=1.5, label=f"nominal {nominal:.4g} mN*m")
    for e in tor["exceedance"]:
        ax.axvline(e["threshold"] * 1e3, color="C1", lw=1.5,
                   label=f"P(T > {e['threshold'] * 1e3:.4g} mN*m) = {100 * e['share']:.3g} %")
    ax.set_xlabel("friction torque [mN*m]")
    ax.set_ylabel("probability density [1/(mN*m)]")
    ax.set_title(f"torque: mean {tor['mean'] * 1e3:.4g}, sd {tor['sd'] * 1e3:.3g} mN*m")
    ax.set_ylim(top=ax.get_ylim()[1] * 1.3)
    ax.legend(fontsize=7, loc="upper left")
    ax = axes[1]
    srt = np.sort(t)
    ax.plot(srt, (np.arange(srt.size) + 0.5) / srt.size, color="C0", lw=1.5, label="empirical CDF of the draws")
    for row in tor["percentiles"]:
        lo, hi = row["ci_low"], row["ci_high"]
        if lo is not None and hi is not None:
            ax.plot([lo * 1e3, hi * 1e3], [row["percent"] / 100] * 2, color="k", lw=3, solid_capstyle="butt")
        ax.plot(row["value"] * 1e3, row["percent"] / 100, "k|", ms=9)
        ax.annotate(f"{_pct_label(row['percent'])} = {row['value'] * 1e3:.4g}", (row["value"] * 1e3, row["percent"] / 100),
                    textcoords="offset points", xytext=(6, -3), fontsize=7, ha="left", va="top")
    ax.plot([], [], color="k", lw=3, label="95 % interval of each percentile")
    ax.axvline(nominal, color="C3", lw=1.5)
    for e in tor["exceedance"]:
        ax.axvline(e["threshold"] * 1e3, color="C1", lw=1.5)
        ax.axhline(1 - e["share"], color="C1", lw=0.8, ls="--")
    ax.set_xlabel("friction torque [mN*m]")
    ax.set_ylabel("share of draws at or below [-]")
    ax.set_title("cumulative distribution")
    ax.legend(fontsize=7, loc="lower right")
    ax = axes[2]
    b = report["breakaway"]
    broke = ang[np.isfinite(ang)]
    if broke.size:
        ax.hist(broke, bins=60, density=False, weights=np.full(broke.size, 1.0 / max(ang.size, 1)), color="C2",
                alpha=0.8)
        ax.set_ylim(top=ax.get_ylim()[1] * 1.35)
    nob = b["no_breakaway"]["share"]
    ax.set_xlim(min(broke.min() if broke.size else 0.0, 90.0) - 2, 92)
    ax.axvline(90, color="k", lw=1)
    if report["nominal"]["breakaway_deg"] is not None:
        ax.axvline(report["nominal"]["breakaway_deg"], color="C3", lw=1.5,
                   label=f"nominal {report['nominal']['breakaway_deg']:.3g} deg")
    ax.set_xlabel("breakaway angle asin(T / (r_cg m_j g)) [deg]")
    ax.set_ylabel("share of all draws per bin [-]")
    ax.set_title("breakaway angle, draws that break away" if nob else "breakaway angle, every draw")
    if nob:
        ax.text(0.98, 0.97, f"{100 * nob:.3g} % of the draws:\nT > r_cg m_j g,\nno breakaway even at 90 deg",
                transform=ax.transAxes, ha="right", va="top", fontsize=7, bbox={"fc": "w", "ec": "0.6"})
    if report["nominal"]["breakaway_deg"] is not None:
        ax.legend(fontsize=7, loc="upper left")
    s = report["sample"]
    fig.suptitle(f"{report['joint']}: friction torque over {s['n']} draws ({s['method']}, seed {s['seed']})",
                 fontweight="bold")
    ins = ", ".join(i.get("name") or i.get("label") for i in report["inputs"])
    fig.text(0.01, 0.005, f"uncertain: {ins}", fontsize=7, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _finish(fig, path)


def plot_sensitivity(report: dict[str, Any], path) -> Path:
    """First-order and total Sobol' indices with their intervals, and the one-at-a-time tornado."""
    plt = _plt()
    rows = sorted(report["sobol"]["indices"], key=lambda r: r["total"])
    tor = list(reversed(report["tornado"]["rows"]))
    h = max(3.2, 0.45 * max(len(rows), len(tor)) + 1.8)
    fig, axes = plt.subplots(1, 2, figsize=(12.5, h))
    ax = axes[0]
    y = np.arange(len(rows))
    for off, key, color, label in ((0.2, "first_order", "C0", "first order S_i (alone)"),
                                   (-0.2, "total", "C1", "total S_Ti (with interactions)")):
        vals = np.array([r[key] for r in rows])
        ci = [r[f"{key}_ci"] for r in rows]
        err = None
        if all(c is not None for c in ci):
            err = np.array([[max(v - c[0], 0.0) for v, c in zip(vals, ci)], [max(c[1] - v, 0.0) for v, c in zip(vals, ci)]])
        ax.barh(y + off, vals, height=0.38, color=color, xerr=err, capsize=3, label=label)
    ax.set_yticks(y, [r["name"] for r in rows])
    ax.set_ylim(-1.3, len(rows) - 0.4)
    ax.set_xlim(min(0.0, min(r["first_order"] for r in rows) - 0.05), 1.05)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("Sobol' index of the torque variance [-] (95 % bootstrap interval)")
    ax.legend(fontsize=7, loc="lower right", ncol=2)
    ax.set_title(f"variance-based sensitivity, N = {report['sobol']['n_base']} base draws")
    ax = axes[1]
    base = report["tornado"]["base"] * 1e3
    yt = np.arange(len(tor))
    for i, r in enumerate(tor):
        lo, hi = r["output_low"], r["output_high"]
        if lo is None or hi is None:
            ax.text(base, i, "not evaluable at an end", ha="center", va="center", fontsize=7, color="C3")
            continue
        ax.barh(i, lo * 1e3 - base, left=base, color="C0", height=0.6)
        ax.barh(i, hi * 1e3 - base, left=base, color="C3", height=0.6)
        unit = r.get("unit", "") if r.get("unit", "") != "-" else ""
        ax.text(min(lo, hi) * 1e3, i, f"{r['low']:.4g} ", ha="right", va="center", fontsize=7)
        ax.text(max(lo, hi) * 1e3, i, f" {r['high']:.4g} {unit}", ha="left", va="center", fontsize=7)
    from matplotlib.patches import Patch
    handles = [Patch(color="C0", label="input at the low end of its band"),
               Patch(color="C3", label="input at the high end of its band")]
    ax.axvline(base, color="k", lw=1)
    ax.set_yticks(yt, [r["name"] for r in tor])
    ax.set_xlabel("friction torque [mN*m], one input at a time")
    ax.set_title(f"tornado around the nominal {base:.4g} mN*m")
    ax.set_ylim(-1.3, len(tor) - 0.4)
    ax.legend(handles=handles, fontsize=7, loc="lower right", ncol=2)
    ax.margins(x=0.25)
    # the title says what the sentence says: "X dominates the spread", "X and Y share the lead", ...
    headline = report["sentence"].split(":")[0].split(" (")[0]
    fig.suptitle(f"{report['joint']}: {headline}", fontweight="bold")
    fig.text(0.01, 0.005, report["sentence"], fontsize=7, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _finish(fig, path)


def plot_margin(report: dict[str, Any], path) -> Path:
    """Available torque against the factored resistive torque over the travel, and TM over the travel."""
    plt = _plt()
    m = report["margin"]
    ang = np.asarray(m["angles_deg"], dtype=float)
    avail = np.asarray(m["available_Nm"], dtype=float) * 1e3
    res = np.asarray(m["factored_resistive_Nm"], dtype=float) * 1e3
    tm = np.asarray(m["margin"], dtype=float)
    fig, axes = plt.subplots(1, 2, figsize=(12.5, 4.4))
    ax = axes[0]
    ax.plot(ang, avail, color="C2", lw=2, label=f"available ({m['available']['source']})")
    ax.plot(ang, res, color="C3", lw=2, label="sum of factored resistive torques")
    ax.fill_between(ang, res, avail, where=avail >= res, color="C2", alpha=0.12, interpolate=True)
    ax.fill_between(ang, res, avail, where=avail < res, color="C3", alpha=0.2, interpolate=True)
    i = int(np.argmin(tm))
    flat = margin_is_flat(tm)
    # the box sits inside the axes, clear of its edges (no tick hidden); a flat margin marks no angle
    box = {"fc": "w", "ec": "0.6", "alpha": 0.9}
    if flat:
        ax.text(0.5, 0.12, f"TM {tm[i]:+.3f} over the whole travel\n(flat: no angle is smallest)", ha="center",
                transform=ax.transAxes, fontsize=8, bbox=box)
    else:
        ax.plot(ang[i], avail[i], "ko", ms=5)
        ax.annotate(f"min TM {tm[i]:+.3f}\nat {ang[i]:g} deg", (ang[i], avail[i]), xytext=(0.5, 0.12),
                    textcoords="axes fraction", ha="center", fontsize=8, bbox=box,
                    arrowprops={"arrowstyle": "->", "color": "0.3"})
    ax.set_ylim(bottom=0)
    ax.set_xlabel("joint angle over the travel [deg]")
    ax.set_ylabel("torque [mN*m]")
    bearing = next(r for r in m["rows"] if r["name"] == "bearing friction")
    ax.set_title(f"bearing friction {bearing['torque_Nm'] * 1e3:.4g} mN*m x {bearing['factor_symbol']} "
                 f"{bearing['factor']:.2f}", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax = axes[1]
    ax.plot(ang, tm, color="k", lw=2, label="torque margin TM" + (" (flat over the travel)" if flat else ""))
    ax.axhline(0, color="C3", lw=1.2, ls="--", label="requirement TM >= 0")
    ax.fill_between(ang, tm, 0, where=tm < 0, color="C3", alpha=0.2, interpolate=True)
    ax.set_xlabel("joint angle over the travel [deg]")
    ax.set_ylabel("torque margin TM [-]")
    ax.set_title("TM = T_avail / (sum FS_f T_f + sum FS_v T_v + sum FS_a T_a) - 1", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    word = "meets" if report["passed"] else "FAILS" if report["passed"] is False else "cannot be shown to meet"
    where = "over the whole travel" if flat else f"at {report['angle_at_min_deg']:g} deg"
    fig.suptitle(f"{report['joint']}: {'torque' if flat else 'minimum torque'} margin {report['min_margin']:+.3f} "
                 f"{where} {word} TM >= 0 (NASA-STD-5017B)", fontweight="bold", color="k" if report["passed"] else "C3")
    fig.text(0.01, 0.005, f"bearing friction: {report['bearing']['basis']}", fontsize=7, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _finish(fig, path)
