"""bearingtrade: friction of preloaded angular-contact ball-bearing joints (Todd/Johnson model).

Library use::

    from bearingtrade import load_joint, evaluate
    joint = load_joint("configs/hinge.toml")
    result = evaluate(joint.inputs, effects=joint.effects, **joint.model_options)
    result.torque_Nm, result.components_Nm

Only numpy is imported here; scipy and matplotlib are imported by the
functions that need them.
"""

from .effects import CONDITIONS, Effect, EffectContext, Param, effect
from .errors import BearingtradeError, ConfigError, DataError, FitError, PluginError
from .model import INPUT_KEYS, Evaluation, evaluate, torque

__version__ = "0.1.0"

__all__ = [
    "CONDITIONS", "Effect", "EffectContext", "Param", "effect", "BearingtradeError", "ConfigError",
    "DataError", "FitError", "PluginError", "INPUT_KEYS", "Evaluation", "evaluate", "torque",
    "load_joint", "__version__",
]


def load_joint(path=None, **kwargs):
    """Load a joint TOML (Table 1 when ``path`` is None); see :func:`bearingtrade.config.load_joint`."""
    from .config import load_joint as _load
    return _load(path, **kwargs)
