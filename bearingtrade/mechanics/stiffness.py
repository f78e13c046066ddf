"""Stiffness of a preloaded angular-contact pair with rigid rings: one bearing, the pair, gapping, launch.

SI units: N, m, Pa, rad. Vectorised over any broadcast of the inputs.

What is here (on the geometry and the loaded contact angle of :mod:`.geometry`):

* the axial state and stiffness of one bearing under an axial load, and its inverse (the load
  at an axial displacement),
* the load sharing of the preloaded pair under an external axial load, with the load at which
  one bearing unloads (gapping),
* the axial, radial and moment (tilt) stiffness of the pair, back-to-back (DB) or face-to-face (DF),
* the peak contact pressures of the launch case.

Both readings of the contact angle (``"nominal"``, ``"free"``) are those of :mod:`.geometry`.

References
----------
T. A. Harris and M. N. Kotzalas, *Rolling Bearing Analysis*, 5th ed., vol. 1, ch. 7 "Distribution of
internal loading" (rigid rings), CRC Press (2007); R. de Mul, J. M. Vree and D. A. Maas, "Equilibrium
and associated load distribution in ball and roller bearings loaded in five degrees of freedom while
neglecting friction", J. Tribol. 111 (1989) 142-148.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from . import contact as contact_mod
from ._checks import checked
from .geometry import (ANGLE_READINGS, BearingGeometry, ball_contacts, ball_load_deflection_constant,
                       groove_centre_distance, operating_contact_angle)

#: Pair arrangements: back-to-back (load lines diverge, "O") and face-to-face (they converge, "X").
ARRANGEMENTS = ("DB", "DF")


@dataclass(frozen=True)
class AxialState:
    """One bearing under an axial load (arrays broadcast over the inputs). SI units."""

    contact_angle_rad: np.ndarray          #: operating angle beta  [rad]
    free_contact_angle_rad: np.ndarray     #: unloaded angle (= beta in the nominal reading)  [rad]
    axial_load_N: np.ndarray               #: F_a  [N]
    ball_load_N: np.ndarray                #: Q = F_a/(Z sin(beta))  [N]
    normal_approach_m: np.ndarray          #: delta_n, inner + outer contact approach  [m]
    axial_displacement_m: np.ndarray       #: delta_a, rings' relative axial displacement from zero load  [m]
    ball_normal_stiffness_N_per_m: np.ndarray  #: k_n = dQ/d delta_n of one ball (contacts in series)  [N/m]
    groove_centre_distance_m: np.ndarray   #: loaded distance A' between the groove centres (inf: nominal)  [m]
    axial_stiffness_N_per_m: np.ndarray    #: dF_a/d delta_a of the bearing  [N/m]
    angle: str = "nominal"


def axial_state(geometry: BearingGeometry, contact_angle: ArrayLike, axial_load: ArrayLike,
                angle: str = "nominal", model: str = "exact") -> AxialState:
    """One bearing under an axial load: angle, ball load, deflections and axial stiffness.

    Parameters
    ----------
    geometry : BearingGeometry
    contact_angle : array_like
        The given angle  [rad]: the operating angle (``angle="nominal"``) or the free angle
        (``"free"``). Nominal must lie in (0, pi/2), free in [0, pi/2).
    axial_load : array_like
        F_a on the bearing  [N]. Must be >= 0.
    angle : str
        ``"nominal"`` (the paper's fixed angle) or ``"free"`` (:func:`operating_contact_angle`).
    model : str
        Contact model, ``"exact"`` by default.

    Returns
    -------
    AxialState

    Notes
    -----
    Per ball, the contacts act as one nonlinear spring between the groove centres:
    ``Q = K delta_n^1.5``, ``k_n = 1.5 K^(2/3) Q^(1/3)``. Nominal (fixed angle):
    ``delta_a = delta_n/sin(beta)`` and ``dF_a/d delta_a = Z k_n sin^2(beta)``, which grows as
    ``F_a^(1/3)``. Free (rigid rings): the spring runs along the line of the groove centres, of
    loaded length ``A' = A cos(beta_f)/cos(beta)``, and carries Q; an axial ring displacement
    stretches it by ``sin(beta) d delta_a`` and turns it, so
    ``dF_a/d delta_a = Z (k_n sin^2(beta) + (Q/A') cos^2(beta))`` (the derivative of Harris's
    ``F_a(delta_a)``, ch. 7; ``dK/d beta`` neglected, < 1e-4 of the stiffness at Table 1).
    """
    if angle not in ANGLE_READINGS:
        raise ValueError(f"angle must be one of {ANGLE_READINGS}, not {angle!r}")
    z = geometry.balls_per_bearing
    fa = checked("axial_load", axial_load, "N", inclusive=True)
    if angle == "nominal":
        beta = checked("contact_angle", contact_angle, "rad", maximum=0.5 * np.pi)
        free = beta
        k = ball_load_deflection_constant(geometry, beta, model)
        a_loaded = np.full(np.shape(k), np.inf)
    else:
        free = checked("contact_angle", contact_angle, "rad", inclusive=True, maximum=0.5 * np.pi)
        beta = operating_contact_angle(geometry, free, fa, model)
        k = ball_load_deflection_constant(geometry, beta, model)
        a_loaded = groove_centre_distance(geometry) * np.cos(free) / np.cos(beta)
    sb = np.sin(beta)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(fa > 0, fa / (z * sb), 0.0)  # 0 (not 0/0) for no load at a zero free angle
        dn = (q / k) ** (2.0 / 3.0)
        kn = 1.5 * np.cbrt(k) ** 2 * np.cbrt(q)
        if angle == "nominal":
            da = dn / sb
            geometric = 0.0
        else:
            a = groove_centre_distance(geometry)
            da = a * np.cos(free) * (np.tan(beta) - np.tan(free))
            geometric = q / a_loaded * np.cos(beta) ** 2
        ka = z * (kn * sb**2 + geometric)
    shape = np.broadcast_shapes(np.shape(ka), np.shape(free), np.shape(fa))

    def b(x):
        return np.broadcast_to(x, shape)
    return AxialState(contact_angle_rad=b(beta), free_contact_angle_rad=b(free), axial_load_N=b(fa),
                      ball_load_N=b(q), normal_approach_m=b(dn), axial_displacement_m=b(da),
                      ball_normal_stiffness_N_per_m=b(kn), groove_centre_distance_m=b(a_loaded),
                      axial_stiffness_N_per_m=b(ka), angle=angle)


def axial_load_at_displacement(geometry: BearingGeometry, contact_angle: ArrayLike, axial_displacement: ArrayLike,
                               angle: str = "nominal", model: str = "exact"
                               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axial load, operating angle and axial stiffness of a bearing at a given axial displacement.

    Parameters
    ----------
    geometry : BearingGeometry
    contact_angle : array_like
        The given angle  [rad] (operating for ``"nominal"``, free for ``"free"``).
    axial_displacement : array_like
        delta_a from the unloaded position  [m]; <= 0 means the bearing is unloaded (gapped).
    angle : str
        ``"nominal"`` or ``"free"``.
    model : str
        Contact model, ``"exact"`` by default.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        F_a [N], beta [rad], dF_a/d delta_a [N/m]; 0, the given angle and 0 where gapped.

    Notes
    -----
    The explicit inverse of :func:`axial_state`. Nominal: ``F_a = Z K sin^2.5(beta) delta_a^1.5``.
    Free: ``tan(beta) = tan(beta_f) + delta_a/(A cos(beta_f))`` and Harris's
    ``F_a = Z K(beta) sin(beta) [A (cos(beta_f)/cos(beta) - 1)]^1.5`` (Harris & Kotzalas, 2007, ch. 7).
    """
    if angle not in ANGLE_READINGS:
        raise ValueError(f"angle must be one of {ANGLE_READINGS}, not {angle!r}")
    given = np.asarray(contact_angle, dtype=float)
    da = np.asarray(axial_displacement, dtype=float)
    loaded = da > 0
    dpos = np.where(loaded, da, 0.0)
    z = geometry.balls_per_bearing
    if angle == "nominal":
        beta = np.broadcast_to(given, np.broadcast_shapes(given.shape, da.shape))
        k = ball_load_deflection_constant(geometry, beta, model)
        dn = dpos * np.sin(beta)
        a_loaded = np.inf
    else:
        a = groove_centre_distance(geometry)
        beta = np.arctan(np.tan(given) + dpos / (a * np.cos(given)))
        k = ball_load_deflection_constant(geometry, beta, model)
        a_loaded = a * np.cos(given) / np.cos(beta)
        dn = a_loaded - a
    sb = np.sin(beta)
    q = k * dn**1.5
    fa = z * q * sb
    kn = 1.5 * k * np.sqrt(dn)
    ka = z * (kn * sb**2 + q / a_loaded * np.cos(beta) ** 2)
    return np.where(loaded, fa, 0.0), beta, np.where(loaded, ka, 0.0)


@dataclass(frozen=True)
class PairAxialState:
    """A preloaded pair under an external axial load (arrays broadcast over the inputs). SI units.

    Bearing 1 is the one the external load loads further, bearing 2 the one it relieves.
    """

    preload_N: np.ndarray                  #: F_p, axial preload of each bearing at zero external load  [N]
    external_load_N: np.ndarray            #: F_ext on the pair  [N]
    axial_load_1_N: np.ndarray             #: F_a of the more loaded bearing  [N]
    axial_load_2_N: np.ndarray             #: F_a of the relieved bearing (0 once gapped)  [N]
    contact_angle_1_rad: np.ndarray        #: operating angle of bearing 1  [rad]
    contact_angle_2_rad: np.ndarray        #: operating angle of bearing 2  [rad]
    ball_load_1_N: np.ndarray              #: Q of bearing 1  [N]
    ball_load_2_N: np.ndarray              #: Q of bearing 2  [N]
    displacement_m: np.ndarray             #: axial displacement of the shaft from the preloaded position  [m]
    axial_stiffness_N_per_m: np.ndarray    #: dF_ext/dx of the pair at this state  [N/m]
    gapping_load_N: np.ndarray             #: F_ext at which bearing 2 unloads  [N]
    gapped: np.ndarray                     #: bearing 2 unloaded (F_ext >= gapping load)  [bool]


def pair_under_axial_load(geometry: BearingGeometry, contact_angle: ArrayLike, preload: ArrayLike,
                          external_load: ArrayLike, angle: str = "nominal", model: str = "exact",
                          tolerance: float = 1e-12, max_iterations: int = 60) -> PairAxialState:
    """Load sharing of a preloaded pair of equal bearings under an external axial load.

    Parameters
    ----------
    geometry : BearingGeometry
    contact_angle : array_like
        The given angle  [rad]: operating or free, as ``angle`` says (:func:`axial_state`).
    preload : array_like
        Axial preload of each bearing with no external load, F_p  [N]. Must be > 0.
    external_load : array_like
        Axial load on the pair, F_ext  [N]; its magnitude is used (bearing 1 is the one it loads).
    angle : str
        ``"nominal"`` or ``"free"``.
    model : str
        Contact model, ``"exact"`` by default.
    tolerance : float
        Convergence tolerance on the displacement, relative to the preload displacement  [-].
    max_iterations : int
        Safeguarded Newton steps at most [-].

    Returns
    -------
    PairAxialState

    Notes
    -----
    Two equal bearings opposed on rigid rings (DB or DF alike): the shaft moves by x, bearing 1
    to ``delta_p + x`` and bearing 2 to ``delta_p - x``, and
    ``F_ext = F_a(delta_p + x) - F_a(delta_p - x)`` (:func:`axial_load_at_displacement`), solved
    for x in ``[0, delta_p]`` by safeguarded Newton with slope ``k_1 + k_2``. Bearing 2 unloads at
    ``x = delta_p``: the gapping load is ``F_a(2 delta_p)``, which is ``2^(3/2) F_p`` at a fixed
    angle (``F_a ~ delta_a^1.5``). Beyond it bearing 1 carries ``F_ext`` alone (Harris &
    Kotzalas, *Rolling Bearing Analysis*, 2007, ch. 7 on preloading).
    """
    if angle not in ANGLE_READINGS:
        raise ValueError(f"angle must be one of {ANGLE_READINGS}, not {angle!r}")
    fp = checked("preload", preload, "N")
    fx = np.abs(checked("external_load", external_load, "N", minimum=-np.inf))
    pre = axial_state(geometry, contact_angle, fp, angle, model)
    dp = pre.axial_displacement_m
    given = pre.free_contact_angle_rad
    f_gap, _, _ = axial_load_at_displacement(geometry, given, 2.0 * dp, angle, model)
    shape = np.broadcast_shapes(np.shape(dp), fx.shape, np.shape(f_gap))
    fx = np.broadcast_to(fx, shape)
    gapped = fx >= f_gap
    # shared case: x in [0, dp]; start from the linear (preload stiffness) estimate
    x = np.clip(fx / (2.0 * pre.axial_stiffness_N_per_m), 0.0, dp)
    lo = np.zeros(shape)
    hi = np.broadcast_to(dp, shape).copy()
    step = np.full(shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(max_iterations):
            f1, _, k1 = axial_load_at_displacement(geometry, given, dp + x, angle, model)
            f2, _, k2 = axial_load_at_displacement(geometry, given, dp - x, angle, model)
            r = f1 - f2 - fx
            lo = np.where(r < 0, x, lo)
            hi = np.where(r > 0, x, hi)
            newton = x - r / (k1 + k2)
            ok = (newton >= lo) & (newton <= hi)
            new = np.where(r == 0, x, np.where(ok, newton, 0.5 * (lo + hi)))
            step = np.abs(new - x)
            x = new
            if not np.any((step > tolerance * dp) & ~gapped):
                break
    x = np.where((step <= tolerance * dp) | gapped, x, np.nan)
    # gapped: bearing 1 alone carries F_ext
    alone = axial_state(geometry, given, np.where(gapped, fx, fp), angle, model)
    f1, b1, k1 = axial_load_at_displacement(geometry, given, dp + x, angle, model)
    f2, b2, k2 = axial_load_at_displacement(geometry, given, dp - x, angle, model)
    z = geometry.balls_per_bearing
    fa1 = np.where(gapped, fx, f1)
    fa2 = np.where(gapped, 0.0, f2)
    beta1 = np.where(gapped, alone.contact_angle_rad, b1)
    beta2 = np.where(gapped, given, b2)
    x_out = np.where(gapped, alone.axial_displacement_m - dp, x)
    return PairAxialState(
        preload_N=np.broadcast_to(fp, shape), external_load_N=fx, axial_load_1_N=fa1, axial_load_2_N=fa2,
        contact_angle_1_rad=beta1, contact_angle_2_rad=np.broadcast_to(beta2, shape),
        ball_load_1_N=fa1 / (z * np.sin(beta1)), ball_load_2_N=fa2 / (z * np.sin(beta2)),
        displacement_m=x_out, axial_stiffness_N_per_m=np.where(gapped, alone.axial_stiffness_N_per_m, k1 + k2),
        gapping_load_N=np.broadcast_to(f_gap, shape), gapped=gapped)


@dataclass(frozen=True)
class PairStiffness:
    """Small-displacement stiffness of a preloaded pair at its preload (arrays). SI units."""

    axial_N_per_m: np.ndarray         #: along the shaft, both bearings  [N/m]
    radial_N_per_m: np.ndarray        #: perpendicular to the shaft, both bearings  [N/m]
    moment_Nm_per_rad: np.ndarray     #: tilt of the shaft about the pair centre  [N*m/rad]
    bearing_axial_N_per_m: np.ndarray  #: axial stiffness of one bearing  [N/m]
    load_centre_spread_m: np.ndarray  #: distance between the two load centres on the axis  [m]
    arrangement: str = "DB"


def pair_stiffness(geometry: BearingGeometry, contact_angle: ArrayLike, preload: ArrayLike,
                   bearing_spacing: ArrayLike, arrangement: str = "DB", angle: str = "nominal",
                   model: str = "exact") -> PairStiffness:
    """Axial, radial and moment stiffness of a preloaded pair of equal bearings.

    Parameters
    ----------
    geometry : BearingGeometry
        One of the two equal bearings (:func:`~bearingtrade.mechanics.geometry.bearing_geometry`).
    contact_angle : array_like
        The given angle  [rad]: operating or free, as ``angle`` says (:func:`axial_state`).
    preload : array_like
        Axial preload of each bearing, F_p  [N]. Must be > 0.
    bearing_spacing : array_like
        Axial distance between the two bearings' ball-centre planes, s  [m]. Must be >= 0.
    arrangement : str
        ``"DB"`` back-to-back (load lines diverge, "O") or ``"DF"`` face-to-face (they converge, "X").
    angle : str
        ``"nominal"`` or ``"free"`` (adds the rigid-ring term of the turning load lines).
    model : str
        Contact model, ``"exact"`` by default.

    Returns
    -------
    PairStiffness

    Notes
    -----
    Assumptions: rigid rings, shaft and housing; all Z equally spaced balls of both bearings
    loaded by the preload (small displacements about it; Z >= 3); no centrifugal or gyroscopic
    loads. Each ball is a spring between the groove curvature centres, which are points of the
    rings; it carries the preload Q along the load line ``n = (cos beta, +/- sin beta)`` (radial,
    axial) with normal stiffness ``k_n = 1.5 Q/delta_n`` and, in the free reading, ``g = Q/A'``
    across it (the line turns; zero in the nominal, fixed-angle reading): per ball
    ``k_n n n^T + g (I - n n^T)``. Summed over the balls (``sum cos^2 psi = Z/2``) and both
    bearings (cf. Harris & Kotzalas, *Rolling Bearing Analysis*, 2007, ch. 7; de Mul, Vree &
    Maas, J. Tribol. 111 (1989) 142-148), with ``c = cos beta``, ``t = sin beta``:

    * axial ``K_a = 2 Z (k_n t^2 + g c^2)``;
    * radial ``K_r = Z (k_n c^2 + g (2 - c^2))``, the same for DB and DF and any s;
    * moment about the pair centre (tilt), per bearing, doubled:
      ``Z k_n c^2 z_c^2/2 + g Z (z_i^2 + rho_i^2/2 - c^2 z_c^2/2) - Q Z (rho_i c/2 + sigma z_i t)``,
      where ``z_c = s/2 - sigma rho tan(beta)`` is where the load lines cross the axis
      (``sigma = -1`` DB, ``+1`` DF), ``rho = R_i + r_b cos(beta)`` the pitch radius and
      ``(rho_i, z_i) = (rho + e c, s/2 + sigma e t)`` the inner groove centre, ``e = r_gi - r_b``.
      The first term dominates: ``K_m ~ Z k_n cos^2(beta) L^2/4`` with the spread of the load
      centres ``L = s + 2 rho tan(beta)`` (DB) or ``|s - 2 rho tan(beta)|`` (DF), so DB is stiffer
      in tilt than DF at the same spacing. The last term is the moment of the preload forces as
      the ring tilts (~Q Z rho, 0.3 % of K_m at Table 1 with s = 0); with it a DF pair whose load
      lines meet on the axis (``s = 2 rho tan beta``) is slightly unstable in tilt at a fixed angle.
      The radial/tilt coupling vanishes by symmetry.

    All three are checked against an explicit 48-ball rigid-ring model differentiated
    numerically (tests).
    """
    if arrangement not in ARRANGEMENTS:
        raise ValueError(f"arrangement must be one of {ARRANGEMENTS} (back-to-back, face-to-face), "
                         f"not {arrangement!r}")
    s = checked("bearing_spacing", bearing_spacing, "m", inclusive=True)
    state = axial_state(geometry, contact_angle, checked("preload", preload, "N"), angle, model)
    beta = state.contact_angle_rad
    z = geometry.balls_per_bearing
    kn = state.ball_normal_stiffness_N_per_m
    q = state.ball_load_N
    g = q / state.groove_centre_distance_m  # 0 in the nominal reading (A' = inf)
    c, t = np.cos(beta), np.sin(beta)
    sigma = -1.0 if arrangement == "DB" else 1.0
    rho = geometry.inner_contact_radius_m + geometry.ball_radius_m * c
    e = geometry.inner_groove_radius_m - geometry.ball_radius_m
    rho_i, z_i = rho + e * c, s / 2.0 + sigma * e * t
    z_c = s / 2.0 - sigma * rho * np.tan(beta)
    radial = z * (kn * c**2 + g * (2.0 - c**2))
    moment = 2.0 * z * (0.5 * kn * c**2 * z_c**2 + g * (z_i**2 + 0.5 * rho_i**2 - 0.5 * c**2 * z_c**2)
                        - q * (0.5 * rho_i * c + sigma * z_i * t))
    return PairStiffness(axial_N_per_m=2.0 * state.axial_stiffness_N_per_m, radial_N_per_m=radial,
                         moment_Nm_per_rad=moment, bearing_axial_N_per_m=state.axial_stiffness_N_per_m,
                         load_centre_spread_m=np.broadcast_to(2.0 * np.abs(z_c), np.shape(moment)),
                         arrangement=arrangement)


@dataclass(frozen=True)
class LaunchState:
    """Contacts of the more loaded bearing of a pair under preload plus a launch axial load. SI units."""

    pair: PairAxialState                 #: load sharing (bearing 1 is the more loaded one)
    inner: contact_mod.HertzContact      #: inner contact of a ball of bearing 1
    outer: contact_mod.HertzContact      #: outer contact of a ball of bearing 1
    peak_pressure_Pa: np.ndarray         #: max(p0 inner, p0 outer)  [Pa]
    gapped: np.ndarray                   #: bearing 2 unloaded under the launch load  [bool]


def launch_contacts(geometry: BearingGeometry, contact_angle: ArrayLike, preload: ArrayLike,
                    launch_axial_load: ArrayLike, angle: str = "nominal", model: str = "exact") -> LaunchState:
    """Peak contact pressures of the launch case: preload plus an external axial load on the pair.

    Parameters
    ----------
    geometry, contact_angle, preload : BearingGeometry, array_like, array_like
        As for :func:`pair_stiffness`: the bearing, the given angle [rad], the preload of each bearing [N].
    launch_axial_load : array_like
        Peak external axial load on the pair on top of the preload  [N] (>= 0 meaningful).
    angle : str
        ``"nominal"`` or ``"free"``.
    model : str
        Contact model for the pressures (and K), ``"exact"`` by default.

    Returns
    -------
    LaunchState
        Ball load and angle of the more loaded bearing (:func:`pair_under_axial_load`) and its
        inner and outer contacts at that angle; whether the pair gaps.

    Notes
    -----
    The non-operating (static) check of NASA-STD-5017B compares a Hertz stress of the most
    heavily loaded contact with an allowable (:mod:`.allowables`); whether that is the peak or
    the mean pressure is the allowable's business, both are given here.
    """
    pair = pair_under_axial_load(geometry, contact_angle, preload, launch_axial_load, angle, model)
    inner, outer = ball_contacts(geometry, pair.contact_angle_1_rad, pair.ball_load_1_N, model)
    return LaunchState(pair=pair, inner=inner, outer=outer,
                       peak_pressure_Pa=np.maximum(inner.peak_pressure_Pa, outer.peak_pressure_Pa),
                       gapped=pair.gapped)
