"""Metrics of rehabilitation runs (issue 33, ``docs/modes.md``): what the patient feels and
does, from a :class:`exo.SimResult` of the lumped plant.

On the lumped plant (eq. (1)) limb and device are one chain; the torque the device exerts on the
limb is τ_cuff = τ_c − ID_device(q, q̇, q̈), q̈ the plant's acceleration under τ_c + τ_h
(:func:`interaction_torque`). The assistance is what the device adds beyond its own
compensation, τ_assist = τ_c − ID_device(q, q̇, 0) (:func:`assistance`). Works are absolute
mechanical works, ∫|τ·q̇| dt summed over the joints, per repetition (:func:`work_per_repetition`).
Smoothness: SPARC (Balasubramanian et al., J. NeuroEng. Rehabil. 2015) and the log
dimensionless jerk (Hogan & Sternad 2009).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import ValidationError
from .metrics import rms
from .model import ArmModel

__all__ = [
    "interaction_torque",
    "interaction_rms",
    "interaction_peak",
    "assistance",
    "work_per_repetition",
    "time_in_tunnel",
    "range_of_motion",
    "sparc",
    "log_dimensionless_jerk",
]

Array = np.ndarray


def _columns(result: Any, *names: str) -> list[Array]:
    out = []
    for n in names:
        v = result[n] if isinstance(result, dict) else getattr(result, n, None)
        if v is None:
            raise ValidationError(f"result: expected a run result with the column {n!r}, got none")
        out.append(np.asarray(v, dtype=float))
    return out


def interaction_torque(result: Any, plant: ArmModel, device: ArmModel) -> Array:
    """τ_cuff per step (steps, n), N·m: the torque the device exerts on the patient's limb,
    τ − ID_device(q, q̇, q̈) with q̈ = FD_plant(q, q̇, τ + d) (``tau`` the applied torque and
    ``disturbance_true`` the patient's τ_h of the run's record)."""
    q, qd, tau, d = _columns(result, "q", "qd", "tau", "disturbance_true")
    out = np.empty_like(tau)
    for k in range(len(q)):
        qdd = plant.forward_dynamics(q[k], qd[k], tau[k] + d[k])
        out[k] = tau[k] - device.inverse_dynamics(q[k], qd[k], qdd)
    return out


def interaction_rms(result: Any, plant: ArmModel, device: ArmModel) -> Array:
    """RMS of :func:`interaction_torque` per joint (n,), N·m."""
    t = interaction_torque(result, plant, device)
    return rms(t)


def interaction_peak(result: Any, plant: ArmModel, device: ArmModel) -> Array:
    """Largest |τ_cuff| per joint (n,), N·m."""
    return np.max(np.abs(interaction_torque(result, plant, device)), axis=0)


def assistance(result: Any, device: ArmModel) -> Array:
    """τ_assist per step (steps, n), N·m: the applied torque beyond the device's own gravity,
    Coriolis and friction compensation, τ − ID_device(q, q̇, 0)."""
    q, qd, tau = _columns(result, "q", "qd", "tau")
    zero = np.zeros(q.shape[1])
    return np.array([tau[k] - device.inverse_dynamics(q[k], qd[k], zero) for k in range(len(q))])


def _repetitions(t: Array, period: float, repetitions: int | None) -> Array:
    if not (isinstance(period, (int, float)) and period > 0):
        raise ValidationError(f"period: expected a number > 0 s, got {period!r}")
    k = np.floor((t + 1e-9) / period).astype(int)
    last = int(k.max()) if repetitions is None else repetitions - 1
    return np.clip(k, 0, last)


def work_per_repetition(
    result: Any, device: ArmModel, period: float, repetitions: int | None = None
) -> dict[str, Array]:
    """Per repetition of ``period`` s: ``device`` work ∫|τ_assist·q̇| dt, ``patient`` work
    ∫|τ_h·q̇| dt (J, summed over the joints) and the device's ``share`` of their sum."""
    t, qd, d = _columns(result, "t", "qd", "disturbance_true")
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    rep = _repetitions(t, period, repetitions)
    n = int(rep.max()) + 1
    dev = np.abs(assistance(result, device) * qd).sum(axis=1) * dt
    pat = np.abs(d * qd).sum(axis=1) * dt
    wd = np.bincount(rep, dev, minlength=n)
    wp = np.bincount(rep, pat, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(wd + wp > 0, wd / (wd + wp), np.nan)
    return {"device": wd, "patient": wp, "share": share}


def time_in_tunnel(result: Any, tunnel: Any, period: float | None = None) -> Any:
    """Fraction of the steps with every joint's |q − q_d| ≤ ``tunnel`` rad (scalar or (n,)):
    one number, or per repetition of ``period`` s."""
    t, q, qr = _columns(result, "t", "q", "q_ref")
    inside = np.all(np.abs(q - qr) <= np.asarray(tunnel, dtype=float), axis=1)
    if period is None:
        return float(inside.mean())
    rep = _repetitions(t, period, None)
    return np.bincount(rep, inside.astype(float)) / np.bincount(rep)


def range_of_motion(result: Any, period: float | None = None) -> Array:
    """max q − min q per joint (n,), rad; per repetition of ``period`` s (reps, n)."""
    t, q = _columns(result, "t", "q")
    if period is None:
        return q.max(axis=0) - q.min(axis=0)
    rep = _repetitions(t, period, None)
    return np.array([q[rep == k].max(axis=0) - q[rep == k].min(axis=0) for k in range(rep.max() + 1)])


def sparc(speed: Any, dt: float, cutoff: float = 10.0, amplitude_threshold: float = 0.05) -> float:
    """Spectral arc length of a speed profile (1-D, sampled every ``dt`` s): the negative arc
    length of its normalised Fourier magnitude up to ``cutoff`` Hz, cut where the magnitude
    stays below ``amplitude_threshold`` (Balasubramanian et al. 2015). −1.40 for a 1-s
    minimum-jerk speed profile sampled at 1 kHz (tests/test_modes.py); more negative is less
    smooth (a 4 Hz, 30 % tremor on it: −1.77)."""
    v = np.asarray(speed, dtype=float)
    if v.ndim != 1 or len(v) < 4:
        raise ValidationError(f"speed: expected a 1-D profile of at least 4 samples, got shape {v.shape}")
    nfft = int(2 ** (np.ceil(np.log2(len(v))) + 4))
    f = np.arange(nfft) / (nfft * dt)
    mag = np.abs(np.fft.fft(v, nfft))
    if mag.max() == 0:
        return 0.0
    mag = mag / mag.max()
    keep = f <= cutoff
    f, mag = f[keep], mag[keep]
    above = np.nonzero(mag >= amplitude_threshold)[0]
    last = above[-1] + 1 if len(above) else len(mag)
    f, mag = f[:last], mag[:last]
    df = np.diff(f) / (f[-1] - f[0]) if f[-1] > f[0] else np.zeros(len(f) - 1)
    return float(-np.sum(np.sqrt(df**2 + np.diff(mag) ** 2)))


def log_dimensionless_jerk(qd: Any, dt: float) -> float:
    """−ln(T³/v_peak² ∫|d²v/dt²|² dt) of a velocity (steps,) or (steps, n) (the joint-space
    speed's jerk): larger (less negative) is smoother (Hogan & Sternad 2009)."""
    v = np.asarray(qd, dtype=float)
    v = v[:, None] if v.ndim == 1 else v
    duration = dt * (len(v) - 1)
    jerk = np.gradient(np.gradient(v, dt, axis=0), dt, axis=0)
    peak = np.max(np.linalg.norm(v, axis=1))
    if peak == 0 or duration == 0:
        raise ValidationError("qd: expected a motion (a non-zero velocity over more than one step)")
    integral = np.sum(jerk**2) * dt
    return float(-np.log(duration**3 / peak**2 * integral))
