"""The human ZMP models against the force plates of a real five-rise recording (OpenCap data)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rewardlfd.demos import DemoSettings
from rewardlfd.human import HumanSettings, cop_summary, recording_cop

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
