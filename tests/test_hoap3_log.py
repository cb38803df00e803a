"""HOAP-3 joint log and foot ZMP files: reader, writer, round trips, malformed rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.errors import InputError
from rewardlfd.hoap3 import (
    COUNTS_PER_DEGREE,
    LOG_PERIOD_S,
    MOTION_S,
    SEATED_Q,
    STANDING_Q,
    angles_from_counts,
    counts_from_angles,
    read_log,
    read_zmp,
    savgol_derivatives,
    write_log,
)

# One encoder count in rad; the writer rounds to the nearest count.
COUNT_RAD = math.radians(1.0 / COUNTS_PER_DEGREE)

ROW = "2,2,0,40,13550,16899,-5756,-334,18810,-2000,1,8801,0,40,-13550,-16899,5756,425,-18800,2000,0,-8800,418,331,60,R,R,R,R"  # noqa: E501


def _write(path: Path, rows: list[str]) -> Path:
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


# ------------------------------------------------------------------ hand cases


def test_counts_map_to_chain_angles_by_hand() -> None:
    raw = np.zeros(25, dtype=int)
    raw[4], raw[5], raw[6] = 209 * 10, 209 * 20, -209 * 30  # c5, c6, c7: 10°, 20°, −30°
    q = angles_from_counts(raw)
    # ankle = −c7, knee = −c6, hip = +c5
    np.testing.assert_allclose(np.rad2deg(q), [30.0, -20.0, 10.0], atol=1e-12)
    np.testing.assert_array_equal(counts_from_angles(q), [-209 * 30, 209 * 20, 209 * 10])


def test_read_two_rows(tmp_path: Path) -> None:
    log = read_log(_write(tmp_path / "a.csv", [ROW, ROW]))
    assert log.raw.shape == (2, 25)
    assert log.period_s == pytest.approx(0.002)
    np.testing.assert_allclose(log.t, [0.0, 0.002])
    np.testing.assert_allclose(
        np.rad2deg(log.q[0]), [5756 / 209, -16899 / 209, 13550 / 209], rtol=1e-12
    )
    assert log.status[0] == ("R", "R", "R", "R")


@pytest.mark.parametrize(
    ("bad_row", "match"),
    [
        (ROW.replace("16899", "16x99", 1), r"row 2, column 6: expected an integer"),
        (ROW.rsplit(",", 1)[0], r"row 2: expected 29 comma-separated fields.*found 28"),
        (ROW[:-1] + "7", r"row 2, column 29: expected a status letter"),
        ("4" + ROW[1:], r"row 2, column 1 \(period, ms\).*found 4"),
        ("", None),  # blank lines are skipped
    ],
)
def test_malformed_rows_name_row_and_column(
    tmp_path: Path, bad_row: str, match: str | None
) -> None:
    path = _write(tmp_path / "bad.csv", [ROW, bad_row, ROW])
    if match is None:
        assert len(read_log(path).t) == 2
        return
    with pytest.raises(InputError, match=match) as info:
        read_log(path)
    assert info.value.file == str(path)


def test_missing_and_too_short_logs(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="existing HOAP-3 joint log"):
        read_log(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="at least 2 samples"):
        read_log(_write(tmp_path / "one.csv", [ROW]))


def test_writer_round_trip_to_encoder_resolution(tmp_path: Path, rng: np.random.Generator) -> None:
    n = 200
    t = np.arange(n) * 0.004
    lo = np.deg2rad([-50.0, -120.0, -60.0])
    hi = np.deg2rad([50.0, 0.0, 75.0])
    q = rng.uniform(lo, hi, size=(n, 3))
    template = read_log(_write(tmp_path / "tpl.csv", [ROW.replace(",R,R,R,R", ",R,S,R,T")] * 2))
    path = write_log(tmp_path / "out.csv", t, q, template)
    back = read_log(path)
    # rounding to the nearest count: at most half a count (plus float noise)
    assert np.max(np.abs(back.q - q)) <= 0.5 * COUNT_RAD * (1 + 1e-9)
    np.testing.assert_allclose(back.t, t, atol=1e-12)
    assert back.period_s == pytest.approx(0.004)
    # left leg mirrors the right; other joints and letters held from the template's first row
    np.testing.assert_array_equal(back.raw[:, 14:17], -back.raw[:, 4:7])
    held = [k for k in range(1, 25) if k not in (4, 5, 6, 14, 15, 16)]
    np.testing.assert_array_equal(back.raw[:, held], np.tile(template.raw[0, held], (n, 1)))
    assert set(back.status) == {("R", "S", "R", "T")}
    # writing what was read gives the same file
    again = write_log(tmp_path / "again.csv", back.t, back.q, back)
    assert again.read_bytes() == path.read_bytes()


def test_writer_without_template_holds_default_posture(tmp_path: Path) -> None:
    q = np.tile(SEATED_Q, (3, 1))
    back = read_log(write_log(tmp_path / "d.csv", [0.0, 0.002, 0.004], q))
    first = np.array(ROW.split(",")[:25], dtype=int)
    held = [k for k in range(25) if k not in (4, 5, 6, 14, 15, 16)]
    np.testing.assert_array_equal(back.raw[0, held], first[held])
    assert np.max(np.abs(back.q - q)) <= 0.5 * COUNT_RAD * (1 + 1e-9)


def test_writer_refuses_bad_time_and_ranges(tmp_path: Path) -> None:
    q = np.tile(SEATED_Q, (3, 1))
    with pytest.raises(ValueError, match="whole number of milliseconds"):
        write_log(tmp_path / "x.csv", [0.0, 0.0015, 0.003], q)
    with pytest.raises(ValueError, match="uniformly sampled"):
        write_log(tmp_path / "x.csv", [0.0, 0.002, 0.005], q)
    bad = q.copy()
    bad[1, 1] = np.deg2rad(10.0)  # knee pitch −10°, range −1..130°
    with pytest.raises(ValueError, match=r"knee pitch at sample 1 is -10.00°"):
        write_log(tmp_path / "x.csv", [0.0, 0.002, 0.004], bad)
    assert not (tmp_path / "x.csv").exists()
    with pytest.raises(ValueError, match="shape"):
        write_log(tmp_path / "x.csv", [0.0, 0.002], q)


def test_read_zmp_mean_in_metres_and_errors(tmp_path: Path) -> None:
    left = _write(tmp_path / "L", ["0 -40.0 1", "0 10.0 1"])
    right = _write(tmp_path / "R", ["0 -20.0 1", "0 30.0 1"])
    np.testing.assert_allclose(read_zmp(left, right), [-0.030, 0.020])
    short = _write(tmp_path / "S", ["0 -20.0 1"])
    with pytest.raises(InputError, match="rows: expected 2 samples"):
        read_zmp(left, short)
    bad = _write(tmp_path / "B", ["0 -20.0 1", "0 abc 1"])
    with pytest.raises(InputError, match="row 2, column 2: expected the sagittal ZMP in mm"):
        read_zmp(left, bad)
    two = _write(tmp_path / "T", ["0 -20.0", "0 1 2"])
    with pytest.raises(InputError, match="row 1: expected 3 whitespace-separated"):
        read_zmp(two, right)


def test_savgol_derivatives_exact_on_a_cubic() -> None:
    dt = 0.002
    t = np.arange(400) * dt
    q = np.column_stack([t**3, 2 * t**2 - t, np.full_like(t, 0.3)])
    qd, qdd = savgol_derivatives(q, dt)
    # a cubic lies in the filter's polynomial space: exact up to round-off
    np.testing.assert_allclose(qd, np.column_stack([3 * t**2, 4 * t - 1, 0 * t]), atol=1e-8)
    np.testing.assert_allclose(qdd, np.column_stack([6 * t, 4 + 0 * t, 0 * t]), atol=1e-6)
    with pytest.raises(ValueError, match="odd"):
        savgol_derivatives(q, dt, window=50)


# ------------------------------------------------------------------ real data


def test_real_log_shape_constants_and_mirroring(hoap3_data: Path) -> None:
    log = read_log(hoap3_data / "levantate.csv")
    assert log.raw.shape == (1487, 25)
    assert log.period_s == LOG_PERIOD_S
    assert log.t[-1] == pytest.approx(MOTION_S)
    # README documents the first and last rows to 0.1°
    np.testing.assert_allclose(np.rad2deg(log.q[0]), np.rad2deg(SEATED_Q), atol=0.05)
    np.testing.assert_allclose(np.rad2deg(log.q[-1]), np.rad2deg(STANDING_Q), atol=0.05)
    np.testing.assert_array_equal(log.raw[:, 14:17], -log.raw[:, 4:7])


def test_real_log_round_trip_is_byte_identical(hoap3_data: Path, tmp_path: Path) -> None:
    src = hoap3_data / "levantate.csv"
    log = read_log(src)
    out = write_log(tmp_path / "levantate.csv", log.t, log.q, log)
    assert out.read_bytes() == src.read_bytes()


def test_real_zmp_range(hoap3_data: Path) -> None:
    zmp = read_zmp(hoap3_data / "ZMP_left_leg", hoap3_data / "ZMP_right_leg")
    assert zmp.shape == (1487,)
    # README: measured range −61 … +65 mm
    assert 1000 * zmp.min() == pytest.approx(-61, abs=0.5)
    assert 1000 * zmp.max() == pytest.approx(65, abs=0.5)


# ------------------------------------------------------------------ hostile files (issue 13, 9)


def test_an_encoder_count_beyond_a_register_is_a_clear_error(tmp_path: Path) -> None:
    # 10^23 used to pass int() and overflow numpy's int64 (OverflowError)
    huge = ROW.replace("16899", "1" + "0" * 23, 1)
    with pytest.raises(InputError, match=r"row 2, column 6: expected an encoder count within"):
        read_log(_write(tmp_path / "huge.csv", [ROW, huge]))


def test_a_binary_or_folder_recording_is_a_clear_error(tmp_path: Path) -> None:
    binary = tmp_path / "ZMP_binary"
    binary.write_bytes(bytes(range(256)) * 4)
    right = _write(tmp_path / "R", ["0 -20.0 1", "0 30.0 1"])
    with pytest.raises(InputError, match="ZMP_binary: file: expected HOAP-3 foot ZMP file as text"):
        read_zmp(binary, right)
    with pytest.raises(InputError, match="joint log as text"):
        read_log(binary)
    with pytest.raises(InputError, match="file: expected HOAP-3 joint log, found a folder"):
        read_log(tmp_path)
    with pytest.raises(InputError, match="found a folder"):
        read_zmp(tmp_path, right)


@pytest.mark.parametrize("value", ["1e300", "-2000", "inf", "nan"])
def test_an_impossible_zmp_is_refused(tmp_path: Path, value: str) -> None:
    # 1e300 mm used to be accepted (printed as "inf mm", and --json failed)
    left = _write(tmp_path / "L", ["0 -40.0 1", f"0 {value} 1"])
    right = _write(tmp_path / "R", ["0 -20.0 1", "0 30.0 1"])
    with pytest.raises(InputError, match=r"row 2, column 2: expected a finite ZMP within ±1000"):
        read_zmp(left, right)
