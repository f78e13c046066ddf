"""Trade-study PNGs. matplotlib is imported here only, with the headless Agg backend.

Each figure has a title naming the joint, labelled axes with units, and is
written atomically in the format of its file's suffix (PNG, SVG or PDF); the same
input gives the same bytes (no timestamps).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..io.outputs import save_figure
from ..units import NM_PER_OZIN


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 100, "savefig.dpi": 110, "axes.grid": True, "grid.alpha": 0.3,
                         "font.size": 9, "svg.hashsalt": "bearingtrade"})
    return plt


def _save(fig, path: str | Path, layout: bool = True) -> Path:
    plt = _plt()
    try:
        if layout:
            fig.tight_layout()
        return save_figure(fig, path)  # the format follows the suffix: .png, .svg or .pdf
    finally:
        plt.close(fig)


def _labels(ax) -> list:
    """The contour labels placed on ``ax`` so far (for :func:`declutter`)."""
    if not hasattr(ax, "_bt_contour_labels"):
        ax._bt_contour_labels = []
    return ax._bt_contour_labels


def declutter(fig, ax) -> None:
    """Hide contour labels that overlap an earlier one or leave the axes (several contour sets converge).

    Labels are kept in the order they were placed, so the torque's own labels win over the design
    contours'. A removed label leaves its line in place, and the legend still names the line.
    """
    texts = _labels(ax)
    if not texts:
        return
    renderer = fig.canvas.get_renderer()
    box = ax.get_window_extent(renderer)
    kept = []
    for t in texts:
        bb = t.get_window_extent(renderer).expanded(1.15, 1.3)
        inside = box.x0 <= bb.x0 and bb.x1 <= box.x1 and box.y0 <= bb.y0 and bb.y1 <= box.y1
        if not inside or any(bb.overlaps(k) for k in kept):
            t.set_visible(False)
        else:
            kept.append(bb)


def _ozin_axis(ax):
    """Secondary axis in oz-in for an axis plotted in mN*m."""
    sec = ax.secondary_yaxis("right", functions=(lambda t: t * 1e-3 / NM_PER_OZIN, lambda o: o * NM_PER_OZIN * 1e3))
    sec.set_ylabel("torque [oz-in]")
    return sec


def _residuals(error_model: str, measured, predicted, sigma=None):
    """Residuals with the project's sign, error = predicted - measured, in the error model's units.

    relative: % of the measured torque; absolute: mN*m; sigma: in units of the given sigma.
    Never divided by a fitted noise level, which is ~0 after an exact fit.
    """
    meas = np.asarray(measured, dtype=float)
    res = np.asarray(predicted, dtype=float) - meas
    if error_model in ("sigma", "stroke") and sigma is not None:
        return res / np.asarray(sigma, dtype=float), "(predicted - measured) / sigma"
    if error_model in ("relative", "angle"):
        return 100 * res / meas, "(predicted - measured) / measured [%]"
    return res * 1e3, "predicted - measured [mN*m]"


SATURATED_LABEL = "eps >= 0.5: whole contact slips, conformity term = 0"


def shade_saturated(ax, x, flags_per_point, color="0.5", label: str | None = SATURATED_LABEL) -> bool:
    """Shade the runs of ``x`` whose points carry the ``saturated_spin`` flag (the regime limit of the strip
    theory, where the conformity term is exactly 0); label the first run. Returns whether anything was shaded."""
    x = np.asarray(x, dtype=float)
    hit = np.array(["saturated_spin" in (f or []) for f in flags_per_point], dtype=bool)
    if not hit.any():
        return False
    edges = np.diff(np.concatenate([[0], hit.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    for n, (a, b) in enumerate(zip(starts, ends)):
        lo = x[a] if a == 0 else 0.5 * (x[a - 1] + x[a])
        hi = x[b] if b == x.size - 1 else 0.5 * (x[b] + x[b + 1])
        ax.axvspan(lo, hi, color=color, alpha=0.12, lw=0, label=label if n == 0 else None)
    return True


def _markers(n: int) -> str:
    """Markers on a curve of few points (<= 20): each computed point is seen."""
    return "o" if n <= 20 else ""


def plot_sweep_angle(report: dict[str, Any], path) -> Path:
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
    beta = np.asarray(report["contact_angle_deg"])
    colors = plt.cm.viridis(np.linspace(0.1, 0.85, len(report["curves"])))
    for col, c in zip(colors, report["curves"]):
        lab = f"{c['preload_scale']:g}x preload ({c['axial_preload_N']:.4g} N)"
        ax1.plot(beta, np.asarray(c["nondimensional_torque"], dtype=float) * 1e3, color=col, label=lab)
        m = c["minimum"]
        ax1.plot(m["contact_angle_deg"], m["nondimensional_torque"] * 1e3, "o", color=col, ms=7, mec="k")
        ax1.annotate(f"nondim. min {m['contact_angle_deg']:.2f} deg",
                     (m["contact_angle_deg"], m["nondimensional_torque"] * 1e3),
                     textcoords="offset points", xytext=(6, 6), fontsize=8, color=col)
        ax2.semilogy(beta, np.asarray(c["torque_Nm"], dtype=float) * 1e3, color=col, marker=_markers(beta.size),
                     ms=3, label=lab)
    if len(report["curves"]) == 1:
        for ax in (ax1, ax2):
            shade_saturated(ax, beta, report["curves"][0].get("flags") or [], label=SATURATED_LABEL if ax is ax1 else None)
    else:  # several curves saturate at different angles: their saturated part is drawn dotted
        labelled = False
        for col, c in zip(colors, report["curves"]):
            hit = np.array(["saturated_spin" in (f or []) for f in c.get("flags") or []], dtype=bool)
            if hit.size != beta.size or not hit.any():
                continue
            for ax, y in ((ax1, np.asarray(c["nondimensional_torque"], dtype=float) * 1e3),
                          (ax2, np.asarray(c["torque_Nm"], dtype=float) * 1e3)):
                ax.plot(beta[hit], y[hit], ls=":", lw=4, color=col, alpha=0.6,
                        label=f"dotted: {SATURATED_LABEL}" if ax is ax1 and not labelled else None)
            labelled = True
    nom = report["nominal_contact_angle_deg"]
    for ax in (ax1, ax2):
        ax.axvline(nom, color="0.4", ls="--", lw=1)
        ax.set_xlabel("contact angle beta [deg]")
    ax1.text(nom, ax1.get_ylim()[0], f" nominal {nom:g} deg", va="bottom", fontsize=8, color="0.3")
    ax1.set_ylabel("nondimensional torque T/(n_b P r_b)  [x1e-3]")
    ax1.set_title("Paper's nondimensional objective (Fig. 10): its minimum marked", fontsize=10)
    ax1.legend(fontsize=8, loc="best")
    ax2.set_ylabel("torque T [mN*m]")
    _ozin_axis(ax2)
    falls = all(np.all(np.diff(np.asarray(c["torque_Nm"], dtype=float)[np.isfinite(np.asarray(c["torque_Nm"],
                                                                                          dtype=float))]) < 0)
                for c in report["curves"])
    ax2.set_title("Dimensional torque at fixed preload" + (": falls monotonically with beta" if falls else ""),
                  fontsize=10)
    fig.suptitle(f"{report['joint']}: friction torque vs contact angle", fontweight="bold")
    return _save(fig, path)


def plot_sweep_preload(report: dict[str, Any], path) -> Path:
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
    f = np.asarray(report["axial_preload_N"], dtype=float)
    comps = report["components_Nm"]
    ax1.stackplot(f, *[np.asarray(v) * 1e3 for v in comps.values()], labels=list(comps), alpha=0.55)
    ax1.plot(f, np.asarray(report["torque_Nm"]) * 1e3, "k-", marker=_markers(f.size), ms=4, lw=1.6, label="total")
    for ax in (ax1, ax2):
        shade_saturated(ax, f, report.get("flags") or [], label=SATURATED_LABEL if ax is ax1 else None)
    nom = report["nominal_axial_preload_N"]
    ax1.axvline(nom, color="0.4", ls="--", lw=1)
    ax1.text(nom, ax1.get_ylim()[0], f" nominal {nom:g} N", va="bottom", fontsize=8, color="0.3")
    ax1.set_xlabel("axial preload F_a [N]")
    ax1.set_ylabel("torque T [mN*m]")
    _ozin_axis(ax1)
    ax1.set_title("Torque and its components (Fig. 11)")
    ax1.legend(loc="upper left", fontsize=8)
    ax2.plot(f, np.asarray(report["nondimensional_torque"]) * 1e3, "C3-", marker=_markers(f.size), ms=4)
    ax2.set_xlabel("axial preload F_a [N]")
    ax2.set_ylabel("nondimensional torque T/(n_b P r_b)  [x1e-3]")
    ax2.set_title("Nondimensional torque")
    fig.suptitle(f"{report['joint']}: friction torque vs preload", fontweight="bold")
    return _save(fig, path)


def _round_levels(lo: float, hi: float) -> np.ndarray:
    """Round 1-2-5 values spanning [lo, hi] (at least two decades' worth of steps, never empty)."""
    lo, hi = max(lo, 1e-12), max(hi, lo * 1.0001)
    out = []
    for e in range(int(np.floor(np.log10(lo))) - 1, int(np.ceil(np.log10(hi))) + 1):
        for m in (1, 2, 5):
            v = m * 10.0 ** e
            if lo <= v <= hi:
                out.append(v)
    return np.array(out) if len(out) >= 2 else np.geomspace(lo, hi, 6)


def plot_map(report: dict[str, Any], path) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9.2, 5.8))
    draw_map(fig, ax, report)
    ax.legend(loc="lower right", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    declutter(fig, ax)
    return _save(fig, path, layout=False)


def draw_map(fig, ax, report: dict[str, Any]) -> None:
    """The torque map on ``ax``: filled contours, round labelled contours, the ridge, the nominal, hatched flags."""
    from matplotlib.colors import LogNorm
    beta = np.asarray(report["contact_angle_deg"], dtype=float)
    load = np.asarray(report["axial_preload_N"], dtype=float)
    t = np.asarray(report["torque_Nm"], dtype=float) / NM_PER_OZIN
    tmin, tmax = float(np.nanmin(t)), float(np.nanmax(t))
    fill = np.geomspace(max(tmin, 1e-12), tmax, 24)
    cs = ax.contourf(beta, load, t, levels=fill, norm=LogNorm(vmin=fill[0], vmax=fill[-1]), cmap="viridis")
    ticks = _round_levels(tmin, tmax)
    lines = ax.contour(beta, load, t, levels=ticks, colors="white", linewidths=0.7, alpha=0.9)
    _labels(ax).extend(ax.clabel(lines, fmt=lambda v: f"{v:g} oz-in", fontsize=7, inline=True))
    cb = fig.colorbar(cs, ax=ax, ticks=ticks)
    cb.ax.set_yticklabels([f"{v:g} oz-in = {v * NM_PER_OZIN * 1e3:.3g} mN*m" for v in ticks], fontsize=7)
    cb.ax.minorticks_off()
    cb.set_label("friction torque T (white contours: the same round values)")
    ridge = np.asarray(report["optimum_angle_deg"], dtype=float)
    ax.plot(ridge, load, "r-", lw=2.2, label="nondimensional optimum (min T/(n_b P r_b)) at each preload")
    nb, nf = report["nominal_contact_angle_deg"], report["nominal_axial_preload_N"]
    ax.plot(nb, nf, "w*", ms=14, mec="k", label=f"nominal design ({nb:g} deg, {nf:g} N)")
    flags = np.asarray(report.get("flags", np.zeros_like(t)), dtype=int)
    bits = report.get("flag_bits") or {}
    sat = bits.get("saturated_spin", 0)
    marks = [("saturated_spin", "xx", "cross-hatched", SATURATED_LABEL),
             (None, "///", "hatched", "another assumption is stretched (see the warnings)")]
    for code, hatch, word, text in marks:
        region = (flags & sat) > 0 if code else (flags & ~sat) > 0
        if np.any(region):
            ax.contourf(beta, load, region.astype(float), levels=[0.5, 1.5], colors="none", hatches=[hatch])
            ax.fill_between([], [], facecolor="none", hatch=hatch, edgecolor="k", label=f"{word}: {text}")
    ax.set_xlabel("contact angle beta [deg]")
    ax.set_ylabel("axial preload F_a [N]")
    ax.set_title(f"{report['joint']}: friction torque over contact angle and preload", fontweight="bold")


def _varying(columns: dict) -> list[str]:
    """The numeric columns that vary (label columns, text, are not plotted against)."""
    return [c for c, v in columns.items()
            if np.asarray(v).dtype.kind in "biuf" and np.unique(np.asarray(v, dtype=float)).size > 1]


def plot_compare(report: dict[str, Any], path) -> Path:
    from ..fitting.diagnose import column_label
    plt = _plt()
    rows = report["rows"]
    cols = _varying({c: rows[c] for c in rows if c not in _ROW_KEYS})[:4]
    ncols = 1 + max(len(cols), 1)
    fig, axes = plt.subplots(1, ncols, figsize=(4.2 * ncols, 4.2), squeeze=False)
    axes = axes[0]
    meas = np.asarray(rows["measured_Nm"]) * 1e3
    pred = np.asarray(rows["predicted_Nm"]) * 1e3
    sigma = np.asarray(rows["sigma_Nm"]) * 1e3
    out = np.asarray(rows["outlier"], dtype=bool)
    ax = axes[0]
    ax.errorbar(pred, meas, yerr=sigma, fmt="o", ms=4, alpha=0.8, label="rows, +/-1 sd (see below)")
    if out.any():
        ax.plot(pred[out], meas[out], "rx", ms=9, mew=2, label="outlier rows")
    lo, hi = min(meas.min(), pred.min()), max(meas.max(), pred.max())
    ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="measured = predicted")
    b = report.get("band_Nm")
    if b and b.get("evaluable", True) and b["low_ratio"] is not None:
        # an unbounded top is drawn to the top of the axes and labelled so
        top = b["high_ratio"] if b["high_ratio"] is not None else 1e3
        ax.fill_between([lo, hi], [lo * b["low_ratio"], hi * b["low_ratio"]], [lo * top, hi * top],
                        color="C1", alpha=0.15, label="[uncertainty] band (worst case"
                        + (", unbounded above)" if b["high_ratio"] is None else ")"))
        if b["high_ratio"] is None:  # keep the data in view, not the drawn-out band
            ax.set_ylim(min(meas.min(), lo * b["low_ratio"]) * 0.9, max(meas.max(), pred.max()) * 1.15)
    ax.set_xlabel("predicted torque [mN*m]")
    ax.set_ylabel("measured torque [mN*m]")
    if lo > 0 and hi / lo > 20:  # log axes only for positive torques (a trace's are signed)
        ax.set_xscale("log")
        ax.set_yscale("log")
    m = report["metrics"]
    ax.set_title(f"RMSE {m['rmse_Nm']:.3g} N*m" + (f", bias {m['bias_pct']:+.2g} %" if m["bias_pct"] is not None else ""))
    ax.legend(fontsize=6.5, loc="upper left")
    resid, rlabel = _residuals(report["error_model"], rows["measured_Nm"], rows["predicted_Nm"], rows["sigma_Nm"])
    sig = [f for f in report["structure"]["findings"] if f["significant"]]
    found = {f["columns"][0] for f in sig if len(f["columns"]) == 1}  # a trend along this column itself
    joint = {c for f in sig if len(f["columns"]) > 1 for c in f["columns"]} - found  # only jointly with another
    for ax, col in zip(axes[1:], cols):
        x = np.asarray(rows[col], dtype=float)
        ax.plot(x, resid, "o", ms=4, alpha=0.8)
        if out.any():
            ax.plot(x[out], resid[out], "rx", ms=9, mew=2)
        ax.axhline(0, color="k", lw=1)
        ax.set_title(f"vs {col}" + (" (structure found)" if col in found else
                                     " (structure only jointly with another column)" if col in joint else ""),
                     color="C3" if col in found or col in joint else "k", fontsize=9)
        ax.set_xlabel(column_label(col))
        ax.set_ylabel(rlabel)
    if not cols:
        axes[1].axis("off")
        axes[1].text(0.5, 0.5, "no input or condition column varies:\nno residual trends to show",
                     ha="center", va="center", transform=axes[1].transAxes)
    a = report["agreement"]
    head = {"within_noise": "agrees within noise", "disagrees": "does not agree within noise",
            "noise_unknown": "noise unknown", "scale_mismatch": "check units", "untested": "fit untested",
            "not_detected": "no misfit detected (weak test)"}[a["kind"]]
    fig.suptitle(f"{report['joint']}: model vs measurements: {head}", fontweight="bold")
    fig.text(0.01, 0.005, f"error bars: {report['sigma_label']}; noise floor: {report['noise']['source']}",
             fontsize=7, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _save(fig, path, layout=False)


_ROW_KEYS = ("line", "measured_Nm", "predicted_Nm", "error_Nm", "error_pct", "sigma_Nm", "z", "outlier",
             "predicted_before_Nm", "last_line", "samples", "stroke")  # the last three: a trace's bins


def plot_fit(report: dict[str, Any], path) -> Path:
    from ..fitting.diagnose import column_label
    plt = _plt()
    rows = report["rows"]
    x_name = report["x_column"]
    x = (np.asarray(rows[x_name], dtype=float) if x_name
         else np.arange(1, len(rows["measured_Nm"]) + 1, dtype=float))
    order = np.argsort(x, kind="stable")
    meas = np.asarray(rows["measured_Nm"])[order] * 1e3
    before = np.asarray(rows["predicted_before_Nm"])[order] * 1e3
    after = np.asarray(rows["predicted_Nm"])[order] * 1e3
    xs = x[order]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    ax1.plot(xs, meas, "ko", ms=4, label="measured")
    ax1.plot(xs, before, "C0.", ms=5, label=f"model before (RMSE {report['rmse_before_Nm']:.3g} N*m)")
    ax1.plot(xs, after, "C3.", ms=5, label=f"model after: {' + '.join(report['with'])} (RMSE {report['rmse_after_Nm']:.3g} N*m)")
    ax1.set_ylabel("torque [mN*m]")
    ax1.legend(fontsize=8)
    sig = np.asarray(rows["sigma_Nm"])[order]
    # _residuals takes N*m (its absolute branch converts to mN*m itself)
    r_before, rlabel = _residuals(report["error_model"], meas / 1e3, before / 1e3, sig)
    r_after, _ = _residuals(report["error_model"], meas / 1e3, after / 1e3, sig)
    span_after = float(np.nanmax(np.abs(r_after))) if np.any(np.isfinite(r_after)) else 0.0
    span_before = float(np.nanmax(np.abs(r_before))) if np.any(np.isfinite(r_before)) else 0.0
    clip = None
    if span_before > 10.0 * max(span_after, 1e-300):  # "before" would flatten "after" and the noise band to a line
        clip = 4.0 * span_after
        cut = np.abs(r_before) > clip
        ax2.plot(xs[~cut], r_before[~cut], "C0o", ms=3, label=f"before (points beyond +/-{clip:.3g} drawn at the edge)")
        ax2.plot(xs[cut], np.clip(r_before[cut], -clip, clip), "C0^", ms=4, alpha=0.6)
        ax2.set_ylim(-1.1 * clip, 1.1 * clip)
    else:
        ax2.plot(xs, r_before, "C0o", ms=3, label="before")
    ax2.plot(xs, r_after, "C3o", ms=3, label="after")
    ax2.axhline(0, color="k", lw=1)
    if report["noise"]["source"] != "none":
        band, _ = _residuals(report["error_model"], meas / 1e3, meas / 1e3 + sig, sig)
        ax2.fill_between(xs, -np.abs(band), np.abs(band), color="0.5", alpha=0.15, step="mid",
                         label=f"noise floor, {report['sigma_label']}")
    ax2.set_ylabel(rlabel)
    ax2.set_xlabel(column_label(x_name) if x_name else "data row")
    pos = xs[np.isfinite(xs) & (xs > 0)]
    if x_name and pos.size and np.all(xs[np.isfinite(xs)] >= 0) and pos.max() / pos.min() > 300:
        # e.g. rotation since a reversal: the pre-rolling lives in the first 1 % of the axis
        ax2.set_xscale("symlog", linthresh=float(max(np.percentile(pos, 5), 1e-4 * pos.max())))
        ax2.set_xlabel((column_label(x_name)) + " (log scale above the smallest values)")
    if not x_name:
        ax2.set_xlim(0.5, xs.size + 0.5)
        if xs.size <= 20:
            ax2.set_xticks(np.arange(1, xs.size + 1))
    ax2.legend(fontsize=7)
    fa = report["fitness_after"]
    tail = ("noise unknown" if report["noise"]["source"] == "none" else
            "no misfit detected (weak test)" if fa["passes"] and fa.get("weak") else
            "reaches the noise" if fa["passes"] else "does not reach the noise" if fa["passes"] is False
            else "fit untested")
    fig.suptitle(f"{report['joint']}: fit of {', '.join(report['with'])}: {tail}", fontweight="bold")
    return _save(fig, path)


def plot_diagnose(report: dict[str, Any], path) -> Path:
    plt = _plt()
    cands = report["candidates"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 1.2 + 0.42 * max(len(cands), 3)))
    names = [c["effect"] for c in cands][::-1]
    gain = [-c["bic_vs_none"] for c in cands][::-1]
    rmse = [c["rmse_Nm"] * 1e3 for c in cands][::-1]
    v = report["verdict"]
    named = {v["effect"], *v.get("confounded_with", []), *v.get("also", [])} if v["effect"] else set()
    colors = ["C3" if n in named else "C0" for n in names]
    ax1.barh(names, gain, color=colors)
    ax1.axvline(6, color="k", ls=":", lw=1)
    ax1.axvline(0, color="k", lw=0.8)
    ax1.text(6, len(names) - 0.4, " 6 = strong", fontsize=7, va="bottom")
    top = max([g for g in gain if np.isfinite(g)] + [12.0])
    left = -2.0 * top
    ax1.set_xlim(right=1.1 * top)  # room for the "6 = strong" label
    if min((g for g in gain if np.isfinite(g)), default=0.0) < left:
        # a model-form candidate 10^4 worse would squash the leaders' bars to nothing: cut the axis there and
        # print the value of every bar that runs past it
        ax1.set_xlim(left=left)
        for i, g in enumerate(gain):
            if np.isfinite(g) and g < left:
                ax1.text(left, i, f" {g:.0f} \u2190", va="center", ha="left", fontsize=8, color="w",
                         fontweight="bold")
        ax1.set_xlabel("BIC improvement over adding nothing (higher = better; axis cut on the left)")
    else:
        ax1.set_xlabel("BIC improvement over adding nothing (higher = better)")
    ax2.barh(names, rmse, color=colors)
    ax2.axvline(report["baseline_rmse_Nm"] * 1e3, color="k", ls="--", lw=1, label="no effect added")
    ax2.set_xlabel("RMSE after fitting the candidate [mN*m]")
    ax2.legend(fontsize=8)
    import textwrap
    fig.suptitle(textwrap.fill(f"{report['joint']}: which effect is missing? {v['headline']}", 100),
                 fontweight="bold")
    if v.get("also"):  # the bars score each candidate alone; the second effect was chosen on top of the first
        fig.text(0.01, 0.01, textwrap.fill(
            f"Bars: each candidate alone. {', '.join(v['also'])} is named as the second effect because, fitted "
            f"together with {v['effect']}, it improves the BIC by a further {v.get('also_bic_gain', float('nan')):.1f} "
            f"and the pair reaches the noise.", 170), fontsize=8, color="0.25", va="bottom")
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        return _save(fig, path, layout=False)
    return _save(fig, path)
