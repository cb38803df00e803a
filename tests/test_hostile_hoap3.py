"""HOAP-3 inputs that must be refused, naming the file and the field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rewardlfd.errors import InputError
from rewardlfd.fullbody import read_mass_properties
from rewardlfd.hoap3 import manual_mass_ratios, robot_mass_kg
from rewardlfd.util.paths import hoap3_file


def _mass_file(tmp_path: Path, **changes: object) -> Path:
    data = json.loads(hoap3_file("mass_properties.json").read_text(encoding="utf-8"))
    data.update(changes)
    f = tmp_path / "mass_properties.json"
    f.write_text(json.dumps(data), encoding="utf-8")
    return f


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"links": 5}, "links"), ({"total_mass_kg": 100.0}, "total_mass_kg")],
)
def test_a_mass_file_gets_one_verdict_in_identify_and_execute(
    tmp_path: Path, changes: dict[str, object], field: str
) -> None:
    f = _mass_file(tmp_path, **changes)
    for read in (read_mass_properties, robot_mass_kg, manual_mass_ratios):
        with pytest.raises(InputError, match=rf"mass_properties\.json: {field}: expected"):
            read(f)
