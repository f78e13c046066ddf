"""The joint record: a frozen, validated description of one bearing joint and how to model it.

A :class:`Joint` holds no TOML and no file handling: :mod:`bearingtrade.io.config` turns TOML
into a Joint and back. It is immutable; changing it (a fit, an optimum angle) gives a new one::

    fitted = joint.replace(effects=result.settings)
    other = joint.with_inputs(contact_angle_deg=20.0)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from ..effects import Effect, EffectSetting
from ..errors import PluginError
from ..spec import TABLE1, TABLE1_NAME
from .evaluate import evaluate, negative_total_error


@dataclass(frozen=True)
class DeclaredNoise:
    """A declared measurement uncertainty (1 standard deviation), the noise floor of a test rig.

    ``absolute_Nm`` and ``relative`` combine as ``sigma^2 = absolute^2 + (relative * T)^2``;
    ``angle_deg`` applies to breakaway-angle data and is propagated through Eq. 41,
    ``sigma_T = r_cg m_j g cos(theta) sigma_theta``.
    """

    absolute_Nm: float = 0.0
    relative: float = 0.0
    angle_deg: float = 0.0
    origin: str = ""
    #: the torque gauge's reading step [N*m] (0: not declared); its rounding, step/sqrt(12), joins the floor
    resolution_Nm: float = 0.0

    @property
    def empty(self) -> bool:
        return self.absolute_Nm == 0 and self.relative == 0 and self.angle_deg == 0

    def text(self) -> str:
        """The declaration in words, e.g. ``2 % of reading + 1e-05 N*m``."""
        parts = []
        if self.relative:
            parts.append(f"{100 * self.relative:g} % of reading")
        if self.absolute_Nm:
            parts.append(f"{self.absolute_Nm:.3g} N*m")
        if self.angle_deg:
            parts.append(f"{self.angle_deg:g} deg of breakaway angle")
        return " + ".join(parts) or "none"

    def as_table(self) -> dict[str, float]:
        """The ``[measurement]`` keys that reproduce this declaration."""
        out: dict[str, float] = {}
        if self.absolute_Nm:
            out["torque_sigma_Nm"] = self.absolute_Nm
        if self.relative:
            out["torque_sigma_pct"] = 100 * self.relative
        if self.angle_deg:
            out["breakaway_sigma_deg"] = self.angle_deg
        if self.resolution_Nm:
            out["resolution_Nm"] = self.resolution_Nm
        return out


def _frozen_map(value) -> Mapping:
    return MappingProxyType(dict(value or {}))


@dataclass(frozen=True)
class Joint:
    """A validated joint: model inputs (SI, angle in deg), model variants, effects and metadata.

    Mapping fields are read-only views and sequences are tuples, so a Joint cannot be changed
    in place; use :meth:`replace` or :meth:`with_inputs`.
    """

    name: str = TABLE1_NAME
    inputs: Mapping[str, float] = field(default_factory=lambda: dict(TABLE1))
    kinematics: str = "cage"
    hertz: str = "circular"
    effects: tuple[EffectSetting, ...] = ()
    conditions: Mapping[str, float] = field(default_factory=dict)
    #: what is uncertain: {key: Distribution} for inputs, "effect.param" and condition ranges, and the
    #: correlated fitted parameters as one CorrelatedNormal under "fit" (bearingtrade.studies.distributions)
    uncertainty: Mapping[str, Any] = field(default_factory=dict)
    measurement: DeclaredNoise | None = None
    plugin_files: tuple[Path, ...] = ()
    registry: Mapping[str, Effect] = field(default_factory=dict)
    path: Path | None = None
    defaulted: frozenset[str] = frozenset()
    #: the ``--set KEY=VALUE`` overrides applied on top of the file, as given
    overrides: tuple[str, ...] = ()
    #: the model inputs that an override set
    overridden: frozenset[str] = frozenset()
    #: the ``[fit]`` record of the last ``fit --write``: data, date, parameters, values, stderr, covariance
    fit_record: Mapping[str, Any] | None = None
    #: the ``[drive]`` table of the mechanism, for the torque margin (plain data, validated at load)
    drive: Mapping[str, Any] | None = None
    #: ``[model] contact_angle``: "nominal" (the TOML angle is the operating angle) or "free" (unloaded)
    contact_angle: str = "nominal"
    #: ``[bearing] arrangement`` of the pair: "DB" (back-to-back) or "DF" (face-to-face)
    arrangement: str = "DB"
    #: ``[material] grade`` of the bearing steel (NASA-STD-5017B Table 3), or None
    grade: str | None = None
    #: ``[limits]``: the design limits (:class:`bearingtrade.model.design.Limits`), or None
    limits: Any = None
    #: ``[friction] lubrication``: "dry", "solid", "oil" or "grease" (judges a fitted friction coefficient), or None
    lubrication: str | None = None

    def __post_init__(self):
        for name in ("inputs", "conditions", "uncertainty", "registry"):
            object.__setattr__(self, name, _frozen_map(getattr(self, name)))
        object.__setattr__(self, "effects", tuple(self.effects))
        object.__setattr__(self, "plugin_files", tuple(self.plugin_files))
        object.__setattr__(self, "defaulted", frozenset(self.defaulted))
        object.__setattr__(self, "overrides", tuple(self.overrides))
        object.__setattr__(self, "overridden", frozenset(self.overridden))

    @property
    def model_options(self) -> dict[str, str]:
        """The ``[model]`` variants, as keyword arguments of :func:`bearingtrade.model.evaluate`."""
        return {"kinematics": self.kinematics, "hertz": self.hertz, "contact_angle": self.contact_angle}

    @property
    def label(self) -> str:
        return str(self.path) if self.path else "Table 1 (built-in default)"

    def identity(self) -> dict[str, Any]:
        """Which joint a result belongs to, for JSON and the comment lines that open a CSV.

        ``name``, ``file`` (None for the built-in Table 1), ``sha256`` of the file's bytes as read now
        (None without a file, or if it is gone), the command-line ``overrides`` and the bearingtrade
        ``version`` that computed the result: enough to trace a number back to its input.
        """
        from ..version import __version__
        digest = None
        if self.path is not None:
            try:
                import hashlib
                digest = hashlib.sha256(Path(self.path).read_bytes()).hexdigest()
            except OSError:
                digest = None
        return {"name": self.name, "file": str(self.path) if self.path else None, "sha256": digest,
                "overrides": list(self.overrides), "version": __version__}

    def replace(self, **changes) -> "Joint":
        """A new joint with some fields changed (the joint itself never changes).

        Parameters
        ----------
        **changes
            Field names and their new values.
        """
        return dataclasses.replace(self, **changes)

    def with_inputs(self, **changes: float) -> "Joint":
        """A new joint with some model inputs replaced.

        Parameters
        ----------
        **changes
            Input names and values, in the unit each name carries ([N], [deg], [m] ...).
        """
        return dataclasses.replace(self, inputs=dict(self.inputs, **changes))

    def evaluate(self, inputs: Mapping | None = None, conditions: Mapping | None = None, effects=None):
        """Evaluate the model for this joint, optionally with some inputs or conditions replaced.

        Parameters
        ----------
        inputs : mapping, optional
            Inputs to replace, scalars or arrays in the unit each name carries ([N], [deg], [m] ...).
        conditions : mapping, optional
            Conditions to replace ([deg/s], [degC], [deg] ...).
        effects : sequence of EffectSetting, optional
            Effects to use instead of the joint's own.

        Returns
        -------
        Evaluation
            See :func:`bearingtrade.model.evaluate`; ``[model]`` options, effects and ``[conditions]``
            apply.
        """
        merged = dict(self.inputs)
        merged.update(inputs or {})
        conds = dict(self.conditions)
        conds.update(conditions or {})
        ev = evaluate(merged, **self.model_options, effects=self.effects if effects is None else effects,
                      conditions=conds)
        negative = negative_total_error(ev)
        if negative is not None:
            raise PluginError(negative)
        return ev
