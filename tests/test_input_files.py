"""The run's input fingerprint covers exactly the files the demonstrations loader reads."""

from __future__ import annotations

from pathlib import Path

import pytest

from rewardlfd.errors import InputError
from rewardlfd.mocap import DemoSettings, input_files, scan_demonstrations


def _folder(root: Path) -> Path:
    root.mkdir()
    for name in ("P01_T01.c3d", "P01_T02.C3D", "P02_T03.c3D", "P02_T04.C3d"):
        (root / name).write_bytes(name.encode())
    (root / "participants.csv").write_text("id,weight_kg,height_m\n1,70,1.70\n2,80,1.80\n")
    (root / "notes.txt").write_text("not read")
    (root / "sub").mkdir()
    (root / "sub" / "P01_T09.c3d").write_bytes(b"not read: only the folder itself is scanned")
    return root


def test_input_files_are_exactly_what_the_loader_reads(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import rewardlfd.mocap._scan as dataset

    folder = _folder(tmp_path / "lab")
    read: list[Path] = []
    real_participants = dataset.read_participants

    def record_c3d(path: Path) -> None:
        read.append(Path(path))
        raise InputError(path, "file", "a C3D file")  # excluded: only the reading matters

    def record_table(path: Path) -> object:
        read.append(Path(path))
        return real_participants(path)

    monkeypatch.setattr(dataset, "read_recording", record_c3d)
    monkeypatch.setattr(dataset, "read_participants", record_table)
    demos = scan_demonstrations(folder, DemoSettings())
    assert len(demos.excluded) == 4
    assert sorted(read) == sorted(input_files(folder, DemoSettings()))
    # issue 13, 3: ".c3D" and ".C3d" used to be left out of the fingerprint
    assert {p.name for p in input_files(folder)} >= {"P02_T03.c3D", "P02_T04.C3d"}


def test_the_fingerprint_changes_when_an_odd_case_trial_changes(tmp_path: Path) -> None:
    from rewardlfd.app.run import _fingerprint

    folder = _folder(tmp_path / "lab")
    before = _fingerprint(folder, input_files(folder))
    (folder / "P02_T03.c3D").write_bytes(b"edited after the run")
    assert _fingerprint(folder, input_files(folder)) != before
    (folder / "notes.txt").write_text("a file the loader does not read")
    after = _fingerprint(folder, input_files(folder))
    assert after == _fingerprint(folder, input_files(folder))
    assert len(after) == 5  # four trials and the participants table


def test_a_renamed_participants_table_is_the_one_fingerprinted(tmp_path: Path) -> None:
    folder = _folder(tmp_path / "lab")
    (folder / "participants.csv").rename(folder / "people.csv")
    names = [p.name for p in input_files(folder, DemoSettings(participants_file="people.csv"))]
    assert names[-1] == "people.csv" and "participants.csv" not in names
