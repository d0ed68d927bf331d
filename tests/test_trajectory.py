"""exo.trajectory: the new constructors, from_csv (validation naming file/line/column, degrees vs
radians, resampling accuracy) and check_limits."""

from __future__ import annotations

from pathlib import Path

import exo
import numpy as np
import pytest

tr = exo.trajectory


@pytest.fixture(scope="module")
def arm() -> exo.ArmModel:
    return exo.ArmModel()


def write_csv(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text("\n".join([header, *rows]) + "\n", encoding="utf-8")
    return path


def test_min_jerk_boundaries_and_peak_speed() -> None:
    q0, q1 = np.array([0.1, 0.2, 0.3, 0.0]), np.array([0.5, 1.0, 1.5, 0.2])
    t = tr.min_jerk(q0, q1, t0=1.0, duration=2.0)
    for time, q in ((1.0, q0), (3.0, q1), (0.0, q0), (5.0, q1)):
        a, b, c = t.sample(time)
        np.testing.assert_allclose(a, q, atol=1e-12)
        np.testing.assert_allclose(b, 0.0, atol=1e-12)
        np.testing.assert_allclose(c, 0.0, atol=1e-12)
    _, qd, _ = t.sample(2.0)
    np.testing.assert_allclose(qd, 1.875 * (q1 - q0) / 2.0, rtol=1e-12)
    with pytest.raises(exo.ValidationError, match="duration"):
        tr.min_jerk(q0, q1, 0.0, 0.0)


def test_via_points_continuity_and_errors() -> None:
    times = [0.0, 1.0, 1.5, 3.0]
    pos = [[0.1, 0.1, 0.3, 0.0], [0.3, 0.8, 1.0, -0.2], [0.4, 0.9, 1.8, 0.1], [0.1, 0.1, 0.3, 0.0]]
    s = tr.via_points(times, pos)
    eps = 1e-7
    for t in times[1:-1]:
        left, right = s.sample(t - eps), s.sample(t + eps)
        for k, tol in zip(range(3), (1e-5, 1e-4, 1e-3)):
            np.testing.assert_allclose(left[k], right[k], atol=tol, err_msg=f"derivative {k} at {t}")
        np.testing.assert_allclose(s.sample(t)[0], pos[times.index(t)], atol=1e-12)
    with pytest.raises(exo.ValidationError, match="strictly increasing"):
        tr.via_points([0.0, 1.0, 1.0], pos[:3])
    with pytest.raises(exo.ValidationError, match=f"at most {tr.MAX_VIA_POINTS}"):
        n = tr.MAX_VIA_POINTS + 1
        tr.via_points(np.arange(n, dtype=float), np.zeros((n, 4)))
    with pytest.raises(exo.ValidationError, match="positions"):
        tr.via_points([0.0, 1.0], [[0.0, 0.0, 0.0]])


def test_sampled_is_exact_for_a_quintic() -> None:
    t = np.array([0.0, 0.3, 0.9, 1.4, 2.0])
    c = np.array([0.2, -0.4, 0.3, 0.05, -0.02, 0.004])  # q(t) = Σ c_k t^k, all joints

    def q_of(x: np.ndarray, d: int) -> np.ndarray:
        coeffs = c.copy()
        for _ in range(d):
            coeffs = np.polyder(coeffs[::-1])[::-1]
        return np.polyval(coeffs[::-1], x)

    cols = [np.repeat(q_of(t, d)[:, None], 4, axis=1) for d in range(3)]
    s = tr.sampled(t, *cols)
    for x in np.linspace(0.0, 2.0, 41):
        got = s.sample(float(x))
        for d in range(3):
            np.testing.assert_allclose(got[d], q_of(np.array([x]), d)[0], atol=1e-10)
    with pytest.raises(exo.ValidationError, match="strictly increasing"):
        tr.sampled([0.0, 0.0], *[np.zeros((2, 4))] * 3)


def test_array_memory_order_does_not_matter() -> None:
    """A Fortran-ordered or strided (n, 4) array is read by index, not in memory order: the
    columns of ``np.column_stack`` / ``x.T`` stay the joints (this used to swap values)."""
    t = np.linspace(0.0, 1.0, 11)
    q = np.column_stack([np.full(11, v) for v in (0.1, 0.2, 0.7, -0.35)])
    z = np.zeros_like(q)
    expected = tr.sampled(t, q, z, z).sample(0.5)[0]
    for other in (np.asfortranarray(q), np.ascontiguousarray(q.T).T, np.repeat(q, 2, axis=0)[::2]):
        np.testing.assert_array_equal(tr.sampled(t, other, z, z).sample(0.5)[0], expected)
    np.testing.assert_array_equal(expected, [0.1, 0.2, 0.7, -0.35])
    ctrl = exo.RbfnnDobController(exo.ArmModel())
    a = ctrl.step(0.0, q[0], z[0], q[0] + 0.01, z[0], z[0], 1e-3)
    ctrl.reset()
    strided = np.repeat(q + 0.01, 2, axis=1)[:, ::2]  # non-contiguous rows
    b = ctrl.step(0.0, q[0], z[0], strided[0], z[0], z[0], 1e-3)
    np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------------------------------
# from_csv
# ---------------------------------------------------------------------------------------------


def test_from_csv_errors_name_file_line_and_column(tmp_path: Path) -> None:
    good = ["0.0,0.1,0.2,0.3,0.0", "0.1,0.1,0.2,0.3,0.0"]
    missing = write_csv(tmp_path / "missing.csv", "t,SR,SP,EP", good)
    with pytest.raises(exo.ValidationError, match=r"missing\.csv: line 1: missing column 'WY'"):
        tr.from_csv(missing)
    bad = write_csv(tmp_path / "bad.csv", "t,SR,SP,EP,WY", [good[0], "0.1,0.1,abc,0.3,0.0"])
    with pytest.raises(
        exo.ValidationError, match=r"bad\.csv: line 3, column 'SP': expected a finite number, got 'abc'"
    ):
        tr.from_csv(bad)
    nan = write_csv(tmp_path / "nan.csv", "t,SR,SP,EP,WY", [good[0], "0.1,0.1,0.2,nan,0.0"])
    with pytest.raises(exo.ValidationError, match=r"nan\.csv: line 3, column 'EP'"):
        tr.from_csv(nan)
    short = write_csv(tmp_path / "short.csv", "t,SR,SP,EP,WY", [good[0], "0.1,0.1,0.2"])
    with pytest.raises(exo.ValidationError, match=r"short\.csv: line 3, column 'EP'"):
        tr.from_csv(short)
    back = write_csv(tmp_path / "back.csv", "t,SR,SP,EP,WY", [*good, "0.05,0.1,0.2,0.3,0.0"])
    with pytest.raises(
        exo.ValidationError, match=r"back\.csv: line 4, column 't': time 0\.05 s is not greater"
    ):
        tr.from_csv(back)
    with pytest.raises(exo.ValidationError, match="cannot read"):
        tr.from_csv(tmp_path / "nope.csv")
    # Any joint count 1..8 (a URDF arm's joints); not none, and as many as the model's joints.
    with pytest.raises(exo.ValidationError, match="columns: expected 1 to 8 column names"):
        tr.from_csv(bad, columns=())
    with pytest.raises(exo.ValidationError, match=r"columns: expected 4 column names for the model's joints"):
        tr.from_csv(bad, columns=("SR", "SP"), model=exo.ArmModel())


def _recording(tmp_path: Path, degrees: bool) -> tuple[Path, np.ndarray]:
    t = np.arange(0.0, 4.0 + 1e-9, 0.01)  # 100 Hz
    q = np.stack([0.5 + 0.3 * np.sin(2 * np.pi * 0.5 * t + p) for p in (0.0, 0.5, 1.0, 1.5)], axis=1)
    q[:, 3] = 0.1 * np.sin(2 * np.pi * 0.5 * t)  # inside the wrist range
    vals = np.degrees(q) if degrees else q
    rows = [f"{ti:.6f}," + ",".join(f"{v:.12g}" for v in row) for ti, row in zip(t, vals)]
    return write_csv(tmp_path / f"rec_{degrees}.csv", "t,SR,SP,EP,WY", rows), t


def test_from_csv_degrees_and_radians_agree_and_resampling_is_accurate(tmp_path: Path, arm) -> None:
    rad, _ = _recording(tmp_path, degrees=False)
    deg, _ = _recording(tmp_path, degrees=True)
    a = tr.from_csv(rad, rate=1000.0, model=arm)
    b = tr.from_csv(deg, rate=1000.0, degrees=True)
    w = 2 * np.pi * 0.5
    worst = np.zeros(3)
    for x in np.arange(0.5, 3.5, 0.0137):  # interior: away from the natural-spline ends
        ra, rb = a.sample(float(x)), b.sample(float(x))
        np.testing.assert_allclose(ra[0], rb[0], atol=1e-9)
        truth = [
            0.5 + 0.3 * np.sin(w * x + np.array([0.0, 0.5, 1.0, 1.5])),
            0.3 * w * np.cos(w * x + np.array([0.0, 0.5, 1.0, 1.5])),
            -0.3 * w * w * np.sin(w * x + np.array([0.0, 0.5, 1.0, 1.5])),
        ]
        for k in range(3):
            worst[k] = max(worst[k], float(np.max(np.abs(ra[k][:3] - truth[k][:3]))))
    print(f"\nfrom_csv resampling 100 Hz -> 1 kHz, worst interior errors q, qd, qdd: {worst}")
    # Cubic spline with h = 0.01 s on a 0.5 Hz sine: O(h^4) in q, O(h^3) in qd, O(h^2) in qdd.
    assert worst[0] < 1e-7 and worst[1] < 1e-5 and worst[2] < 1e-3
    # Radians read as degrees are small angles: not the same trajectory.
    c = tr.from_csv(rad, degrees=True)
    assert abs(c.sample(1.0)[0][0] - a.sample(1.0)[0][0]) > 0.1


def test_from_csv_checks_limits_when_given_a_model(tmp_path: Path, arm) -> None:
    rows = ["0.0,0.1,0.2,0.3,0.0", "0.5,0.1,0.2,0.3,40.0", "1.0,0.1,0.2,0.3,0.0"]
    p = write_csv(tmp_path / "wrist.csv", "t,SR,SP,EP,WY", rows)
    tr.from_csv(p, degrees=True)  # no model: no check
    with pytest.raises(
        exo.ValidationError, match=r"wrist\.csv: leaves the joint limits: joint WY .* rad > upper"
    ):
        tr.from_csv(p, degrees=True, model=arm)


def test_check_limits_names_joint_time_and_value(arm) -> None:
    lower, upper = arm.position_limits
    inside = tr.hold((lower + upper) / 2)
    tr.check_limits(inside, arm, duration=1.0)
    q0 = (lower + upper) / 2
    q1 = q0.copy()
    q1[2] = upper[2] + 0.2  # EP beyond its upper limit
    out = tr.min_jerk(q0, q1, 0.0, 10.0)
    with pytest.raises(
        exo.ValidationError, match=r"joint EP \(index 2\) at t = [\d.]+ s: q_d = [\d.]+ rad > upper"
    ):
        tr.check_limits(out, arm, duration=10.0)
    fast = tr.min_jerk(q0, q0 + np.array([0.0, 1.0, 0.0, 0.0]), 0.0, 0.4)  # 1.875/0.4 = 4.7 rad/s
    with pytest.raises(exo.ValidationError, match="velocity limit: joint SP"):
        tr.check_limits(fast, arm, duration=0.4)
    tr.check_limits(fast, arm, duration=0.4, velocity=False)


def test_from_csv_finds_t_or_time(tmp_path: Path) -> None:
    rows = ["0.0,0.1,0.2,0.3,0.0", "0.1,0.1,0.2,0.3,0.0", "0.2,0.1,0.2,0.3,0.0"]
    a = tr.from_csv(write_csv(tmp_path / "t.csv", "t,SR,SP,EP,WY", rows))
    b = tr.from_csv(write_csv(tmp_path / "time.csv", "time,SR,SP,EP,WY", rows))
    np.testing.assert_array_equal(a.sample(0.15)[0], b.sample(0.15)[0])
    none = write_csv(tmp_path / "none.csv", "seconds,SR,SP,EP,WY", rows)
    with pytest.raises(
        exo.ValidationError, match=r"none\.csv: line 1: missing the time column, expected one of 't', 'time'"
    ):
        tr.from_csv(none)
    c = tr.from_csv(none, time_column="seconds")
    np.testing.assert_array_equal(a.sample(0.15)[0], c.sample(0.15)[0])


def test_from_csv_reads_what_spreadsheets_write(tmp_path: Path) -> None:
    """A "CSV UTF-8" export (byte-order mark, CRLF), a semicolon-separated one with decimal
    commas (locales that write 0,5) and a tab-separated one give the trajectory of the plain
    file; a file in another encoding is refused naming the byte, not with a UnicodeDecodeError."""
    rows = ["0.0,0.1,0.2,0.3,0.0", "0.1,0.15,0.25,0.35,0.05", "0.2,0.1,0.2,0.3,0.0"]
    header = "t,SR,SP,EP,WY"
    plain = tr.from_csv(write_csv(tmp_path / "plain.csv", header, rows))
    bom = tmp_path / "bom.csv"
    bom.write_text("\r\n".join([header, *rows]) + "\r\n", encoding="utf-8-sig")
    semi = write_csv(
        tmp_path / "semi.csv", header.replace(",", ";"), [r.replace(",", ";").replace(".", ",") for r in rows]
    )
    tab = write_csv(tmp_path / "tab.csv", header.replace(",", "\t"), [r.replace(",", "\t") for r in rows])
    for path in (bom, semi, tab):
        other = tr.from_csv(path)
        for t in (0.0, 0.05, 0.13, 0.2):
            for a, b in zip(other.sample(t), plain.sample(t)):
                np.testing.assert_array_equal(a, b)
    latin = tmp_path / "latin.csv"
    latin.write_bytes(("t,SR,SP,EP,WY,Winkel °\n" + "\n".join(r + ",1" for r in rows)).encode("latin-1"))
    with pytest.raises(exo.ValidationError, match=r"latin\.csv: not UTF-8 text \(byte 0xb0 at offset \d+\)"):
        tr.from_csv(latin)


def test_range_middle_cuts_the_swing_to_the_speed_share() -> None:
    """The shared map of the reference patterns on any arm: the middle of each range, and a half
    width cut so that a full-range pattern with |du/dt| ≤ peak_rate keeps within speed_share of
    the velocity limit; uncut where the limit allows the whole range."""
    arm = exo.ArmModel()
    p = arm.params()
    middle, half = exo.trajectory.range_middle(arm)
    assert np.array_equal(middle, (p["lower"] + p["upper"]) / 2)
    assert np.array_equal(half, (p["upper"] - p["lower"]) / 2)
    slow_mid, slow = exo.trajectory.range_middle(arm, peak_rate=1e-3, speed_share=0.5)
    assert np.array_equal(slow_mid, middle) and np.array_equal(slow, half)
    fast_rate = 10.0  # 2 h · 10 /s is beyond half of every joint's limit
    _, fast = exo.trajectory.range_middle(arm, peak_rate=fast_rate, speed_share=0.5)
    np.testing.assert_allclose(2 * fast * fast_rate, 0.5 * p["velocity"], rtol=1e-12)
    assert np.all(fast < half)
    # tones_about: a multisine about the middle, at rest and lowest at t = 0, inside m ± h.
    ref = exo.trajectory.tones_about(middle, half * 0.5, ((0.2, 0.75), (0.5, 0.25)))
    q0, qd0, _ = (np.asarray(x) for x in ref.sample(0.0))
    np.testing.assert_allclose(q0, middle - 0.5 * half, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd0, 0.0, atol=1e-12)
    assert np.array_equal(exo.trajectory.within_limits(arm, 0.5).sample(1.3)[0], ref.sample(1.3)[0])
