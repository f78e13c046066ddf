"""bearingtrade: friction of preloaded angular-contact ball-bearing joints (Todd/Johnson model).

Library use::

    from bearingtrade import load_joint
    joint = load_joint("configs/hinge.toml")     # a frozen Joint (Table 1 when no path)
    e = joint.evaluate()                           # [model], [effects] and [conditions] apply
    e.torque_Nm, e.components_Nm
    joint.evaluate({"axial_preload_N": [55, 110, 220]}).torque_Nm

Measurements (each call returns a result with ``.report()`` and ``.as_dict()``, the CLI's ``--json``)::

    from bearingtrade import load_joint, read_measurements, compare, diagnose, fit
    data = read_measurements("examples/hinge_synthetic.csv", joint)
    print(diagnose(joint, data, sigma="2%").report())
    result = fit(joint, data, ["thermal_preload", "seal_drag"], sigma="2%")
    result.params, result.stderr, result.joint

The package is grouped by layer, imports running downward only (``tests/test_architecture.py``
holds the line): ``errors``/``units``/``spec``/``files`` (base), ``mechanics`` (pure physics),
``effects``, ``model``, ``studies`` and ``fitting``, ``io``, ``reporting``, ``cli``.

Nothing heavy is imported here: the names below load their modules on first use, and scipy and matplotlib
are imported by the functions that need them.

Reference
---------
The physics follows the Todd/Johnson friction model as used in "Friction Model of a Revolute Joint
for a Precision Deployable Spacecraft Structure" (the paper; :data:`PAPER`), with M. J. Todd and
K. L. Johnson, "A model for Coulomb torque hysteresis in ball bearings", Int. J. Mech. Sci. 29
(1987) 339-354, and K. L. Johnson, *Contact Mechanics*, Cambridge University Press (1985). The
reading of the paper's typos and ambiguous steps is in ``docs/interpretation.md``.
"""

from .errors import BearingtradeError, ConfigError, DataError, FitError, InputError, PluginError
from .version import __version__

#: The facade's names and the module each comes from, imported on first use (PEP 562): ``import
#: bearingtrade`` (and ``bearingtrade --version``) then costs no numpy, and a command imports only
#: what it uses.
_LAZY = {"CONDITIONS": "effects", "Effect": "effects", "EffectContext": "effects", "Param": "effects",
         "effect": "effects", "Evaluation": "model", "Joint": "model", "evaluate": "model", "torque": "model",
         "INPUT_KEYS": "spec", "INPUTS": "spec"}
_SUBPACKAGES = {"effects", "model", "mechanics", "studies", "fitting", "io", "reporting", "cli", "spec", "units",
                "files"}


def __getattr__(name: str):
    import importlib
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY) | _SUBPACKAGES)


#: The paper whose model and Table 1 joint this package implements.
PAPER = ("\"Friction Model of a Revolute Joint for a Precision Deployable Spacecraft Structure\" "
         "(Todd/Johnson ball-bearing friction: spin and conformity microslip, material hysteresis; Table 1 hinge)")

__all__ = [
    "CONDITIONS", "Effect", "EffectContext", "Param", "effect", "BearingtradeError", "ConfigError",
    "DataError", "FitError", "InputError", "PluginError", "INPUT_KEYS", "INPUTS", "Evaluation", "Joint", "evaluate",
    "torque", "load_joint", "read_measurements", "compare", "diagnose", "fit", "PAPER", "__version__",
]


def load_joint(path=None, **kwargs):
    """Load a joint TOML (Table 1 when ``path`` is None); see :func:`bearingtrade.io.config.load_joint`."""
    from .io.config import load_joint as _load
    return _load(path, **kwargs)


def read_measurements(path, joint, *, delimiter=None, decimal=None):
    """Read and check a measurement CSV against a joint; see :func:`bearingtrade.io.measurements.read_measurements`.

    Parameters
    ----------
    path : str or Path
        The CSV (``torque_Nm``, ``torque_ozin`` or ``breakaway_deg``, plus input and condition columns).
    joint : Joint
        The joint the rows are read against (Eq. 41 for breakaway angles, the inputs a column overrides).
    delimiter, decimal : str, optional
        Dialect overrides (default: detected).
    """
    from .io.measurements import read_measurements as _read
    return _read(path, joint, delimiter=delimiter, decimal=decimal)


def _analysis(joint, data, sigma, error_model):
    import os

    from .fitting.api import Analysis
    if isinstance(data, (str, os.PathLike)):
        data = read_measurements(data, joint)
    return Analysis(joint, data, sigma, error_model)


def compare(joint, data, sigma=None, *, error_model="auto"):
    """The model against measurements (``bearingtrade compare``): a :class:`~bearingtrade.fitting.api.Comparison`.

    Parameters
    ----------
    joint : Joint
        From :func:`load_joint`.
    data : str, Path or Measurements
        A CSV path, or what :func:`read_measurements` returned.
    sigma : None, str or number, optional
        Declared uncertainty (1 sd) as ``--sigma`` takes it (``"2%"``, ``"1e-5Nm"``, ``"2%,1e-5Nm"``)
        or a number [N*m]; default the joint's ``[measurement]``.
    error_model : str
        As ``--error-model`` (``"auto"`` by default).
    """
    return _analysis(joint, data, sigma, error_model).compare()


def diagnose(joint, data, sigma=None, *, error_model="auto", robust=False):
    """Rank every candidate effect and give a verdict (``bearingtrade diagnose``): a
    :class:`~bearingtrade.fitting.api.Diagnosis`. Arguments as :func:`compare`; ``robust`` as ``--robust``."""
    return _analysis(joint, data, sigma, error_model).diagnose(robust=robust)


def fit(joint, data, effects=(), sigma=None, *, free=(), hold_existing=False, error_model="auto", robust=False):
    """Fit effects and/or inputs (``bearingtrade fit``): a :class:`~bearingtrade.fitting.api.FitReport`.

    ``effects`` are effect names (``--with``), ``free`` config inputs (``--free``); ``hold_existing``
    keeps the joint's own effects at their values. The other arguments as :func:`compare`. The fitted
    joint is ``result.joint``.
    """
    return _analysis(joint, data, sigma, error_model).fit(effects, free, hold_existing, robust)
