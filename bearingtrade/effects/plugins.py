"""Loading user effects from Python files (``[plugins] files`` or ``--plugin``).

A plug-in file is ordinary Python that declares effects with
:func:`bearingtrade.effect`; every module-level :class:`~bearingtrade.Effect`
is collected. A plug-in is only ever executed because the user named its file.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import sys
import traceback
from pathlib import Path

from ..errors import PluginError
from ..files import decode_text, read_input
from ..spec import INPUT_KEYS
from . import BUILTIN_EFFECTS, NAME_RULE, Effect, valid_name


def load_plugin_file(path: str | Path) -> list[Effect]:
    """Execute one plug-in file and return the effects it declares (source = its path)."""
    p = Path(path)
    text = decode_text(read_input(p, PluginError, "a plug-in file"), p, PluginError)
    try:
        code = compile(text, str(p), "exec")
    except SyntaxError as exc:
        raise PluginError(f"{p}:{exc.lineno}: syntax error in plug-in: {exc.msg}") from None
    import hashlib  # only when a plug-in is loaded (keeps CLI start-up lean)
    digest = hashlib.sha1(str(p.resolve()).encode()).hexdigest()[:10]
    modname = f"bearingtrade_plugin_{p.stem}_{digest}"
    spec = importlib.util.spec_from_loader(modname, loader=None)
    module = importlib.util.module_from_spec(spec)
    module.__file__ = str(p)
    sys.modules[modname] = module
    try:
        exec(code, module.__dict__)
    except PluginError as exc:
        sys.modules.pop(modname, None)
        raise PluginError(f"{p}: {exc}") from None
    except SystemExit as exc:
        sys.modules.pop(modname, None)
        raise PluginError(f"{p}: the plug-in called exit ({exc.code!r}) while it was imported") from None
    except ImportError as exc:
        sys.modules.pop(modname, None)
        raise PluginError(f"{p}: import error in plug-in: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - any failure of user code is the user's to fix
        sys.modules.pop(modname, None)
        line = traceback.extract_tb(exc.__traceback__)[-1].lineno
        raise PluginError(f"{p}:{line}: plug-in raised {type(exc).__name__}: {exc}") from None
    found = [v for v in vars(module).values() if isinstance(v, Effect)]
    if not found:
        raise PluginError(f"{p}: declares no effects (decorate a function with @bearingtrade.effect(...))")
    return [dataclasses.replace(e, source=str(p)) for e in found]


#: Names an effect may not take: the paper's components and the model inputs (fitted like effects).
RESERVED_NAMES = {**{c: f"the model's {c} torque component" for c in ("spin", "conformity", "hysteresis")},
                  **{k: f"the model input {k}" for k in INPUT_KEYS}}


def build_registry(files: list[Path]) -> dict[str, Effect]:
    """Built-in effects plus those of the named plug-in files; a name clash is an error."""
    registry = dict(BUILTIN_EFFECTS)
    seen: set[Path] = set()
    for f in files:
        rp = Path(f).resolve()
        if rp in seen:
            continue
        seen.add(rp)
        for eff in load_plugin_file(f):
            if not valid_name(eff.name):  # an Effect built by hand, past the decorator's check
                raise PluginError(f"{f}: effect {eff.name!r}: an effect name must be {NAME_RULE}")
            if eff.name in RESERVED_NAMES:
                raise PluginError(f"{f}: effect {eff.name!r} has the name of {RESERVED_NAMES[eff.name]}; "
                                  f"use distinct names")
            if eff.name in BUILTIN_EFFECTS:
                raise PluginError(f"{f}: effect {eff.name!r} clashes with the built-in effect of that name; rename it")
            if eff.name in registry:
                raise PluginError(f"{f}: effect {eff.name!r} is already defined in {registry[eff.name].source}")
            registry[eff.name] = eff
    return registry
