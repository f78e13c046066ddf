"""The design map: the torque map with contact-stress and stiffness contours and the infeasible region.

matplotlib is imported only through :mod:`bearingtrade.reporting.plots` (headless Agg), and the
figure is written by :func:`bearingtrade.io.outputs.save_figure` in the format of the suffix.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..io.outputs import save_figure
from .plots import _labels, _plt, _round_levels, declutter, draw_map


def _spots(cs, x=None, y=None) -> list[tuple[float, float]]:
    """One label position per contour level: the point of its longest piece nearest to the line x or y.

    The torque's labels sit where matplotlib puts them (mostly at the left, where the contours
    crowd); the design contours are labelled away from there, p0 at a fixed angle, the stiffness at
    a fixed preload, so the three sets of labels do not pile up. They are drawn over their lines
    (not inline), so a label that :func:`declutter` hides leaves no gap.
    """
    out = []
    for segs in cs.allsegs:
        pieces = [sg for sg in segs if len(sg) > 2]
        if not pieces:
            continue
        seg = max(pieces, key=len)
        i = int(np.argmin(np.abs(seg[:, 0] - x))) if x is not None else int(np.argmin(np.abs(seg[:, 1] - y)))
        if not 0 < i < len(seg) - 1:  # the line leaves the map before it: label it half-way along
            i = len(seg) // 2
        out.append((float(seg[i, 0]), float(seg[i, 1])))
    return out


def _boxed(texts):
    """Contour labels drawn over their line: a dark box keeps them readable."""
    for t in texts:
        t.set_bbox({"facecolor": "0.1", "alpha": 0.55, "edgecolor": "none", "pad": 0.6})
    return texts


def _nice_levels(lo: float, hi: float, n: int = 6) -> np.ndarray:
    """About ``n`` round values between ``lo`` and ``hi`` (linear)."""
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
        return np.array([])
    raw = (hi - lo) / n
    mag = 10 ** np.floor(np.log10(raw))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=10 * mag)
    return np.arange(np.ceil(lo / step) * step, hi, step)


def plot_design_map(report: dict[str, Any], path) -> Path:
    """The ``map`` figure with the design: p0 (exact Hertz, GPa) and pair axial stiffness (N/um) contours,
    the infeasible region shaded when the joint has ``[limits]``, and the feasible ridge."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9.6, 7.0))
    draw_map(fig, ax, report)
    beta = np.asarray(report["contact_angle_deg"], dtype=float)
    load = np.asarray(report["axial_preload_N"], dtype=float)
    p0 = np.maximum(np.asarray(report["peak_pressure_inner_Pa"], dtype=float),
                    np.asarray(report["peak_pressure_outer_Pa"], dtype=float)) / 1e9
    k = np.asarray(report["axial_stiffness_N_per_m"], dtype=float) / 1e6
    def contours(values, levels, color, style, fmt, label, **where):
        if not levels.size:
            return
        cs = ax.contour(beta, load, values, levels=levels, colors=color, linewidths=1.1, linestyles=style)
        _labels(ax).extend(_boxed(ax.clabel(cs, fmt=fmt, fontsize=7, inline=False,
                                            manual=_spots(cs, **where) or False)))
        ax.plot([], [], style, color=color, label=label)
    contours(p0, _nice_levels(float(np.nanmin(p0)), float(np.nanmax(p0))), "orange", "--",
             lambda v: f"p0 {v:g} GPa", "peak contact pressure p0, exact Hertz [GPa]",
             x=float(beta.min() + 0.8 * np.ptp(beta)))
    contours(k, _round_levels(max(float(np.nanmin(k)), 1e-9), float(np.nanmax(k))), "cyan", ":",
             lambda v: f"{v:g} N/um", "axial stiffness of the pair [N/um]", y=float(load.min() + 0.88 * np.ptp(load)))
    title = f"{report['joint']}: torque map with contact stress and stiffness"
    if "feasible" in report:
        feas = np.asarray(report["feasible"], dtype=float)
        if np.any(feas < 0.5):
            ax.contourf(beta, load, feas, levels=[-0.5, 0.5], colors=["white"], alpha=0.6)
            ax.contour(beta, load, feas, levels=[0.5], colors="k", linewidths=1.6)
            failing = sorted(k[len("margin_"):] for k in report if k.startswith("margin_")
                             and np.any(np.asarray(report[k], dtype=float) < 0))
            ax.fill_between([], [], color="white", alpha=0.6, edgecolor="k",
                            label="faded: violates [limits]; black line: the feasible edge")
            fig.text(0.5, 0.035, "limits failed somewhere on the map: " + ", ".join(failing), fontsize=7,
                     ha="center", color="0.2")
            # each limit's own edge (margin = 0), so the binding one can be seen, not only the feasible boundary
            styles = ["-", "--", "-.", ":"]
            for i, name in enumerate(failing):
                mg = np.asarray(report[f"margin_{name}"], dtype=float)
                if np.nanmin(mg) < 0 < np.nanmax(mg):
                    ax.contour(beta, load, mg, levels=[0.0], colors=[f"C{(i + 4) % 10}"], linewidths=1.2,
                               linestyles=styles[i % len(styles)])
                    ax.plot([], [], styles[i % len(styles)], color=f"C{(i + 4) % 10}", label=f"edge of {name}")
        ridge = np.asarray(report["constrained_optimum_angle_deg"], dtype=float)
        free_ridge = np.asarray(report["optimum_angle_deg"], dtype=float)
        # drawn (and listed) only where it leaves the free ridge: elsewhere it would hide under the red line
        apart = ~np.isclose(ridge, free_ridge, rtol=0, atol=1e-6, equal_nan=True)
        if np.any(apart & np.isfinite(ridge)):
            shown = np.where(apart | np.roll(apart, 1) | np.roll(apart, -1), ridge, np.nan)
            ax.plot(shown, load, "m-", lw=2.0, label="feasible min of T/(n_b P r_b) (where off the red line)")
        title += "; faded: violates [limits]"
        best = report.get("least_torque_optimum")
        if best and best.get("contact_angle_deg") is not None:
            active = ", ".join(best["active_constraints"]) or "none"
            ax.plot(best["contact_angle_deg"], best["axial_preload_N"], "D", color="magenta", mec="k", ms=9,
                    label=f"least torque meeting [limits]: {best['contact_angle_deg']:.2f} deg, "
                          f"{best['axial_preload_N']:.4g} N\n(active: {active})")
    if report.get("contact_angle") == "free":
        ax.set_xlabel("free (unloaded) contact angle beta_f [deg]")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, fontsize=7, framealpha=0.9)
    ax.set_title(title, fontweight="bold", fontsize=9)
    fig.text(0.01, 0.005, "contact stress and stiffness: exact Hertz, rigid rings, whatever [model] hertz the friction "
             "uses", fontsize=7, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    declutter(fig, ax)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)
