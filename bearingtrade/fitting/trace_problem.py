"""compare, diagnose and fit on a rig trace: the trace reduced to bin means, the model along the path.

The samples of a trace are not independent rows: neighbours share the Dahl state, the ripple
phase, the speed. The statistics of :mod:`~bearingtrade.fitting.problem` (lack of fit, BIC,
outliers, structure tests, cross-validation) need independent rows, so a :class:`TraceProblem`
reduces the trace to **bins** and works on their means:

* a bin is a run of consecutive samples of one stroke, at most :data:`BIN_SAMPLES` long, cut
  also where the rotation since the reversal crosses ``r0 2^j`` (``r0`` a quarter of the reversal
  deadband), so the pre-rolling after each reversal is resolved on a log scale, and at gaps;
* each bin's row is the mean measured torque, the mean of each condition (``angle_deg``,
  ``rotation_deg``, ``speed_deg_s``, ``direction`` and any other column), its first and last line;
* the **model** is evaluated at every sample along the path (:func:`bearingtrade.model.trace.trace_torque`:
  the steady torque of the model and effects times the direction, or the stateful Dahl model when
  ``dahl`` is on) and averaged over the same bins, so the comparison is exact for any bin size;
* samples before the first reversal are left out (the Dahl state at the start of a record is
  unknown); a trace without a reversal keeps them, its state taken as rest, and says so;
* a fit on a trace of more than :data:`WARM_START_SAMPLES` samples starts from its answer on a window
  of whole strokes mid-trace (about 1/16 of the samples; the model run from rest at the window's first
  stroke, whose bins are left out): the full problem and its optimum are unchanged, it only needs fewer
  evaluations of the whole trace (:meth:`TraceProblem.warm_start_problem`).

Error models for the signed torque (``relative`` is impossible: the torque changes sign; ``angle``
is for breakaway data):

``stroke`` (the default)
    the torque noise of each stroke, measured from the data: the rms of the torque about its
    centred 15-sample moving average over the stroke's steady part
    (:func:`~bearingtrade.fitting.traces.loop_statistics`), so a bin of m samples has
    ``sigma = c s_k / sqrt(m)``. ``c >= 1`` corrects for serially correlated noise: the robust
    scale of the second differences of consecutive full bins in steady parts, in units of what
    white noise would give (1 for white noise; flagged above 1.2). A known-sigma floor: chi-square
    lack of fit, BIC ``chi^2 + k ln n``.
``sigma``
    a ``torque_sigma_Nm`` column or a declared ``[measurement]`` / ``--sigma`` per sample
    (``2%`` is of the sample's ``|T|``); a bin's sigma is ``sqrt(sum sigma_i^2) / m``, with the
    angle term below.

Both known-sigma models add the angle's noise and encoder step carried through the torque's
slope along the stroke (effective variance, Orear 1982): near a reversal the torque changes by
``sigma`` N*m per rad, so an angle error of a few 1e-4 deg is a torque error comparable with the
torque noise there.
``absolute``
    the same, unknown noise on every sample: a bin's weight is ``sqrt(m)``; no noise floor.

Percentages (``rms_pct``, ``error_pct``) are of the trace's running torque (the median ``|T|`` of
the strokes' steady parts), not of each bin's signed torque, which crosses zero at every reversal.
Cross-validation leaves out contiguous blocks of strokes (time), not levels of a column.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..effects import EffectSetting
from ..errors import DataError
from ..mechanics.dahl import dahl_path
from ..model import evaluate
from ..model.trace import along_path, fixed_sign_torque, split_dahl
from ..spec import present_keys
from . import noise as noise_mod
from .noise import NoiseFloor
from .model_form import SOURCE as MODEL_FORM_SOURCE
from .problem import ERROR_MODELS, Problem, fallback_notes, metrics
from .traces import Kinematics, LoopStats, loop_statistics

#: Most samples in one bin.
BIN_SAMPLES = 25
#: The log-rotation edges start at this fraction of the reversal deadband [-].
ROTATION_EDGE_FRACTION = 0.25
#: Part of a stroke's travel after which its torque counts as steady (as in loop_statistics).
STEADY_FRACTION = 0.5
#: Noise correlation factor above which the report flags serially correlated noise.
CORRELATION_FLAG = 1.2
#: Fewest second differences for the correlation factor.
MIN_TRIPLES = 30
#: Predictions kept per problem (compare and diagnose ask for the same model more than once).
CACHE_SIZE = 8
#: Steady torques kept per problem (a step in the rest slope alone leaves it unchanged).
STEADY_CACHE_SIZE = 2
TRACE_ERROR_MODELS = ("auto", "stroke", "sigma", "absolute")


@dataclass(frozen=True)
class TraceBins:
    """The bins of a trace: ``bin`` per sample (-1: not used), and per bin its samples and place."""

    bin: np.ndarray
    counts: np.ndarray
    first: np.ndarray
    last: np.ndarray
    stroke: np.ndarray
    r0_deg: float
    used_from: int

    @property
    def n(self) -> int:
        return int(self.counts.size)

    def mean(self, values: np.ndarray, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Mean of a per-sample array over each bin [unit of values].

        With ``start``/``stop``, ``values`` holds samples ``start .. stop - 1`` only (cut at stroke starts, so
        the bins there are whole) and the means are those of the bins from ``bin[max(start, used_from)]`` to
        ``bin[stop - 1]``. Every sample from ``used_from`` on is in a bin, in order, so the sums run over the
        same samples in the same order either way.
        """
        stop = self.bin.size if stop is None else stop
        first = max(start, self.used_from)
        v = np.broadcast_to(np.asarray(values, dtype=float), (stop - start,))[first - start:]
        b = self.bin[first:stop]
        b0 = int(b[0]) if b.size else 0
        nb = int(b[-1]) - b0 + 1 if b.size else 0
        return np.bincount(b - b0 if b0 else b, weights=v, minlength=nb) / self.counts[b0:b0 + nb]


def trace_bins(kin: Kinematics, max_samples: int = BIN_SAMPLES) -> TraceBins:
    """Cut a trace into bins: runs of at most ``max_samples`` consecutive samples of one stroke,
    cut where the rotation since the reversal crosses ``r0 2^j`` and at gaps.

    Parameters
    ----------
    kin : Kinematics
        The trace's kinematics.
    max_samples : int
        Most samples per bin [-].

    Returns
    -------
    TraceBins
    """
    n = kin.n
    start = int(kin.reversals[0]) if kin.reversals.size else 0
    r0 = max(ROTATION_EDGE_FRACTION * kin.threshold_deg, 1e-12)
    rot = kin.rotation_deg
    with np.errstate(divide="ignore"):
        level = np.where(rot < r0, 0, np.floor(np.log2(np.maximum(rot, r0) / r0)) + 1).astype(np.int64)
    idx = np.arange(n)
    cut = np.zeros(n, dtype=bool)
    cut[start] = True
    cut[1:] |= (kin.stroke[1:] != kin.stroke[:-1]) | (level[1:] != level[:-1])
    if kin.gaps.size:
        cut[kin.gaps] = True
    run_start = np.maximum.accumulate(np.where(cut, idx, 0))
    cut |= (idx - run_start) % max_samples == 0
    cut[:start] = False
    b = np.cumsum(cut) - 1
    b[:start] = -1
    nb = int(b[-1]) + 1
    counts = np.bincount(b[start:], minlength=nb)
    first = np.flatnonzero(cut)
    last = np.append(first[1:] - 1, n - 1)
    return TraceBins(bin=b, counts=counts, first=first, last=last, stroke=kin.stroke[first].astype(np.int64),
                     r0_deg=r0, used_from=start)


@dataclass(frozen=True)
class TracePrediction:
    """What :meth:`TraceProblem.predict` returns: bin means [N*m], the model at every sample [N*m] and its
    form (``"stateful Dahl"`` or ``"Coulomb"``)."""

    torque_Nm: np.ndarray
    sample_torque_Nm: np.ndarray
    form: str


#: Effects whose code reads no condition but those they declare in ``needs`` (the model is evaluated with only
#: those, so a steady torque that varies with none of them is one number, not one per sample).
KNOWN_SOURCES = ("built-in", "config input", MODEL_FORM_SOURCE)
#: Above this many samples a fit on a trace first runs on a window of whole strokes, about
#: 1/WARM_START_FRACTION of the samples, and starts the full fit from its answer (as ``fit`` does for tables).
WARM_START_SAMPLES = 2 ** 17
WARM_START_FRACTION = 16
#: Fewest strokes a warm-start window holds (its first, whose Dahl state is unknown, is left out).
WARM_START_STROKES = 4


class TraceProblem(Problem):
    """A :class:`~bearingtrade.fitting.problem.Problem` on a trace's bin means (see the module docstring).

    Built by ``Problem(joint, data, ...)`` whenever ``data.trace`` is set, so compare, diagnose and fit
    need no other call. ``keep`` masks bins (robust fits drop outlier bins). ``window``, a range of strokes
    ``(first, stop)``, evaluates the model on those strokes only, from rest at the first one's start, and
    keeps only the bins of the strokes after it (the warm start of a fit on a long trace).
    """

    def __init__(self, joint, data, error_model: str = "auto", declared=None, keep: np.ndarray | None = None,
                 window: tuple[int, int] | None = None):
        if error_model not in ERROR_MODELS:
            raise DataError(f"unknown error model {error_model!r}; for a trace choose one of "
                            f"{', '.join(TRACE_ERROR_MODELS)}")
        declared = declared if declared is not None else getattr(joint, "measurement", None)
        if declared is not None and declared.empty:
            declared = None
        trace = data.trace
        kin = trace.kinematics
        self.joint, self.data, self.declared, self.trace = joint, data, declared, trace
        self.kin = kin
        self.path_deg = kin.path_deg if kin.path_deg is not None else kin.clean_angle_deg
        self._requested_error_model = error_model
        self.breakaway = False
        cache = trace.__dict__.setdefault("_bearingtrade_cache", {})
        if "bins" not in cache:
            cache["bins"] = trace_bins(kin)
            cache["stats"] = loop_statistics(kin, trace.torque_Nm)
        self.bins: TraceBins = cache["bins"]
        self.stats: LoopStats = cache["stats"]
        self._trace_cache = cache
        bins = self.bins
        mask = np.ones(bins.n, dtype=bool) if keep is None else np.asarray(keep, dtype=bool).copy()
        self._keep = mask
        self._window = window
        if window is None:
            self._samples = (0, kin.n)
        else:
            first, stop = window
            starts = kin.stroke_start
            self._samples = (int(starts[first]), int(starts[stop]) if stop < starts.size else kin.n)
            mask = mask & (bins.stroke > first) & (bins.stroke < stop)
        self.rows = np.flatnonzero(mask)
        self.n = int(self.rows.size)
        if self.n == 0:
            raise DataError(f"{data.path}: no bins left to analyse")
        self.repeated_blocks, self.index_columns, self.resolution = [], [], None
        self.excluded_lines = ([] if keep is None else
                               [int(data.lines[bins.first[i]]) for i in np.flatnonzero(~self._keep)])
        self.excluded = [(ln, "bin left out (outlier of the robust fit)") for ln in self.excluded_lines]
        lines = np.asarray(data.lines)
        self.lines = [int(v) for v in lines[bins.first[self.rows]]]
        self.last_lines = lines[bins.last[self.rows]].astype(np.int64)
        self.samples = bins.counts[self.rows]
        self.y = self._binned("torque_Nm", trace.torque_Nm)[self.rows]
        # per-sample model inputs: scalars from the joint unless the trace has a column for them
        self.sample_inputs = {k: (np.asarray(data.overrides[k], dtype=float) if k in data.overrides
                                  else float(joint.inputs.get(k))) for k in present_keys(joint.inputs, data.overrides)}
        self.sample_conditions = {k: float(v) for k, v in joint.conditions.items()}
        self.sample_conditions.update({k: np.asarray(v, dtype=float) for k, v in data.conditions.items()})
        binned = {k: self._binned(k, v)[self.rows] for k, v in data.columns().items()}
        self.columns = binned
        self.inputs = {k: (np.full(self.n, v) if np.ndim(v) == 0 else self._binned(k, v)[self.rows])
                       for k, v in self.sample_inputs.items()}
        self.conditions = {k: np.full(self.n, float(v)) for k, v in joint.conditions.items()}
        self.conditions.update({k: binned[k] for k in data.conditions})
        self.groups = np.arange(self.n)
        # per sample: the kept row whose inputs it takes when a caller changes the inputs per row
        row_of_bin = np.full(bins.n, -1, dtype=np.int64)
        row_of_bin[self.rows] = np.arange(self.n)
        per_sample = np.where(bins.bin >= 0, row_of_bin[np.maximum(bins.bin, 0)], -1)
        self._sample_row = np.maximum(np.maximum.accumulate(per_sample), 0) if per_sample.size else per_sample
        self._cache: OrderedDict = OrderedDict()
        self._steady_cache: OrderedDict = OrderedDict()
        self._contacts: dict = {}
        self._window_path = None
        steady = self.stats.strokes["steady_torque_Nm"]
        complete = self.stats.strokes["complete"]
        pool = np.abs(steady[complete & np.isfinite(steady)])
        if not pool.size:
            pool = np.abs(steady[np.isfinite(steady)])
        self.reference_Nm = float(np.median(pool)) if pool.size else float(np.median(np.abs(self.y)))
        travel = self.stats.strokes["travel_deg"]
        rot = self.columns.get("rotation_deg", np.zeros(self.n))
        self.steady_rows = rot >= STEADY_FRACTION * travel[bins.stroke[self.rows]]
        self.notes: list[str] = fallback_notes(joint.effects, self.sample_conditions, "the trace does")
        if not kin.reversals.size:
            self.notes.append("the trace has no reversal: every sample is compared, the Dahl state at the start "
                              "taken as rest")
        self._choose_error_model(error_model)

    # ------------------------------------------------------------------ the reduction

    def reduction_text(self) -> str:
        b = self.bins
        start = ("samples before the first reversal (line " f"{int(self.data.lines[b.used_from])}) are left out, "
                 "their Dahl state being unknown; " if b.used_from else "")
        return (f"samples of a trace are not independent rows: compare, diagnose and fit use the means of {b.n} bins "
                f"(runs of at most {BIN_SAMPLES} samples of one stroke, cut where the rotation since the reversal "
                f"crosses {b.r0_deg:.3g} deg x 2^j); {start}the model is evaluated at every sample along the path "
                f"and averaged over the same bins")

    def trace_summary(self) -> dict[str, Any]:
        """The reduction in figures (part of every report's preamble on a trace)."""
        k = self.kin
        return {"samples": k.n, "reversals": int(k.reversals.size), "strokes": k.n_strokes, "bins": self.bins.n,
                "bins_used": self.n, "bin_samples_max": BIN_SAMPLES, "rotation_edge_deg": self.bins.r0_deg,
                "first_line_used": int(self.data.lines[self.bins.used_from]),
                "reversal_threshold_deg": k.threshold_deg, "angle_noise_deg": k.noise_deg,
                "encoder_step_deg": k.encoder_step_deg, "running_torque_Nm": self.reference_Nm,
                "noise_correlation_factor": getattr(self, "correlation_factor", None),
                "model_form": self._form(), "reduction": self.reduction_text()}

    def _form(self) -> str:
        names = {s.name for s in self.joint.effects}
        return ("stateful Dahl along the path (the dahl effect's rest slope)" if "dahl" in names else
                "Coulomb: direction x steady torque (no dahl effect in the joint)")

    # ------------------------------------------------------------------ error model and floor

    def _stroke_noise(self) -> np.ndarray:
        """Per-sample torque noise of each kept bin's stroke [N*m] (NaN strokes take the median)."""
        noise = np.asarray(self.stats.strokes["noise_Nm"], dtype=float)
        finite = noise[np.isfinite(noise) & (noise > 0)]
        if not finite.size:
            raise DataError(f"{self.data.path}: the torque shows no noise (its rms about the smoothed running torque "
                            f"is 0 in every stroke), so the stroke error model has no scale; declare the rig's "
                            f"uncertainty with --sigma (e.g. --sigma 1e-5Nm) or use --error-model absolute")
        filled = np.where(np.isfinite(noise) & (noise > 0), noise, float(np.median(finite)))
        return filled

    def _correlation_factor(self, noise_by_stroke: np.ndarray) -> float | None:
        """Robust scale of second differences of consecutive full steady bins over what white noise gives."""
        b = self.bins
        full = b.counts == BIN_SAMPLES
        travel = self.stats.strokes["travel_deg"]
        rot = b.mean(self.kin.rotation_deg)
        steady = rot >= STEADY_FRACTION * travel[b.stroke]
        ok = full & steady
        mid = np.flatnonzero(ok[1:-1] & ok[:-2] & ok[2:] & (b.stroke[:-2] == b.stroke[2:])) + 1
        if mid.size < MIN_TRIPLES:
            return None
        ybar = b.mean(self.trace.torque_Nm)
        d2 = ybar[mid - 1] - 2 * ybar[mid] + ybar[mid + 1]
        white = math.sqrt(6.0 / BIN_SAMPLES) * noise_by_stroke[b.stroke[mid]]
        return float(noise_mod.robust_scale(d2 / white))

    def _angle_noise_torque(self) -> np.ndarray:
        """The torque error of each kept bin from the angle's noise and quantisation [N*m].

        Effective variance (Orear, Am. J. Phys. 50 (1982) 912): an error ``e`` in the angle moves a
        torque of slope ``dT/dtheta`` by ``dT/dtheta e``. The slope is the measured one, a central
        difference of neighbouring bin means along the stroke (one-sided at its ends); ``e`` has the
        angle noise and the encoder step's ``q / sqrt(12)`` [rad]. The errors of the path's running
        extreme stay correlated over a slow bin, so this term is not divided by the bin's samples.
        """
        k, b = self.kin, self.bins
        s_theta = math.radians(math.hypot(k.noise_deg, k.encoder_step_deg / math.sqrt(12.0)))
        if s_theta == 0 or b.n < 2:
            return np.zeros(self.n)
        theta = np.deg2rad(b.mean(k.clean_angle_deg))
        ybar = b.mean(self.trace.torque_Nm)
        j = np.arange(b.n)
        lo = np.where((j > 0) & (b.stroke[np.maximum(j - 1, 0)] == b.stroke), j - 1, j)
        hi = np.where((j < b.n - 1) & (b.stroke[np.minimum(j + 1, b.n - 1)] == b.stroke), j + 1, j)
        dtheta = np.abs(theta[hi] - theta[lo])
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.where(dtheta > 0, np.abs(ybar[hi] - ybar[lo]) / dtheta, 0.0)
        return (slope * s_theta)[self.rows]

    def _choose_error_model(self, error_model: str) -> None:
        data = self.data
        has_column = data.sigma_Nm is not None
        if error_model == "auto":
            error_model = "sigma" if (has_column or self.declared is not None) else "stroke"
        if error_model == "relative":
            raise DataError(f"{data.path}: the relative error model needs positive torques, and a trace's torque is "
                            f"signed (it follows the direction of motion); use --error-model stroke (the default for "
                            f"traces: each stroke's measured torque noise), sigma or absolute")
        if error_model == "angle":
            raise DataError(f"{data.path}: the angle error model is for breakaway angles, not a torque trace; use "
                            f"--error-model stroke, sigma or absolute")
        if error_model == "sigma" and not has_column and self.declared is None:
            raise DataError(f"{data.path}: --error-model sigma needs a torque_sigma_Nm column, a [measurement] table "
                            f"or --sigma")
        self.error_model = error_model
        m = self.samples.astype(float)
        self.correlation_factor = None
        findings: list[str] = []
        if error_model == "stroke":
            noise = self._stroke_noise()
            c_hat = self._correlation_factor(noise)
            c = max(1.0, c_hat) if c_hat is not None else 1.0
            self.correlation_factor = c_hat
            per_sample = noise[self.bins.stroke[self.rows]]
            angle_term = self._angle_noise_torque()
            self.scale = np.sqrt((c * per_sample) ** 2 / m + angle_term ** 2)
            self.known_scale = True
            rms = float(np.median(noise))
            text = (f"torque noise of each stroke: median {rms:.3g} N*m per sample (rms about the 15-sample moving "
                    f"average of the steady part), over sqrt(samples) per bin")
            if c_hat is None:
                text += "; too few full steady bins to test the noise for serial correlation (taken as white)"
            else:
                text += f"; serial-correlation factor {c_hat:.2f} (1 = white noise)"
                if c_hat > CORRELATION_FLAG:
                    findings.append(f"the bin means scatter {c_hat:.2f} times what independent samples would give: "
                                    f"the torque noise is serially correlated (a filtered transducer?); the bins' "
                                    f"sigmas are inflated by that factor")
            self.floor = NoiseFloor("stroke_noise", text, True, None, {"rms_Nm": rms}, tuple(findings))
        elif error_model == "sigma":
            if has_column:
                per = np.asarray(data.sigma_Nm, dtype=float)
                origin = f"the {data.sigma_column} column"
            else:
                d = self.declared
                if d.angle_deg:
                    raise DataError(f"{data.path}: a breakaway-angle uncertainty ({d.angle_deg:g} deg) was declared, "
                                    f"but the data are a torque trace; declare torque_sigma_Nm / torque_sigma_pct")
                per = np.sqrt(d.absolute_Nm ** 2 + (d.relative * np.abs(self.trace.torque_Nm)) ** 2)
                origin = f"declared {d.text()} ({d.origin or 'declared'}) per sample"
            b = self.bins
            sel = b.bin >= 0
            var = np.bincount(b.bin[sel], weights=np.broadcast_to(per, b.bin.shape)[sel] ** 2, minlength=b.n)
            self.scale = np.sqrt((var / b.counts ** 2)[self.rows] + self._angle_noise_torque() ** 2)
            self.known_scale = True
            rms = float(np.sqrt(np.mean(np.broadcast_to(per, b.bin.shape)[sel] ** 2)))
            self.floor = NoiseFloor("declared" if not has_column else "sigma_column",
                                    f"{origin}: rms {rms:.3g} N*m per sample, over sqrt(samples) per bin", True, None,
                                    {"rms_Nm": rms})
        else:
            self.scale = 1.0 / np.sqrt(m)
            self.known_scale = False
            self.floor = NoiseFloor("none", "none: the absolute error model on a trace takes the same, unknown noise "
                                            "on every sample, and a trace has no replicates", False)
        if np.any(~(self.scale > 0)) or not np.all(np.isfinite(self.scale)):
            raise DataError(f"{data.path}: the {error_model} error model gives a zero or non-finite noise scale")

    def without(self, index) -> "TraceProblem":
        """The same problem without some of its bins (indices into this problem's rows)."""
        keep = self._keep.copy()
        keep[self.rows[np.asarray(index, dtype=int)]] = False
        return TraceProblem(self.joint, self.data, self._requested_error_model, self.declared, keep, self._window)

    def warm_start_problem(self) -> "TraceProblem | None":
        """The same problem on a window of whole strokes in the middle of a long trace (kept), or None.

        Above :data:`WARM_START_SAMPLES` samples: about 1/:data:`WARM_START_FRACTION` of them, in whole
        strokes, plus the stroke before, from whose start the model runs from rest (its own bins are left
        out, as the samples before a trace's first reversal are); the same error model and bins. ``fit``
        starts the full least squares from the answer on it: the same problem and optimum, fewer full
        evaluations. None for a short trace, a window already, or too few strokes.
        """
        kin = self.kin
        if self._window is not None or kin.n <= WARM_START_SAMPLES:
            return None
        sub = getattr(self, "_warm_start", None)
        if sub is None:
            starts = np.append(kin.stroke_start, kin.n)
            first_used = int(self.bins.stroke[self.rows[0]])
            want = kin.n / WARM_START_FRACTION
            middle = 0.5 * (starts[first_used] + kin.n)
            lead = max(first_used, int(np.searchsorted(starts, middle - 0.5 * want, side="right")) - 1)
            stop = int(np.searchsorted(starts, starts[lead + 1] + want, side="left"))
            stop = min(max(stop, lead + WARM_START_STROKES), kin.n_strokes)
            if stop - lead < WARM_START_STROKES or stop - lead >= kin.n_strokes - first_used:
                return None
            try:
                sub = TraceProblem(self.joint, self.data, self._requested_error_model, self.declared, self._keep,
                                   (lead, stop))
            except DataError:
                return None
            if sub.n <= 2 * len(self.joint.effects) + 10:
                return None
            self._warm_start = sub
        return sub

    def _binned(self, name: str, values: np.ndarray) -> np.ndarray:
        """Bin means of a per-sample column, every bin (kept with the trace: each problem on it shares them)."""
        binned = self._trace_cache.setdefault("binned", {})
        key = (name, id(values))
        if key not in binned:
            binned[key] = (values, self.bins.mean(values))  # the column stays alive, so its id stays its own
        return binned[key][1]

    # ------------------------------------------------------------------ model and scores

    def _sample_values(self, inputs: dict | None) -> dict:
        lo, hi = self._samples
        if inputs is None:
            if self._window is None:
                return self.sample_inputs
            return {k: (v if np.ndim(v) == 0 else v[lo:hi]) for k, v in self.sample_inputs.items()}
        out = {}
        for k, v in inputs.items():
            a = np.asarray(v, dtype=float)
            if a.ndim == 0 or (a.size and np.all(a == a.flat[0])):
                out[k] = np.full(1, float(a.flat[0]))  # an array: invalid values are marked, not raised
            else:
                out[k] = a[self._sample_row[lo:hi]]
        return out

    def _sample_conditions(self, others: Sequence[EffectSetting]) -> dict:
        """The conditions per sample (of the window) the steady torque's effects are given.

        Effects of known code (:data:`KNOWN_SOURCES`) get only the conditions they declare, so a steady
        torque that depends on none of the per-sample ones is one number (the same number as at every
        sample); a plug-in may read any condition, so with one every condition is given.
        """
        conds = self.sample_conditions
        if all(s.effect.source in KNOWN_SOURCES for s in others):
            needs = {c for s in others for c in s.effect.needs}
            conds = {k: v for k, v in conds.items() if k in needs}
        lo, hi = self._samples
        if self._window is not None:
            conds = {k: (v if np.ndim(v) == 0 else v[lo:hi]) for k, v in conds.items()}
        return conds

    def _path(self):
        """The Dahl steps of the path, the direction as floats (kept with the trace), for this problem's samples."""
        cache = self._trace_cache
        if "dahl_path" not in cache:
            cache["dahl_path"] = dahl_path(np.deg2rad(self.path_deg))
            cache["direction"] = np.asarray(self.kin.direction, dtype=float)
        if self._window is None:
            return cache["dahl_path"], cache["direction"]
        if self._window_path is None:  # kept: a long window's steps are laid out for the block-wise scan once
            lo, hi = self._samples
            self._window_path = (cache["dahl_path"].window(lo, hi), cache["direction"][lo:hi])
        return self._window_path

    @staticmethod
    def _kept(cache: OrderedDict, size: int, settings, inputs: dict | None, make):
        """``make()``, kept in ``cache`` (the last ``size``) by the effect settings when the inputs are the joint's."""
        if inputs is not None:
            return make()
        key = tuple((s.name, s.effect.kind, tuple(sorted(s.params.items()))) for s in settings)
        hit = cache.get(key)
        if hit is not None:
            cache.move_to_end(key)
            return hit
        cache[key] = out = make()
        if len(cache) > size:
            cache.popitem(last=False)
        return out

    def _steady(self, others: list[EffectSetting], inputs: dict | None) -> tuple[np.ndarray, np.ndarray | float]:
        """The steady running torque of the model and the effects but dahl and the fixed-sign ones, and the
        fixed-sign torques' sum (:func:`~bearingtrade.model.trace.fixed_sign_torque`), each per sample or one
        number [N*m].

        Kept for the last few effect settings: a fit's Jacobian step in the rest slope leaves it as it is.
        """
        def make():
            ev = evaluate(self._sample_values(inputs), effects=others, conditions=self._sample_conditions(others),
                          contact_cache=self._contacts, **self.joint.model_options)
            fixed = fixed_sign_torque(ev, others)
            return np.asarray(ev.torque_Nm, dtype=float) - fixed, fixed
        return self._kept(self._steady_cache, STEADY_CACHE_SIZE, others, inputs, make)

    def predict(self, settings: Sequence[EffectSetting], inputs: dict | None = None) -> TracePrediction:
        """The model along the trace (every sample), averaged over the kept bins."""
        def make():
            others, dahl = split_dahl(settings)
            path, direction = self._path()
            sigma = None if dahl is None else float(dahl.params["rest_slope_Nm_per_rad"])
            # the model along the path: trace_torque's steps, with the path and the steady torque kept
            steady, fixed = self._steady(others, inputs)
            torque, _ = along_path(steady, direction, sigma, path)
            torque = np.broadcast_to(torque + fixed, direction.shape)
            lo, hi = self._samples
            means = self.bins.mean(torque, lo, hi)
            b0 = int(self.bins.bin[max(lo, self.bins.used_from)])
            return TracePrediction(means[self.rows - b0], torque, "stateful Dahl" if dahl is not None else "Coulomb")
        return self._kept(self._cache, CACHE_SIZE, settings, inputs, make)

    def metrics(self, pred: np.ndarray) -> dict[str, Any]:
        """Error metrics [N*m]; percentages of the running torque (the signed torque crosses zero)."""
        out = metrics(self.y, pred)
        err = np.asarray(pred, dtype=float) - self.y
        ref = self.reference_Nm if self.reference_Nm > 0 else 1.0
        out.update({"bias_pct": float(100 * np.mean(err) / ref), "mape_pct": float(100 * np.mean(np.abs(err)) / ref),
                    "rms_pct": float(100 * np.sqrt(np.mean(err ** 2)) / ref), "pct_of": "the running torque",
                    "running_torque_Nm": self.reference_Nm})
        return out

    def percent(self, err: np.ndarray) -> np.ndarray:
        """Errors in % of the running torque."""
        ref = self.reference_Nm if self.reference_Nm > 0 else 1.0
        return 100 * np.asarray(err, dtype=float) / ref

    def row_labels(self) -> dict[str, np.ndarray]:
        """Each label column per bin: its first sample's cell, or ``first|last`` where the bin spans two."""
        out = {}
        for k, v in self.data.labels.items():
            cells = np.asarray(v, dtype=str)
            a, b = cells[self.bins.first[self.rows]], cells[self.bins.last[self.rows]]
            out[k] = np.where(a == b, a, np.char.add(np.char.add(a, "|"), b))
        return out

    def row_extras(self) -> dict[str, np.ndarray]:
        """Per-bin columns a table has not: its last line, its samples and its stroke."""
        return {"last_line": self.last_lines, "samples": self.samples,
                "stroke": self.bins.stroke[self.rows]}

    def cv_groups(self) -> tuple[np.ndarray, str]:
        """10 contiguous blocks of strokes (in time), or of bins when there are fewer than 10 strokes."""
        stroke = self.bins.stroke[self.rows]
        strokes = np.unique(stroke)
        if strokes.size >= 10:
            _, inv = np.unique(stroke, return_inverse=True)
            return (inv.ravel() * 10 // strokes.size).astype(int), "10 contiguous blocks of strokes (time)"
        return (np.arange(self.n) * 10 // self.n).astype(int), "10 contiguous blocks of bins (time)"

    @property
    def sigma_label(self) -> str:
        return {"stroke_noise": "+/-1 sd of each bin mean: its stroke's torque noise / sqrt(samples)",
                "sigma_column": f"+/-1 sd of each bin mean: {self.data.sigma_column} / sqrt(samples)",
                "declared": f"+/-1 sd of each bin mean: declared {self.declared.text() if self.declared else ''} "
                            f"/ sqrt(samples)",
                "none": "+/-1 sd estimated from the misfit (no noise floor; not a measurement uncertainty)",
                }[self.floor.source]

    def summary(self) -> dict[str, Any]:
        out = super().summary()
        out["trace"] = self.trace_summary()
        return out
