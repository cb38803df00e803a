"""Recordings and tables that must be refused, or whose trial must be excluded, with the reason."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from rewardlfd.mocap import DemoSettings, read_trc, sagittal_kinematics, scan_demonstrations
from rewardlfd.mocap._process import segment_rises

OPENCAP = Path(
    os.environ.get("REWARDLFD_OPENCAP_DIR")
    or Path(__file__).resolve().parents[2] / "shared" / "data" / "opencap"
)
SUBJECT2 = OPENCAP / "subject2_STS1.trc"


def _cropped(tmp_path: Path, start_s: float) -> Path:
    """Subject 2's recording without its first ``start_s`` seconds."""
    lines = SUBJECT2.read_text(encoding="utf-8").splitlines()
    head, body = lines[:6], [line for line in lines[6:] if line.strip()]
    keep = [line for line in body if float(line.split("\t")[1]) >= start_s - 1e-9]
    counts = head[2].split("\t")
    counts[2] = str(len(keep))
    head[2] = "\t".join(counts)
    out = tmp_path / f"P02_T01_from_{start_s:g}s.trc"
    out.write_text("\n".join(head + keep) + "\n", encoding="utf-8")
    return out


@pytest.mark.skipif(not SUBJECT2.is_file(), reason="OpenCap recordings not present")
@pytest.mark.parametrize("start_s", [0.25, 0.3, 0.4, 0.5])
def test_a_recording_that_starts_mid_rise_does_not_count_that_rise(
    tmp_path: Path, start_s: float
) -> None:
    kin = sagittal_kinematics(read_trc(_cropped(tmp_path, start_s)), DemoSettings())
    rises = segment_rises(kin, DemoSettings())
    first = rises[0]
    if first.events is not None:  # the cut fell after the first rise: the second comes first
        assert first.events.onset / kin.rate_hz > 0.5
    else:
        assert "already under way at the start of the recording" in first.reason


@pytest.mark.skipif(not SUBJECT2.is_file(), reason="OpenCap recordings not present")
def test_the_whole_recording_keeps_its_first_rise() -> None:
    kin = sagittal_kinematics(read_trc(SUBJECT2), DemoSettings())
    rises = segment_rises(kin, DemoSettings())
    assert len(rises) == 5 and all(r.events is not None for r in rises)


FORCES4 = OPENCAP / "subject4_STSweakLegs1_grf.mot"


def _lab_with_forces(tmp_path: Path, change: Callable[[int, str, float], float]) -> Path:
    """Subjects 2 and 4 with subject 4's force file rewritten value by value."""
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "P02_T01.trc").symlink_to(SUBJECT2)
    (folder / "P04_T01.trc").symlink_to(OPENCAP / "subject4_STSweakLegs1.trc")
    (folder / "participants.csv").write_text(
        "id,weight_kg,height_m\n2,78.2,1.91\n4,62.6,1.68\n", encoding="utf-8"
    )
    lines = FORCES4.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 1
    labels = lines[start].split("\t")
    out = lines[: start + 1]
    for row, line in enumerate(lines[start + 1 :]):
        values = line.split("\t")
        changed = [
            change(row, labels[j], float(v)) if v.strip() else v for j, v in enumerate(values)
        ]
        out.append("\t".join("" if v != v else str(v) for v in changed))  # NaN: an empty field
    (folder / "P04_T01_grf.mot").write_text("\n".join(out) + "\n", encoding="utf-8")
    return folder


def _force(label: str) -> bool:
    return "force" in label and label[-2:] in ("vx", "vy", "vz")


@pytest.mark.skipif(not FORCES4.is_file(), reason="OpenCap recordings not present")
@pytest.mark.parametrize(
    "change",
    [
        lambda row, label, v: v * 1000.0 if _force(label) else v,  # mN read as N
        lambda row, label, v: 1e300 if row == 400 and label == "ground_force_1_vy" else v,
        lambda row, label, v: v * 4.0 if _force(label) else v,  # 4 body weights throughout
    ],
    ids=["millinewtons", "1e300", "four-body-weights"],
)
def test_implausible_forces_exclude_the_trial_naming_file_and_field(
    tmp_path: Path, change: Callable[[int, str, float], float]
) -> None:
    demos = scan_demonstrations(_lab_with_forces(tmp_path, change))
    assert {t.participant for t in demos.trials} == {2}
    reasons = [x.reason for x in demos.excluded if x.participant == 4]
    assert reasons and all("P04_T01_grf.mot" in r and "force" in r for r in reasons), reasons


def _within(seconds: float, work: Callable[[], object]) -> BaseException | None:
    """Run ``work`` in a thread; the exception it raised (fails the test when it hangs)."""
    import threading

    caught: list[BaseException] = []

    def target() -> None:
        try:
            work()
        except BaseException as exc:  # handed to the test
            caught.append(exc)

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), "hangs"
    return caught[0] if caught else None


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "huge"])
def test_a_participants_table_that_is_no_regular_small_file_is_refused(
    tmp_path: Path, kind: str
) -> None:
    from rewardlfd.errors import InputError
    from rewardlfd.mocap import read_participants

    table = tmp_path / "participants.csv"
    if kind == "fifo":
        os.mkfifo(table)
    elif kind == "dev-zero":
        table.symlink_to("/dev/zero")
    else:
        with table.open("w", encoding="utf-8") as handle:
            handle.write("id,weight_kg,height_m\n")
            handle.truncate(200 * 1024 * 1024)
    error = _within(10.0, lambda: read_participants(table))
    assert isinstance(error, InputError) and "participants.csv" in str(error)
    assert "regular file" in str(error) or "at most" in str(error)


def _ending_at(tmp_path: Path, end_s: float) -> Path:
    lines = SUBJECT2.read_text(encoding="utf-8").splitlines()
    head, body = lines[:6], [line for line in lines[6:] if line.strip()]
    keep = [line for line in body if float(line.split("\t")[1]) <= end_s + 1e-9]
    counts = head[2].split("\t")
    counts[2] = str(len(keep))
    head[2] = "\t".join(counts)
    out = tmp_path / f"P02_T01_to_{end_s:g}s.trc"
    out.write_text("\n".join(head + keep) + "\n", encoding="utf-8")
    return out


@pytest.mark.skipif(not SUBJECT2.is_file(), reason="OpenCap recordings not present")
def test_a_recording_ending_mid_rise_says_so_not_no_movement(tmp_path: Path) -> None:
    from rewardlfd.errors import InputError

    kin = sagittal_kinematics(read_trc(_ending_at(tmp_path, 0.5)), DemoSettings())
    with pytest.raises(InputError, match="ends during the rise") as info:
        segment_rises(kin, DemoSettings())
    assert "no movement" not in str(info.value)


@pytest.mark.skipif(not FORCES4.is_file(), reason="OpenCap recordings not present")
def test_a_loaded_plate_without_any_centre_of_pressure_says_so(tmp_path: Path) -> None:
    def no_cop(row: int, label: str, v: float) -> float:
        return float("nan") if label.startswith("ground_force_1_p") else v

    demos = scan_demonstrations(_lab_with_forces(tmp_path, no_cop))
    (reason,) = [x.reason for x in demos.excluded if x.participant == 4]
    assert "ground_force_1 centre of pressure" in reason and "nan cm" not in reason
