"""Who a recording shows: the participants table's file column, else the file-name rule."""

from __future__ import annotations

from pathlib import Path

import pytest

from rewardlfd.errors import InputError
from rewardlfd.mocap import Participant, force_file_beside, name_rule, read_participants


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("subject4_STSweakLegs1.trc", ("subject4", 4, None)),
        ("P03_T07.c3d", ("P03", 3, 7)),
        ("p3_t7.C3D", ("p3", 3, 7)),
        ("anna_rise_2.trc", ("anna", None, None)),
        ("walk.trc", ("walk", None, None)),
    ],
)
def test_the_name_rule(name: str, expected: tuple[object, ...]) -> None:
    assert name_rule(name) == expected


def test_the_file_column_and_blank_cells(tmp_path: Path) -> None:
    table = tmp_path / "participants.csv"
    table.write_text("id,weight_kg,height_m,pattern\n1,70,,a_*;b.trc\n2,,1.8,c.trc\n")
    rows = read_participants(table)
    assert rows[1].files == ("a_*", "b.trc") and rows[1].matches("A_x.TRC")
    assert rows[1].matches("b.trc") and not rows[1].matches("c.trc")
    assert rows[1].weight_kg == 70 and rows[1].height_m != rows[1].height_m  # NaN: estimate
    table.write_text("id,weight_kg,height_m,file\n1,70,1.7,\n")
    with pytest.raises(InputError, match="column file"):
        read_participants(table)


def test_the_old_table_still_reads(tmp_path: Path) -> None:
    table = tmp_path / "participants.csv"
    table.write_text("id,weight_kg,height_m\n3,70,1.7\n")
    assert read_participants(table) == {3: Participant(3, 70.0, 1.7)}


def test_the_force_file_beside_a_recording(tmp_path: Path) -> None:
    trc = tmp_path / "subject4_STS.trc"
    trc.write_text("")
    assert force_file_beside(trc) is None
    (tmp_path / "subject4_STS_GRF.sto").write_text("")
    assert force_file_beside(trc) == tmp_path / "subject4_STS_GRF.sto"
    (tmp_path / "subject4_STS_grf.mot").write_text("")
    assert force_file_beside(trc) == tmp_path / "subject4_STS_grf.mot"  # .mot first
