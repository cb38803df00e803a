"""One recording loaded on its own: the rises of a file, whatever its name, and its errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.errors import InputError
from rewardlfd.mocap import (
    DemoSettings,
    Participant,
    generate_dataset,
    load_recording,
    read_participants,
    scan_demonstrations,
)

# ../shared/data/opencap beside the repository (read-only; never committed).
OPENCAP = Path(__file__).resolve().parents[2] / "shared" / "data" / "opencap"
# Subject4 of the source's scaling setup (the data's README): 62.6 kg, 1.68 m.
SUBJECT4 = Participant(4, 62.6, 1.68)


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Participant]:
    """A folder with one generated C3D recording of participant 2, and that participant."""
    folder = generate_dataset(tmp_path_factory.mktemp("gen"), participants=[2], n_trials=1)
    return folder, read_participants(folder / "participants.csv")[2]


def test_a_renamed_c3d_gives_the_trials_of_the_folder(
    generated: tuple[Path, Participant], tmp_path: Path
) -> None:
    folder, person = generated
    (original,) = sorted(folder.glob("*.c3d"))
    renamed = tmp_path / "sit to stand.C3D"
    shutil.copyfile(original, renamed)
    one = load_recording(renamed, person)
    assert one.trials and one.generated and one.source == str(renamed)
    assert one.participants == {2: person}
    in_folder = scan_demonstrations(folder).trials
    assert len(one.trials) == len(in_folder)
    for mine, theirs in zip(one.trials, in_folder, strict=True):
        assert mine.file == str(renamed) and mine.participant == 2 and mine.trial == 1
        assert mine.rise == theirs.rise and mine.seat_off == theirs.seat_off
        assert mine.seat_off_source == theirs.seat_off_source
        np.testing.assert_array_equal(mine.q, theirs.q)
        assert mine.foot_m == theirs.foot_m and mine.chain == theirs.chain
    assert load_recording(renamed, person, trial=7).trials[0].trial == 7


def test_an_opencap_trc_with_its_forces() -> None:
    trc = OPENCAP / "subject4_STSweakLegs1.trc"
    mot = OPENCAP / "subject4_STSweakLegs1_grf.mot"
    if not (trc.is_file() and mot.is_file()):
        pytest.skip(f"OpenCap recordings not found in {OPENCAP} (see its README)")
    one = load_recording(trc, SUBJECT4, DemoSettings(marker_set="opencap"), forces=mot)
    assert not one.generated and not one.excluded
    assert [t.rise for t in one.trials] == [1, 2, 3, 4, 5]
    assert {t.seat_off_source for t in one.trials} == {"force"}
    assert all(t.grf is not None and t.file == str(trc) for t in one.trials)
    # Without its force file, seat-off comes from the kinematics.
    bare = load_recording(trc, SUBJECT4, DemoSettings(marker_set="opencap"))
    assert {t.seat_off_source for t in bare.trials} == {"kinematic"}


def test_errors_name_the_real_file(generated: tuple[Path, Participant], tmp_path: Path) -> None:
    folder, person = generated
    (recording,) = sorted(folder.glob("*.c3d"))
    missing = tmp_path / "nowhere.c3d"
    with pytest.raises(InputError, match="existing file") as info:
        load_recording(missing, person)
    assert info.value.file == str(missing)
    no_forces = tmp_path / "nowhere_grf.mot"
    with pytest.raises(InputError, match=r"force file.*existing file") as info:
        load_recording(recording, person, forces=no_forces)
    assert info.value.file == str(no_forces)
    broken = tmp_path / "broken.c3d"
    broken.write_bytes(b"not a C3D file")
    with pytest.raises(InputError) as info:
        load_recording(broken, person)
    assert info.value.file == str(broken) and "P01_T01" not in str(info.value)
    with pytest.raises(InputError, match="weight_kg") as info:
        load_recording(recording, Participant(2, 5.0, 1.68))
    assert info.value.file == str(recording)
