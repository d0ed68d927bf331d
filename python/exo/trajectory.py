"""Reference trajectories q_d(t), q̇_d(t), q̈_d(t) for the 4 joints (rad, rad/s, rad/s²).

Constructors: :func:`periodic` (the paper's periodic experiment), :func:`multisine`,
:func:`hold`, :func:`min_jerk` (point-to-point), :func:`via_points` (quintic spline, continuous
q, q̇, q̈), :func:`sampled` (samples with quintic Hermite interpolation) and :func:`from_csv`
(recorded joint angles resampled to the control rate). :func:`check_limits` checks a trajectory
against a model's joint limits.
"""

from __future__ import annotations

import csv
import math
import os
from typing import Any

import numpy as np

from . import _core
from ._validate import finite_array, float_array, number, positive
from .errors import ValidationError
from .model import ArmModel

__all__ = [
    "Trajectory",
    "periodic",
    "multisine",
    "hold",
    "min_jerk",
    "via_points",
    "sampled",
    "from_csv",
    "within_limits",
    "range_middle",
    "tones_about",
    "check_limits",
    "check_samples",
    "check_speed_share",
    "SPEED_SHARE",
    "ACCEL_TIME",
    "MAX_VIA_POINTS",
]

#: Most via points of :func:`via_points`.
MAX_VIA_POINTS: int = _core.MAX_VIA_POINTS

#: Most samples :func:`check_limits` takes (a 10**9 s span at 1 ms would never return).
MAX_CHECK_SAMPLES: int = 10_000_000

Trajectory = _core.Trajectory


def periodic() -> _core.Trajectory:
    """The periodic reference of the paper's periodic experiment (Fig. 7, Table 2).

    The paper does not publish its trajectory; ours is a slow raise-and-lower of the whole arm:
    q_d,i(t) = o_i − a_i1 cos(2π·0.2 t) − a_i2 cos(2π·0.4 t), with o = (0.55, 0.85, 1.25, −0.10) rad,
    a_1 = (0.35, 0.50, 0.45, 0.20) rad, a_2 = (0.10, 0.15, 0.10, 0.05) rad (period 5 s).
    """
    return _core.Trajectory.periodic()


def periodic_for(arm: ArmModel, *, named: str, instead: str) -> _core.Trajectory:
    """:func:`periodic` as the default reference of a run on ``arm``. It is the paper's, for its
    four joints: on an arm of another joint count it is refused, the message starting with
    ``named`` (the argument or config key and the default) and ending with ``instead`` (what to
    give)."""
    paper_joints = len(_core.ARM_JOINT_NAMES)
    if arm.n_joints != paper_joints:
        raise ValidationError(
            f"{named} is the paper's reference for its {paper_joints} joints, and this arm has "
            f"{arm.n_joints}; {instead}"
        )
    return periodic()


def multisine(offset: Any, amplitude: Any, frequency: Any, phase: Any = None) -> _core.Trajectory:
    """q_d,i(t) = offset_i + Σ_k amplitude_ik sin(2π frequency_ik t + phase_ik).

    ``offset`` (n,) rad for n joints; ``amplitude`` (n, K) rad, ``frequency`` (n, K) Hz, ``phase``
    (n, K) rad (default 0), K ≤ 8. An (n,) amplitude/frequency means one term per joint.
    """
    offset = finite_array("offset", offset, ndim=1, unit="rad")
    amplitude = finite_array("amplitude", amplitude, unit="rad")
    frequency = finite_array("frequency", frequency, unit="Hz")
    if phase is not None:
        phase = finite_array("phase", phase, unit="rad")
    if amplitude.ndim not in (1, 2) or frequency.ndim not in (0, 1, 2):
        raise ValidationError(
            f"amplitude/frequency: expected (n,) or (n, K) arrays, got shapes {amplitude.shape} and {frequency.shape}"
        )
    if np.any(frequency < 0):
        raise ValidationError(f"frequency: expected values >= 0 Hz, got {frequency.tolist()!r}")
    amp = np.atleast_2d(np.asarray(amplitude, dtype=float))
    if amplitude.ndim == 1:  # one term per joint
        amp = amp.T
    n = amp.shape[0]
    freq = np.asarray(frequency, dtype=float)
    try:
        freq = np.broadcast_to(
            freq.reshape(-1, 1) if freq.ndim == 1 and freq.shape[0] == n else freq, amp.shape
        )
        ph = np.zeros_like(amp) if phase is None else np.asarray(phase, dtype=float)
        ph = np.broadcast_to(ph.reshape(-1, 1) if ph.ndim == 1 and ph.shape[0] == n else ph, amp.shape)
    except ValueError:
        raise ValidationError(
            f"frequency/phase: expected shapes that match amplitude {amp.shape}, got {np.shape(frequency)} and "
            f"{np.shape(phase)}"
        ) from None
    return _core.Trajectory.multisine(offset, amp, np.ascontiguousarray(freq), np.ascontiguousarray(ph))


#: Tones of :func:`within_limits`: frequencies (Hz) and shares of the amplitude.
WITHIN_LIMITS_TONES: tuple[tuple[float, float], ...] = ((0.2, 0.75), (0.5, 0.25))

#: Share of each joint's velocity limit a reference exo generates for an arm may use
#: (:func:`within_limits`, the scenarios on another arm, ``exo run --speed-share``): |q̇_d,i| ≤
#: 0.5 · velocity limit leaves the other half to the feedback that corrects a tracking error.
#: Usual range 0.2 – 0.8; in (0, 1].
SPEED_SHARE: float = 0.5

#: Time from rest to the speed share, s, that bounds a generated reference's acceleration:
#: |q̈_d,i| ≤ speed_share · velocity limit / ACCEL_TIME (URDF states no acceleration limit; a
#: quarter second to full speed is what a worn joint's actuator and its wearer tolerate).
ACCEL_TIME: float = 0.25

#: Samples per second of the checks of a generated reference (its peak speed, acceleration and
#: the effort it needs): every 10 ms of the pattern's period.
REFERENCE_CHECK_RATE: float = 100.0

#: Bisection steps of the amplitude that keeps the effort of :func:`within_limits` within the
#: effort limits (the scale is found to 2⁻¹² of the full amplitude).
EFFORT_BISECTION_STEPS: int = 12


def _tone_peaks(tones: tuple[tuple[float, float], ...]) -> tuple[float, float, float]:
    """(period s, peak |u̇| 1/s, peak |ü| 1/s²) of the unit pattern u(t) = −Σ s_k cos(2π f_k t)
    of ``tones``, sampled on 20 000 points of its period (when the frequencies share one of at
    most 100 s, else 100 s), with 0.1 % added for what falls between the samples."""
    freqs = [f for f, _ in tones if f > 0]
    period = 100.0
    if freqs:
        for p in (1.0 / min(freqs) * k for k in range(1, 101)):
            if all(abs(p * f - round(p * f)) < 1e-9 for f in freqs):
                period = min(p, 100.0)
                break
    t = np.linspace(0.0, period, 20_001)
    w = [(2 * math.pi * f, s) for f, s in tones]
    ud = sum(s * om * np.sin(om * t) for om, s in w)
    udd = sum(s * om * om * np.cos(om * t) for om, s in w)
    return period, 1.001 * float(np.max(np.abs(ud))), 1.001 * float(np.max(np.abs(udd)))


def check_speed_share(speed_share: Any, name: str = "speed_share") -> float:
    """``speed_share`` checked: a number in (0, 1] (:data:`SPEED_SHARE`); errors start with
    ``name`` (the argument or option, e.g. ``--speed-share``)."""
    share = positive(name, speed_share)
    if share > 1.0:
        raise ValidationError(
            f"{name}: expected a share in (0, 1] of each joint's velocity limit, got {speed_share!r}"
        )
    return share


def within_limits(arm: ArmModel, fraction: float = 0.4, speed_share: float = SPEED_SHARE) -> _core.Trajectory:
    """A two-tone multisine for the joints of any ``arm``, inside every limit of each joint:

    q_d,i(t) = m_i − a_i (0.75 cos(2π·0.2 t) + 0.25 cos(2π·0.5 t)),

    around the middle m_i of the range (h_i its half width; the reference of
    ``crates/exo-core/tests/integration/fit.rs`` and of ``exo run --urdf``). It starts at rest at m − a.
    The amplitude a_i is ``fraction`` · h_i, cut where a limit needs it:

    * |q̇_d,i| ≤ ``speed_share`` · the velocity limit (:data:`SPEED_SHARE`, in (0, 1]);
    * |q̈_d,i| ≤ ``speed_share`` · the velocity limit / :data:`ACCEL_TIME`;
    * the effort the nominal model needs along it, τ = M q̈_d + C q̇_d + G + τ_f (eq. (1),
      :meth:`exo.ArmModel.inverse_dynamics`), within every joint's effort limit: all
      amplitudes are scaled together (bisection) until the peak |τ_i| over the period fits.

    ``fraction`` in (0, 1] keeps (1 − ``fraction``) of the half range from each limit. Raises
    :class:`exo.ValidationError` naming the joint when the arm cannot even hold the middle of
    its ranges within its effort limits.
    """
    if not isinstance(arm, ArmModel):
        raise ValidationError(f"arm: expected an exo.ArmModel, got {type(arm).__name__}")
    fraction = positive("fraction", fraction)
    if fraction > 1.0:
        raise ValidationError(f"fraction: expected a number in (0, 1] of the half range, got {fraction!r}")
    share = check_speed_share(speed_share)
    tones = WITHIN_LIMITS_TONES
    period, peak_rate, peak_accel = _tone_peaks(tones)
    middle, half = range_middle(arm)
    vmax = arm.params()["velocity"]
    amplitude = np.minimum.reduce(
        [half * fraction, share * vmax / peak_rate, share * vmax / ACCEL_TIME / peak_accel]
    )
    scale = _effort_scale(arm, middle, amplitude, tones, period)
    return tones_about(middle, amplitude * scale, tones)


def _peak_effort(
    arm: ArmModel,
    middle: np.ndarray,
    amplitude: np.ndarray,
    tones: tuple[tuple[float, float], ...],
    period: float,
) -> np.ndarray:
    """Peak |τ_i| / effort_i along :func:`tones_about` (``middle``, ``amplitude``) over ``period``."""
    ref = tones_about(middle, amplitude, tones)
    effort = arm.params()["effort"]
    peak = np.zeros(arm.n_joints)
    for t in np.arange(0.0, period, 1.0 / REFERENCE_CHECK_RATE):
        q, qd, qdd = ref.sample(float(t))
        peak = np.maximum(peak, np.abs(arm.inverse_dynamics(q, qd, qdd)))
    return peak / effort


def _effort_scale(
    arm: ArmModel,
    middle: np.ndarray,
    amplitude: np.ndarray,
    tones: tuple[tuple[float, float], ...],
    period: float,
) -> float:
    """The largest s in [0, 1] (to 2⁻¹²) with the effort along amplitude s · ``amplitude``
    within the effort limits (:func:`within_limits`)."""
    if np.all(_peak_effort(arm, middle, amplitude, tones, period) <= 1.0):
        return 1.0
    hold = np.abs(arm.inverse_dynamics(middle, np.zeros_like(middle), np.zeros_like(middle)))
    effort = arm.params()["effort"]
    over = np.flatnonzero(hold > effort)
    if over.size:
        i = int(over[0])
        raise ValidationError(
            f"arm: joint {arm.joint_names[i]} (index {i}) needs {hold[i]:.4g} N·m to hold the middle of "
            f"the joint ranges, more than its effort limit {effort[i]:.4g} N·m: no reference inside its "
            "limits moves about there"
        )
    lo, hi = 0.0, 1.0
    for _ in range(EFFORT_BISECTION_STEPS):
        mid = (lo + hi) / 2
        if np.all(_peak_effort(arm, middle, amplitude * mid, tones, period) <= 1.0):
            lo = mid
        else:
            hi = mid
    return lo


def range_middle(
    arm: ArmModel, peak_rate: float = 0.0, speed_share: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(middle m_i, half width h_i) of each joint's position range, rad. With ``peak_rate`` > 0
    (1/s), the peak of |du/dt| of a pattern u that sweeps the whole range (m − h to m + h for u
    from 0 to 1), h_i is cut so that the joint's speed 2 h_i · ``peak_rate`` stays within
    ``speed_share`` (in (0, 1]) of its velocity limit (the reference patterns of the scenarios
    on any arm, with :data:`SPEED_SHARE`)."""
    p = arm.params()
    middle = (p["lower"] + p["upper"]) / 2
    half = (p["upper"] - p["lower"]) / 2
    peak_rate = number("peak_rate", peak_rate, unit="1/s")
    if peak_rate <= 0.0:
        return middle, half
    share = check_speed_share(speed_share)
    speed = 2 * half * peak_rate
    cut = np.minimum(1.0, share * p["velocity"] / np.maximum(speed, 1e-300))
    return middle, half * cut


def tones_about(
    middle: np.ndarray, half: np.ndarray, tones: tuple[tuple[float, float], ...]
) -> _core.Trajectory:
    """q_d,i(t) = m_i − Σ_k s_k h_i cos(2π f_k t) for ``tones`` (f_k Hz, share s_k of ``half``):
    a multisine that starts at rest at its lowest point, per joint ``middle`` m_i and ``half``
    h_i, rad."""
    amplitude = np.stack([half * share for _, share in tones], axis=1)
    frequency = np.broadcast_to([f for f, _ in tones], amplitude.shape)
    return multisine(middle, amplitude, frequency, np.full(amplitude.shape, -np.pi / 2))


def hold(q: Any) -> _core.Trajectory:
    """A constant set-point ``q`` (n,), rad, for n joints."""
    return _core.Trajectory.hold(q)


def min_jerk(q0: Any, q1: Any, t0: float = 0.0, duration: float = 2.0) -> _core.Trajectory:
    """Minimum-jerk point-to-point motion (Flash & Hogan 1985) from ``q0`` (n,) rad at ``t0`` s to
    ``q1`` (n,) rad at ``t0 + duration`` s:

    q_d = q0 + (q1 − q0)(10s³ − 15s⁴ + 6s⁵), s = (t − t0)/duration,

    with zero velocity and acceleration at both ends (peak speed 1.875 |q1 − q0| / duration at the
    midpoint); it holds q0 before t0 and q1 after.
    """
    return _core.Trajectory.min_jerk(
        q0, q1, number("t0", t0, unit="s"), positive("duration", duration, unit="s")
    )


def via_points(times: Any, positions: Any) -> _core.Trajectory:
    """A quintic spline through via points: ``times`` (M,) s strictly increasing, ``positions``
    (M, n) rad for n joints, 2 ≤ M ≤ :data:`MAX_VIA_POINTS`.

    Position, velocity and acceleration are continuous. Rest (zero velocity and acceleration) at
    the first and last points; at an interior point each joint's velocity is the mean of the two
    neighbouring slopes, or zero where the slope changes sign or is zero (a repeated position is a
    pause), and its acceleration follows the same rule on the velocities. Holds outside.
    """
    t = float_array("times", times, unit="s")
    if t.ndim == 1 and len(t) > MAX_VIA_POINTS:
        raise ValidationError(
            f"times: at most {MAX_VIA_POINTS} via points (MAX_VIA_POINTS) are supported, got {len(t)}"
        )
    return _core.Trajectory.via_points(t, float_array("positions", positions, unit="rad"))


def sampled(times: Any, q: Any, qd: Any, qdd: Any) -> _core.Trajectory:
    """Samples ``times`` (K,) s strictly increasing, ``q`` (K, n) rad for n joints, ``qd`` (K, n)
    rad/s, ``qdd`` (K, n) rad/s², interpolated between samples by quintic Hermite polynomials (C² when
    the samples are consistent; exact for polynomials of degree ≤ 5). Outside the sampled time
    range it holds the first or last position with zero velocity and acceleration."""
    return _core.Trajectory.sampled(times, q, qd, qdd)


# ---------------------------------------------------------------------------------------------
# Recorded data
# ---------------------------------------------------------------------------------------------


def _natural_cubic(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Second derivatives at the knots of the natural cubic spline through (x, y[:, j])."""
    n = len(x)
    m = np.zeros_like(y)
    if n < 3:
        return m
    h = np.diff(x)
    rhs = 6.0 * (np.diff(y[1:], axis=0) / h[1:, None] - np.diff(y[:-1], axis=0) / h[:-1, None])
    sub = h[:-1].copy()  # below the diagonal (first unused)
    diag = 2.0 * (h[:-1] + h[1:])
    sup = h[1:].copy()  # above the diagonal (last unused)
    # Thomas algorithm, vectorised over the columns.
    c = np.zeros(n - 2)
    d = np.zeros_like(rhs)
    c[0] = sup[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, n - 2):
        den = diag[i] - sub[i] * c[i - 1]
        c[i] = sup[i] / den
        d[i] = (rhs[i] - sub[i] * d[i - 1]) / den
    for i in range(n - 4, -1, -1):
        d[i] -= c[i] * d[i + 1]
    m[1:-1] = d
    return m


def _eval_cubic(
    x: np.ndarray, y: np.ndarray, m: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, q̇, q̈ of the natural cubic spline (knots ``x``, values ``y``, second derivatives
    ``m``) at the times ``t``, evaluated in blocks of :data:`_EVAL_BLOCK` samples so that the
    temporaries stay small beside the three results."""
    q = np.empty((len(t), y.shape[1]))
    qd = np.empty_like(q)
    qdd = np.empty_like(q)
    for s in range(0, len(t), _EVAL_BLOCK):
        tb = t[s : s + _EVAL_BLOCK]
        k = np.clip(np.searchsorted(x, tb, side="right") - 1, 0, len(x) - 2)
        h = (x[k + 1] - x[k])[:, None]
        a = ((x[k + 1] - tb)[:, None]) / h
        b = 1.0 - a
        y0, y1, m0, m1 = y[k], y[k + 1], m[k], m[k + 1]
        q[s : s + len(tb)] = a * y0 + b * y1 + ((a**3 - a) * m0 + (b**3 - b) * m1) * h * h / 6.0
        qd[s : s + len(tb)] = (y1 - y0) / h - (3 * a * a - 1) / 6.0 * h * m0 + (3 * b * b - 1) / 6.0 * h * m1
        qdd[s : s + len(tb)] = a * m0 + b * m1
    return q, qd, qdd


#: Samples per block of :func:`_eval_cubic`.
_EVAL_BLOCK = 65_536

#: The time column names :func:`from_csv` looks for, in this order, when none is given.
TIME_COLUMNS: tuple[str, ...] = ("t", "time")


#: Column separators of :func:`from_csv`, the first the header line holds: a comma, else a
#: semicolon (spreadsheets in locales with a decimal comma, which is then read as a point), else a tab.
CSV_DELIMITERS = (",", ";", "\t")

#: Most samples :func:`from_csv` builds (span × rate + 1), and most data rows it reads: 200 s at
#: 1 kHz. Each sample of an 8-joint trajectory holds about 400 bytes (q, q̇, q̈ and the time, in
#: numpy and in the compiled trajectory), so a file can never make more than about 80 MB of them
#: (a two-row file spanning 10⁵ s used to ask for gigabytes). Resample a longer recording at a
#: lower ``rate`` or split it.
MAX_CSV_SAMPLES: int = 200_000

#: Longest field :func:`from_csv` reads, characters (Python's csv default); a longer one is an error
#: naming the line and column.
MAX_CSV_FIELD: int = 131_072


def _read_rows(
    f: Any, name: str, columns: list[str], time_column: str | None
) -> tuple[np.ndarray, np.ndarray, str, int]:
    """The times and the rows of joint angles of :func:`from_csv`'s open file ``f`` (``name``
    in messages), in the file's units (before any conversion to radians), with the time
    column's name and the line of the last row. At most :data:`MAX_CSV_SAMPLES` rows; every
    error is a :class:`exo.ValidationError` naming the file, the line and the column."""
    # The delimiter from the start of the header line (a bounded read: no giant line in memory).
    first = f.readline(MAX_CSV_FIELD)
    f.seek(0)
    delimiter = next((d for d in CSV_DELIMITERS if d in first), ",")
    decimal_comma = delimiter == ";"
    reader = csv.reader(f, delimiter=delimiter)
    lineno = 1
    try:
        header = next(reader, None)
        if header is None:
            raise ValidationError(f"{name}: line 1: expected a header line, the file is empty")
        header = [h.strip() for h in header]
        seen: dict[str, int] = {}
        for j, h in enumerate(header):
            if h and h in seen:
                raise ValidationError(
                    f"{name}: line 1, column {h!r}: the header names {h!r} twice (columns {seen[h] + 1} "
                    f"and {j + 1}); expected distinct column names"
                )
            seen[h] = j
        if time_column is None:
            found = [c for c in TIME_COLUMNS if c in header]
            if not found:
                raise ValidationError(
                    f"{name}: line 1: missing the time column, expected one of "
                    f"{', '.join(repr(c) for c in TIME_COLUMNS)}; the header has {', '.join(header)[:200]}"
                )
            time_column = found[0]
        if time_column in columns:
            raise ValidationError(
                f"{name}: line 1, column {time_column!r}: the time column is also given as a joint column"
            )
        if len(set(columns)) != len(columns):
            raise ValidationError(f"columns: expected distinct column names, got {columns!r}")
        index = []
        for col in [time_column, *columns]:
            if col not in seen:
                raise ValidationError(
                    f"{name}: line 1: missing column {col!r}; the header has {', '.join(header)[:200]}"
                )
            index.append((col, seen[col]))
        times: list[float] = []
        values: list[float] = []
        last = -math.inf
        for line in reader:
            lineno = reader.line_num
            if not line or all(not c.strip() for c in line):
                continue
            if len(times) >= MAX_CSV_SAMPLES:
                raise ValidationError(
                    f"{name}: line {lineno}: more than {MAX_CSV_SAMPLES} data rows (MAX_CSV_SAMPLES); "
                    "expected a shorter recording (split the file or thin it out)"
                )
            row = []
            for col, j in index:
                text = line[j].strip() if j < len(line) else ""
                try:
                    v = float(text.replace(",", ".") if decimal_comma else text)
                except ValueError:
                    v = math.nan
                if not math.isfinite(v):
                    raise ValidationError(
                        f"{name}: line {lineno}, column {col!r}: expected a finite number, got {text[:40]!r}"
                    )
                row.append(v)
            if not row[0] > last:
                raise ValidationError(
                    f"{name}: line {lineno}, column {time_column!r}: time {row[0]!r} s is not greater "
                    f"than the previous time {last!r} s (times must be strictly increasing)"
                )
            last = row[0]
            times.append(row[0])
            values.extend(row[1:])
    except csv.Error as e:
        raise ValidationError(
            f"{name}: line {reader.line_num or lineno}: not readable as CSV ({e}); expected fields of at "
            f"most {MAX_CSV_FIELD} characters (MAX_CSV_FIELD)"
        ) from None
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float).reshape(len(times), len(columns))
    return t, y, time_column, lineno


def _sample_count(name: str, x: np.ndarray, rate: float, time_column: str, last_line: int) -> int:
    """The samples of the grid x[0] + k/rate over [x[0], x[-1]]: at most :data:`MAX_CSV_SAMPLES`,
    else a :class:`exo.ValidationError` naming the file, the last row's line and the time column."""
    with np.errstate(over="ignore", invalid="ignore"):
        span = float(x[-1] - x[0])
        count = span * rate + 1e-9
    if not (math.isfinite(count) and count < MAX_CSV_SAMPLES):
        raise ValidationError(
            f"{name}: line {last_line}, column {time_column!r}: the rows span {span:.6g} s, which at "
            f"rate = {rate:g} Hz is more than {MAX_CSV_SAMPLES} samples (MAX_CSV_SAMPLES); expected at "
            f"most {(MAX_CSV_SAMPLES - 1) / rate:.6g} s, or a lower rate"
        )
    return int(math.floor(count)) + 1


def from_csv(
    path: str | os.PathLike[str],
    columns: Any = None,
    rate: float = 1000.0,
    degrees: bool = False,
    time_column: str | None = None,
    model: ArmModel | None = None,
) -> _core.Trajectory:
    """Recorded joint angles from a CSV file, resampled to the control rate.

    Args:
        path: a CSV file with a header line; one row per sample. UTF-8 text, with or without
            the byte-order mark spreadsheets write; columns separated by commas, or by
            semicolons (then a decimal comma is read as a point) or tabs (:data:`CSV_DELIMITERS`,
            the first the header line holds).
        columns: the column names holding the joint angles, one per joint in joint order; default
            ``model.joint_names`` when ``model`` is given, else the default arm's (SR, SP, EP, WY).
        rate: the control rate to resample to, Hz (e.g. 1000 for dt = 1 ms).
        degrees: True when the angles are in degrees (converted to radians), False for radians.
        time_column: the column holding the time, s (strictly increasing; need not be uniform).
            Default: ``t``, else ``time`` (:data:`TIME_COLUMNS`, the first the header has).
        model: when given, the trajectory is checked against its joint limits
            (:func:`check_limits`).

    The angles are interpolated by a natural cubic spline (C²: continuous position, velocity
    and acceleration; zero acceleration at the ends), which is sampled on the uniform grid
    t_0 + k/rate for q, q̇, q̈ and returned as a :func:`sampled` trajectory. The spline
    interpolates: filter noisy recordings first (noise is amplified in q̇ and q̈).

    Bounded: at most :data:`MAX_CSV_SAMPLES` data rows and samples (span × rate), fields of at
    most :data:`MAX_CSV_FIELD` characters, so no file makes the process run out of memory.

    Errors (:class:`exo.ValidationError`) name the file, the line and the column: a missing or
    duplicated column, a value that is not a finite number, a time that does not increase, fewer
    than two rows, too many rows or samples, a field too long or not CSV, a spline that overflows.
    """
    rate = positive("rate", rate, unit="Hz")
    if not isinstance(degrees, (bool, np.bool_)):
        raise ValidationError(f"degrees: expected True or False, got {degrees!r}")
    if columns is None:
        columns = tuple(_core.ARM_JOINT_NAMES) if model is None else tuple(model.joint_names)
    if isinstance(columns, (str, bytes)) or not hasattr(columns, "__iter__"):
        raise ValidationError(
            f"columns: expected 1 to 8 column names, one per joint in joint order, got {columns!r:.80}"
        )
    columns = list(columns)
    if not 1 <= len(columns) <= 8:
        raise ValidationError(
            f"columns: expected 1 to 8 column names, one per joint in joint order, got {columns!r:.80}"
        )
    if not all(isinstance(c, (str, int)) and not isinstance(c, bool) for c in columns):
        raise ValidationError(f"columns: expected column names (strings), got {columns!r:.80}")
    columns = [str(c) for c in columns]
    if model is not None and len(columns) != model.n_joints:
        raise ValidationError(
            f"columns: expected {model.n_joints} column names for the model's joints "
            f"({', '.join(model.joint_names)}), got {len(columns)}: {columns!r}"
        )
    if time_column is not None and not isinstance(time_column, str):
        raise ValidationError(f"time_column: expected a column name or None, got {time_column!r}")
    if not isinstance(path, (str, os.PathLike)):
        raise ValidationError(f"path: expected a file path (str or os.PathLike), got {type(path).__name__}")
    try:
        name = os.fspath(path)
    except TypeError:
        raise ValidationError(f"path: expected a file path, got {type(path).__name__}") from None
    if not isinstance(name, str):
        raise ValidationError(f"path: expected a text file path, got {name!r:.80}")
    try:
        # utf-8-sig: the byte-order mark spreadsheet programs write ("CSV UTF-8") is skipped.
        with open(name, newline="", encoding="utf-8-sig") as f:
            x, y, time_column, last_line = _read_rows(f, name, columns, time_column)
    except OSError as e:
        raise ValidationError(f"{name}: cannot read the file ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise ValidationError(
            f"{name}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset {e.start}); save it as UTF-8"
        ) from None
    except ValidationError:
        raise
    except ValueError as e:  # an embedded NUL in the path
        raise ValidationError(f"path: {name!r:.80} is not a valid file path ({e})") from None
    if len(x) < 2:
        raise ValidationError(f"{name}: expected at least 2 data rows, got {len(x)}")
    n = _sample_count(name, x, rate, time_column, last_line)
    with np.errstate(all="ignore"):
        if degrees:
            y = np.radians(y)
        m = _natural_cubic(x, y)
        grid = x[0] + np.arange(n) / rate
        q, qd, qdd = _eval_cubic(x, y, m, grid)
    for what, arr in (("angle", q), ("velocity", qd), ("acceleration", qdd)):
        bad = ~np.isfinite(arr)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise ValidationError(
                f"{name}: column {columns[j]!r}: the spline's {what} overflows at t = {grid[k]:.6g} s; "
                "expected angles and times of physical size"
            )
    try:
        traj = _core.Trajectory.sampled(grid, q, qd, qdd)
    except ValidationError as e:
        raise ValidationError(f"{name}: {e}") from None
    if model is not None:
        check_limits(traj, model, duration=float(x[-1]), dt=1.0 / rate, t0=float(x[0]), what=name)
    return traj


def check_limits(
    trajectory: Any,
    model: ArmModel,
    duration: float,
    dt: float = 0.01,
    t0: float = 0.0,
    *,
    velocity: bool = True,
    what: str = "trajectory",
) -> None:
    """Raise :class:`exo.ValidationError` if ``trajectory`` leaves ``model``'s joint limits.

    Samples t = t0, t0 + dt, …, ``duration`` (s) and checks lower ≤ q_d ≤ upper (rad) and, when
    ``velocity``, |q̇_d| ≤ the velocity limit (rad/s). The message names the joint, the time and
    the value (``what`` names the trajectory, e.g. a file).
    """
    if not isinstance(model, ArmModel):
        raise ValidationError(f"model: expected an exo.ArmModel, got {type(model).__name__}")
    if not isinstance(trajectory, _core.Trajectory):
        raise ValidationError(
            f"trajectory: expected an exo.trajectory trajectory, got {type(trajectory).__name__}"
        )
    duration = number("duration", duration, unit="s")
    dt = positive("dt", dt, unit="s")
    t0 = number("t0", t0, unit="s")
    if trajectory.n_joints != model.n_joints:
        raise ValidationError(
            f"{what}: has {trajectory.n_joints} joints, and the arm {model.n_joints} "
            f"({', '.join(model.joint_names)})"
        )
    steps = (
        math.floor((duration - t0) / dt + 1e-9) + 1 if duration - t0 < dt * MAX_CHECK_SAMPLES else math.inf
    )
    if steps > MAX_CHECK_SAMPLES:
        raise ValidationError(
            f"duration: checking {duration - t0:.4g} s every dt = {dt} s needs more than "
            f"{MAX_CHECK_SAMPLES} samples (MAX_CHECK_SAMPLES); expected a shorter span or a larger dt"
        )
    n = max(int(steps), 1)
    times = t0 + np.arange(n) * dt
    samples = [trajectory.sample(float(t)) for t in times]
    q = np.array([x[0] for x in samples]).reshape(n, -1)
    qd = np.array([x[1] for x in samples]).reshape(n, -1)
    check_samples(times, q, qd, model, velocity=velocity, what=what)


#: Tolerance of :func:`check_samples` on positions (rad) and speeds (rad/s): rounding, not slack.
LIMIT_TOLERANCE: float = 1e-9


def check_samples(
    times: Any, q: Any, qd: Any, model: ArmModel, *, velocity: bool = True, what: str = "trajectory"
) -> None:
    """The check of :func:`check_limits` on samples already taken: ``times`` (K,) s, ``q`` and
    ``qd`` (K, n) rad and rad/s against ``model``'s position range and (when ``velocity``)
    velocity limit; the first violation in time raises :class:`exo.ValidationError` naming the
    joint, the time and the value. The one reference check of :func:`exo.simulate`, the
    scenarios and :func:`from_csv`."""
    p = model.params()
    lower, upper, vmax = p["lower"], p["upper"], p["velocity"]
    names = model.joint_names
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    tol = LIMIT_TOLERANCE
    bad_q = (q < lower - tol) | (q > upper + tol)
    bad_v = (np.abs(qd) > vmax + tol) if velocity else np.zeros_like(bad_q)
    bad = bad_q | bad_v
    if not bad.any():
        return
    k = int(np.flatnonzero(bad.any(axis=1))[0])
    i = int(np.flatnonzero(bad[k])[0])
    t = float(times[k])
    if bad_q[k, i]:
        side = f"< lower limit {lower[i]:.4g}" if q[k, i] < lower[i] else f"> upper limit {upper[i]:.4g}"
        raise ValidationError(
            f"{what}: leaves the joint limits: joint {names[i]} (index {i}) at t = {t:.4g} s: "
            f"q_d = {q[k, i]:.4g} rad {side} rad"
        )
    raise ValidationError(
        f"{what}: exceeds the velocity limit: joint {names[i]} (index {i}) at t = {t:.4g} s: "
        f"|qd_d| = {abs(qd[k, i]):.4g} rad/s > {vmax[i]:.4g} rad/s"
    )
