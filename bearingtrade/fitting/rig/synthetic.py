"""Synthetic rig traces: a known angle history and Dahl torque, then the rig's noise and encoder step.

What the rig would record, with the truth it was made from (for tests, examples and benchmarks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ...mechanics.dahl import dahl_torque


@dataclass
class SyntheticTrace:
    """A synthetic rig trace: what the rig records, and the truth it was made from.

    Measured: ``time_s``, ``angle_deg`` (noise, then encoder quantisation), ``torque_Nm``
    (noise). Truth: ``true_angle_deg``, ``true_torque_Nm``, ``steady_torque_Nm`` (per
    sample, with the ripple), ``reversals`` (the samples nearest the true turning points),
    ``params``.
    """

    time_s: np.ndarray
    angle_deg: np.ndarray
    torque_Nm: np.ndarray
    true_angle_deg: np.ndarray
    true_torque_Nm: np.ndarray
    steady_torque_Nm: np.ndarray
    reversals: np.ndarray
    params: dict[str, Any]

    def columns(self) -> dict[str, np.ndarray]:
        """The columns a rig file would hold: ``time_s``, ``angle_deg``, ``torque_Nm``."""
        return {"time_s": self.time_s, "angle_deg": self.angle_deg, "torque_Nm": self.torque_Nm}


def synthetic_trace(*, motion: str = "sine", amplitude_deg: float = 20.0, frequency_Hz: float = 0.5,
                    cycles: int = 10, sample_rate_Hz: float = 1000.0, centre_deg: float = 0.0,
                    steady_torque_Nm: float = 2e-3, rest_slope_Nm_per_rad: float = 2.0, offset_Nm: float = 0.0,
                    torque_noise_Nm: float = 0.0, angle_noise_deg: float = 0.0, encoder_step_deg: float = 0.0,
                    ripple_amplitude_Nm: float = 0.0, ripple_order: int = 0, ripple_phase_deg: float = 0.0,
                    ripple_follows_direction: bool = True, seed: int = 0) -> SyntheticTrace:
    """A rig trace with planted friction: stateful Dahl, a running torque, ripple, noise and quantisation.

    Motion ``centre + A s(2 pi f t)``, with ``s`` a sine or a triangle wave of the same phase
    (starting at the centre, moving up), for a whole number of cycles: the true reversals
    are at ``t = (2k + 1) / (4 f)``, ``2 * cycles`` of them. The true torque is the stateful
    Dahl model (:func:`bearingtrade.mechanics.dahl.dahl_torque`) from rest along the true
    angle with ``T_ss(theta) = T_run + A_r sin(n theta + phi)`` (or the ripple added to the
    torque when it does not follow the direction), plus the offset. The rig records
    ``torque + N(0, torque_noise)`` and ``round((theta + N(0, angle_noise)) / q) q``.

    Parameters
    ----------
    motion : {"sine", "triangle"}
    amplitude_deg : float
        Half peak-to-peak angle [deg].
    frequency_Hz : float
        Motion frequency [Hz].
    cycles : int
        Whole cycles recorded.
    sample_rate_Hz : float
        [Hz]
    centre_deg : float
        Mean angle [deg].
    steady_torque_Nm : float
        Running torque ``T_run`` [N*m].
    rest_slope_Nm_per_rad : float
        Dahl rest slope ``sigma`` [N*m/rad].
    offset_Nm : float
        Bias torque added to every sample [N*m].
    torque_noise_Nm, angle_noise_deg : float
        Gaussian noise standard deviations [N*m], [deg].
    encoder_step_deg : float
        Quantisation step of the recorded angle [deg]; 0 for none.
    ripple_amplitude_Nm, ripple_order, ripple_phase_deg
        The hidden ripple ``A_r sin(n theta + phi)`` [N*m], [-], [deg].
    ripple_follows_direction : bool
        Friction ripple (modulates ``T_ss``) or a fixed-sign torque ripple.
    seed : int
        Seed of the noise.

    Returns
    -------
    SyntheticTrace

    References
    ----------
    Dahl, P. R., AIAA J. 14 (12) (1976) 1675-1682.
    """
    t, theta_deg, reversals = angle_history(amplitude_deg, frequency_Hz, cycles, sample_rate_Hz, centre_deg, motion)
    params = dict(motion=motion, amplitude_deg=amplitude_deg, frequency_Hz=frequency_Hz, cycles=cycles,
                  sample_rate_Hz=sample_rate_Hz)
    return synthetic_from_angle(t, theta_deg, reversals, steady_torque_Nm=steady_torque_Nm,
                                rest_slope_Nm_per_rad=rest_slope_Nm_per_rad, offset_Nm=offset_Nm,
                                torque_noise_Nm=torque_noise_Nm, angle_noise_deg=angle_noise_deg,
                                encoder_step_deg=encoder_step_deg, ripple_amplitude_Nm=ripple_amplitude_Nm,
                                ripple_order=ripple_order, ripple_phase_deg=ripple_phase_deg,
                                ripple_follows_direction=ripple_follows_direction, seed=seed, params=params)


def angle_history(amplitude_deg: float | Sequence[float], frequency_Hz: float | Sequence[float],
                  cycles: int | Sequence[int], sample_rate_Hz: float = 1000.0, centre_deg: float = 0.0,
                  motion: str = "sine") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A back-and-forth angle history: ``centre + A s(2 pi f t)``, whole cycles, in one or more blocks.

    ``s`` is a sine or a triangle wave of the same phase (starting at the centre, moving up).
    With sequences, block j runs ``cycles[j]`` cycles at ``amplitude_deg[j]`` and ``frequency_Hz[j]``
    (a scalar applies to every block); each block ends at the centre, so the history is continuous.

    Parameters
    ----------
    amplitude_deg : float or sequence of float
        Half peak-to-peak angle of each block [deg], > 0.
    frequency_Hz : float or sequence of float
        Motion frequency of each block [Hz], > 0.
    cycles : int or sequence of int
        Whole cycles of each block, >= 1.
    sample_rate_Hz : float
        [Hz], > 0.
    centre_deg : float
        Mean angle [deg].
    motion : {"sine", "triangle"}

    Returns
    -------
    time_s, angle_deg : ndarray
        [s], [deg]; the last sample closes the last cycle.
    reversals : ndarray of int
        The samples nearest the true turning points, ``t = (2k + 1) / (4 f)`` in each block.

    Raises
    ------
    ValueError
        a non-positive or non-finite amplitude, frequency or rate, fewer than one cycle, or blocks
        of unequal lengths.
    """
    if motion not in ("sine", "triangle"):
        raise ValueError(f"motion must be 'sine' or 'triangle', not {motion!r}")
    amps, freqs, cycs = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (amplitude_deg, frequency_Hz, cycles))
    m = max(amps.size, freqs.size, cycs.size)
    try:
        amps, freqs, cycs = (np.broadcast_to(v, (m,)) for v in (amps, freqs, cycs))
    except ValueError:
        raise ValueError("amplitude_deg, frequency_Hz and cycles must have one value or one per block") from None
    for name, v in (("amplitude_deg", amps), ("frequency_Hz", freqs), ("sample_rate_Hz", np.array([sample_rate_Hz]))):
        if not (np.all(np.isfinite(v)) and np.all(v > 0)):
            raise ValueError(f"{name} must be finite and > 0")
    if np.any(cycs < 1) or np.any(cycs != np.round(cycs)):
        raise ValueError("cycles must be whole numbers >= 1")
    times, angles, revs = [], [], []
    offset_s, offset_n = 0.0, 0
    for a, f, c in zip(amps, freqs, cycs):
        n = int(round(c * sample_rate_Hz / f))
        tl = np.arange(n + 1) / sample_rate_Hz
        phase = 2 * np.pi * f * tl
        shape = np.sin(phase) if motion == "sine" else 2 / np.pi * np.arcsin(np.sin(phase))
        k = np.arange(2 * int(c))
        revs.append(offset_n + np.round((2 * k + 1) / (4 * f) * sample_rate_Hz).astype(np.int64))
        keep = slice(None) if not times else slice(1, None)  # a block's first sample is the last one's end
        times.append(offset_s + tl[keep])
        angles.append(centre_deg + a * shape[keep])
        offset_s += n / sample_rate_Hz
        offset_n += n
    return np.concatenate(times), np.concatenate(angles), np.concatenate(revs)


def synthetic_from_angle(time_s: np.ndarray, true_angle_deg: np.ndarray, reversals: np.ndarray | None = None, *,
                         steady_torque_Nm: float = 2e-3, rest_slope_Nm_per_rad: float = 2.0, offset_Nm: float = 0.0,
                         torque_noise_Nm: float = 0.0, angle_noise_deg: float = 0.0, encoder_step_deg: float = 0.0,
                         ripple_amplitude_Nm: float = 0.0, ripple_order: int = 0, ripple_phase_deg: float = 0.0,
                         ripple_follows_direction: bool = True, seed: int = 0,
                         params: dict[str, Any] | None = None) -> SyntheticTrace:
    """A rig trace along a given true angle history (see :func:`synthetic_trace` for the planted terms).

    Parameters
    ----------
    time_s, true_angle_deg : ndarray
        The motion [s], [deg].
    reversals : ndarray of int, optional
        The true turning samples (kept in the result for tests).
    steady_torque_Nm, rest_slope_Nm_per_rad, offset_Nm, torque_noise_Nm, angle_noise_deg, encoder_step_deg
        As for :func:`synthetic_trace` [N*m], [N*m/rad], [N*m], [N*m], [deg], [deg].
    ripple_amplitude_Nm, ripple_order, ripple_phase_deg, ripple_follows_direction, seed
        As for :func:`synthetic_trace`.
    params : dict, optional
        Extra entries for ``SyntheticTrace.params`` (the motion's description).

    Returns
    -------
    SyntheticTrace
    """
    for name, v in (("steady_torque_Nm", steady_torque_Nm), ("rest_slope_Nm_per_rad", rest_slope_Nm_per_rad)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0")
    if ripple_follows_direction and abs(ripple_amplitude_Nm) >= steady_torque_Nm:
        raise ValueError("ripple_amplitude_Nm must be smaller than steady_torque_Nm for a friction ripple")
    t = np.asarray(time_s, dtype=float)
    theta_deg = np.asarray(true_angle_deg, dtype=float)
    n = theta_deg.size
    theta = np.deg2rad(theta_deg)
    wave = ripple_amplitude_Nm * np.sin(ripple_order * theta + math.radians(ripple_phase_deg)) if ripple_order \
        else np.zeros(n)
    steady = steady_torque_Nm + (wave if ripple_follows_direction else 0.0)
    true = dahl_torque(theta, steady, rest_slope_Nm_per_rad) + offset_Nm + (0.0 if ripple_follows_direction else wave)
    rng = np.random.default_rng(seed)
    angle = theta_deg + angle_noise_deg * rng.standard_normal(n)
    if encoder_step_deg > 0:
        angle = np.round(angle / encoder_step_deg) * encoder_step_deg
    torque = true + torque_noise_Nm * rng.standard_normal(n)
    out = dict(params or {})
    out.update(steady_torque_Nm=steady_torque_Nm, rest_slope_Nm_per_rad=rest_slope_Nm_per_rad, offset_Nm=offset_Nm,
               torque_noise_Nm=torque_noise_Nm, angle_noise_deg=angle_noise_deg, encoder_step_deg=encoder_step_deg,
               ripple_amplitude_Nm=ripple_amplitude_Nm, ripple_order=ripple_order,
               ripple_phase_deg=ripple_phase_deg, ripple_follows_direction=ripple_follows_direction, seed=seed)
    revs = np.zeros(0, dtype=np.int64) if reversals is None else np.asarray(reversals, dtype=np.int64)
    return SyntheticTrace(time_s=t, angle_deg=angle, torque_Nm=torque, true_angle_deg=theta_deg, true_torque_Nm=true,
                          steady_torque_Nm=np.broadcast_to(steady, (n,)).copy(), reversals=revs, params=out)
