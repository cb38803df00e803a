"""The human ZMP models against the force plates of a real five-rise recording (OpenCap data)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rewardlfd.human import HumanSettings, cop_summary, recording_cop
from rewardlfd.mocap import DemoSettings

pytestmark = pytest.mark.slow  # every rise of the real recordings

# ../shared/data/opencap beside the repository (read-only; never committed).
OPENCAP = Path(__file__).resolve().parents[2] / "shared" / "data" / "opencap"
RECORDING = "subject4_STSweakLegs1"
# Mass and height of Subject4 from the source's scaling setup (the data's README).
WEIGHT_KG, HEIGHT_M = 62.6, 1.68
OPENCAP_SET = DemoSettings(marker_set="opencap")


@pytest.fixture(scope="module")
def subject4() -> tuple[Path, Path]:
    """The TRC and force file of Subject4; the tests are skipped without them."""
    trc, mot = OPENCAP / f"{RECORDING}.trc", OPENCAP / f"{RECORDING}_grf.mot"
    if not (trc.is_file() and mot.is_file()):
        pytest.skip(f"OpenCap recordings not found in {OPENCAP} (see its README)")
    return trc, mot


def test_segment_model_meets_the_measured_cop(subject4: tuple[Path, Path]) -> None:
    trc, mot = subject4
    result = recording_cop(trc, mot, WEIGHT_KG, HEIGHT_M, OPENCAP_SET)
    assert not result.generated
    assert [s[2] for s in result.seat_off] == ["force"] * 5
    assert sorted({r.rise for r in result.rows}) == [1, 2, 3, 4, 5]
    pooled = cop_summary(result.rows)["pooled"]
    # The target for the default model over every post-seat-off sample: 3.5 cm.
    assert pooled["segments"]["rmse_m"] <= 0.035
    # The paper's chain is reported beside it and is worse on this recording (issue: 3.9 cm).
    assert pooled["chain"]["rmse_m"] > pooled["segments"]["rmse_m"]
    # The measured COP never leaves the feet; the chain leaves them on 8-19 % of the samples
    # (the measurement): the segment model less often than the chain and below that.
    assert pooled["segments"]["outside_share"] < min(0.08, pooled["chain"]["outside_share"])
    female = recording_cop(
        trc, mot, WEIGHT_KG, HEIGHT_M, OPENCAP_SET, HumanSettings(segment_table="de_leva_female")
    )
    # The other column of de Leva's table moves the result by millimetres, not centimetres.
    assert cop_summary(female.rows)["pooled"]["segments"]["rmse_m"] == pytest.approx(
        pooled["segments"]["rmse_m"], abs=0.005
    )


def test_demos_cop_command(subject4: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    from rewardlfd.cli import main

    trc, mot = subject4
    args = [
        "demos",
        "cop",
        str(trc),
        "--forces",
        str(mot),
        "--weight",
        "62.6",
        "--height",
        "1.68",
        "--marker-set",
        "opencap",
    ]
    assert main([*args, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {r["model"] for r in data["trials"]} == {"segments", "chain"}
    assert len(data["trials"]) == 10 and set(data["pooled"]) == {"segments", "chain"}
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "recorded" in text and "segments" in text and "chain" in text


def test_segment_com_obeys_newton_against_the_vertical_force(subject4: tuple[Path, Path]) -> None:
    """m·(z̈_com + g) of the segment model against the measured vertical force of both feet.

    An independent check of the model's centre of mass (not of its ZMP): after seat-off the
    feet carry the whole body, so Newton's law ties the two. Measured on this recording: RMSE
    28-35 N (5 % of the body weight), correlation 0.98-0.99; the bounds leave a margin of half
    that again for the filtering of the markers (4 Hz) against the raw force.
    """
    import numpy as np

    from rewardlfd.human import com_kinematics
    from rewardlfd.mocap import Participant, load_recording
    from rewardlfd.model import GRAVITY

    trc, mot = subject4
    demos = load_recording(trc, Participant(4, WEIGHT_KG, HEIGHT_M), OPENCAP_SET, forces=mot)
    assert len(demos.trials) == 5
    weight = WEIGHT_KG * GRAVITY
    for trial in demos.trials:
        assert trial.grf is not None
        z_acc = com_kinematics(trial.markers, trial.t)[2][:, 1]
        after = slice(trial.seat_off, None)
        model = WEIGHT_KG * (z_acc[after] + GRAVITY)
        measured = np.asarray(trial.grf.fz)[after]
        assert np.sqrt(np.mean((model - measured) ** 2)) < 0.08 * weight
        assert np.corrcoef(model, measured)[0, 1] > 0.95
