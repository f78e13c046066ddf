"""One door to a problem: :func:`problem_for` builds a table's :class:`~bearingtrade.fitting.problem.Problem`
or a rig trace's :class:`~bearingtrade.fitting.rig.problem.TraceProblem`, so callers never choose by hand.

Both answer the same calls (compare, diagnose, fit); what differs between them is said by the problem
itself (``is_trace``, ``signed_torque``, ``searches_terms``, ``unit_of_rows()``, ``cv_groups()``,
``warm_start_problem()``), not by tests of its type.
"""

from __future__ import annotations

import numpy as np

from ..model import DeclaredNoise
from .problem import Problem
from .rig.problem import TraceProblem


def problem_for(joint, data, error_model: str = "auto", declared: DeclaredNoise | None = None,
                keep: np.ndarray | None = None) -> Problem:
    """The problem of ``data`` against ``joint``: a :class:`TraceProblem` for a rig trace, else a :class:`Problem`.

    Parameters
    ----------
    joint : the joint (its model options, effects and ``[measurement]`` declaration)
    data : the measurements (:class:`bearingtrade.io.measurements.Measurements`); a trace when ``data.trace`` is set
    error_model : one of :data:`bearingtrade.fitting.problem.ERROR_MODELS`
    declared : a declared measurement uncertainty (``--sigma``); default: the joint's ``[measurement]``
    keep : optional boolean mask over the data rows (a trace's: over its bins)
    """
    if getattr(data, "trace", None) is not None:
        return TraceProblem(joint, data, error_model, declared, keep)
    return Problem(joint, data, error_model, declared, keep)
