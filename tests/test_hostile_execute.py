"""``rewardlfd execute`` and ``identify`` on broken companion files: one clear error."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.app.execute import _generated_note, execution_record
from rewardlfd.errors import InputError
from rewardlfd.hoap3 import IdentifySettings, identify_hoap3
from rewardlfd.trajectory import CSV_COLUMNS, plan_zmp
from rewardlfd.util.paths import hoap3_file

LOG = hoap3_file("levantate.csv")
needs_recording = pytest.mark.skipif(LOG is None, reason="HOAP-3 recording not present")


def _plan(tmp_path: Path, text: str | bytes) -> Path:
    csv = tmp_path / "plan.csv"
    if isinstance(text, bytes):
        csv.write_bytes(text)
    else:
        csv.write_text(text, encoding="utf-8")
    return tmp_path / "plan_hoap3.csv"


def _table(t: np.ndarray) -> str:
    rows = [",".join(CSV_COLUMNS)]
    zmp = CSV_COLUMNS.index("zmp_m")
    for value in t:
        row = ["0"] * len(CSV_COLUMNS)
        row[0], row[zmp] = f"{value:.6f}", "0.01"
        rows.append(",".join(row))
    return "\n".join(rows) + "\n"


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("", "header"),
        (",".join(CSV_COLUMNS) + "\n", "rows"),
        (b"t_s,zmp_m\n\xff\xfe\x00\n", "file"),
        ("x,y\n1,2\n3,4\n", "column 't_s'"),
    ],
)
def test_a_broken_companion_csv_is_one_error_naming_it(
    tmp_path: Path, text: str | bytes, field: str
) -> None:
    with pytest.raises(InputError, match=rf"plan\.csv: {field}: expected"):
        plan_zmp(_plan(tmp_path, text), 500)


def test_a_companion_csv_in_milliseconds_is_refused(tmp_path: Path) -> None:
    n = 500  # a 1 s log at 2 ms
    seconds = np.arange(0.0, 1.0 + 1e-9, 0.01)
    zmp, _ = plan_zmp(_plan(tmp_path, _table(seconds)), n)
    assert zmp is not None and zmp.shape == (n,)
    with pytest.raises(InputError, match=r"plan\.csv: column 't_s': expected .*seconds"):
        plan_zmp(_plan(tmp_path, _table(1000 * seconds)), n)


@pytest.mark.parametrize("content", [b"5", b"[1, 2]", b"\xff\xfe{", b'{"demonstrations": 5}'])
def test_a_strange_summary_beside_a_plan_is_ignored(tmp_path: Path, content: bytes) -> None:
    log = tmp_path / "run" / "plans" / "plan_hoap3.csv"
    log.parent.mkdir(parents=True)
    (tmp_path / "run" / "summary.json").write_bytes(content)
    assert _generated_note(log) == ""


def _recording(tmp_path: Path, left: list[str], right: list[str]) -> Path:
    assert LOG is not None
    folder = tmp_path / "rec"
    folder.mkdir()
    shutil.copy(LOG, folder / "levantate.csv")
    (folder / "ZMP_left_leg").write_text("\n".join(left) + "\n", encoding="utf-8")
    (folder / "ZMP_right_leg").write_text("\n".join(right) + "\n", encoding="utf-8")
    return folder


def _zmp_rows(name: str) -> list[str]:
    assert LOG is not None
    return (LOG.parent / name).read_text(encoding="utf-8").splitlines()


@needs_recording
def test_execute_refuses_a_zmp_shorter_than_the_log(tmp_path: Path) -> None:
    left, right = _zmp_rows("ZMP_left_leg")[:400], _zmp_rows("ZMP_right_leg")[:400]
    folder = _recording(tmp_path, left, right)
    with pytest.raises(InputError, match=r"ZMP_right_leg: rows: expected \d+ samples"):
        execution_record(folder / "levantate.csv")


@needs_recording
def test_a_zmp_that_never_enters_the_support_is_refused(tmp_path: Path) -> None:
    def outside(rows: list[str]) -> list[str]:
        return [" ".join([r.split()[0], "900", r.split()[2]]) for r in rows]

    folder = _recording(
        tmp_path, outside(_zmp_rows("ZMP_left_leg")), outside(_zmp_rows("ZMP_right_leg"))
    )
    quick = IdentifySettings(popsize=6, maxiter=5, profile_points=3, compare_segments=False)
    for attempt in (
        lambda: identify_hoap3(
            folder / "levantate.csv", folder / "ZMP_left_leg", folder / "ZMP_right_leg", quick
        ),
        lambda: execution_record(folder / "levantate.csv"),
    ):
        with pytest.raises(InputError, match=r"ZMP_left_leg.*: ZMP: expected .*support"):
            attempt()


@needs_recording
@pytest.mark.parametrize("present", ["ZMP_left_leg", "ZMP_right_leg"])
def test_one_foot_zmp_file_beside_a_log_is_an_error_not_a_plan(
    tmp_path: Path, present: str
) -> None:
    assert LOG is not None
    shutil.copy(LOG, tmp_path / "levantate.csv")
    shutil.copy(LOG.parent / present, tmp_path / present)
    other = "ZMP_right_leg" if present == "ZMP_left_leg" else "ZMP_left_leg"
    with pytest.raises(InputError, match=rf"{other}: file: expected both foot ZMP files"):
        execution_record(tmp_path / "levantate.csv")
