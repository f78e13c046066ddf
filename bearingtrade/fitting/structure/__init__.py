"""Residual structure tests: does a fitted model's standardized residual still depend on the data's columns?

:func:`residual_structure` runs the family (Kruskal-Wallis, serial correlation, periodogram,
interaction, and the label-column tests) under one Holm family-wise error rate; see
:mod:`bearingtrade.fitting.structure.family` for the method and its references.
"""

from .family import StructureReport, holm_adjust, residual_structure
from .interaction import interaction_test
from .kruskal import kruskal_test
from .periodogram import baluev_fap, periodogram_test
from .serial import serial_correlation, sweep_groups

__all__ = ["StructureReport", "baluev_fap", "holm_adjust", "interaction_test", "kruskal_test", "periodogram_test",
           "residual_structure", "serial_correlation", "sweep_groups"]
