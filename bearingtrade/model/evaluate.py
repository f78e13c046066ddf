"""The joint friction model: the paper's three components plus any switched-on effects.

``evaluate(inputs, ...)`` is the one place every effect plugs into. It

1. checks the inputs against their specs (:mod:`bearingtrade.spec`),
2. applies the input effects in order (e.g. an effective preload),
3. solves the contact state (Hertz, spin parameter, slip bands),
4. sums the paper's components (Eq. 35): ``spin``, ``conformity``, ``hysteresis``,
5. adds each torque effect as a component of its own name.

Inputs are keyed by the config names, which carry their unit (``axial_preload_N``,
``contact_angle_deg`` ...). The angle is converted to radians once, here, at the edge of the
physics; everything below is SI.

Domain. A scalar input outside its physical domain raises :class:`~bearingtrade.errors.InputError`
naming it. Inside array inputs, out-of-domain elements give NaN in every output (as pvlib
does) and are marked in :attr:`Evaluation.invalid`; callers that show numbers to people flag
or refuse those points.

Reference: the paper, "Friction Model of a Revolute Joint for a Precision Deployable Spacecraft
Structure" (see :data:`bearingtrade.PAPER`); the reading of its ambiguous steps is in
``docs/interpretation.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from .. import spec as spec_mod
from ..effects import EffectContext, EffectSetting, condition_values
from ..errors import InputError, PluginError
from ..mechanics import contact as contact_mod
from ..mechanics import friction, strip
from ..mechanics import geometry as geometry_mod
from ..mechanics import hertz as hertz_mod
from ..mechanics import spin as spin_mod

PAPER_COMPONENTS = ("spin", "conformity", "hysteresis")
#: Contact models: the paper's circular-formula semi-axes (default), elliptical Hertz (Hamrock-Brewe's
#: fits), or exact Hertz (complete elliptic integrals).
HERTZ_MODELS = ("circular", "elliptical", "exact")
#: The name of each in :mod:`bearingtrade.mechanics.contact`.
CONTACT_MODEL = {"circular": "circular", "elliptical": "hamrock-brewe", "exact": "exact"}
#: How the TOML contact angle is read: the operating angle (the paper's), or the free (unloaded) angle.
CONTACT_ANGLE_READINGS = geometry_mod.ANGLE_READINGS
KINEMATICS = strip.KINEMATICS


@dataclass(frozen=True)
class ContactState:
    """Per-ball contact quantities (arrays broadcast over the inputs). SI units.

    The unsuffixed fields belong to the inner contact (the paper's Eq. 7 takes M_z there);
    ``*_outer`` fields are the outer contact's. With the paper's circular formulas both
    contacts share b and eps, so the outer fields equal the inner ones.
    """

    ball_load_N: np.ndarray
    compression_parameter: np.ndarray
    conformity_ratio: np.ndarray
    outer_contact_radius_m: np.ndarray
    semi_major_axis_m: np.ndarray
    semi_minor_axis_inner_m: np.ndarray
    semi_minor_axis_outer_m: np.ndarray
    epsilon: np.ndarray
    delta: np.ndarray
    eta_1: np.ndarray
    eta_2: np.ndarray
    spin_coefficient: np.ndarray
    conformity_coefficient: np.ndarray
    semi_major_axis_outer_m: np.ndarray
    epsilon_outer: np.ndarray
    conformity_coefficient_outer: np.ndarray
    contact_angle_rad: np.ndarray
    n_balls: np.ndarray
    hertz: str = "circular"
    #: unloaded angle the operating angle was solved from (= contact_angle_rad when read as nominal)  [rad]
    free_contact_angle_rad: np.ndarray | None = None
    #: ``"nominal"`` (the TOML angle is the operating angle) or ``"free"``
    contact_angle: str = "nominal"
    #: conformity r_go/r_b of the outer contact (= conformity_ratio with one groove radius)  [-]
    conformity_ratio_outer: np.ndarray | None = None
    #: the two grooves differ (the paper's one-groove formulas, Eqs. 36-37, do not apply)
    separate_grooves: bool = False
    #: E' = E/(1 - nu^2)  [Pa]
    effective_modulus_Pa: np.ndarray | None = None
    #: curvature sums (1/R_xi, 1/R_yi, 1/R_xo, 1/R_yo)  [1/m]
    curvatures_m: tuple | None = None


@dataclass(frozen=True)
class Evaluation:
    """The model's answer: total torque, its components, and what it was computed from.

    ``invalid`` is None, or a boolean array marking the points whose inputs were outside their
    domain; every output is NaN there.
    """

    torque_Nm: np.ndarray
    components_Nm: dict[str, np.ndarray]
    contact: ContactState
    inputs: dict[str, np.ndarray]
    #: T/(n_b P r_b) [-], or a function that computes it (a fit asks for the torque alone)
    nondimensional_source: Any
    n_balls: np.ndarray
    invalid: np.ndarray | None = None

    @property
    def nondimensional_torque(self) -> np.ndarray:
        """``T/(n_b P r_b)`` [-] (Eq. 36 for the paper's terms), computed on first use."""
        value = self.__dict__.get("_nondimensional")
        if value is None:
            src = self.nondimensional_source
            value = src() if callable(src) else src
            object.__setattr__(self, "_nondimensional", value)
        return value


class _Once:
    """A value computed on first call and kept."""

    def __init__(self, fn: Callable[[], Any]):
        self._fn, self._value = fn, None

    def __call__(self) -> Any:
        if self._fn is not None:
            self._value, self._fn = self._fn(), None
        return self._value


def _model_name(hertz: str) -> str:
    """The :mod:`bearingtrade.mechanics.contact` name of a ``[model] hertz`` option."""
    return CONTACT_MODEL[hertz]


def grooves(inputs: Mapping[str, ArrayLike]) -> tuple[np.ndarray, np.ndarray, bool]:
    """Inner and outer groove radii r_gi, r_go [m], and whether they can differ.

    Parameters
    ----------
    inputs : mapping of array_like
        ``groove_radius_m`` [m] and optionally ``groove_radius_inner_m``, ``groove_radius_outer_m`` [m]
        (each defaults to ``groove_radius_m``).

    Returns
    -------
    tuple
        ``(r_gi, r_go, separate)``; ``separate`` is False when both come from ``groove_radius_m``
        or are given equal (scalars), so that the paper's one-groove formulas apply unchanged.
    """
    rgi = np.asarray(spec_mod.resolved(inputs, "groove_radius_inner_m"), dtype=float)
    rgo = np.asarray(spec_mod.resolved(inputs, "groove_radius_outer_m"), dtype=float)
    separate = (spec_mod.given(inputs, "groove_radius_inner_m") or spec_mod.given(inputs, "groove_radius_outer_m"))
    if separate and rgi.shape == rgo.shape and np.array_equal(rgi, rgo):
        separate = False
    return rgi, rgo, bool(separate)


def contact_state(inputs: Mapping[str, ArrayLike], kinematics: str = "cage", hertz: str = "circular",
                  free_contact_angle_deg: ArrayLike | None = None, contact_angle: str = "nominal") -> ContactState:
    """Solve the contact of one ball: load, Hertz semi-axes, eps, delta, C_z, C_r.

    Parameters
    ----------
    inputs : mapping of array_like
        Every key of :data:`bearingtrade.spec.INPUT_KEYS`, in the units its name carries
        (``axial_preload_N`` [N], ``contact_angle_deg`` [deg] -- the *operating* angle here --, radii [m],
        ``youngs_modulus_Pa`` [Pa]); optionally ``groove_radius_inner_m``, ``groove_radius_outer_m`` [m].
    kinematics : str
        ``"cage"`` (default) or ``"literal"`` spin kinematics [-].
    hertz : str
        ``"circular"`` (default), ``"elliptical"`` or ``"exact"`` contact model [-].
    free_contact_angle_deg : array_like, optional
        The unloaded angle [deg] the operating angle was solved from (recorded only); default: the
        operating angle.
    contact_angle : str
        How the TOML angle was read, ``"nominal"`` or ``"free"`` [-] (recorded only).

    Returns
    -------
    ContactState
        Per-ball loads [N], semi-axes [m], spin parameters and slip coefficients [-].

    Notes
    -----
    ``hertz="circular"``: Appendix Eqs. A3-A4, Eqs. 8, 16-20, 26, 28, 38-39, read as in
    ``docs/interpretation.md``. Both contacts share b, P and |eps| (Eq. 5), so C_ri = C_ro.
    ``hertz="elliptical"`` (beyond the paper): Hamrock-Brewe elliptical contact at each race,
    ``hertz="exact"``: exact Hertz from the complete elliptic integrals
    (:mod:`bearingtrade.mechanics.contact`; Johnson, *Contact Mechanics*, 1985, Sec. 4.2). For
    both, b_i != b_o; the spin is split between the contacts by Eq. 5, M_zi = M_zo
    (:func:`bearingtrade.mechanics.spin.split_spin`), and each contact gets its own eps, delta and C_r.

    Separate groove radii (beyond the paper): each contact takes b (and its conformity
    ``c_k = r_gk/r_b`` in Eq. 16) from its own groove. With the circular formulas the two b then
    differ too, so the spin is split by Eq. 5 exactly as for the elliptical models; with equal
    radii the split is the paper's equal one and nothing changes.
    """
    if hertz not in HERTZ_MODELS:
        raise ValueError(f"hertz must be one of {HERTZ_MODELS}, not {hertz!r}")
    beta = np.deg2rad(np.asarray(inputs["contact_angle_deg"], dtype=float))
    n_b = np.asarray(inputs["bearings"], dtype=float) * np.asarray(inputs["balls_per_bearing"], dtype=float)
    rb = np.asarray(inputs["ball_radius_m"], dtype=float)
    ri = np.asarray(inputs["inner_race_radius_m"], dtype=float)
    rgi, rgo, separate = grooves(inputs)
    load = hertz_mod.ball_normal_load(inputs["axial_preload_N"], inputs["balls_per_bearing"], beta)
    ro = hertz_mod.outer_contact_radius(ri, rb, beta)
    c = hertz_mod.conformity_ratio(rgi, rb)
    c_o = hertz_mod.conformity_ratio(rgo, rb) if separate else c
    e_prime = contact_mod.effective_modulus(inputs["youngs_modulus_Pa"], inputs["poisson_ratio"])
    cx_i, cx_o = 1.0 / rb + 1.0 / ri, 1.0 / rb - 1.0 / ro
    cy_i = 1.0 / rb - 1.0 / rgi
    cy_o = 1.0 / rb - 1.0 / rgo if separate else cy_i
    if hertz == "circular":
        k = hertz_mod.hertz_elastic_constant(inputs["youngs_modulus_Pa"], inputs["poisson_ratio"])
        b = b_o = hertz_mod.contact_semi_major_axis(load, k, rb, rgi)
        a_i = hertz_mod.contact_semi_minor_axis_inner(load, k, rb, ri)
        a_o = hertz_mod.contact_semi_minor_axis_outer(load, k, rb, ro)
        if separate:
            b_o = hertz_mod.contact_semi_major_axis(load, k, rb, rgo)
        else:
            eps = eps_o = strip.spin_parameter(rb, b, c, beta, ri, ro, kinematics)
    else:
        model = _model_name(hertz)
        k_i = contact_mod.contact_constants(e_prime, cx_i, cy_i, model)
        k_o = contact_mod.contact_constants(e_prime, cx_o, cy_o, model)
        cube = np.cbrt(load)
        b, a_i = k_i.transverse_per_cbrt_load * cube, k_i.rolling_per_cbrt_load * cube
        b_o, a_o = k_o.transverse_per_cbrt_load * cube, k_o.rolling_per_cbrt_load * cube
    split = hertz != "circular" or separate
    if split:
        r_ei = strip.effective_radii(rb, c, beta, ri, ro)[0]
        r_eo = strip.effective_radii(rb, c_o, beta, ri, ro)[1]
        total = np.sin(beta) * (1.0 / ri + 1.0 / ro) * (0.5 if kinematics == "literal" else 1.0)
        eps, eps_o = spin_mod.split_spin(total, rb, b, b_o, r_ei, r_eo)
    delta = strip.band_half_width(eps)
    eta_1, eta_2 = strip.slip_bands(eps, delta)
    c_r = strip.conformity_coefficient(eta_1, eta_2)
    c_r_o = strip.conformity_coefficient(*strip.slip_bands(eps_o)) if split else c_r
    free = beta if free_contact_angle_deg is None else np.deg2rad(np.asarray(free_contact_angle_deg, dtype=float))
    return ContactState(
        ball_load_N=load, compression_parameter=hertz_mod.compression_parameter(load, inputs["youngs_modulus_Pa"], rb),
        conformity_ratio=c, outer_contact_radius_m=ro, semi_major_axis_m=b,
        semi_minor_axis_inner_m=a_i, semi_minor_axis_outer_m=a_o, epsilon=eps, delta=delta,
        eta_1=eta_1, eta_2=eta_2, spin_coefficient=strip.spin_coefficient(eta_1, eta_2),
        conformity_coefficient=c_r, semi_major_axis_outer_m=b_o, epsilon_outer=eps_o,
        conformity_coefficient_outer=c_r_o, contact_angle_rad=beta, n_balls=n_b, hertz=hertz,
        free_contact_angle_rad=free, contact_angle=contact_angle, conformity_ratio_outer=c_o,
        separate_grooves=separate, effective_modulus_Pa=e_prime,
        curvatures_m=(cx_i, cy_i, cx_o, cy_o),
    )


def paper_components(inputs: Mapping[str, ArrayLike], contact: ContactState) -> dict[str, np.ndarray]:
    """The three Todd/Johnson torques of the whole set (Eq. 35).

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs (``sliding_mu`` [-], ``hysteresis_loss_factor`` [-], ``ball_radius_m`` [m],
        ``inner_race_radius_m`` [m]).
    contact : ContactState
        The solved contact (:func:`contact_state`).

    Returns
    -------
    dict of ndarray
        ``spin``, ``conformity`` and ``hysteresis`` torques [N*m].
    """
    n_b, beta = contact.n_balls, contact.contact_angle_rad
    ri = np.asarray(inputs["inner_race_radius_m"], dtype=float)
    rb = np.asarray(inputs["ball_radius_m"], dtype=float)
    s = contact
    return {
        "spin": friction.spin_torque(n_b, inputs["sliding_mu"], s.ball_load_N, s.semi_major_axis_m,
                                     s.spin_coefficient, beta),
        "conformity": friction.conformity_torque(n_b, inputs["sliding_mu"], s.ball_load_N, s.semi_major_axis_m, rb,
                                                 s.conformity_coefficient, s.conformity_coefficient_outer,
                                                 ri, s.outer_contact_radius_m, s.semi_major_axis_outer_m),
        "hysteresis": friction.hysteresis_torque(n_b, inputs["hysteresis_loss_factor"], s.ball_load_N, rb,
                                                 s.semi_minor_axis_inner_m, s.semi_minor_axis_outer_m,
                                                 ri, s.outer_contact_radius_m),
    }


def eq37_coefficients(inputs: Mapping[str, ArrayLike], contact: ContactState
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Eq. 37's ``A1, A2, A3`` [-] for the circular model (None for other contact models).

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs (``sliding_mu`` [-], ``hysteresis_loss_factor`` [-], radii [m]).
    contact : ContactState
        The solved contact.

    Returns
    -------
    tuple of ndarray, or None
        ``(A1, A2, A3)`` [-]; their constants hold for the circular formulas with one groove
        radius only (None otherwise).
    """
    if contact.hertz != "circular" or contact.separate_grooves:
        return None
    rb = np.asarray(inputs["ball_radius_m"], dtype=float)
    return friction.nondimensional_coefficients(
        inputs["sliding_mu"], inputs["hysteresis_loss_factor"], contact.contact_angle_rad,
        np.asarray(inputs["inner_race_radius_m"], dtype=float) / rb, contact.outer_contact_radius_m / rb,
        contact.spin_coefficient, contact.conformity_coefficient, contact.conformity_coefficient_outer)


def nondimensional(inputs: Mapping[str, ArrayLike], contact: ContactState,
                   components: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
    """``T/(n_b P r_b)`` [-] from Eq. 36 (not from Eq. 35; the tests check that they agree).

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs (``poisson_ratio`` [-], ``ball_radius_m`` [m] ...).
    contact : ContactState
        The solved contact.
    components : mapping of ndarray, optional
        The paper's components [N*m] when already computed (:func:`paper_components`); used
        where Eq. 36 does not apply.

    Returns
    -------
    ndarray
        The nondimensional torque [-]. Eq. 36's constants hold for the circular formulas with
        one groove radius only; otherwise it is Eq. 35 divided by ``n_b P r_b``.
    """
    rb = np.asarray(inputs["ball_radius_m"], dtype=float)
    if contact.hertz != "circular" or contact.separate_grooves:
        comps = components if components is not None else paper_components(inputs, contact)
        total = sum(comps[k] for k in PAPER_COMPONENTS)
        return total / (contact.n_balls * contact.ball_load_N * rb)
    s = contact
    return friction.nondimensional_torque(
        s.compression_parameter, s.conformity_ratio, inputs["poisson_ratio"], inputs["sliding_mu"],
        inputs["hysteresis_loss_factor"], s.contact_angle_rad, np.asarray(inputs["inner_race_radius_m"]) / rb,
        s.outer_contact_radius_m / rb, s.spin_coefficient, s.conformity_coefficient, s.conformity_coefficient)


def _check_effect_type(name: str, source: str, value) -> None:
    """Refuse a return value whose type is no quantity: booleans, text, dates (complex: :func:`_check_effect_output`).

    ``np.asarray(True, float)`` is 1.0, so without this a flag would pass as 1 N*m.
    """
    where = f"effect {name!r} ({source})"
    if value is None:
        raise PluginError(f"{where} returned None, not a torque or an input value (does the function end with "
                          f"`return ...`?)")
    kind = value.dtype.kind if isinstance(value, (np.ndarray, np.generic)) else np.asarray(value).dtype.kind \
        if isinstance(value, (bool, list, tuple)) else None
    if kind == "b":
        raise PluginError(f"{where} returned booleans (True/False), not a torque or an input value; return "
                          f"numbers in the unit the effect declares (e.g. N*m), such as np.where(flag, c_Nm, 0.0)")
    if kind is not None and kind not in "iufO":  # an object array is judged by its conversion to float
        what = {"c": "complex numbers", "U": "text", "S": "bytes", "M": "dates", "m": "time spans"}.get(kind, "objects")
        raise PluginError(f"{where} returned {what} (dtype {np.asarray(value).dtype}), not numbers")


def _check_effect_output(name: str, source: str, value, shape, nonnegative: bool) -> np.ndarray:
    where = f"effect {name!r} ({source})"
    if np.iscomplexobj(value):
        raise PluginError(f"{where} returned complex numbers; a torque or input must be real")
    _check_effect_type(name, source, value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise PluginError(f"{where} returned {type(value).__name__}, not numbers") from None
    try:
        arr = np.broadcast_to(arr, shape)
    except ValueError:
        raise PluginError(f"{where} returned shape {arr.shape}; expected one value or shape {shape}") from None
    if not np.all(np.isfinite(arr)):
        raise PluginError(f"{where} returned NaN or inf")
    if nonnegative and np.any(arr < 0):
        raise PluginError(f"{where} returned a negative drag torque (min {arr.min():.3g} N*m)")
    return arr


#: A total below ``-NEGATIVE_RTOL * sum(|component|)`` is negative; above it, rounding (Dahl's 1 - exp(0) = 0).
NEGATIVE_RTOL = 1e-9


def negative_total_error(ev: "Evaluation") -> str | None:
    """Why an evaluation's total torque is negative, naming the effects that made it so; None when it is not.

    The model's torque is the magnitude of a friction torque, which opposes the motion (the signed
    trace torque is ``direction * T``); the paper's three components are never negative, so only an
    effect (a plug-in returning a signed value) can take the total below zero. Used by
    :meth:`bearingtrade.model.Joint.evaluate`, so every command that reports a torque refuses it;
    fits call :func:`evaluate` directly and may pass through such values on the way.

    Parameters
    ----------
    ev : Evaluation
        The result of :func:`evaluate` (total and components [N*m]).

    Returns
    -------
    str or None
        The message (point count, lowest total [N*m], the effects' negative parts [N*m]).
    """
    total = np.asarray(ev.torque_Nm, dtype=float)
    with np.errstate(invalid="ignore"):
        if not np.any(total < 0):  # the usual case, one pass (a 20-million-point map builds nothing more)
            return None
    comps = {k: np.broadcast_to(np.asarray(v, dtype=float), total.shape) for k, v in ev.components_Nm.items()}
    scale = sum((np.abs(v) for v in comps.values()), np.zeros(total.shape))
    with np.errstate(invalid="ignore"):
        bad = total < -NEGATIVE_RTOL * scale
    if not np.any(bad):
        return None
    i = np.unravel_index(int(np.nanargmin(np.where(bad, total, np.nan))), total.shape) if total.ndim else ()
    culprits = [f"{k!r} adds {float(v[i]):.4g} N*m" for k, v in comps.items()
                if k not in PAPER_COMPONENTS and float(v[i]) < 0]
    count = int(np.count_nonzero(bad))
    at = "" if total.ndim == 0 else f" at {count} of {total.size} points, the lowest"
    return (f"the total friction torque is negative{at} {float(total[i]):.4g} N*m"
            + (f" (effect {', '.join(culprits)})" if culprits else "")
            + ": a friction torque opposes the motion, so its magnitude cannot fall below 0; bound the effect's "
              "parameters (Param bounds) or make it keep the total >= 0 (a torque that drives the joint belongs "
              "in [drive] available)")


def _impossible_contact(values, contact: ContactState, invalid):
    """A contact semi-axis at or beyond the ball radius is impossible (the ball would be flattened past its
    centre): a scalar evaluation raises with the likely unit slip named; array points are marked invalid."""
    rb = np.asarray(values["ball_radius_m"], dtype=float)
    with np.errstate(invalid="ignore"):
        big = np.maximum(np.maximum(contact.semi_major_axis_m, contact.semi_major_axis_outer_m),
                         np.maximum(contact.semi_minor_axis_inner_m, contact.semi_minor_axis_outer_m)) / rb
        bad = ~(big < 1.0)
    if invalid is not None:
        bad = bad & ~np.broadcast_to(invalid, np.broadcast_shapes(np.shape(bad), np.shape(invalid)))
    if not np.any(bad):
        return invalid
    if all(np.ndim(v) == 0 for v in values.values()):
        hint = spec_mod.unit_slip_hint(values)
        raise InputError(f"impossible contact: the contact semi-axis is {float(np.max(big)):.3g} times the ball "
                         f"radius (it must be far below 1: Hertz contact needs a small contact patch)"
                         + (f"; likely a unit slip: {hint}" if hint else "; check the units of the inputs"))
    return bad if invalid is None else (np.broadcast_to(invalid, np.shape(bad)) | bad)


def _call_effect(setting: EffectSetting, ctx: EffectContext):
    try:
        with np.errstate(all="ignore"):
            return setting.effect.func(ctx, **setting.params)
    except PluginError:
        raise
    except Exception as exc:  # noqa: BLE001 - a user's effect that fails is the user's to fix
        import traceback
        line = traceback.extract_tb(exc.__traceback__)[-1]
        key = exc.args[0] if isinstance(exc, KeyError) and exc.args else None
        if isinstance(key, str) and key not in ctx.conditions and key not in ctx.inputs:
            raise PluginError(f"effect {setting.name!r} ({setting.effect.source}:{line.lineno}) raised KeyError "
                              f"{key!r} while it was evaluated; if it reads ctx.conditions[{key!r}], declare it: "
                              f"needs=({key!r},) in @effect (an effect is handed the known conditions and the "
                              f"columns it declares)") from None
        raise PluginError(f"effect {setting.name!r} ({setting.effect.source}:{line.lineno}) raised "
                          f"{type(exc).__name__} while it was evaluated: {exc}") from None


def geometry(inputs: Mapping[str, ArrayLike]) -> geometry_mod.BearingGeometry:
    """The bearing of the joint as :class:`bearingtrade.mechanics.geometry.BearingGeometry` (inputs already validated).

    Parameters
    ----------
    inputs : mapping of array_like
        ``ball_radius_m``, ``inner_race_radius_m``, the groove radii [m], ``balls_per_bearing`` [-],
        ``youngs_modulus_Pa`` [Pa], ``poisson_ratio`` [-].

    Returns
    -------
    BearingGeometry
        One steel, ``E' = E/(1 - nu^2)`` (Hamrock & Anderson, NASA RP-1105, 1983).
    """
    rgi, rgo, _ = grooves(inputs)
    return geometry_mod.BearingGeometry(
        ball_radius_m=np.asarray(inputs["ball_radius_m"], dtype=float),
        inner_contact_radius_m=np.asarray(inputs["inner_race_radius_m"], dtype=float),
        inner_groove_radius_m=rgi, outer_groove_radius_m=rgo,
        balls_per_bearing=np.asarray(inputs["balls_per_bearing"], dtype=float),
        effective_modulus_Pa=contact_mod.effective_modulus(inputs["youngs_modulus_Pa"], inputs["poisson_ratio"]))


def operating_angle_deg(inputs: Mapping[str, ArrayLike]) -> np.ndarray:
    """Operating contact angle [deg] when ``contact_angle_deg`` is the free (unloaded) angle.

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs: ``contact_angle_deg`` [deg] is the free angle, ``axial_preload_N`` [N]
        the axial load of each bearing; geometry [m], ``youngs_modulus_Pa`` [Pa], ``poisson_ratio`` [-].

    Returns
    -------
    ndarray
        The loaded angle [deg], NaN where the solve did not converge or an input is invalid.

    Notes
    -----
    Harris's rigid-ring equilibrium under a thrust load, with the deflection constants of the
    exact Hertz contacts (:func:`bearingtrade.mechanics.geometry.operating_contact_angle`; Harris &
    Kotzalas, *Rolling Bearing Analysis*, 2007, ch. 7). The inner race radius R_i stays fixed.
    """
    free = np.deg2rad(np.asarray(inputs["contact_angle_deg"], dtype=float))
    with np.errstate(all="ignore"):
        beta = geometry_mod.operating_contact_angle(geometry(inputs), free, inputs["axial_preload_N"], "exact")
    return np.rad2deg(beta)


#: Inputs the contact state (and the operating angle) does not read: a change of only these reuses a cached
#: contact (tests/test_trace_workflows.py checks that contact_state ignores them).
FRICTION_KEYS = ("sliding_mu", "hysteresis_loss_factor", "moving_mass_kg", "cg_radius_m")


def _validated(values: Mapping[str, np.ndarray], cache: dict | None) -> np.ndarray | None:
    """:func:`bearingtrade.spec.validate` of the inputs, remembered in ``cache`` while they are the same.

    A fit evaluates the same data columns many times: the same array objects (kept alive by the
    cache, so their ids stay theirs) and the same scalar values need no second check.
    """
    if cache is None:
        return spec_mod.validate(values)
    key = tuple((k, ("id", id(v)) if v.size > 1 else ("value", float(v.reshape(-1)[0]) if v.size else None))
                for k, v in values.items())
    hit = cache.get("validated")
    if hit is not None and hit[0] == key:
        return hit[2]
    invalid = spec_mod.validate(values)
    cache["validated"] = (key, [v for v in values.values() if v.size > 1], invalid)
    return invalid


def _identity(values: Mapping[str, np.ndarray], keys) -> tuple:
    return tuple((k, "s", float(values[k])) if values[k].ndim == 0 else (k, "a", id(values[k])) for k in keys)


def _same_mask(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.array_equal(a, b))


def _recall(cache: dict | None, key):
    """The kept entry ``key`` (or None), marked the most recently used: a fit of an input effect keeps
    hitting one contact state while its cores change, and the contact must not be the one evicted."""
    if cache is None or key is None or key not in cache:
        return None
    cache[key] = hit = cache.pop(key)
    return hit


def _remember(cache: dict, key, value, values: Mapping[str, np.ndarray]) -> None:
    """Keep ``value`` under ``key``, evicting the least recently used of the two kept entries."""
    kept = [k for k in cache if k != "validated"]  # the input check is remembered beside them
    if len(kept) >= 2:  # a contact state and a core: each ~20 arrays of the inputs' size
        cache.pop(kept[0])
    cache[key] = (value, list(values.values()))  # the arrays stay alive, so their ids stay theirs


def evaluate(inputs: Mapping[str, ArrayLike], *, kinematics: str = "cage", hertz: str = "circular",
             effects: Iterable[EffectSetting] = (), conditions: Mapping[str, ArrayLike] | None = None,
             contact_angle: str = "nominal", contact_cache: dict | None = None) -> Evaluation:
    """Evaluate the joint friction torque and its breakdown.

    Parameters
    ----------
    inputs : mapping of array_like
        Every key of :data:`bearingtrade.spec.INPUT_KEYS`, scalars or arrays that broadcast
        together, in the unit each name carries ([N], [deg], [m], [Pa], [kg], [-]).
    kinematics : str
        ``"cage"`` (default) or ``"literal"`` spin kinematics [-].
    hertz : str
        ``"circular"`` (default, the paper), ``"elliptical"`` (Hamrock-Brewe) or ``"exact"`` contact [-].
    effects : iterable of EffectSetting
        Switched-on effects with their parameters (SI), applied in order.
    conditions : mapping of array_like, optional
        Test conditions (``speed_deg_s`` [deg/s], ``temperature_C`` [degC] ...); a missing known
        condition takes its neutral value (:data:`bearingtrade.effects.CONDITIONS`).
    contact_angle : str
        ``"nominal"`` (default, the paper: ``contact_angle_deg`` is the operating angle) or
        ``"free"`` (it is the unloaded angle; the operating angle under the preload after the input
        effects comes from :func:`operating_angle_deg`) [-].
    contact_cache : dict, optional
        A dict the caller keeps between calls [-]: the contact state (and the operating angle) is
        solved again only when an input it reads is a different array or scalar (all but
        :data:`FRICTION_KEYS`), the paper's components only when any input is (a fit of torque
        effects evaluates the same core many times, a fit of ``sliding_mu`` the same contact). The
        numbers are the same either way.

    Returns
    -------
    Evaluation
        ``components_Nm`` holds ``spin``, ``conformity``, ``hysteresis`` and one entry per torque
        effect [N*m]; their sum is ``torque_Nm`` [N*m].

    Raises
    ------
    InputError
        A scalar input outside its domain (the message names it), or, for scalar inputs, an
        operating-angle solve that does not converge (arrays: those points are marked invalid).
    PluginError
        An effect name that clashes with a component, or an effect that fails or returns
        something unphysical (the message names the effect).
    """
    if contact_angle not in CONTACT_ANGLE_READINGS:
        raise ValueError(f"contact_angle must be one of {CONTACT_ANGLE_READINGS}, not {contact_angle!r}")
    effects = list(effects)
    values = {k: np.asarray(inputs[k], dtype=float) for k in spec_mod.present_keys(inputs)}
    invalid = _validated(values, contact_cache)
    conds, _ = condition_values(effects, conditions or {})
    shape = np.broadcast_shapes(*(v.shape for v in values.values()), *(v.shape for v in conds.values()))

    for setting in effects:
        if setting.effect.kind != "input":
            continue
        out = _call_effect(setting, EffectContext(values, conds))
        if not isinstance(out, Mapping):
            raise PluginError(f"input effect {setting.name!r} ({setting.effect.source}) must return a dict of "
                              f"changed inputs, not {type(out).__name__}")
        for key, val in out.items():
            if key not in values:
                raise PluginError(f"input effect {setting.name!r} changed unknown input {key!r}")
            arr = _check_effect_output(setting.name, setting.effect.source, val, shape, False)
            ok = spec_mod.INPUTS[key].valid(arr) | (False if invalid is None else np.broadcast_to(invalid, shape))
            if not np.all(ok):
                bad = float(np.asarray(arr)[~ok].reshape(-1)[0])
                raise PluginError(f"input effect {setting.name!r} ({setting.effect.source}) made {key} = {bad:g}, "
                                  f"which {spec_mod.INPUTS[key].rule} ({spec_mod.INPUTS[key].unit})")
            values[key] = arr
    broken = spec_mod.cross_rule_errors(values) & (True if invalid is None else ~invalid)
    if np.any(broken):
        raise PluginError(f"the input effects made an impossible joint: {spec_mod.cross_rule_message(values)}")

    keys = tuple(values)
    core_key = contact_key = None
    if contact_cache is not None:
        core_key = ("core", kinematics, hertz, contact_angle, _identity(values, keys))
        contact_key = ("contact", kinematics, hertz, contact_angle,
                       _identity(values, tuple(k for k in keys if k not in FRICTION_KEYS)))
    core = _recall(contact_cache, core_key)
    found = _recall(contact_cache, contact_key)
    if found is not None and not _same_mask(found[0][3], invalid):
        found = None  # a friction input now marks other points invalid: solve again
    before = invalid
    if core is not None:
        contact, invalid, extra_shape, components, nondim_core = core[0]
        components = dict(components)
        shape = np.broadcast_shapes(shape, extra_shape)
    elif found is not None:
        contact, invalid, extra_shape, _ = found[0]
        shape = np.broadcast_shapes(shape, extra_shape)
    if core is None and found is None:
        free = None
        state_inputs = values
        extra_shape: tuple = ()
        if contact_angle == "free":
            beta = operating_angle_deg(values)
            failed = ~np.isfinite(beta) & (True if invalid is None else ~np.broadcast_to(invalid, np.shape(beta)))
            if np.any(failed):
                if np.ndim(beta) == 0:
                    raise InputError(f"the operating contact angle did not converge for the free angle "
                                     f"{float(values['contact_angle_deg']):g} deg under "
                                     f"{float(values['axial_preload_N']):g} N (rigid-ring equilibrium, exact Hertz); check the geometry or use "
                                     f"[model] contact_angle = \"nominal\"")
                invalid = failed if invalid is None else (np.broadcast_to(invalid, failed.shape) | failed)
            free = values["contact_angle_deg"]
            state_inputs = dict(values, contact_angle_deg=beta)
            extra_shape = np.shape(beta)
            shape = np.broadcast_shapes(shape, extra_shape)
        with np.errstate(all="ignore"):
            contact = contact_state(state_inputs, kinematics, hertz, free, contact_angle)
            invalid = _impossible_contact(values, contact, invalid)
        if contact_key is not None:
            _remember(contact_cache, contact_key, (contact, invalid, extra_shape, before), values)
    if core is None:
        with np.errstate(all="ignore"):
            components = paper_components(values, contact)
        paper = dict(components)

        def _core_nondim(values=values, contact=contact, paper=paper):
            with np.errstate(all="ignore"):
                return nondimensional(values, contact, paper)
        nondim_core = _Once(_core_nondim)
        if core_key is not None:
            _remember(contact_cache, core_key, (contact, invalid, extra_shape, dict(components), nondim_core), values)
    with np.errstate(all="ignore"):
        steady = None
        for late in (False, True):
            for setting in effects:
                eff = setting.effect
                if eff.kind != "torque" or eff.after_steady != late:
                    continue
                if setting.name in components:
                    raise PluginError(f"effect {setting.name!r} ({eff.source}) has the name of a torque component "
                                      f"already in the model; use distinct names")
                if late and steady is None:
                    steady = np.broadcast_to(sum(components.values()), shape)
                ctx = EffectContext(values, conds, contact, steady)
                out = _call_effect(setting, ctx)
                if not np.iscomplexobj(out):
                    _check_effect_type(setting.name, eff.source, out)
                if invalid is not None:
                    out = np.where(np.broadcast_to(invalid, shape), 0.0, np.broadcast_to(np.asarray(out, float), shape))
                components[setting.name] = _check_effect_output(setting.name, eff.source, out, shape, eff.nonnegative)
        total = np.broadcast_to(sum(components.values()), shape)
        n_b = contact.n_balls
    if invalid is not None:
        mask = np.broadcast_to(invalid, shape)
        total = np.where(mask, np.nan, total)
        invalid = mask
    extras = {k: v for k, v in components.items() if k not in PAPER_COMPONENTS}

    def _nondim(nondim_core=nondim_core, extras=extras, contact=contact, rb=values["ball_radius_m"],
                shape=shape, mask=invalid):
        # Eq. 36 covers the paper's three terms; effect torques are normalised the same way, T/(n_b P r_b)
        with np.errstate(all="ignore"):
            extra = sum(extras.values(), np.zeros(shape))
            nd = np.broadcast_to(nondim_core() + extra / (contact.n_balls * contact.ball_load_N * rb), shape)
        return nd if mask is None else np.where(mask, np.nan, nd)
    if invalid is not None:
        components = {k: np.where(invalid, np.nan, v) for k, v in components.items()}
    return Evaluation(torque_Nm=total, components_Nm=components, contact=contact, inputs=values,
                      nondimensional_source=_nondim, n_balls=n_b, invalid=invalid)


def torque(inputs: Mapping[str, ArrayLike], **kwargs) -> np.ndarray:
    """Total torque only [N*m]; see :func:`evaluate`.

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs, in the units their names carry ([N], [deg], [m], [Pa], [kg], [-]).
    **kwargs
        As for :func:`evaluate`.

    Returns
    -------
    ndarray
        The total friction torque of the set [N*m].
    """
    return evaluate(inputs, **kwargs).torque_Nm
