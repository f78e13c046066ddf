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
    :mod:`~bearingtrade.fitting.rig.problem`, where a trace is reduced to bin means.

The *level* of the noise comes from the :class:`~bearingtrade.fitting.noise.NoiseFloor`:
known with ``sigma``; otherwise from replicates when the data repeat a setting; otherwise
unknown. Every row counts: rows with the same setting are replicates whether or not their
readings are equal (a gauge reads in steps). ``n`` is the data rows less the lines left out for a
reason that is listed with each (``--exclude``, ``--drop-repeated-blocks``, a robust fit's
outliers). A block of 3 or more lines that repeats an earlier block in order is warned of (a
copy-paste slip?) and kept unless asked. The gauge's reading step (declared or detected) adds
``q^2/12`` to the noise floor; see docs/rows-and-resolution.md.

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
from . import rows as rows_mod
from .noise import NoiseFloor
from .screen import MAX_OTHER_COLUMNS

ERROR_MODELS = ("auto", "sigma", "relative", "absolute", "angle", "stroke")
#: Relative residual floor: below it, fits are "exact" (1 ppm).
RESIDUAL_FLOOR = 1e-6
#: Above this many rows a fit first runs on a seeded subsample of WARM_START_SUBSAMPLE rows and starts
#: the full fit from its answer: the same least-squares problem and optimum, in fewer full evaluations.
WARM_START_ROWS = 2 ** 17
WARM_START_SUBSAMPLE = 2 ** 15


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

    #: the rig trace the rows come from (a :class:`~bearingtrade.fitting.rig.problem.TraceProblem`), else None
    trace = None
    #: rows whose torque is steady (all of a table's): the [uncertainty] band's ratios use them
    steady_rows = None
    #: text label columns by name (a table's; a trace has none)
    labels: dict = {}
    #: the rows are a rig trace's bin means (:class:`~bearingtrade.fitting.rig.problem.TraceProblem`)
    is_trace = False
    #: the torque is signed by the direction of motion (a trace's); a table holds magnitudes
    signed_torque = False
    #: diagnose may search the grammar for a term the library misses (not on a trace's bin means)
    searches_terms = True
    #: columns beyond the model's and the effects' that the structure tests and the proposal search take
    #: (the rest are screened out: :mod:`bearingtrade.fitting.screen`; ``--max-columns`` sets it)
    max_other_columns = MAX_OTHER_COLUMNS
    #: fits kept by their arguments (:func:`~bearingtrade.fitting.fit.fit`), or None: a warm-start subsample's
    fit_memo: dict | None = None

    def unit_of_rows(self) -> str:
        """What one row of this problem is, in the words of a report: "rows" (a table's)."""
        return "rows"

    def __init__(self, joint, data, error_model: str = "auto", declared: DeclaredNoise | None = None,
                 keep: np.ndarray | None = None, keep_reason: str = "left out (outlier of the robust fit)"):
        if error_model not in ERROR_MODELS:
            raise DataError(f"unknown error model {error_model!r}; choose one of {', '.join(ERROR_MODELS)}")
        if getattr(data, "trace", None) is not None:
            raise DataError(f"{data.path}: a rig trace is compared as bin means along its path, not as a table: "
                            f"build its problem with bearingtrade.fitting.factory.problem_for(joint, data)")
        declared = declared if declared is not None else getattr(joint, "measurement", None)
        self.declared_resolution = float(getattr(declared, "resolution_Nm", 0.0) or 0.0) if declared else 0.0
        if not self.declared_resolution:
            self.declared_resolution = float(getattr(getattr(joint, "measurement", None), "resolution_Nm", 0.0) or 0.0)
        if declared is not None and declared.empty:
            declared = None
        self.joint, self.data, self.declared = joint, data, declared
        self._requested_error_model = error_model
        self.breakaway = data.angle_deg is not None

        all_columns = {k: np.broadcast_to(np.asarray(v, dtype=float), (data.n,)) for k, v in data.columns().items()}
        #: condition columns that number trials/runs (an index): tested for drift, never a setting
        self.index_columns = [k for k, v in data.conditions.items() if k not in data.overrides
                              and rows_mod.index_like(k, np.asarray(v, dtype=float))]
        grouping = {k: v for k, v in all_columns.items() if k not in self.index_columns}
        tol = dict(getattr(data, "replicate_tol", {}) or {})
        for k, t in tol.items():
            if k not in grouping:
                raise DataError(f"{data.path}: --replicate-tol {k}={t:g}: the data have no condition column {k!r} "
                                f"(columns: {', '.join(all_columns) or 'none'})")
            grouping[k] = rows_mod.within_tolerance(grouping[k], t)
        y_all = np.asarray(data.torque_Nm, dtype=float)
        lines_all = np.asarray(data.lines)
        #: (first line, last line, first line of the earlier block it repeats, rows) of the blocks that
        #: repeat an earlier block exactly and would hardly do so by chance (COPY_CHANCE)
        self.repeated_blocks = self._copied_blocks(all_columns, grouping, y_all, lines_all)
        reasons: dict[int, str] = {}
        for line, why in (getattr(data, "exclude", {}) or {}).items():
            reasons[int(line)] = why
        if getattr(data, "drop_repeated_blocks", False):
            index_of = {int(v): i for i, v in enumerate(lines_all.tolist())}
            for a, b, src, k in self.repeated_blocks:
                i0 = index_of[a]
                for j in range(k):
                    reasons.setdefault(int(lines_all[i0 + j]),
                                       f"repeats lines {src}-{src + (b - a)} (--drop-repeated-blocks)")
        mask = np.ones(data.n, dtype=bool)
        if reasons:
            mask &= ~np.isin(lines_all, np.fromiter(reasons, dtype=np.int64))
        dropped = np.zeros(0, dtype=np.int64)
        if keep is not None:
            dropped = lines_all[mask & ~np.asarray(keep, dtype=bool)]
            mask &= np.asarray(keep, dtype=bool)
        self.rows = np.nonzero(mask)[0]
        self._keep_reason = keep_reason
        # the list of lines left out is built when asked for (a fit's warm-start subsample leaves out
        # most of 10^6 rows and never reports them)
        self._exclusion_parts = (reasons, dropped, lines_all)
        self.n = int(self.rows.size)
        if self.n == 0:
            raise DataError(f"{data.path}: no rows left to analyse")
        sel = slice(None) if self.n == data.n else self.rows  # every row kept: views, no copies
        self.lines = np.asarray(data.lines)[sel]
        self.columns = {k: v[sel] for k, v in all_columns.items()}
        self.groups = noise_mod.setting_groups({k: v[sel] for k, v in grouping.items()}, self.n)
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
        for a, b, src, k in self.repeated_blocks:
            kept = "left out (--drop-repeated-blocks)" if getattr(data, "drop_repeated_blocks", False) else \
                "kept (--drop-repeated-blocks leaves such blocks out)"
            self.notes.append(f"lines {a}-{b} repeat lines {src}-{src + (b - a)} exactly, in order ({k} rows, setting "
                              f"and reading): a copy-paste slip? {kept}")
        for k in self.index_columns:
            self.notes.append(f"column {k!r} numbers the rows (an increasing integer index): it is tested for drift, "
                              f"not taken as a test condition, and rows that differ only in it are replicates")
        if tol:
            self.notes.append("replicates grouped within " + ", ".join(f"{k} +/- {t:g}" for k, t in tol.items())
                              + " (--replicate-tol)")
        self._choose_error_model(error_model)

    @property
    def excluded(self) -> list[tuple[int, str]]:
        """Every line left out, with its reason, in file order."""
        got = self.__dict__.get("_excluded")
        if got is None:
            reasons, dropped, lines_all = self._exclusion_parts
            present = set(lines_all.tolist()) if reasons else set()
            got = [(ln, why) for ln, why in reasons.items() if ln in present]
            got += [(int(ln), self._keep_reason) for ln in dropped.tolist() if int(ln) not in reasons]
            got.sort()
            self.__dict__["_excluded"] = got
        return got

    @excluded.setter
    def excluded(self, value) -> None:
        self.__dict__["_excluded"] = list(value)

    @property
    def excluded_lines(self) -> list[int]:
        got = self.__dict__.get("_excluded_lines")
        return got if got is not None else [ln for ln, _ in self.excluded]

    @excluded_lines.setter
    def excluded_lines(self, value) -> None:
        self.__dict__["_excluded_lines"] = list(value)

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
        step, step_source = self._reading_step()
        #: the gauge's reading step [N*m] and where it comes from ("declared", "--resolution", "detected"), or None
        self.resolution = {"step_Nm": step, "source": step_source, "sigma_Nm": step / math.sqrt(12.0)} if step else None
        step_var = (step**2 / 12.0) if step else 0.0
        if step and self.known_scale:  # a known sigma and the rounding add in quadrature, row by row
            self.scale = np.sqrt(self.scale**2 + step_var)

        # replicate pure error, in the weighted units (scale constant within a group for all but
        # per-reading sigmas, where the group's mean sigma is used)
        wscale = self.scale if error_model != "sigma" else self._group_mean(self.scale)
        # the rounding is in the replicates' scatter already; with no known sigma it is added, so that
        # readings that round to one value still leave a floor (with a known sigma it is in the scale)
        tied = bool(step) and (rows_mod.equal_reading_share(self.groups, y) or 0.0) >= rows_mod.TIED_SHARE
        pe = noise_mod.pure_error(y / wscale, self.groups, 0.0 if self.known_scale else step_var / wscale**2,
                                  shared=tied)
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
            if pure.resolution_ss > 0:
                share = pure.resolution_ss / pure.ss
                text += f" (the gauge's reading step gives {100 * share:.0f} % of this variance)"
            self.floor = NoiseFloor("replicates", text, False, pure, level)
        else:
            why = "and no setting is repeated"
            cols = {k: v for k, v in self.columns.items() if k not in self.index_columns}
            cands = [k for k in cols if k in data.conditions]
            if len(cands) > rows_mod.BLOCKING_MAX_CANDIDATES:  # a wide file of logged channels: each candidate
                cands = [k for k in cands if k in CONDITIONS]   # costs a grouping of all columns, so only the
            blocking = rows_mod.blocking_columns(cols, self.n, cands) if self.n > 1 else []  # model's conditions
            if blocking:
                why = (f"and no setting is repeated: {', '.join(repr(b) for b in blocking)} "
                       f"{'differs' if len(blocking) == 1 else 'differ'} between otherwise identical rows "
                       f"(--replicate-tol COLUMN=TOL groups such rows as replicates, if that is right for the rig)")
            self.floor = NoiseFloor("none", "none: no uncertainty column, no declared [measurement] or --sigma, "
                                            + why, False)
        if self.resolution:
            r = self.resolution
            said = (f"gauge resolution {r['step_Nm']:.3g} N*m ({r['source']}): +/- {r['sigma_Nm']:.2g} N*m "
                    f"(step/sqrt(12)) in the noise floor")
            if not self.floor.exists:
                said = (f"gauge resolution {r['step_Nm']:.3g} N*m ({r['source']}): +/- {r['sigma_Nm']:.2g} N*m, a lower "
                        f"bound on the noise, not a floor")
            self.floor = NoiseFloor(self.floor.source, self.floor.text + "; " + said, self.floor.known,
                                    self.floor.pure, {**self.floor.level, "resolution_Nm": r["step_Nm"],
                                                      "resolution_sigma_Nm": r["sigma_Nm"]}, self.floor.findings)

    #: A repeated block is called a copy-paste slip only when replicates coincide so rarely that it
    #: would repeat by chance less often than this (share of equal replicate readings ** rows).
    COPY_CHANCE = 0.01

    def _copied_blocks(self, columns, grouping, y, lines) -> list[tuple[int, int, int, int]]:
        blocks = rows_mod.repeated_blocks(columns, y)
        if not blocks:
            return []
        skip = np.zeros(y.size, dtype=bool)
        for s0, k, _ in blocks:
            skip[s0:s0 + k] = True
        share = rows_mod.equal_reading_share(noise_mod.setting_groups(grouping, y.size), y, skip) or 0.0
        return [(int(lines[s0]), int(lines[s0 + k - 1]), int(lines[src]), k) for s0, k, src in blocks
                if share ** k < self.COPY_CHANCE]

    def _reading_step(self) -> tuple[float | None, str | None]:
        """The gauge's reading step [N*m]: the option, else [measurement] resolution_Nm, else detected."""
        given = getattr(self.data, "resolution_Nm", None)
        if given:
            return float(given), "--resolution"
        if self.declared_resolution:
            return self.declared_resolution, "declared in [measurement]"
        if self.breakaway or self.is_trace:
            return None, None  # angles are read in degrees; a trace's steps are the encoder's (see loop)
        factor = 1.0
        if self.data.measured_column == "torque_ozin":
            from ..units import NM_PER_OZIN
            factor = NM_PER_OZIN
        step = rows_mod.reading_step(np.asarray(self.data.torque_Nm, dtype=float) / factor)
        if step is None:
            return None, None
        return step * factor, ("detected: every reading is a multiple of it" if factor == 1.0 else
                               f"detected: every reading is a multiple of {step:g} oz-in")

    def without(self, index) -> "Problem":
        """The same problem without some of its rows (indices into this problem's rows)."""
        keep = np.zeros(self.data.n, dtype=bool)  # this problem's rows (a mask: no sort of 10^6 indices)
        keep[self.rows] = True
        keep[self.rows[np.asarray(index, dtype=int)]] = False
        out = Problem(self.joint, self.data, self._requested_error_model, self.declared, keep, self._keep_reason)
        for key in self.label_indicators:
            out.add_label_indicator(key)
        return out

    def warm_start_problem(self, min_rows: int = WARM_START_ROWS,
                           subsample: int = WARM_START_SUBSAMPLE) -> "Problem | None":
        """A seeded subsample of ``subsample`` rows of a table of more than ``min_rows`` (kept), else None.

        ``fit`` starts the full least squares from its answer on it: the same error model, problem and
        optimum, in fewer full evaluations.
        """
        if self.n <= min_rows:
            return None
        sub = getattr(self, "_warm_start_problem", None)
        if sub is None:
            idx = np.sort(np.random.default_rng(0).choice(self.n, subsample, replace=False))
            keep = np.zeros(self.data.n, dtype=bool)
            keep[self.rows[idx]] = True
            sub = Problem(self.joint, self.data, self.error_model, self.declared, keep)
            sub.fit_memo = {}  # fits on it, kept: a screen's fit is the warm start of the same fit on all rows
            self._warm_start_problem = sub
        return sub

    def cv_groups(self) -> tuple[np.ndarray, str]:
        """Groups for leave-one-group-out cross-validation, and how they were formed.

        The levels of the varying column with the most levels between 3 and 12 (a test programme's
        preloads, temperatures ...); otherwise 10 contiguous blocks along the first varying column;
        otherwise leave-one-out.
        """
        varying = {c: v for c, v in self.columns.items() if np.unique(v).size >= 2}
        levels = {c: np.unique(v).size for c, v in varying.items()}
        fit_for = [c for c, nl in levels.items() if 3 <= nl <= 12]
        if fit_for:
            col = max(fit_for, key=lambda c: (levels[c], c))
            _, g = np.unique(varying[col], return_inverse=True)
            return np.asarray(g).reshape(-1), f"the {levels[col]} levels of {col}"
        if varying and self.n >= 10:
            col = next(iter(varying))
            order = np.argsort(varying[col], kind="stable")
            g = np.empty(self.n, dtype=int)
            g[order] = np.arange(self.n) * 10 // self.n
            return g, f"10 contiguous blocks of {col}"
        return np.arange(self.n), "leave-one-out"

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

    def conditions_for(self, settings: Sequence[EffectSetting]) -> dict[str, np.ndarray]:
        """The condition columns an evaluation with ``settings`` hands its effects (``ctx.conditions``).

        The known conditions (:data:`bearingtrade.effects.CONDITIONS`) the data or the joint give, and
        every other column an effect switched on declares in its ``needs``; not the rest of a wide
        file's logged channels: 3000 of them, broadcast at every evaluation, made one 40-row fit cost
        ~7 ms instead of ~1 ms. An effect reads what it declares (see docs/effects.md).
        """
        wanted = {need for s in settings for need in s.effect.needs}
        return {k: v for k, v in self.conditions.items() if k in CONDITIONS or k in wanted}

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
        ev = evaluate(inputs, effects=settings, **self.joint.model_options, conditions=self.conditions_for(settings),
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

    def forget_contacts(self) -> None:
        """Drop the kept contact states (each ~20 arrays of the rows' size); :meth:`predict` solves again."""
        self._contacts.clear()

    def forget_predictions(self) -> None:
        """Drop the kept contact states and predictions (up to 8 arrays of the rows' size): the same numbers again."""
        self.forget_contacts()
        self.__dict__.get("_predictions", {}).clear()  # a trace's problem keeps none

    def predict_rows(self, settings: Sequence[EffectSetting], inputs: dict, rows: slice) -> np.ndarray:
        """The torque [N*m] of the rows ``rows`` only, ``inputs`` and the settings' parameters given for them.

        The numbers of :meth:`predict` on those rows (the model is evaluated row by row); nothing is
        kept, so a caller evaluating 10^6 rows in blocks holds one block's intermediate arrays at a
        time (the ``[uncertainty]`` band of ``compare``).
        """
        n = len(range(*rows.indices(self.n)))
        inputs = {k: (np.full(1, np.asarray(v, dtype=float).flat[0]) if k not in self.data.overrides and np.ndim(v)
                      and np.all(np.asarray(v) == np.asarray(v).flat[0]) else v) for k, v in inputs.items()}
        ev = evaluate(inputs, effects=settings, **self.joint.model_options,
                      conditions={k: v[rows] for k, v in self.conditions_for(settings).items()})
        return np.broadcast_to(np.asarray(ev.torque_Nm, dtype=float), (n,))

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

    def standard_sigma(self, pred: np.ndarray, k: int = 0) -> np.ndarray:
        """The per-row sd [N*m] that :meth:`standardized` divides by: ``error / standard_sigma = z`` exactly."""
        if self.known_scale:
            return np.broadcast_to(self.scale, (self.n,))
        if self.floor.pure is not None:
            return np.broadcast_to(self.scale * math.sqrt(self.floor.pure.variance), (self.n,))
        w = self.weighted(pred)
        s = self._robust_scale(pred, w) or math.sqrt(np.mean(w**2)) or 1.0
        return np.broadcast_to(self.scale * s, (self.n,))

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

    def scale_check(self, pred: np.ndarray) -> dict[str, Any]:
        """``measured = k predicted + b`` over the rows, weighted by their noise scale (:func:`noise.scale_check`)."""
        return noise_mod.scale_check(self.y, np.asarray(pred, dtype=float), self.scale)

    def unit_hint(self, pred: np.ndarray) -> dict[str, Any] | None:
        """A unit slip (one factor, no offset, within 5 % of a unit factor), or None."""
        return noise_mod.unit_factor_hint(self.y, np.asarray(pred, dtype=float), check=self.scale_check(pred))

    def mismatch(self, pred: np.ndarray) -> dict[str, Any] | None:
        """A large factor between measured and predicted that is no unit slip (:func:`noise.model_mismatch`), or None."""
        if self.unit_hint(pred):
            return None
        return noise_mod.model_mismatch(self.scale_check(pred))

    def summary(self) -> dict[str, Any]:
        """The preamble every report shares: data, error model, noise floor, duplicates."""
        return {"joint": self.joint.name, "config": self.joint.label, "identity": self.joint.identity(),
                "data": str(self.data.path),
                "n": self.n, "rows_in_file": self.data.n, "measured_column": self.data.measured_column,
                "columns_read": list(self.data.columns_read),
                "error_model": self.error_model, "noise": self.floor.to_dict(),
                "excluded": [{"line": ln, "reason": why} for ln, why in self.excluded],
                "excluded_lines": list(self.excluded_lines),
                "repeated_blocks": [{"first_line": a, "last_line": b, "repeats_from_line": src, "rows": k}
                                    for a, b, src, k in self.repeated_blocks],
                "index_columns": list(self.index_columns),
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
