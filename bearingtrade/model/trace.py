"""The model on a rig trace: the signed friction torque along an angle history, Dahl state carried.

On a table every row is an independent, steady measurement and :func:`~bearingtrade.model.evaluate`
gives its torque. A trace (time, joint angle, signed torque; :mod:`bearingtrade.io.traces`) is one
motion, and its torque depends on the path:

* the **steady running torque** ``T_ss >= 0`` at each sample is the paper's model plus every
  switched-on effect *except* ``dahl``, evaluated at that sample's conditions (``speed_deg_s``,
  ``angle_deg``, ``direction``, ``temperature_C`` ...): :func:`~bearingtrade.model.evaluate`, unchanged;
* every torque effect is friction: it adds to the magnitude ``T_ss`` and so takes the direction's
  sign with it, **except** an effect declared ``fixed_sign=True`` (the built-in ``rig_offset``, a
  plug-in's gravity unbalance or cable preload): its torque ``T_fix`` is added to the signed torque
  as it is, ``T = direction x T_ss + T_fix`` (or the Dahl torque on ``T_ss`` plus ``T_fix``), and is
  not part of ``T_ss``;
* **with** the ``dahl`` effect switched on, the torque is the *stateful* Dahl model along the path,
  ``dT/dtheta = sigma (1 - sgn(dtheta) T / T_ss)`` (:func:`bearingtrade.mechanics.dahl.dahl_torque`,
  exact per step): after each reversal it starts from the torque the last stroke reached (about
  ``-T_ss`` after a full stroke, less after a partial one) and pre-rolls towards ``+T_ss`` over an
  angle of a few ``T_ss / sigma``. The built-in ``dahl`` effect of :func:`evaluate` is its *from-rest*
  form, ``T_ss (1 - exp(-sigma phi / T_ss))``, which starts every stroke from zero torque: on a trace
  it would halve the loop's width at each reversal, so here it is replaced by the stateful form
  (same parameter ``rest_slope_Nm_per_rad``);
* **without** it, the torque is ``direction * T_ss``: Coulomb friction, a rectangular loop.

The path is the trace's clean angle (monotone within each stroke, continuous at reversals;
:class:`bearingtrade.fitting.traces.Kinematics`); the state at the first sample is an input (rest,
zero torque, by default: the state at the start of a record is unknown, so comparisons leave the
first stroke out).

Reference: Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12) (1976)
1675-1682 (paper ref. 22); the steady torque: the paper's Eq. 35 and the effects.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..effects import EffectSetting
from ..errors import InputError
from ..mechanics.dahl import DahlPath, dahl_path, dahl_torque
from .evaluate import Evaluation, evaluate

#: The effect whose from-rest form the trace model replaces by the stateful one.
DAHL = "dahl"
#: Floor of the steady torque fed to the Dahl model, as a fraction of its mean (a plug-in ripple larger
#: than the friction would otherwise make T_ss <= 0, where Dahl's law is undefined).
STEADY_FLOOR = 1e-6


@dataclass(frozen=True)
class TraceEvaluation:
    """The model along a trace, per sample.

    ``torque_Nm``: signed torque [N*m]; ``steady_Nm``: the steady running torque ``T_ss >= 0``
    [N*m]; ``rest_slope_Nm_per_rad``: the Dahl rest slope used, or None (Coulomb loop);
    ``steady``: the :class:`~bearingtrade.model.Evaluation` of ``T_ss`` and the fixed-sign torques
    (its components, contact state); ``floored``: samples where ``T_ss`` was raised to the floor before
    the Dahl model; ``fixed_Nm``: the fixed-sign torques' sum, added as it is [N*m] (0 without any).
    """

    torque_Nm: np.ndarray
    steady_Nm: np.ndarray
    rest_slope_Nm_per_rad: float | None
    steady: Evaluation
    floored: int = 0
    fixed_Nm: np.ndarray | float = 0.0

    @property
    def form(self) -> str:
        """``"stateful Dahl"`` or ``"Coulomb"``: what the model's loop is."""
        return "stateful Dahl" if self.rest_slope_Nm_per_rad is not None else "Coulomb"


def split_dahl(effects: Iterable[EffectSetting]) -> tuple[list[EffectSetting], EffectSetting | None]:
    """The effects that make the steady torque, and the ``dahl`` setting (or None).

    Parameters
    ----------
    effects : iterable of EffectSetting
        Switched-on effects [-].

    Returns
    -------
    others : list of EffectSetting
    dahl : EffectSetting or None
    """
    others, dahl = [], None
    for s in effects:
        if s.name == DAHL:
            dahl = s
        else:
            others.append(s)
    return others, dahl


def fixed_sign_torque(ev: Evaluation, effects: Iterable[EffectSetting]) -> np.ndarray | float:
    """The sum of the fixed-sign torque effects' components of an evaluation [N*m] (0.0 without any).

    Parameters
    ----------
    ev : Evaluation
        The evaluation of the steady torque with every effect but ``dahl`` [N*m].
    effects : iterable of EffectSetting
        The switched-on effects [-].

    Returns
    -------
    ndarray or float
        ``sum T_fix`` [N*m]: added to the signed torque as it is, not to ``T_ss``.
    """
    names = [s.name for s in effects if s.effect.kind == "torque" and s.effect.fixed_sign]
    if not names:
        return 0.0
    return np.asarray(sum(np.asarray(ev.components_Nm[n], dtype=float) for n in names), dtype=float)


def trace_torque(inputs: Mapping[str, ArrayLike], *, path_deg: ArrayLike, direction: ArrayLike,
                 effects: Sequence[EffectSetting] = (), conditions: Mapping[str, ArrayLike] | None = None,
                 kinematics: str = "cage", hertz: str = "circular", contact_angle: str = "nominal",
                 initial_torque_Nm: float = 0.0, path: DahlPath | None = None) -> TraceEvaluation:
    """Signed friction torque along an angle history: steady torque from the model, Dahl state carried.

    Parameters
    ----------
    inputs : mapping of array_like
        Every model input (:data:`bearingtrade.spec.INPUT_KEYS`, and any optional one), scalars or one per sample, in the
        units their names carry ([N], [deg], [m], [Pa], [kg], [-]).
    path_deg : array_like
        The angle path the Dahl state is driven along, 1-D, one per sample [deg] (a trace's clean
        angle: monotone within each stroke).
    direction : array_like
        Direction of motion per sample, +1 or -1 [-] (the Coulomb form's sign).
    effects : sequence of EffectSetting
        Switched-on effects; ``dahl`` selects the stateful form with its ``rest_slope_Nm_per_rad``
        [N*m/rad], the others make the steady torque.
    conditions : mapping of array_like, optional
        Conditions per sample (``speed_deg_s`` [deg/s], ``angle_deg`` [deg], ``rotation_deg``
        [deg], ``direction`` [-], ``temperature_C`` [degC] ...).
    kinematics, hertz, contact_angle : str
        The ``[model]`` variants [-], as for :func:`~bearingtrade.model.evaluate`.
    initial_torque_Nm : float
        Torque at the first sample [N*m]; 0 is the joint at rest.
    path : DahlPath, optional
        :func:`bearingtrade.mechanics.dahl.dahl_path` of ``path_deg`` in rad [rad], to skip
        recomputing its steps (a fit evaluates one path many times); the numbers are the same.

    Returns
    -------
    TraceEvaluation

    Raises
    ------
    InputError
        A path and a direction of different lengths, or inputs that give no finite steady torque.

    Notes
    -----
    With ``dahl``: ``T = dahl_torque(theta, T_ss, sigma) + T_fix`` (exact step solution of Dahl's ODE with
    ``T_ss`` constant over a step; :func:`bearingtrade.mechanics.dahl.dahl_torque`), ``T_ss`` floored at
    ``1e-6`` of its mean. Without: ``T = direction * T_ss + T_fix``. ``T_fix`` is the sum of the
    fixed-sign torque effects (:func:`fixed_sign_torque`; 0 without any).

    References
    ----------
    Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12) (1976)
    1675-1682; the paper's Eq. 35 for the steady torque.
    """
    path_arr = np.asarray(path_deg, dtype=float)
    sign = np.asarray(direction, dtype=float)
    if path_arr.ndim != 1 or sign.shape != path_arr.shape:
        raise InputError(f"a trace needs one path angle and one direction per sample (got shapes {path_arr.shape} "
                         f"and {sign.shape})")
    others, dahl = split_dahl(effects)
    ev = evaluate(inputs, effects=others, conditions=conditions, kinematics=kinematics, hertz=hertz,
                  contact_angle=contact_angle)
    fixed = fixed_sign_torque(ev, others)
    steady = np.broadcast_to(np.asarray(ev.torque_Nm, dtype=float) - fixed, path_arr.shape)
    sigma = None if dahl is None else float(dahl.params["rest_slope_Nm_per_rad"])
    if sigma is not None and path is None:
        path = dahl_path(np.deg2rad(path_arr))
    torque, floored = along_path(steady, sign, sigma, path, initial_torque_Nm)
    return TraceEvaluation(torque + fixed, steady, sigma, ev, floored, fixed)


def along_path(steady_Nm: ArrayLike, direction: ArrayLike, rest_slope_Nm_per_rad: float | None,
               path: DahlPath | None, initial_torque_Nm: float = 0.0) -> tuple[np.ndarray, int]:
    """The signed torque along a path from the steady running torque: Coulomb, or Dahl with the state carried.

    Parameters
    ----------
    steady_Nm : array_like
        Steady running torque ``T_ss``, one number or one per sample [N*m].
    direction : array_like
        Direction of motion per sample, +1 or -1 [-].
    rest_slope_Nm_per_rad : float or None
        Dahl rest slope ``sigma`` [N*m/rad]; None for the Coulomb loop ``direction * T_ss``.
    path : DahlPath or None
        The path's steps (:func:`bearingtrade.mechanics.dahl.dahl_path`) [rad], needed with a rest slope.
    initial_torque_Nm : float
        Torque at the first sample [N*m].

    Returns
    -------
    torque : ndarray
        Signed torque per sample [N*m].
    floored : int
        Samples where ``T_ss`` was raised to ``STEADY_FLOOR`` of its mean before the Dahl model [-].

    Raises
    ------
    InputError
        A steady torque that is not finite at some sample.

    References
    ----------
    Dahl, P. R., "Solid friction damping of mechanical vibrations", AIAA J. 14 (12) (1976) 1675-1682.
    """
    steady = np.asarray(steady_Nm, dtype=float)
    if not np.all(np.isfinite(steady)):
        bad = int(np.argmax(~np.isfinite(np.broadcast_to(steady, np.shape(direction)))))
        raise InputError(f"the model gives no finite steady torque at sample {bad} of the trace (an input "
                         f"outside its valid range there)")
    if rest_slope_Nm_per_rad is None:
        return direction * steady, 0
    if path is None:
        raise ValueError("the stateful Dahl model needs the path (dahl_path)")
    floor = STEADY_FLOOR * max(float(np.mean(np.abs(steady))), 1e-300)
    low = steady < floor
    fed = np.where(low, floor, steady) if low.any() else steady
    floored = int(np.count_nonzero(np.broadcast_to(low, (path.n,))))
    return dahl_torque(None, fed, rest_slope_Nm_per_rad, initial_torque_Nm, path=path), floored
