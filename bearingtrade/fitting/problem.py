"""A joint, a measurement set, an error model and a noise floor: predicts, weighs and scores.

Error models (the *shape* of the noise across rows; stated in every report):

``sigma``
    each row's sigma is known: a sigma column, or a declared ``[measurement]`` / ``--sigma``.
``relative``
    (default for torques without sigma) noise proportional to the torque, as for transducers
    specified in % of reading; the weight of a row is the mean reading of its setting.
``angle``
    (default for breakaway angles without sigma) the *angle* scatter is common to the rows, so
    the torque scatter is ``r_cg m_j g cos(theta) sigma_theta`` (Eq. 41 differentiated).
``absolute``
    the same noise in N*m on every row.
``stroke``
    (default for rig traces) each stroke's measured torque noise; see
    :mod:`~bearingtrade.fitting.trace_problem`, where a trace is reduced to bin means.

The *level* of the noise comes from the :class:`~bearingtrade.fitting.noise.NoiseFloor`:
known with ``sigma``; otherwise from replicates when the data repeat a setting; otherwise
unknown. Rows that repeat an earlier row exactly (same setting and same reading) are counted
once and listed: they are most likely copied entries, not independent readings.

Residual sign, everywhere: ``error = predicted - measured``. Internally the weighted residual
``w = (measured - predicted) / scale`` is what least squares minimises.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..effects import CONDITIONS, EffectSetting, condition_values
from ..errors import DataError
from ..mechanics.friction import breakaway_torque_sigma
from ..model import DeclaredNoise, evaluate
from ..spec import implausible_warnings, present_keys
from . import noise as noise_mod
from .noise import NoiseFloor

ERROR_MODELS = ("auto", "sigma", "relative", "absolute", "angle", "stroke")
#: Relative residual floor: below it, fits are "exact" (1 ppm).
RESIDUAL_FLOOR = 1e-6


def fallback_notes(effects, conditions, source: str) -> list[str]:
    """A note for each condition a switched-on effect needs that ``source`` ("the data do") does not give."""
    _, fallback = condition_values(effects, conditions)
    notes = []
    for need in fallback:
        users = [s.name for s in effects if need in s.effect.needs]
        notes.append(f"effect {users[0]!r} needs condition {need!r}, which {source} not give: "
                     f"using its neutral value {CONDITIONS[need].neutral:g}")
    return notes


class Predicted:
    """A kept prediction: only ``torque_Nm`` (what compare, diagnose and fit read of a prediction)."""

    __slots__ = ("torque_Nm",)

    def __init__(self, torque_Nm: np.ndarray):
        self.torque_Nm = torque_Nm


class Problem:
    """Everything compare, fit and diagnose need about one data set against one joint.

    Parameters
    ----------
    joint : the joint (its model options, effects and ``[measurement]`` declaration)
    data : the measurements (:class:`bearingtrade.measurements.Measurements`)
    error_model : one of :data:`ERROR_MODELS`
    declared : a declared measurement uncertainty (``--sigma``); default: the joint's ``[measurement]``
    keep : optional boolean mask over the data rows (robust fits rank on the inliers)
    """

    #: the rig trace the rows come from (a :class:`~bearingtrade.fitting.trace_problem.TraceProblem`), else None
    trace = None
    #: rows whose torque is steady (all of a table's): the [uncertainty] band's ratios use them
    steady_rows = None
    #: text label columns by name (a table's; a trace has none)
    labels: dict = {}

    def __new__(cls, joint=None, data=None, *args, **kwargs):
        # a trace is reduced to bin means and compared along its path: the same calls, another problem
        if cls is Problem and getattr(data, "trace", None) is not None:
            from .trace_problem import TraceProblem
            cls = TraceProblem
        return super().__new__(cls)

    def __init__(self, joint, data, error_model: str = "auto", declared: DeclaredNoise | None = None,
                 keep: np.ndarray | None = None):
        if error_model not in ERROR_MODELS:
            raise DataError(f"unknown error model {error_model!r}; choose one of {', '.join(ERROR_MODELS)}")
        declared = declared if declared is not None else getattr(joint, "measurement", None)
        if declared is not None and declared.empty:
            declared = None
        self.joint, self.data, self.declared = joint, data, declared
        self._requested_error_model = error_model
        self.breakaway = data.angle_deg is not None

        all_columns = {k: np.broadcast_to(np.asarray(v, dtype=float), (data.n,)) for k, v in data.columns().items()}
        groups_all = noise_mod.setting_groups(all_columns, data.n)
        dup = noise_mod.duplicate_rows(groups_all, np.asarray(data.torque_Nm, dtype=float))
        mask = dup < 0
        if keep is not None:
            mask &= np.asarray(keep, dtype=bool)
        self.rows = np.nonzero(mask)[0]
        #: (line, line it repeats exactly): counted once
        self.duplicates = [(data.lines[i], data.lines[dup[i]]) for i in np.nonzero(dup >= 0)[0]]
        self.excluded_lines = ([] if keep is None else
                               [data.lines[i] for i in np.nonzero(~np.asarray(keep, dtype=bool))[0]])
        self.n = int(self.rows.size)
        if self.n == 0:
            raise DataError(f"{data.path}: no rows left to analyse")
        sel = slice(None) if self.n == data.n else self.rows  # every row kept: views, no copies
        self.lines = np.asarray(data.lines)[sel]
        self.columns = {k: v[sel] for k, v in all_columns.items()}
        self.groups = (groups_all if self.n == data.n else noise_mod.setting_groups(self.columns, self.n))
        self.y = np.asarray(data.torque_Nm, dtype=float)[sel]
        # a config input (not a data column) is one number: a broadcast view, and a scalar for the model
        self.inputs = {k: (np.asarray(data.overrides[k], dtype=float)[sel] if k in data.overrides
                           else np.broadcast_to(np.asarray(joint.inputs.get(k), dtype=float), (self.n,)))
                       for k in present_keys(joint.inputs, data.overrides)}
        self._model_inputs = {k: (v if k in data.overrides else np.asarray(joint.inputs.get(k), dtype=float))
                              for k, v in self.inputs.items()}
        self._predictions: dict = {}
        self._contacts: dict = {}
        self.conditions = {k: np.broadcast_to(np.asarray(v, dtype=float), (self.n,))
                           for k, v in joint.conditions.items()}
        self.conditions.update({k: np.asarray(v, dtype=float)[sel] for k, v in data.conditions.items()})
        #: the text label columns (lot, build, operator ...), one label per row
        self.labels = {k: np.asarray(v, dtype=object)[sel] for k, v in getattr(data, "labels", {}).items()
                       if len(v) == data.n}
        for eff in getattr(joint, "registry", {}).values():  # a plug-in may read "lot=B": 1 on lot B's rows, else 0
            for need in eff.needs:
                self.add_label_indicator(need)
        #: things the user should know about how the data meet the model (printed as warnings)
        self.notes: list[str] = fallback_notes(joint.effects, self.conditions, "the data do")
        self.notes += implausible_warnings(joint.inputs)
        if self.duplicates:
            shown = ", ".join(f"{a} (= line {b})" for a, b in self.duplicates[:5])
            more = f" and {len(self.duplicates) - 5} more" if len(self.duplicates) > 5 else ""
            self.notes.append(f"{len(self.duplicates)} row(s) repeat an earlier row exactly, setting and reading: "
                              f"lines {shown}{more}. Likely duplicated entries: each is counted once")
        self._choose_error_model(error_model)

    # ------------------------------------------------------------------ error model and floor

    def _group_mean(self, values: np.ndarray) -> np.ndarray:
        m = int(self.groups.max()) + 1
        sums = np.bincount(self.groups, weights=values, minlength=m)
        counts = np.bincount(self.groups, minlength=m)
        return (sums / np.maximum(counts, 1))[self.groups]

    def _declared_sigma(self) -> np.ndarray:
        d = self.declared
        if d.angle_deg and not self.breakaway:
            raise DataError(f"{self.data.path}: a breakaway-angle uncertainty ({d.angle_deg:g} deg) was declared, "
                            f"but the data are torques; declare torque_sigma_Nm / torque_sigma_pct instead")
        var = np.full(self.n, d.absolute_Nm**2) + (d.relative * np.abs(self.y)) ** 2
        if d.angle_deg:
            cap = self.data.gravity_capacity_Nm[self.rows]
            var = var + breakaway_torque_sigma(cap, self.data.angle_deg[self.rows], d.angle_deg) ** 2
        return np.sqrt(var)

    def _choose_error_model(self, error_model: str) -> None:
        data, y = self.data, self.y
        has_column = data.sigma_Nm is not None
        if error_model == "auto":
            if has_column or self.declared is not None:
                error_model = "sigma"
            else:
                error_model = "angle" if self.breakaway else "relative"
        if error_model == "sigma" and not has_column and self.declared is None:
            raise DataError(f"{data.path}: --error-model sigma needs an uncertainty column (torque_sigma_Nm, "
                            f"torque_sigma_ozin, breakaway_sigma_deg), a [measurement] table or --sigma")
        if error_model == "stroke":
            raise DataError(f"{data.path}: the stroke error model is for rig traces (time_s and angle_deg columns); "
                            f"a table takes sigma, relative, absolute or angle")
        if error_model == "angle" and not self.breakaway:
            raise DataError(f"{data.path}: the angle error model needs breakaway_deg data")
        self.error_model = error_model
        self.known_scale = error_model == "sigma"
        if error_model == "sigma":
            if has_column:
                self.scale = np.asarray(data.sigma_Nm, dtype=float)[self.rows]
                source, origin = "sigma_column", f"the {data.sigma_column} column"
                if self.declared is not None:
                    self.notes.append(f"the data give {data.sigma_column}; the declared uncertainty "
                                      f"({self.declared.text()}) is not used")
            else:
                self.scale = self._declared_sigma()
                source, origin = "declared", f"declared {self.declared.text()} ({self.declared.origin or 'declared'})"
        elif error_model == "relative":
            if np.any(y <= 0):
                raise DataError(f"{data.path}: the relative error model needs positive torques; "
                                f"use --error-model absolute")
            self.scale = self._group_mean(np.abs(y))
        elif error_model == "angle":
            cos = np.maximum(np.cos(np.deg2rad(self._group_mean(data.angle_deg[self.rows]))),
                             noise_mod.MIN_COS_BREAKAWAY)
            self.scale = data.gravity_capacity_Nm[self.rows] * cos * (math.pi / 180.0)  # N*m per deg of scatter
        else:
            self.scale = np.ones_like(y)
        if np.any(self.scale <= 0) or not np.all(np.isfinite(self.scale)):
            raise DataError(f"{data.path}: the {error_model} error model gives a zero or non-finite noise scale")

        # replicate pure error, in the weighted units (scale constant within a group for all but
        # per-reading sigmas, where the group's mean sigma is used)
        wscale = self.scale if error_model != "sigma" else self._group_mean(self.scale)
        pe = noise_mod.pure_error(y / wscale, self.groups)
        pure = pe if pe.dof >= 1 and pe.ss > 0 else None
        findings: list[str] = []
        if self.known_scale:
            rel = float(np.sqrt(np.mean((self.scale / np.abs(np.where(y != 0, y, np.nan))) ** 2)))
            level = {"rms_Nm": float(np.sqrt(np.mean(self.scale**2)))}
            if math.isfinite(rel):
                level["rms_pct"] = 100 * rel
            text = f"{origin}: rms {level['rms_Nm']:.3g} N*m" + (f" ({level['rms_pct']:.3g} % of reading)"
                                                                 if "rms_pct" in level else "")
            if pure is not None:
                f = noise_mod.check_declared_against_replicates(pure)
                if f:
                    findings.append(f)
                text += f"; {pure.dof} replicate degrees of freedom also present"
            self.floor = NoiseFloor(source, text, True, pure, level, tuple(findings))
        elif pure is not None:
            s_pe = math.sqrt(pure.variance)
            sig = self.scale * s_pe
            level = {"rms_Nm": float(np.sqrt(np.mean(sig**2)))}
            unit = {"relative": "% of reading", "angle": "deg of breakaway angle", "absolute": "N*m"}[error_model]
            shown = {"relative": 100 * s_pe, "angle": s_pe, "absolute": s_pe}[error_model]
            level[{"relative": "pct", "angle": "deg", "absolute": "Nm"}[error_model]] = shown
            repeated = int(np.count_nonzero(np.bincount(self.groups) > 1))
            text = (f"replicates: {repeated} repeated setting(s) give {pure.dof} degrees of freedom of pure error; "
                    f"noise {shown:.3g} {unit}")
            self.floor = NoiseFloor("replicates", text, False, pure, level)
        else:
            self.floor = NoiseFloor("none", "none: no uncertainty column, no declared [measurement] or --sigma, "
                                            "and no setting is repeated", False)

    def without(self, index) -> "Problem":
        """The same problem without some of its rows (indices into this problem's rows)."""
        keep = np.ones(self.data.n, dtype=bool)
        if self.excluded_lines:
            keep[[i for i, line in enumerate(self.data.lines) if line in set(self.excluded_lines)]] = False
        keep[self.rows[np.asarray(index, dtype=int)]] = False
        out = Problem(self.joint, self.data, self._requested_error_model, self.declared, keep)
        for key in self.label_indicators:
            out.add_label_indicator(key)
        return out

    # ------------------------------------------------------------------ model and scores

    @property
    def available_conditions(self) -> set[str]:
        return set(self.data.conditions) | set(self.label_indicators)

    @property
    def label_indicators(self) -> list[str]:
        """The ``label=value`` conditions made from the label columns (see :meth:`add_label_indicator`)."""
        return self.__dict__.setdefault("_label_indicators", [])

    def add_label_indicator(self, key: str) -> bool:
        """Make condition ``key`` = ``"lot=B"`` from label column ``lot``: 1.0 on its rows labelled B, else 0.0.

        So an effect can depend on a text label: it ``needs=("lot=B",)`` and reads
        ``ctx.conditions["lot=B"]``. Returns False when ``key`` names no label column.
        """
        name, eq, value = key.partition("=")
        if not eq or name not in self.labels:
            return False
        if key not in self.conditions:
            self.conditions[key] = (np.asarray([str(v) for v in self.labels[name]], dtype=object) == value
                                    ).astype(float)
            self.label_indicators.append(key)
        return True

    def predict(self, settings: Sequence[EffectSetting], inputs: dict | None = None):
        """The model at every row: an :class:`~bearingtrade.model.Evaluation` whose ``torque_Nm`` has n values
        (a kept prediction returns a :class:`Predicted`, with ``torque_Nm`` only).

        Config inputs go to the model as scalars (the contact is solved once, not once per row), the
        contact state is reused while its inputs are unchanged, and the last few predictions of the
        problem's own inputs are kept (compare and diagnose ask for the same model more than once).
        The numbers are those of :func:`~bearingtrade.model.evaluate` on the full arrays.
        """
        key = None
        if inputs is None:
            key = tuple((s.name, s.effect.kind, s.effect.source, tuple(sorted(s.params.items()))) for s in settings)
            hit = self._predictions.get(key)
            if hit is not None:
                return hit
            inputs = self._model_inputs
        else:
            # a row-constant input as one element (an array still: invalid values are marked, not raised)
            inputs = {k: (np.full(1, np.asarray(v, dtype=float).flat[0]) if k not in self.data.overrides and np.ndim(v)
                          and np.all(np.asarray(v) == np.asarray(v).flat[0]) else v) for k, v in inputs.items()}
        ev = evaluate(inputs, effects=settings, **self.joint.model_options, conditions=self.conditions,
                      contact_cache=self._contacts)
        if np.shape(ev.torque_Nm) != (self.n,):
            import dataclasses
            ev = dataclasses.replace(ev, torque_Nm=np.broadcast_to(ev.torque_Nm, (self.n,)))
        if key is not None:
            if len(self._predictions) >= 8:
                self._predictions.pop(next(iter(self._predictions)))
            # only the torque is kept (a whole Evaluation of 10^6 rows holds ~20 arrays of them)
            self._predictions[key] = Predicted(ev.torque_Nm)
        return ev

    def metrics(self, pred: np.ndarray) -> dict[str, Any]:
        """Error metrics of a prediction, ``error = predicted - measured`` [N*m and %] (:func:`metrics`)."""
        return metrics(self.y, pred)

    def percent(self, err: np.ndarray) -> np.ndarray:
        """Errors in % of each row's measured torque (NaN where it is zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.y != 0, 100 * np.asarray(err, dtype=float) / self.y, np.nan)

    def row_extras(self) -> dict[str, np.ndarray]:
        """Per-row columns beyond the data's own (none for a table; a trace's bins add some)."""
        return {}

    def row_labels(self) -> dict[str, np.ndarray]:
        """The data's text (label) columns, one cell per analysed row, as read (a bearing size, a lot)."""
        return {k: np.asarray(v, dtype=str)[self.rows] for k, v in self.data.labels.items()}

    def weighted(self, pred: np.ndarray) -> np.ndarray:
        """``(measured - predicted) / scale``: what least squares minimises."""
        return (self.y - pred) / self.scale

    def rss(self, pred: np.ndarray) -> float:
        return float(np.sum(self.weighted(pred) ** 2))

    def floor_rss(self) -> float:
        unit = 1.0 if self.error_model == "relative" else float(np.mean(np.abs(self.y / self.scale)))
        return self.n * (RESIDUAL_FLOOR * unit) ** 2

    def exact(self, rss: float) -> bool:
        """True when the residual is zero to within 1 ppm (an exact fit: no scatter left to estimate)."""
        return not self.known_scale and rss <= self.floor_rss()

    def bic(self, rss: float, k: int) -> float:
        """Schwarz's BIC: ``chi^2 + k ln n`` with known sigma, else ``n ln(RSS/n) + k ln n``."""
        if self.known_scale:
            return rss + k * math.log(self.n)
        return self.n * math.log(max(rss, self.floor_rss()) / self.n) + k * math.log(self.n)

    def fitness(self, rss: float, k: int) -> noise_mod.Fitness:
        return noise_mod.lack_of_fit(rss, self.n, k, self.floor)

    def noise_sigma(self, rss: float, k: int) -> np.ndarray:
        """Per-row noise standard deviation  [N*m]: known, from replicates, or estimated from the misfit."""
        if self.known_scale:
            return self.scale
        if self.floor.pure is not None:
            return self.scale * math.sqrt(self.floor.pure.variance)
        return self.scale * math.sqrt(rss / max(self.n - k, 1))

    @property
    def sigma_label(self) -> str:
        """What the error bars of a plot are (the noise floor, or an estimate from the misfit)."""
        return {"sigma_column": f"+/-1 sd: {self.data.sigma_column}",
                "declared": f"+/-1 sd: declared {self.declared.text() if self.declared else ''}",
                "replicates": "+/-1 sd: pure error of the replicates",
                "none": "+/-1 sd estimated from the misfit (no noise floor; not a measurement uncertainty)",
                }[self.floor.source]

    def standardized(self, pred: np.ndarray, k: int = 0) -> np.ndarray:
        """Residual in units of the noise: known sigma, replicate pure error, or a robust estimate (MAD)."""
        w = self.weighted(pred)
        if self.known_scale:
            return w
        if self.floor.pure is not None:
            return w / math.sqrt(self.floor.pure.variance)
        s = self._robust_scale(pred, w) or math.sqrt(np.mean(w**2)) or 1.0
        return w / s

    def _robust_scale(self, pred, w: np.ndarray) -> float:
        """:func:`noise.robust_scale` of ``weighted(pred)``, kept for the last ``pred`` (compare asks three times)."""
        memo = self.__dict__.get("_robust_memo")
        if memo is not None and memo[0] is pred:
            return memo[1]
        s = noise_mod.robust_scale(w)
        self.__dict__["_robust_memo"] = (pred, s)  # pred is kept alive, so "is" cannot confuse two arrays
        return s

    def outliers(self, pred: np.ndarray, exclude=()) -> dict[str, Any]:
        """Rows whose robust standardized residual passes :func:`noise.outlier_threshold`.

        ``z`` is reported with the project's sign, ``(predicted - measured) / sigma``. Rows in
        ``exclude`` (suspected outliers) do not enter an estimated scale.
        """
        w = self.weighted(pred)
        keep = np.ones(self.n, dtype=bool)
        keep[np.asarray(exclude, dtype=int)] = False
        if self.known_scale:
            z, basis = w, "the known sigma"
        elif self.floor.pure is not None:
            z, basis = w / math.sqrt(self.floor.pure.variance), "the replicates' pure error"
        else:
            s = self._robust_scale(pred, w) if keep.all() else noise_mod.robust_scale(w[keep])
            z, basis = (w / s if s > 0 else np.zeros_like(w)), "a robust scale of the residual"
        thr = noise_mod.outlier_threshold(self.n, self.scale_dof())
        idx = np.nonzero(np.abs(z) > thr)[0] if self.n >= 5 else np.array([], dtype=int)
        idx = idx[np.argsort(-np.abs(z[idx]), kind="stable")]
        cap = noise_mod.max_outliers(self.n)
        broad = int(idx.size) if idx.size > cap else 0
        if broad:
            idx = np.array([], dtype=int)
        return {"threshold_z": thr, "basis": basis, "rule": f"|z| > {thr:.2f}: Bonferroni at "
                f"{noise_mod.OUTLIER_FAMILY_ALPHA:g} over {self.n} rows (and at least the tail of "
                f"{noise_mod.OUTLIER_MIN_Z:g} sd)" + ("" if self.known_scale else ", Student's t for the estimated scale") + ", "
                f"at most {cap} rows", "beyond_threshold_not_outliers": broad,
                "rows": [{"line": self.lines[i], "z": float(-z[i]), "measured_Nm": float(self.y[i]),
                          "predicted_Nm": float(pred[i]), "error_Nm": float(pred[i] - self.y[i])} for i in idx],
                "index": idx}

    def scale_dof(self) -> float | None:
        """Degrees of freedom behind the noise scale: None (known), the pure-error dof, or n - 1."""
        if self.known_scale:
            return None
        if self.floor.pure is not None:
            return float(self.floor.pure.dof)
        return float(max(self.n - 1, 1))

    def unit_hint(self, pred: np.ndarray) -> dict[str, Any] | None:
        return noise_mod.unit_factor_hint(self.y, np.asarray(pred, dtype=float))

    def summary(self) -> dict[str, Any]:
        """The preamble every report shares: data, error model, noise floor, duplicates."""
        return {"joint": self.joint.name, "config": self.joint.label, "identity": self.joint.identity(),
                "data": str(self.data.path),
                "n": self.n, "rows_in_file": self.data.n, "measured_column": self.data.measured_column,
                "columns_read": list(self.data.columns_read),
                "error_model": self.error_model, "noise": self.floor.to_dict(),
                "duplicates": [{"line": a, "repeats_line": b} for a, b in self.duplicates],
                "excluded_lines": list(self.excluded_lines),
                "residual_sign": "error = predicted - measured"}


def metrics(y: np.ndarray, pred: np.ndarray) -> dict[str, float]:
    """Error metrics with ``error = predicted - measured``  [N*m and %]."""
    err = pred - y
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(y != 0, err / y, np.nan)
    has_rel = bool(np.any(np.isfinite(rel)))
    return {"n": int(y.size), "rmse_Nm": float(np.sqrt(np.mean(err**2))), "mae_Nm": float(np.mean(np.abs(err))),
            "bias_Nm": float(np.mean(err)), "bias_pct": float(100 * np.nanmean(rel)) if has_rel else None,
            "mape_pct": float(100 * np.nanmean(np.abs(rel))) if has_rel else None,
            "rms_pct": float(100 * np.sqrt(np.nanmean(rel**2))) if has_rel else None}
