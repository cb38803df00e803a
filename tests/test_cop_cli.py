"""``rewardlfd demos cop`` on files the test writes itself: errors and the generated label."""

from __future__ import annotations

from pathlib import Path

import pytest

from rewardlfd.cli import main


def test_missing_recording_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nowhere.trc"
    forces = tmp_path / "nowhere_grf.mot"
    status = main(
        ["demos", "cop", str(missing), "--forces", str(forces), "--weight", "70", "--height", "1.7"]
    )
    assert status != 0
    err = capsys.readouterr().err
    assert str(missing) in err and "existing file" in err


def test_recording_without_forces_is_an_error_and_says_generated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from rewardlfd.mocap import generate_dataset

    folder = generate_dataset(tmp_path / "gen", participants=[2], n_trials=1)
    (recording,) = sorted(folder.glob("*.c3d"))
    status = main(["demos", "cop", str(recording), "--weight", "60.9", "--height", "1.68"])
    captured = capsys.readouterr()
    assert status == 1
    assert "GENERATED" in captured.out
    assert "no rise with measured forces" in captured.err and str(recording) in captured.err
    # The messages name the user's file, never a trial name of the loader's own.
    assert "P01_T01" not in captured.out + captured.err
