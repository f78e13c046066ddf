"""Legal inputs that stretch the model's assumptions: flags per point and warnings, not errors.

Every point the model evaluates can carry flags (:data:`FLAGS`). A single-point command prints
them as warnings; a sweep or a map reports them per row or point (JSON ``flags``, CSV column
``flags``) and summarises them as warnings that count the points they concern. A flag is never a
number that looks like a result: a point outside the model's domain is flagged and its numbers are
null, not NaN.
"""

from __future__ import annotations

import numpy as np

from ..spec import PRELOAD_FLOOR_N
from .design import exact_transverse_semi_axes

#: b / r_b above which the half-space assumption of Hertz theory is stretched (warning only).
CONTACT_SIZE_LIMIT = 0.3

#: Flag code -> what it means (the order is the bit order of a map's flag mask).
FLAGS = {
    "invalid_input": "an input lies outside its physical domain, the contact would be impossible (a semi-axis "
                     "beyond the ball radius), or the loaded contact angle could not be solved; the model is not "
                     "evaluated there",
    "large_contact": f"the contact ellipse b/r_b (exact Hertz) exceeds {CONTACT_SIZE_LIMIT}: Hertz's small-contact "
                     f"(half-space) assumption is stretched",
    "saturated_spin": "the spin parameter eps >= 0.5: the slip bands are fully saturated (the whole contact "
                      "slips, M_z = 0.375 mu P b); the strip theory's stick bands have vanished",
    "preload_lost": f"the whole preload is gone (the preload the model uses is at or below {PRELOAD_FLOOR_N:g} N: "
                    "as given, or after an input effect such as thermal_preload): the bearings unload and the joint "
                    "is loose, which this preloaded-bearing model does not describe; the torque shown is that of a "
                    "vanishing preload",
}
FLAG_BITS = {code: 1 << i for i, code in enumerate(FLAGS)}


def contact_size_ratio(evaluation, ball_radius_m) -> np.ndarray:
    """``max(b_i, b_o)/r_b`` of the *exact* Hertz contacts [-], shaped like the torque.

    Parameters
    ----------
    evaluation : Evaluation
        The result of :func:`bearingtrade.model.evaluate`.
    ball_radius_m : array_like
        Ball radius r_b [m].

    Notes
    -----
    Exact Hertz (Johnson, *Contact Mechanics*, 1985, Sec. 4.2) whatever ``[model] hertz`` the
    friction uses: the paper's circular formula underestimates b by 27 % at Table 1, so on it the
    size warning would fire only at 1391 N of preload instead of 536 N.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        b_i, b_o = exact_transverse_semi_axes(evaluation.contact)
        return np.broadcast_to(np.maximum(b_i, b_o) / np.asarray(ball_radius_m, dtype=float),
                               np.shape(evaluation.torque_Nm))


def point_flags(evaluation, ball_radius_m) -> dict[str, np.ndarray]:
    """Which points carry which flag.

    Parameters
    ----------
    evaluation : Evaluation
        The result of :func:`bearingtrade.model.evaluate` (scalar or array).
    ball_radius_m : array_like
        Ball radius r_b [m].

    Returns
    -------
    dict of ndarray of bool
        One boolean array per code of :data:`FLAGS`, shaped like the torque.
    """
    ev = evaluation
    shape = np.shape(ev.torque_Nm)
    ratio = contact_size_ratio(ev, ball_radius_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        eps = np.broadcast_to(np.asarray(ev.contact.epsilon), shape)
        invalid = (np.zeros(shape, dtype=bool) if ev.invalid is None else np.broadcast_to(ev.invalid, shape))
        lost = np.broadcast_to(preload_lost(ev.inputs), shape)
        return {"invalid_input": np.asarray(invalid),
                "large_contact": ~invalid & (ratio > CONTACT_SIZE_LIMIT),
                "saturated_spin": ~invalid & (eps >= 0.5),
                "preload_lost": ~invalid & lost}


def preload_lost(inputs) -> np.ndarray:
    """Where input effects took the whole preload away (``axial_preload_N`` at the floor) [bool].

    Parameters
    ----------
    inputs : mapping
        The inputs the model used (``Evaluation.inputs``, after the input effects) [their units].
    """
    return np.asarray(inputs.get("axial_preload_N", np.inf), dtype=float) <= PRELOAD_FLOOR_N


def lost_preload_warning(lost: int, total: int, unit: str = "points", where: str = "", effects=()) -> str:
    """The warning for ``lost`` of ``total`` evaluations (draws, rows, samples) whose preload was taken away.

    Parameters
    ----------
    lost, total : int
        Evaluations concerned, and evaluated [-]; ``total == 1`` speaks of the joint itself.
    unit : str
        What was evaluated ("draws", "rows", "samples", "model runs").
    where : str
        Appended to the count (e.g. " at -40 degC").
    effects : sequence of EffectSetting
        The effects switched on: those of kind "input" that change ``axial_preload_N`` are named as
        the cause; with none, the preload itself (as given, in a data column or drawn) is at the floor.
    """
    share = f"{lost} of {total} {unit} ({100 * lost / total:.3g} %){where} lose" if total > 1 else \
        f"the joint{where} loses"
    causes = [s.name for s in effects if s.effect.kind == "input" and "axial_preload_N" in s.effect.changes]
    cause = (f"input effect {', '.join(map(repr, causes))} takes it away" if causes else
             f"the preload itself, as given or drawn, is at or below {PRELOAD_FLOOR_N:g} N")
    return (f"{share} the whole preload ({cause}): the bearings unload "
            f"and the joint is loose there, which this preloaded-bearing model does not describe; the torque there "
            f"is that of a vanishing preload")


def flag_mask(flags: dict[str, np.ndarray]) -> np.ndarray:
    """The flags as one integer bit mask per point (:data:`FLAG_BITS`) [-].

    Parameters
    ----------
    flags : dict of ndarray of bool
        As returned by :func:`point_flags` (one boolean per point) [-].
    """
    mask = None
    for code, on in flags.items():
        bits = np.where(on, FLAG_BITS[code], 0).astype(np.uint8)
        mask = bits if mask is None else (mask | bits)
    return mask


def flags_at(flags: dict[str, np.ndarray], index) -> list[str]:
    """The flag codes of one point.

    Parameters
    ----------
    flags : dict of ndarray of bool
        As returned by :func:`point_flags` (one boolean per point) [-].
    index : int or tuple
        The point.
    """
    return [code for code, on in flags.items() if bool(np.asarray(on)[index])]


def flag_warnings(counts: dict[str, int], total: int) -> list[str]:
    """One warning per raised flag, saying how many of the ``total`` points it concerns.

    Parameters
    ----------
    counts : dict of int
        Points per flag code [-].
    total : int
        Points evaluated [-].
    """
    out = []
    for code, n in counts.items():
        if n:
            where = "" if total == 1 else f" at {n} of {total} points"
            out.append(FLAGS[code][0].upper() + FLAGS[code][1:] + where)
    return out


def model_warnings(evaluation, ball_radius_m) -> list[str]:
    """Warnings about the model's assumptions at the evaluated points.

    Parameters
    ----------
    evaluation, ball_radius_m : Evaluation, array_like
        As for :func:`point_flags`: the result of :func:`bearingtrade.model.evaluate`, r_b [m].

    Returns
    -------
    list of str
        One sentence per stretched assumption (:data:`FLAGS`, except out-of-domain points, which the
        caller reports with their reason), saying at how many points it happens; the contact-size
        warning gives the largest b/r_b.
    """
    flags = point_flags(evaluation, ball_radius_m)
    flags.pop("invalid_input")
    out = flag_warnings({c: int(np.count_nonzero(v)) for c, v in flags.items()}, int(np.size(evaluation.torque_Nm)))
    if np.any(flags["large_contact"]):
        ratio = contact_size_ratio(evaluation, ball_radius_m)
        worst = float(np.max(ratio[flags["large_contact"]]))
        out[0] += f" (largest b/r_b = {worst:.3g})"
        if worst >= 1.0:
            out[0] += ("; at b/r_b >= 1 the exact contact would be larger than the ball, so such a point is not "
                       "physical (the friction model's own, smaller contact is still evaluated)")
    return out
