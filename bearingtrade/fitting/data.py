"""The measurement record that compare, fit and diagnose work on (read by :mod:`bearingtrade.io.measurements`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class Measurements:
    path: Path
    torque_Nm: np.ndarray
    measured_column: str
    sigma_Nm: np.ndarray | None
    overrides: dict[str, np.ndarray] = field(default_factory=dict)
    conditions: dict[str, np.ndarray] = field(default_factory=dict)
    labels: dict[str, list[str]] = field(default_factory=dict)
    lines: list[int] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: the uncertainty column the data gave (None: none)
    sigma_column: str | None = None
    #: measured breakaway angles [deg] and the largest gravity torque r_cg m_j g [N*m] per row
    #: (breakaway data only: the angle error model and Eq. 41 propagation need them)
    angle_deg: np.ndarray | None = None
    gravity_capacity_Nm: np.ndarray | None = None
    #: the rig trace these rows come from (:class:`bearingtrade.io.traces.Trace`), or None for a table
    trace: Any = None
    #: how each header with a unit was read: header, model column, unit, factor (empty: none had a unit)
    columns_read: list[dict] = field(default_factory=list)
    #: the user's choices about rows (CLI options): lines to leave out, with the reason said for each
    #: (``--exclude``); leave out blocks that repeat an earlier block (``--drop-repeated-blocks``); the
    #: gauge's reading step [N*m] (``--resolution``, over ``[measurement] resolution_Nm``); condition
    #: columns grouped within a tolerance when replicates are found (``--replicate-tol``)
    exclude: dict[int, str] = field(default_factory=dict)
    drop_repeated_blocks: bool = False
    resolution_Nm: float | None = None
    replicate_tol: dict[str, float] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.torque_Nm.size)

    def columns(self) -> dict[str, np.ndarray]:
        """Every input override and condition column (what diagnostics look at)."""
        return {**self.overrides, **self.conditions}
