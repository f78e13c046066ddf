"""Rig traces: a time series of joint angle and signed torque from a rig that turns the joint back and forth.

* :mod:`~bearingtrade.fitting.rig.kinematics`: smoothing, reversal detection, strokes, rotation and speed
  (:func:`kinematics`, :class:`Kinematics`), and the checks of time and torque;
* :mod:`~bearingtrade.fitting.rig.loops`: loop statistics per stroke and cycle, the loop table, the ripple
  spectrum;
* :mod:`~bearingtrade.fitting.rig.dahl_fit`: the free Dahl fit (:func:`fit_dahl`) and whether the rest slope
  is resolved;
* :mod:`~bearingtrade.fitting.rig.synthetic`: synthetic traces with their truth;
* :mod:`~bearingtrade.fitting.rig.problem`: :class:`TraceProblem`, compare, diagnose and fit on a trace's bin
  means (built by :func:`bearingtrade.fitting.factory.problem_for`). Its names are loaded on first use
  (PEP 562): it needs the model and the effects, which reading a trace (:mod:`bearingtrade.io.traces`) does not.
"""

from .dahl_fit import RESOLVED_DELTA_CHI2, DahlFit, angle_resolution_deg, fit_dahl, rest_slope_resolution
from .kinematics import (
    NOISE_FACTOR, SPEED_WINDOW_SAMPLES, STEP_FACTOR, Kinematics, angle_noise_deg, check_time, check_torque,
    detect_reversals, encoder_step_deg, group_median, kinematics, moving_average, play_operator,
    reversal_threshold_deg, stroke_path, turning_points,
)
from .loops import NOISE_WINDOW, LoopStats, loop_statistics, loop_table, ripple_spectrum
from .synthetic import SyntheticTrace, angle_history, synthetic_from_angle, synthetic_trace

_FROM_PROBLEM = ("BIN_SAMPLES", "TraceBins", "TracePrediction", "TraceProblem", "trace_bins")


def __getattr__(name: str):
    if name in _FROM_PROBLEM:
        from . import problem
        return getattr(problem, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_FROM_PROBLEM))

__all__ = [
    "BIN_SAMPLES", "NOISE_FACTOR", "NOISE_WINDOW", "RESOLVED_DELTA_CHI2", "SPEED_WINDOW_SAMPLES", "STEP_FACTOR",
    "DahlFit", "Kinematics", "LoopStats", "SyntheticTrace", "TraceBins", "TracePrediction", "TraceProblem",
    "angle_history", "angle_noise_deg", "angle_resolution_deg", "check_time", "check_torque", "detect_reversals",
    "encoder_step_deg", "fit_dahl", "group_median", "kinematics", "loop_statistics", "loop_table",
    "moving_average", "play_operator", "rest_slope_resolution", "reversal_threshold_deg", "ripple_spectrum",
    "stroke_path", "synthetic_from_angle", "synthetic_trace", "trace_bins", "turning_points",
]
