"""Recordings and tables that must be refused, or whose trial must be excluded, with the reason."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rewardlfd.mocap import DemoSettings, read_trc, sagittal_kinematics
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
