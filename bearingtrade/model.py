"""The joint friction model: the paper's three components plus any switched-on effects.

``evaluate(inputs, ...)`` is the one place every later effect plugs into. It

1. applies the input effects in order (e.g. effective preload),
2. solves the contact state (Hertz, spin parameter, slip bands),
3. sums the paper's components (Eq. 35): ``spin``, ``conformity``, ``hysteresis``,
4. adds each torque effect as a component of its own name.

Inputs are keyed by the config names, which carry their unit
(``axial_preload_N``, ``contact_angle_deg`` ...). The angle is converted to
radians here, at the edge of the physics; everything below is SI.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from . import friction, strip
from . import hertz as hertz_mod
from .effects import CONDITIONS, EffectContext, EffectSetting
from .errors import PluginError

#: The model inputs, by config key, in the order the tables show them.
INPUT_KEYS = (
    "axial_preload_N", "contact_angle_deg", "sliding_mu", "hysteresis_loss_factor",
    "ball_radius_m", "groove_radius_m", "inner_race_radius_m", "balls_per_bearing", "bearings",
    "youngs_modulus_Pa", "poisson_ratio", "moving_mass_kg", "cg_radius_m",
)

PAPER_COMPONENTS = ("spin", "conformity", "hysteresis")
#: Contact models: the paper's circular-formula semi-axes (default), or elliptical Hertz (Hamrock-Brewe).
HERTZ_MODELS = ("circular", "elliptical")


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
    hertz: str = "circular"


@dataclass(frozen=True)
class Evaluation:
    """The model's answer: total torque, its components, and what it was computed from."""

    torque_Nm: np.ndarray
    components_Nm: dict[str, np.ndarray]
    contact: ContactState
    inputs: dict[str, np.ndarray]
    nondimensional_torque: np.ndarray
    n_balls: np.ndarray


def contact_state(inputs: Mapping[str, ArrayLike], kinematics: str = "cage", hertz: str = "circular") -> ContactState:
    """Solve the contact of one ball: load, Hertz semi-axes, eps, delta, C_z, C_r.

    ``hertz="circular"`` (default): Appendix Eqs. A3-A4, Eqs. 8, 16-20, 26, 28, 38-39,
    read as NOTES 1-9. Both contacts share b, P and |eps| (Eq. 5 and NOTES 9), so C_ri = C_ro.

    ``hertz="elliptical"`` (a variant beyond the paper): Hamrock-Brewe elliptical contact
    at each race (:func:`hertz.elliptical_contact`), so b_i != b_o; the spin is split
    between the contacts by Eq. 5, M_zi = M_zo (:func:`strip.split_spin`), and each contact
    gets its own eps, delta and C_r.
    """
    if hertz not in HERTZ_MODELS:
        raise ValueError(f"hertz must be one of {HERTZ_MODELS}, not {hertz!r}")
    beta = np.deg2rad(inputs["contact_angle_deg"])
    rb = np.asarray(inputs["ball_radius_m"], dtype=float)
    rg = np.asarray(inputs["groove_radius_m"], dtype=float)
    ri = np.asarray(inputs["inner_race_radius_m"], dtype=float)
    load = hertz_mod.ball_normal_load(inputs["axial_preload_N"], inputs["balls_per_bearing"], beta)
    ro = hertz_mod.outer_contact_radius(ri, rb, beta)
    c = hertz_mod.conformity_ratio(rg, rb)
    if hertz == "circular":
        k = hertz_mod.hertz_elastic_constant(inputs["youngs_modulus_Pa"], inputs["poisson_ratio"])
        b = b_o = hertz_mod.contact_semi_major_axis(load, k, rb, rg)
        a_i = hertz_mod.contact_semi_minor_axis_inner(load, k, rb, ri)
        a_o = hertz_mod.contact_semi_minor_axis_outer(load, k, rb, ro)
        eps = eps_o = strip.spin_parameter(rb, b, c, beta, ri, ro, kinematics)
    else:
        transverse = 1.0 / (1.0 / rb - 1.0 / rg)
        b, a_i = hertz_mod.elliptical_contact(load, inputs["youngs_modulus_Pa"], inputs["poisson_ratio"],
                                              1.0 / (1.0 / rb + 1.0 / ri), transverse)
        b_o, a_o = hertz_mod.elliptical_contact(load, inputs["youngs_modulus_Pa"], inputs["poisson_ratio"],
                                                1.0 / (1.0 / rb - 1.0 / ro), transverse)
        r_ei, r_eo = strip.effective_radii(rb, c, beta, ri, ro)
        total = np.sin(beta) * (1.0 / ri + 1.0 / ro) * (0.5 if kinematics == "literal" else 1.0)
        eps, eps_o = strip.split_spin(total, rb, b, b_o, r_ei, r_eo)
    delta = strip.band_half_width(eps)
    eta_1, eta_2 = strip.slip_bands(eps, delta)
    c_r = strip.conformity_coefficient(eta_1, eta_2)
    c_r_o = c_r if hertz == "circular" else strip.conformity_coefficient(*strip.slip_bands(eps_o))
    return ContactState(
        ball_load_N=load, compression_parameter=hertz_mod.compression_parameter(load, inputs["youngs_modulus_Pa"], rb),
        conformity_ratio=c, outer_contact_radius_m=ro, semi_major_axis_m=b,
        semi_minor_axis_inner_m=a_i, semi_minor_axis_outer_m=a_o, epsilon=eps, delta=delta,
        eta_1=eta_1, eta_2=eta_2, spin_coefficient=strip.spin_coefficient(eta_1, eta_2),
        conformity_coefficient=c_r, semi_major_axis_outer_m=b_o, epsilon_outer=eps_o,
        conformity_coefficient_outer=c_r_o, hertz=hertz,
    )


def paper_components(inputs: Mapping[str, ArrayLike], contact: ContactState) -> dict[str, np.ndarray]:
    """The three Todd/Johnson torques of the whole set  [N*m] (Eq. 35)."""
    beta = np.deg2rad(inputs["contact_angle_deg"])
    n_b = np.asarray(inputs["bearings"], dtype=float) * np.asarray(inputs["balls_per_bearing"], dtype=float)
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


def nondimensional(inputs: Mapping[str, ArrayLike], contact: ContactState) -> np.ndarray:
    """``T/(n_b P r_b)`` from Eq. 36 (not from Eq. 35; tests check they agree).

    Eq. 36's constants hold for the circular formulas only; for the elliptical variant the
    nondimensional torque is Eq. 35 divided by n_b P r_b.
    """
    if contact.hertz != "circular":
        n_b = np.asarray(inputs["bearings"], dtype=float) * np.asarray(inputs["balls_per_bearing"], dtype=float)
        total = sum(paper_components(inputs, contact).values())
        return total / (n_b * contact.ball_load_N * np.asarray(inputs["ball_radius_m"], dtype=float))
    beta = np.deg2rad(inputs["contact_angle_deg"])
    rb = np.asarray(inputs["ball_radius_m"], dtype=float)
    s = contact
    return friction.nondimensional_torque(
        s.compression_parameter, s.conformity_ratio, inputs["poisson_ratio"], inputs["sliding_mu"],
        inputs["hysteresis_loss_factor"], beta, np.asarray(inputs["inner_race_radius_m"]) / rb,
        s.outer_contact_radius_m / rb, s.spin_coefficient, s.conformity_coefficient, s.conformity_coefficient)


def _check_effect_output(name: str, source: str, value, shape, nonnegative: bool) -> np.ndarray:
    where = f"effect {name!r} ({source})"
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


def evaluate(inputs: Mapping[str, ArrayLike], *, kinematics: str = "cage", hertz: str = "circular",
             effects: Iterable[EffectSetting] = (), conditions: Mapping[str, ArrayLike] | None = None
             ) -> Evaluation:
    """Evaluate the joint friction torque and its breakdown.

    Parameters
    ----------
    inputs : every key of :data:`INPUT_KEYS`; scalars or arrays that broadcast
        together (units as in the key names)
    kinematics : ``"cage"`` (default) or ``"literal"`` spin kinematics (NOTES 9)
    hertz : ``"circular"`` (default, the paper) or ``"elliptical"`` contact (Hamrock-Brewe)
    effects : switched-on effects with their parameters, applied in order
    conditions : test-condition arrays (``speed_deg_s``...); a missing known
        condition takes its neutral value (:data:`bearingtrade.effects.CONDITIONS`)

    Returns
    -------
    :class:`Evaluation`; ``components_Nm`` holds ``spin``, ``conformity``,
    ``hysteresis`` and one entry per torque effect. Their sum is ``torque_Nm``.
    """
    effects = list(effects)
    values = {k: np.asarray(inputs[k], dtype=float) for k in INPUT_KEYS}
    conds = {k: np.asarray(v, dtype=float) for k, v in (conditions or {}).items()}
    for setting in effects:
        for need in setting.effect.needs:
            if need not in conds:
                if need in CONDITIONS:
                    conds[need] = np.asarray(CONDITIONS[need].neutral)
                else:
                    raise PluginError(f"effect {setting.name!r} needs condition {need!r}; give it as a data "
                                      f"column or in [conditions]")
    shape = np.broadcast_shapes(*(v.shape for v in values.values()), *(v.shape for v in conds.values()))

    for setting in effects:
        if setting.effect.kind != "input":
            continue
        out = setting.effect.func(EffectContext(values, conds), **setting.params)
        if not isinstance(out, Mapping):
            raise PluginError(f"input effect {setting.name!r} ({setting.effect.source}) must return a dict of "
                              f"changed inputs, not {type(out).__name__}")
        for key, val in out.items():
            if key not in values:
                raise PluginError(f"input effect {setting.name!r} changed unknown input {key!r}")
            values[key] = _check_effect_output(setting.name, setting.effect.source, val, shape, False)

    contact = contact_state(values, kinematics, hertz)
    components = paper_components(values, contact)
    steady = None
    for late in (False, True):
        for setting in effects:
            eff = setting.effect
            if eff.kind != "torque" or eff.after_steady != late:
                continue
            if late and steady is None:
                steady = np.broadcast_to(sum(components.values()), shape)
            ctx = EffectContext(values, conds, contact, steady)
            name = setting.name if setting.name not in components else f"{setting.name}_{len(components)}"
            components[name] = _check_effect_output(setting.name, eff.source, eff.func(ctx, **setting.params),
                                                    shape, eff.nonnegative)
    total = np.broadcast_to(sum(components.values()), shape)
    n_b = values["bearings"] * values["balls_per_bearing"]

    # Eq. 36 covers the paper's three terms; effect torques are normalised the same way, T/(n_b P r_b)
    extra = sum((v for k, v in components.items() if k not in PAPER_COMPONENTS), np.zeros(shape))
    nondim = nondimensional(values, contact) + extra / (n_b * contact.ball_load_N * values["ball_radius_m"])
    return Evaluation(torque_Nm=total, components_Nm=components, contact=contact, inputs=values,
                      nondimensional_torque=nondim, n_balls=n_b)


def torque(inputs: Mapping[str, ArrayLike], **kwargs) -> np.ndarray:
    """Total torque only  [N*m]; see :func:`evaluate`."""
    return evaluate(inputs, **kwargs).torque_Nm
