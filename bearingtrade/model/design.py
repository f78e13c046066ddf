"""What the designer must check beside friction: contact stress, approach, stiffness, gapping, limits.

The friction model may keep the paper's circular semi-axes (``[model] hertz``), but every design
check here uses real contact mechanics: the exact Hertz contact (complete elliptic integrals,
:mod:`bearingtrade.mechanics.contact`) by default, whatever ``hertz`` the friction uses. The
reports say so (``design.contact_model``).

Everything is vectorised over the inputs, so a sweep or a map gets the checks at every point.
SI units; angles in degrees at this edge, as the inputs carry them.

* :func:`design_state`: operating and free contact angle, ball load, the inner and outer contacts
  (semi-axes, p0, mean pressure, approach, contact stiffness), the axial stiffness of one bearing
  and of the preloaded pair, the radial and moment stiffness of the pair, the gapping load.
* :class:`Limits` and :func:`limit_checks`: the ``[limits]`` table and each check as a margin,
  ``allowable/actual - 1`` for a maximum, ``actual/required - 1`` for a minimum (pass: >= 0).

References: Harris & Kotzalas, *Rolling Bearing Analysis*, 5th ed. (2007), vol. 1, ch. 7 (rigid-ring
equilibrium, load sharing, stiffness); Johnson, *Contact Mechanics* (1985), Sec. 4.2 (Hertz);
NASA-STD-5017B (2022), Table 3 (allowables; read as mean Hertz stress, see
:mod:`bearingtrade.mechanics.allowables`).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike

from .. import spec as spec_mod
from ..errors import InputError
from ..mechanics import allowables as allow_mod
from ..mechanics import contact as contact_mod
from ..mechanics import geometry as geometry_mod
from ..mechanics import stiffness as stiffness_mod
from .evaluate import CONTACT_MODEL, ContactState, geometry

#: The contact model of the design checks unless told otherwise.
DESIGN_CONTACT_MODEL = "exact"
ARRANGEMENTS = stiffness_mod.ARRANGEMENTS
GRADES = allow_mod.GRADES
ALLOWABLE_CONDITIONS = allow_mod.CONDITIONS
#: ``[limits]`` keys: name -> (meaning, unit).
LIMIT_KEYS = {
    "allowable": ("NASA-STD-5017B Table 3 allowable of [material] grade: \"quiet\" or \"non-quiet\" running", "-"),
    "max_contact_pressure_Pa": ("explicit limit on the peak contact pressure p0 (instead of allowable)", "Pa"),
    "min_axial_stiffness_N_per_m": ("least axial stiffness of the preloaded pair", "N/m"),
    "min_radial_stiffness_N_per_m": ("least radial stiffness of the preloaded pair", "N/m"),
    "min_moment_stiffness_Nm_per_rad": ("least moment (tilt) stiffness of the pair; needs [bearing] bearing_spacing_m",
                                        "N*m/rad"),
    "launch_axial_load_N": ("peak external axial load on the pair at launch, on top of the preload", "N"),
}


# ----------------------------------------------------------------------------- limits

@dataclass(frozen=True)
class Limits:
    """The ``[limits]`` table of a joint: what the design must satisfy. None = not asked."""

    allowable: str | None = None
    max_contact_pressure_Pa: float | None = None
    min_axial_stiffness_N_per_m: float | None = None
    min_radial_stiffness_N_per_m: float | None = None
    min_moment_stiffness_Nm_per_rad: float | None = None
    launch_axial_load_N: float | None = None

    @property
    def empty(self) -> bool:
        return all(getattr(self, k) is None for k in LIMIT_KEYS)

    @property
    def stress_limited(self) -> bool:
        return self.allowable is not None or self.max_contact_pressure_Pa is not None

    def as_table(self) -> dict[str, Any]:
        """The ``[limits]`` keys that reproduce these limits (TOML round trip)."""
        return {k: getattr(self, k) for k in LIMIT_KEYS if getattr(self, k) is not None}


def nearest_grade(grade: str) -> str | None:
    """The tabulated grade closest in spelling to ``grade`` (for the error message), or None.

    Parameters
    ----------
    grade : str
        A grade as the user spelled it [-].
    """
    close = difflib.get_close_matches(str(grade).strip().upper(), [g.upper() for g in GRADES], n=1, cutoff=0.3)
    return next((g for g in GRADES if g.upper() == close[0]), None) if close else None


def check_grade(grade: str) -> str:
    """The canonical spelling of a tabulated grade; InputError naming the nearest one otherwise.

    Parameters
    ----------
    grade : str
        ``"440C"``, ``"52100"``, ``"M50"`` or ``"M62"`` (case and an ``AISI`` prefix ignored) [-].
    """
    try:
        return allow_mod.contact_stress_allowable(grade, "quiet").grade
    except ValueError:
        near = nearest_grade(grade)
        hint = f"; did you mean {near!r}?" if near else ""
        raise InputError(f"[material] grade = {grade!r}: no tabulated allowable{hint} Known grades: "
                         f"{', '.join(GRADES)} (NASA-STD-5017B Table 3); or give [limits] max_contact_pressure_Pa"
                         ) from None


def check_limits(limits: Limits, grade: str | None, where: str = "", spacing_given: bool = True) -> Limits:
    """Validate a :class:`Limits` against the grade; InputError naming the key and the fix.

    Parameters
    ----------
    limits : Limits
        The limits to check.
    grade : str or None
        ``[material] grade`` [-]; needed by ``allowable``.
    where : str
        Prefix of the messages (a file name).
    spacing_given : bool
        Whether ``[bearing] bearing_spacing_m`` is given (a moment-stiffness limit needs it) [-].
    """
    loc = f"{where}[limits]"
    if limits.min_moment_stiffness_Nm_per_rad is not None and not spacing_given:
        raise InputError(f"{loc} min_moment_stiffness_Nm_per_rad needs the distance between the bearings: set "
                         f"[bearing] bearing_spacing_m")
    if limits.allowable is not None:
        cond = str(limits.allowable).strip().lower().replace("_", "-").replace(" ", "-")
        if cond not in ALLOWABLE_CONDITIONS:
            raise InputError(f"{loc} allowable = {limits.allowable!r}: choose one of "
                             f"{', '.join(repr(c) for c in ALLOWABLE_CONDITIONS)}")
        if grade is None:
            raise InputError(f"{loc} allowable = {limits.allowable!r} needs the steel: set [material] grade "
                             f"(one of {', '.join(GRADES)}) or give max_contact_pressure_Pa instead")
        if limits.max_contact_pressure_Pa is not None:
            raise InputError(f"{loc}: give allowable or max_contact_pressure_Pa, not both")
    for key in ("max_contact_pressure_Pa", "min_axial_stiffness_N_per_m", "min_radial_stiffness_N_per_m",
                "min_moment_stiffness_Nm_per_rad"):
        v = getattr(limits, key)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise InputError(f"{loc} {key} = {v!r}: must be a finite number > 0 ({LIMIT_KEYS[key][1]})")
    v = limits.launch_axial_load_N
    if v is not None and not (math.isfinite(v) and v >= 0):
        raise InputError(f"{loc} launch_axial_load_N = {v!r}: must be a finite number >= 0 (N)")
    return limits


@dataclass(frozen=True)
class StressLimit:
    """A contact-stress limit as the designer gave it: its stress, kind (peak or mean) and source."""

    stress_Pa: float
    kind: str
    source: str
    verified: bool

    @property
    def peak_pressure_Pa(self) -> float:
        """The limit as a peak pressure p0 (1.5 x a mean allowable: the Hertz pressure is semi-ellipsoidal)."""
        return self.stress_Pa * (1.5 if self.kind == "mean" else 1.0)

    def actual(self, peak_pressure: ArrayLike) -> np.ndarray:
        """The stress of this limit's kind from a peak pressure: p0, or the mean 2 p0/3 [Pa].

        Parameters
        ----------
        peak_pressure : array_like
            Peak contact pressure p0 [Pa].
        """
        return allow_mod.hertz_stress(peak_pressure, self.kind)

    def text(self) -> str:
        """The limit in words, with its kind and source."""
        what = "mean Hertz stress P/(pi a b)" if self.kind == "mean" else "peak pressure p0"
        return f"{self.stress_Pa / 1e6:.4g} MPa {what} ({self.source})"


def stress_limit(limits: Limits | None, grade: str | None) -> StressLimit | None:
    """The contact-stress limit of ``[limits]``: the grade's tabulated allowable, the explicit peak limit, or None.

    Parameters
    ----------
    limits : Limits or None
        The ``[limits]`` table.
    grade : str or None
        ``[material] grade`` [-].

    Returns
    -------
    StressLimit or None
        NASA-STD-5017B Table 3 entries are MEAN Hertz stress (read so from a public transcription,
        consistent with the standard's brinell-depth rationale and ISO 76; unverified against the
        standard's own text): they are compared with the mean pressure of the contact, like with
        like. An explicit ``max_contact_pressure_Pa`` is a peak pressure, compared with p0.
    """
    if limits is None:
        return None
    if limits.allowable is not None and grade is not None:
        a = allow_mod.contact_stress_allowable(grade, limits.allowable)
        return StressLimit(a.stress_Pa, a.kind, f"{a.grade} {a.condition}, {a.source}"
                           + ("" if a.verified else "; read as mean, unverified against the standard's text"),
                           a.verified)
    if limits.max_contact_pressure_Pa is not None:
        return StressLimit(float(limits.max_contact_pressure_Pa), "peak", "[limits] max_contact_pressure_Pa", True)
    return None


# ----------------------------------------------------------------------------- the contacts

def contacts(contact: ContactState, model: str | None = None
             ) -> tuple[contact_mod.HertzContact, contact_mod.HertzContact]:
    """The inner and outer Hertz contacts of one ball of a solved contact state.

    Parameters
    ----------
    contact : ContactState
        From :func:`bearingtrade.model.contact_state` (its ball load, operating angle and curvatures).
    model : str, optional
        ``"circular"``, ``"elliptical"`` or ``"exact"`` [-]; default: the friction model's own ``hertz``.

    Returns
    -------
    (HertzContact, HertzContact)
        Semi-axes [m], p0 and mean pressure [Pa], approach [m] and contact stiffness [N/m]
        (:func:`bearingtrade.mechanics.contact.point_contact`). The circular model gets its
        consistent circular-contact approach (Greenwood's equivalent radius sqrt(R_x R_y)), and its
        semi-axes are the paper's Eqs. A3-A4.
    """
    name = CONTACT_MODEL[model or contact.hertz]
    cx_i, cy_i, cx_o, cy_o = contact.curvatures_m
    e = contact.effective_modulus_Pa
    load = contact.ball_load_N
    with np.errstate(all="ignore"):
        return (contact_mod.point_contact(load, e, cx_i, cy_i, name),
                contact_mod.point_contact(load, e, cx_o, cy_o, name))


def exact_transverse_semi_axes(contact: ContactState) -> tuple[np.ndarray, np.ndarray]:
    """Exact-Hertz semi-axes across the groove, ``(b_i, b_o)`` [m], of a solved contact state.

    Parameters
    ----------
    contact : ContactState
        The solved contact (its ball load [N] and curvatures [1/m]).

    Returns
    -------
    (ndarray, ndarray)
        b of the inner and outer contacts from the exact Hertz solution (Johnson 1985, Sec. 4.2).
    """
    cx_i, cy_i, cx_o, cy_o = contact.curvatures_m
    with np.errstate(all="ignore"):
        cube = np.cbrt(contact.ball_load_N)
        k_i = contact_mod.exact_constants(contact.effective_modulus_Pa, cx_i, cy_i)
        k_o = contact_mod.exact_constants(contact.effective_modulus_Pa, cx_o, cy_o)
    return k_i.transverse_per_cbrt_load * cube, k_o.transverse_per_cbrt_load * cube


# ----------------------------------------------------------------------------- the design state

@dataclass(frozen=True)
class DesignState:
    """The design quantities of a joint (arrays broadcast over the inputs). SI, angles in deg.

    ``inner``/``outer`` are the contacts of one ball at the preload; ``moment_stiffness_Nm_per_rad``
    is None when no ``bearing_spacing_m`` is given.
    """

    contact_angle: str                      #: "nominal" or "free": how the TOML angle was read
    contact_model: str                      #: contact model of these checks (exact by default)
    arrangement: str                        #: "DB" or "DF"
    operating_contact_angle_deg: np.ndarray  #: the loaded angle  [deg]
    free_contact_angle_deg: np.ndarray      #: the unloaded angle (implied by the operating one when nominal)  [deg]
    free_angle_exists: np.ndarray           #: False where no free angle >= 0 gives the nominal angle  [bool]
    axial_preload_N: np.ndarray             #: F_a of each bearing  [N]
    ball_load_N: np.ndarray                 #: Q  [N]
    inner: contact_mod.HertzContact
    outer: contact_mod.HertzContact
    peak_pressure_Pa: np.ndarray            #: max(p0 inner, p0 outer)  [Pa]
    mean_pressure_Pa: np.ndarray            #: max of the two mean pressures  [Pa]
    contact_size_ratio: np.ndarray          #: max(b_i, b_o)/r_b  [-] (Hertz's small-contact assumption)
    normal_approach_m: np.ndarray           #: delta_i + delta_o of one ball  [m]
    axial_displacement_m: np.ndarray        #: rings' axial displacement from zero load, one bearing  [m]
    bearing_axial_stiffness_N_per_m: np.ndarray  #: one bearing  [N/m]
    axial_stiffness_N_per_m: np.ndarray     #: the preloaded pair  [N/m]
    radial_stiffness_N_per_m: np.ndarray    #: the pair  [N/m]
    moment_stiffness_Nm_per_rad: np.ndarray | None  #: the pair, about its centre  [N*m/rad]
    bearing_spacing_m: float | np.ndarray | None
    gapping_load_N: np.ndarray              #: external axial load at which one bearing unloads  [N]
    gapping_ratio: np.ndarray               #: gapping load / preload  [-] (2^1.5 at a fixed angle)
    notes: tuple[str, ...] = field(default_factory=tuple)


def design_state(inputs: Mapping[str, ArrayLike], contact_angle: str = "nominal", arrangement: str = "DB",
                 model: str = DESIGN_CONTACT_MODEL) -> DesignState:
    """Contact stress, approach, stiffness and gapping of the joint's bearing pair.

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs (:data:`bearingtrade.spec.INPUT_KEYS` and any optional ones), in the units
        their names carry: ``contact_angle_deg`` [deg] (operating or free, see ``contact_angle``),
        ``axial_preload_N`` [N] per bearing, radii and ``bearing_spacing_m`` [m], ``youngs_modulus_Pa`` [Pa].
    contact_angle : str
        ``"nominal"`` (the angle is the operating angle, fixed under load) or ``"free"`` [-].
    arrangement : str
        ``"DB"`` back-to-back or ``"DF"`` face-to-face [-].
    model : str
        Contact model of the checks, ``"exact"`` (default), ``"elliptical"`` or ``"circular"`` [-].

    Returns
    -------
    DesignState

    Raises
    ------
    InputError
        A scalar input out of its domain; fewer than 3 balls per bearing (the pair sums assume
        equally spaced balls); an unknown option.

    Notes
    -----
    Rigid rings (Harris & Kotzalas, *Rolling Bearing Analysis*, 2007, ch. 7): the axial state of
    :func:`bearingtrade.mechanics.stiffness.axial_state`, the pair stiffness of
    :func:`~bearingtrade.mechanics.stiffness.pair_stiffness` and the gapping load ``F_a(2 delta_p)``
    of :func:`~bearingtrade.mechanics.stiffness.pair_under_axial_load` (``2^1.5 F_p`` at a fixed angle).
    The free angle implied by a nominal (operating) angle is the explicit inverse of Harris's
    equilibrium, ``cos(beta_f) = cos(beta) (1 + delta_n/A)`` with ``A = r_gi + r_go - 2 r_b``; when
    that exceeds 1 no unloaded angle gives the nominal one under this preload (``free_angle_exists``
    False, the free angle reported as 0).
    """
    if contact_angle not in geometry_mod.ANGLE_READINGS:
        raise InputError(f"[model] contact_angle = {contact_angle!r}: choose one of "
                         f"{', '.join(geometry_mod.ANGLE_READINGS)}")
    if arrangement not in ARRANGEMENTS:
        raise InputError(f"[bearing] arrangement = {arrangement!r}: choose DB (back-to-back) or DF (face-to-face)")
    values = {k: np.asarray(inputs[k], dtype=float) for k in spec_mod.present_keys(inputs)}
    spec_mod.validate(values)
    z = values["balls_per_bearing"]
    if np.ndim(z) == 0 and z < 3:
        raise InputError(f"[bearing] balls_per_bearing = {float(z):g}: the pair stiffness needs at least 3 equally "
                         f"spaced balls per bearing")
    geom = geometry(values)
    given = np.deg2rad(values["contact_angle_deg"])
    fp = values["axial_preload_N"]
    spacing = values.get("bearing_spacing_m")
    mech = CONTACT_MODEL[model]
    with np.errstate(all="ignore"):
        state = stiffness_mod.axial_state(geom, given, fp, contact_angle, mech)
        stiff = stiffness_mod.pair_stiffness(geom, given, fp, 0.0 if spacing is None else spacing, arrangement,
                                           contact_angle, mech)
        f_gap, _, _ = stiffness_mod.axial_load_at_displacement(geom, state.free_contact_angle_rad,
                                                             2.0 * state.axial_displacement_m, contact_angle, mech)
        beta = state.contact_angle_rad
        inner, outer = geometry_mod.ball_contacts(geom, beta, state.ball_load_N, mech)
        if contact_angle == "nominal":
            cos_free = np.cos(beta) * (1.0 + state.normal_approach_m / geometry_mod.groove_centre_distance(geom))
            exists = cos_free <= 1.0
            free = np.where(exists, np.arccos(np.minimum(cos_free, 1.0)), 0.0)
        else:
            free = state.free_contact_angle_rad
            exists = np.ones(np.shape(free), dtype=bool)
        b_ratio = np.maximum(inner.semi_axis_transverse_m, outer.semi_axis_transverse_m) / geom.ball_radius_m
    notes = []
    if spacing is None:
        notes.append("moment stiffness not computed: give [bearing] bearing_spacing_m (the axial distance "
                     "between the ball-centre planes of the two bearings)")
    return DesignState(
        contact_angle=contact_angle, contact_model=model, arrangement=arrangement,
        operating_contact_angle_deg=(np.broadcast_to(values["contact_angle_deg"], np.shape(beta))
                                     if contact_angle == "nominal" else np.rad2deg(beta)),
        free_contact_angle_deg=np.rad2deg(free) if contact_angle == "nominal" else values["contact_angle_deg"],
        free_angle_exists=np.asarray(exists), axial_preload_N=np.broadcast_to(fp, np.shape(beta)),
        ball_load_N=state.ball_load_N, inner=inner, outer=outer,
        peak_pressure_Pa=np.maximum(inner.peak_pressure_Pa, outer.peak_pressure_Pa),
        mean_pressure_Pa=np.maximum(inner.mean_pressure_Pa, outer.mean_pressure_Pa),
        contact_size_ratio=b_ratio, normal_approach_m=state.normal_approach_m,
        axial_displacement_m=state.axial_displacement_m,
        bearing_axial_stiffness_N_per_m=state.axial_stiffness_N_per_m, axial_stiffness_N_per_m=stiff.axial_N_per_m,
        radial_stiffness_N_per_m=stiff.radial_N_per_m,
        moment_stiffness_Nm_per_rad=None if spacing is None else stiff.moment_Nm_per_rad,
        bearing_spacing_m=None if spacing is None else spacing, gapping_load_N=f_gap,
        gapping_ratio=f_gap / fp, notes=tuple(notes))


# ----------------------------------------------------------------------------- checks against the limits

@dataclass(frozen=True)
class LaunchCheck:
    """The pair under preload plus the launch axial load (arrays). SI."""

    external_load_N: float
    axial_load_1_N: np.ndarray     #: the more loaded bearing  [N]
    axial_load_2_N: np.ndarray     #: the relieved bearing (0 once gapped)  [N]
    ball_load_1_N: np.ndarray      #: Q of the more loaded bearing  [N]
    ball_load_2_N: np.ndarray      #: Q of the relieved bearing  [N]
    contact_angle_1_deg: np.ndarray  #: operating angle of the more loaded bearing  [deg]
    peak_pressure_Pa: np.ndarray   #: max p0 of the more loaded bearing's contacts  [Pa]
    mean_pressure_Pa: np.ndarray   #: its mean pressure  [Pa]
    gapping_load_N: np.ndarray     #: [N]
    gapped: np.ndarray             #: the launch load unloads one bearing  [bool]


def launch_check(inputs: Mapping[str, ArrayLike], launch_axial_load: float, contact_angle: str = "nominal",
                 model: str = DESIGN_CONTACT_MODEL) -> LaunchCheck:
    """Ball loads, contact pressure and gapping of the pair under the launch axial load.

    Parameters
    ----------
    inputs : mapping of array_like
        The model inputs (``contact_angle_deg`` [deg], ``axial_preload_N`` [N], geometry [m] ...).
    launch_axial_load : float
        Peak external axial load on the pair on top of the preload [N].
    contact_angle : str
        ``"nominal"`` or ``"free"`` [-].
    model : str
        Contact model, ``"exact"`` by default [-].

    Returns
    -------
    LaunchCheck

    Notes
    -----
    :func:`bearingtrade.mechanics.stiffness.launch_contacts` (Harris & Kotzalas 2007, ch. 7, preloaded
    pairs): a gapped pair is not an error; the more loaded bearing then carries the launch load
    alone, and the gapping check fails.
    """
    values = {k: np.asarray(inputs[k], dtype=float) for k in spec_mod.present_keys(inputs)}
    geom = geometry(values)
    with np.errstate(all="ignore"):
        ls = stiffness_mod.launch_contacts(geom, np.deg2rad(values["contact_angle_deg"]), values["axial_preload_N"],
                                         float(launch_axial_load), contact_angle, CONTACT_MODEL[model])
    p = ls.pair
    return LaunchCheck(external_load_N=float(launch_axial_load), axial_load_1_N=p.axial_load_1_N,
                       axial_load_2_N=p.axial_load_2_N, ball_load_1_N=p.ball_load_1_N, ball_load_2_N=p.ball_load_2_N,
                       contact_angle_1_deg=np.rad2deg(p.contact_angle_1_rad), peak_pressure_Pa=ls.peak_pressure_Pa,
                       mean_pressure_Pa=np.maximum(ls.inner.mean_pressure_Pa, ls.outer.mean_pressure_Pa),
                       gapping_load_N=p.gapping_load_N, gapped=np.asarray(ls.gapped))


@dataclass(frozen=True)
class Check:
    """One design check: a margin with pass/fail. Arrays broadcast over the inputs."""

    name: str            #: e.g. "contact_stress"
    sense: str           #: "max" (actual must not exceed the limit) or "min"
    actual: np.ndarray   #: the checked quantity  [unit]
    limit: float | np.ndarray  #: the allowable or the required value  [unit]
    unit: str
    basis: str           #: what is compared with what, and where the limit comes from
    margin: np.ndarray = field(init=False)  #: allowable/actual - 1 (max) or actual/required - 1 (min)  [-]

    def __post_init__(self):
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.asarray(self.actual, dtype=float)
            lim = np.asarray(self.limit, dtype=float)
            m = lim / a - 1.0 if self.sense == "max" else a / lim - 1.0
            # a zero actual stress against a maximum has all the margin there is
            m = np.where((self.sense == "max") & (a == 0), np.inf, m)
        object.__setattr__(self, "margin", m)

    @property
    def passes(self) -> np.ndarray:
        return np.asarray(self.margin >= 0)


#: The minimum-stiffness limits: (``[limits]`` key, check name, :class:`DesignState` field).
STIFFNESS_LIMITS = (
    ("min_axial_stiffness_N_per_m", "axial_stiffness", "axial_stiffness_N_per_m"),
    ("min_radial_stiffness_N_per_m", "radial_stiffness", "radial_stiffness_N_per_m"),
    ("min_moment_stiffness_Nm_per_rad", "moment_stiffness", "moment_stiffness_Nm_per_rad"),
)


def limit_checks(design: DesignState, limits: Limits | None, grade: str | None,
                 launch: LaunchCheck | None = None) -> list[Check]:
    """Every check that ``[limits]`` asks for, as margins (empty when there are no limits).

    Parameters
    ----------
    design : DesignState
        From :func:`design_state`.
    limits : Limits or None
        The ``[limits]`` table.
    grade : str or None
        ``[material] grade`` [-].
    launch : LaunchCheck, optional
        From :func:`launch_check` (needed when ``limits.launch_axial_load_N`` is set).

    Returns
    -------
    list of Check
        ``contact_stress`` (at the preload, most loaded contact, like with like: mean against a mean
        allowable, p0 against a peak limit), ``axial_stiffness``, ``radial_stiffness`` and
        ``moment_stiffness`` (of the preloaded pair, minima),
        ``launch_contact_stress`` (the more loaded bearing under preload + launch load) and
        ``launch_gapping`` (launch load against the gapping load: a maximum).
    """
    if limits is None or limits.empty:
        return []
    out: list[Check] = []
    sl = stress_limit(limits, grade)
    if sl is not None:
        out.append(Check("contact_stress", "max", sl.actual(design.peak_pressure_Pa), sl.stress_Pa, "Pa",
                         f"{'mean' if sl.kind == 'mean' else 'peak'} pressure of the most loaded contact at the "
                         f"preload ({design.contact_model} Hertz) against {sl.text()}"))
    for key, name, what in STIFFNESS_LIMITS:
        if getattr(limits, key) is not None:
            actual = getattr(design, what)
            if actual is None:  # no spacing: refused by check_limits for a joint from TOML
                raise InputError(f"[limits] {key} needs [bearing] bearing_spacing_m")
            out.append(Check(name, "min", actual, float(getattr(limits, key)), LIMIT_KEYS[key][1],
                             f"{name.replace('_', ' ')} of the preloaded pair against [limits] {key}"))
    if limits.launch_axial_load_N is not None and launch is not None:
        if sl is not None:
            out.append(Check("launch_contact_stress", "max", sl.actual(launch.peak_pressure_Pa), sl.stress_Pa, "Pa",
                             f"{'mean' if sl.kind == 'mean' else 'peak'} pressure of the more loaded bearing under "
                             f"preload + launch load {launch.external_load_N:g} N against {sl.text()}"))
        out.append(Check("launch_gapping", "max", np.broadcast_to(launch.external_load_N,
                                                                  np.shape(launch.gapping_load_N)),
                         launch.gapping_load_N, "N",
                         "launch axial load against the load at which one bearing of the pair unloads (gapping)"))
    return out


def feasible(checks: list[Check]) -> np.ndarray | bool:
    """True where every check passes (True when there are none).

    Parameters
    ----------
    checks : list of Check
        From :func:`limit_checks`.
    """
    ok: Any = True
    for c in checks:
        ok = ok & c.passes
    return ok


# ----------------------------------------------------------------------------- at the points of an evaluation

#: Per-point design columns of the sweeps and the map: name -> (meaning, unit).
DESIGN_COLUMNS = {
    "operating_contact_angle_deg": ("operating (loaded) contact angle", "deg"),
    "free_contact_angle_deg": ("free (unloaded) contact angle; for a nominal angle, the one it implies", "deg"),
    "peak_pressure_inner_Pa": ("peak contact pressure p0, inner race (exact Hertz)", "Pa"),
    "peak_pressure_outer_Pa": ("peak contact pressure p0, outer race (exact Hertz)", "Pa"),
    "axial_stiffness_N_per_m": ("axial stiffness of the preloaded pair (exact Hertz)", "N/m"),
}


def joint_design(joint, inputs: Mapping[str, ArrayLike] | None = None, model: str = DESIGN_CONTACT_MODEL
                 ) -> tuple[DesignState, list[Check]]:
    """The design state of a joint and its ``[limits]`` checks, at its inputs or at the given ones.

    Parameters
    ----------
    joint : Joint
        Its ``contact_angle`` reading, ``arrangement``, ``grade`` and ``limits`` are used.
    inputs : mapping of array_like, optional
        The model inputs to check, in the units their names carry ([deg], [N], [m] ...); default the
        joint's (as configured: input effects change the friction, not the design checks).
    model : str
        Contact model of the checks, ``"exact"`` by default [-].

    Returns
    -------
    (DesignState, list of Check)
        See :func:`design_state` and :func:`limit_checks` (Harris & Kotzalas 2007, ch. 7).
    """
    values = dict(joint.inputs) if inputs is None else dict(inputs)
    d = design_state(values, joint.contact_angle, joint.arrangement, model)
    limits = joint.limits
    launch = None
    if limits is not None and limits.launch_axial_load_N is not None:
        launch = launch_check(values, limits.launch_axial_load_N, joint.contact_angle, model)
    return d, limit_checks(d, limits, joint.grade, launch)


def design_columns(joint, inputs: Mapping[str, ArrayLike], shape: tuple[int, ...]) -> dict[str, Any]:
    """The design columns at every point of a sweep or map (:data:`DESIGN_COLUMNS`), with the limit margins.

    Parameters
    ----------
    joint : Joint
        The joint (its reading, arrangement, grade and limits).
    inputs : mapping of array_like
        The inputs of the points as configured, e.g. ``dict(joint.inputs, contact_angle_deg=betas)``, in the
        units their names carry ([deg], [N], [m] ...). Input effects (a thermal preload change at test
        conditions) change the friction, not these checks, which use the configured preload.
    shape : tuple of int
        The shape of the points (the torque's) [-].

    Returns
    -------
    dict
        One array per :data:`DESIGN_COLUMNS` key, shaped ``shape``; ``margins``: a dict
        ``check name -> margin array`` [-] (empty without ``[limits]``); ``feasible``: bool array
        (every check passes; all True without limits); ``checks``: the :class:`Check` objects.
        NaN at invalid points (the caller flags them). Exact Hertz (Johnson 1985, Sec. 4.2).
    """
    d, checks = joint_design(joint, inputs)

    def full(x):
        return np.broadcast_to(np.asarray(x, dtype=float), shape)
    out: dict[str, Any] = {
        "operating_contact_angle_deg": full(d.operating_contact_angle_deg),
        "free_contact_angle_deg": full(np.where(d.free_angle_exists, d.free_contact_angle_deg, np.nan)),
        "peak_pressure_inner_Pa": full(d.inner.peak_pressure_Pa),
        "peak_pressure_outer_Pa": full(d.outer.peak_pressure_Pa),
        "axial_stiffness_N_per_m": full(d.axial_stiffness_N_per_m),
    }
    margins = {c.name: full(c.margin) for c in checks}
    ok = np.ones(shape, dtype=bool)
    for m in margins.values():
        ok &= m >= 0  # NaN (an invalid point) is not feasible
    out.update({"margins": margins, "feasible": ok, "checks": checks})
    return out
