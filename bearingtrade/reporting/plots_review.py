"""The one figure of the review report that no single command draws: the torque and its breakdown."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..units import NM_PER_OZIN
from .plots import _plt, _save


def plot_breakdown(report: dict[str, Any], path) -> Path:
    """Horizontal bars of the torque report's components (Eq. 35, plus effects) and the total, in mN*m."""
    plt = _plt()
    comps = dict(report["components_Nm"])
    names = list(comps) + ["total"]
    values = np.array(list(comps.values()) + [report["torque_Nm"]], dtype=float) * 1e3
    fig, ax = plt.subplots(figsize=(8, 0.5 + 0.42 * len(names)))
    colors = [f"C{i}" for i in range(len(comps))] + ["k"]
    y = np.arange(len(names))[::-1]
    ax.barh(y, values, color=colors, alpha=0.75)
    top = float(np.nanmax(np.abs(values))) if values.size else 1.0
    for yi, v, k in zip(y, values, names):
        share = "" if k == "total" else f"  ({100 * report['components_share'][k]:.1f} %)"
        ax.text(max(v, 0) + 0.01 * top, yi, f"{v:.4g} mN*m{share}", va="center", fontsize=8)
    ax.set_yticks(y, names)
    ax.set_xlim(min(0.0, float(np.nanmin(values)) * 1.1), top * 1.45)
    ax.set_xlabel("torque [mN*m]")
    sec = ax.secondary_xaxis("top", functions=(lambda t: t * 1e-3 / NM_PER_OZIN, lambda o: o * NM_PER_OZIN * 1e3))
    sec.set_xlabel("torque [oz-in]", fontsize=8)
    ax.grid(axis="y", visible=False)
    ax.set_title(f"{report['joint']}: friction torque {report['torque_Nm']:.4g} N*m "
                 f"({report['torque_ozin']:.4g} oz-in)", fontweight="bold", fontsize=9)
    return _save(fig, path)
