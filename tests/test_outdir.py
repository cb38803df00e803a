"""Output folders: checked before work, locked, published as one unit, cleaned after a kill."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from rewardlfd.errors import InputError
from rewardlfd.util import outdir
from rewardlfd.util.outdir import (
    JOURNAL,
    check_output_dir,
    check_output_file,
    output_lock,
    publish,
    recover,
    staging_dir,
)


def _stage(folder: Path, files: dict[str, str]) -> Path:
    staged = staging_dir(folder)
    for name, text in files.items():
        (staged / name).parent.mkdir(parents=True, exist_ok=True)
        (staged / name).write_text(text)
    return staged


def _visible(folder: Path) -> dict[str, str]:
    return {
        p.relative_to(folder).as_posix(): p.read_text()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.name.startswith(".")
    }


def test_an_existing_file_or_a_path_under_a_file_is_refused(tmp_path: Path) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(InputError, match=r"f: --out: expected a folder.*found an existing file"):
        check_output_dir(a_file, "--out")
    with pytest.raises(InputError, match=r"found .*f is a file"):
        check_output_dir(a_file / "a" / "b", "--out")
    with pytest.raises(InputError, match="expected a file name, found a folder"):
        check_output_file(tmp_path, "--out")
    assert check_output_dir(tmp_path / "new" / "deep") == tmp_path / "new" / "deep"
    assert (tmp_path / "new" / "deep").is_dir()
    assert check_output_file(tmp_path / "other" / "angles.csv") == tmp_path / "other" / "angles.csv"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path: Path) -> None:
    locked = tmp_path / "ro"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(InputError, match="a folder this user can write into"):
            check_output_dir(locked)
        with pytest.raises(InputError, match="a folder this user can create"):
            check_output_dir(locked / "sub")
    finally:
        locked.chmod(0o700)


def test_a_second_run_into_a_locked_folder_is_refused(tmp_path: Path) -> None:
    with output_lock(tmp_path):
        with pytest.raises(InputError, match=rf"in use by process {os.getpid()}"):
            with output_lock(tmp_path):
                pass
    with output_lock(tmp_path):  # released at the end of the block
        pass


def test_publish_replaces_the_previous_run_as_a_whole(tmp_path: Path) -> None:
    first = {"a.txt": "run 1", "figures/f.png": "run 1", "summary.json": "run 1"}
    publish(_stage(tmp_path, first), tmp_path)
    assert _visible(tmp_path) == first
    second = {"figures/g.png": "run 2", "b.txt": "run 2", "summary.json": "run 2"}
    published = publish(_stage(tmp_path, second), tmp_path)
    # the first run's files are gone, not mixed with the second's
    assert _visible(tmp_path) == second
    assert published[-1].name == "summary.json"
    assert not list(tmp_path.glob(".staging-*")) and not (tmp_path / JOURNAL).exists()


def test_an_interrupted_publication_is_completed_by_the_next_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    publish(_stage(tmp_path, {"a.txt": "1", "c.txt": "1", "summary.json": "1"}), tmp_path)
    second = {"a.txt": "2", "b.txt": "2", "summary.json": "2"}
    staged = _stage(tmp_path, second)
    real_replace = os.replace
    moves: list[str] = []

    def dies_after_one_move(src: str | Path, dst: str | Path) -> None:
        if Path(src).parent == staged and moves:
            raise KeyboardInterrupt
        moves.append(str(src))
        real_replace(src, dst)

    monkeypatch.setattr(outdir.os, "replace", dies_after_one_move)
    with pytest.raises(KeyboardInterrupt):
        publish(staged, tmp_path)
    monkeypatch.setattr(outdir.os, "replace", real_replace)
    # killed mid-publication: no summary, nothing of the first run beside the second's
    assert "summary.json" not in _visible(tmp_path)
    assert set(_visible(tmp_path).values()) <= {"2"}
    done = recover(tmp_path)
    assert any("completed the interrupted publication" in line for line in done)
    assert _visible(tmp_path) == second
    assert not staged.exists() and not (tmp_path / JOURNAL).exists()


def test_a_killed_runs_hidden_files_are_removed(tmp_path: Path) -> None:
    stale = staging_dir(tmp_path)
    (stale / "report.html").write_text("half")
    cache = tmp_path / ".cache"
    cache.mkdir()
    tmp = cache / ".rtpm-1.npz.abcd.rewardlfd.tmp"
    tmp.write_bytes(b"half")
    kept = cache / "rtpm-1.npz"
    kept.write_bytes(b"whole")
    (tmp_path / JOURNAL).write_text(json.dumps({"staging": "../elsewhere", "files": []}))
    done = recover(tmp_path)
    assert not stale.exists() and not tmp.exists() and kept.exists()
    assert not (tmp_path / JOURNAL).exists()
    assert len(done) == 2


def test_a_folder_that_refuses_writes_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # what a read-only or immutable folder does to a write, also when the tests run as root
    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(1, "Operation not permitted", str(tmp_path))

    monkeypatch.setattr(outdir.tempfile, "mkstemp", refuse)
    with pytest.raises(InputError, match=r"expected a folder this user can write into, found Op"):
        check_output_dir(tmp_path, "--out")


def test_the_lock_file_is_removed_on_exit_also_on_failure(tmp_path: Path) -> None:
    from rewardlfd.util.outdir import LOCK_FILE

    with output_lock(tmp_path):
        assert (tmp_path / LOCK_FILE).is_file()
    assert not (tmp_path / LOCK_FILE).exists()
    with pytest.raises(RuntimeError):
        with output_lock(tmp_path):
            raise RuntimeError("a stage failed")
    assert not (tmp_path / LOCK_FILE).exists()


def test_a_run_with_a_bad_data_folder_creates_nothing(tmp_path: Path) -> None:
    from rewardlfd.app.config import load_config
    from rewardlfd.app.run import run

    empty = tmp_path / "empty"
    empty.mkdir()
    for data in (tmp_path / "missing", empty):
        with pytest.raises(InputError, match=r"recordings|data folder"):
            run(load_config(None), tmp_path / "out", data, quiet=True)
        assert not (tmp_path / "out").exists()
