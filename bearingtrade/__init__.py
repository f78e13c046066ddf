"""bearingtrade: friction of preloaded angular-contact ball-bearing joints (Todd/Johnson model).

Library use::

    from bearingtrade import load_joint
    joint = load_joint("configs/hinge.toml")     # a frozen Joint (Table 1 when no path)
    e = joint.evaluate()                           # [model], [effects] and [conditions] apply
    e.torque_Nm, e.components_Nm
    joint.evaluate({"axial_preload_N": [55, 110, 220]}).torque_Nm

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
    "torque", "load_joint", "PAPER", "__version__",
]


def load_joint(path=None, **kwargs):
    """Load a joint TOML (Table 1 when ``path`` is None); see :func:`bearingtrade.io.config.load_joint`."""
    from .io.config import load_joint as _load
    return _load(path, **kwargs)
