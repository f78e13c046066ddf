"""Measurements against the model: compare, diagnose, fit (layer 4; reads no files, see :mod:`bearingtrade.io`).

The public face is :class:`Analysis` (one joint against one set of measurements) with its three
calls, each returning a result that prints its own report (:mod:`bearingtrade.fitting.api`)::

    from bearingtrade.fitting import Analysis
    print(Analysis(joint, data, sigma="2%").diagnose().report())

The package root wraps the same calls and also reads a CSV path: :func:`bearingtrade.compare`,
:func:`bearingtrade.diagnose`, :func:`bearingtrade.fit`. Importing this package is light; scipy is
imported by the calls.
"""

from .api import Analysis, Comparison, Diagnosis, FitReport, Result, declared_sigma

__all__ = ["Analysis", "Comparison", "Diagnosis", "FitReport", "Result", "declared_sigma"]
