"""Unit conversions used at the edges. SI inside, always; these factors are applied only where
data enter (CSV columns, TOML keys with their unit in the name) or leave (tables, plots, JSON).
"""

#: One ounce-force inch in newton-metres (1 ozf = 0.27801385 N, 1 in = 0.0254 m).
NM_PER_OZIN = 7.0615518e-3
#: One pound-force inch in newton-metres.
NM_PER_LBFIN = 0.1129848290276167


def ozin(torque_Nm):
    """Torque in oz-in from N*m."""
    import numpy as np
    return np.asarray(torque_Nm) / NM_PER_OZIN


#: Magnitudes a measured torque (or its uncertainty) can have [N*m]: from below the resolution of the
#: finest torsion balances (1e-12) to far above any ball-bearing joint (1e6). A value outside is a unit
#: slip or a corrupt cell, and would underflow or overflow the weighted residuals (1/sigma^2).
TORQUE_MAGNITUDE_NM = (1e-12, 1e6)
#: Smallest time step of a rig trace [s] (a 1 GHz sample rate): finer steps overflow speeds.
MIN_TIME_STEP_S = 1e-9


def torque_magnitude_error(values, allow_zero: bool = True):
    """``(index, message)`` of the first torque whose magnitude is outside :data:`TORQUE_MAGNITUDE_NM`, or None.

    Parameters
    ----------
    values : array_like
        Torques or torque uncertainties [N*m] (signed values are judged by their magnitude).
    allow_zero : bool
        Whether an exact 0 is accepted (a reading; an uncertainty must be > 0 and is checked elsewhere).
    """
    import numpy as np
    v = np.abs(np.asarray(values, dtype=float)).reshape(-1)
    lo, hi = TORQUE_MAGNITUDE_NM
    bad = ((v < lo) & ~((v == 0) & allow_zero)) | (v > hi)
    if not bad.any():
        return None
    i = int(np.argmax(bad))
    return i, (f"{v[i]:.3g} N*m is outside the torques a rig measures ({lo:g} to {hi:g} N*m"
               + (", or 0" if allow_zero else "") + "): check the unit")


_REGISTRY = None


def unit_registry():
    """The shared :mod:`pint` unit registry, made on first use.

    pint is imported here, inside the function, and only by a column header whose unit the fast
    path of :mod:`bearingtrade.io.columns` does not know (``torque [mN*m]``, ``preload_lbf``): it
    costs about 0.3 s, which CLI start-up must not pay. ``cache_folder=":auto:"`` keeps pint's parsed
    definitions between runs (pint's own cache, in the user's cache folder).
    """
    global _REGISTRY
    if _REGISTRY is None:
        import pint
        try:
            _REGISTRY = pint.UnitRegistry(cache_folder=":auto:")
        except Exception:  # an unwritable cache folder: pint without its cache is only slower
            _REGISTRY = pint.UnitRegistry()
    return _REGISTRY
