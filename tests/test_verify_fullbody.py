"""[engine] verify = "fullbody": a DE result is kept only when it stands in full-body physics."""

from __future__ import annotations

from pathlib import Path

import pytest

from rewardlfd import engine


def test_verified_imitation_stands_in_full_body_physics(
    hoap3_data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("mujoco")
    from rewardlfd import robot

    monkeypatch.setenv("REWARDLFD_HOAP3_DIR", str(hoap3_data))
    template = engine.synthetic_template()
    settings = engine.EngineSettings(popsize=4, maxiter=3, verify="fullbody", verify_candidates=6)
    result = engine.imitate(template, settings)
    assert result.verification.startswith("full-body: ")
    if "stood" in result.verification and "none of" not in result.verification:
        # the kept member is within the 3-link limits and stands when executed again
        assert result.feasible
        (outcome,) = robot.execute_plans(
            [robot.plan_from_motion("kept", result)], hoap3_data / "mass_properties.json"
        )
        assert outcome.stood
    plain = engine.imitate(template, settings.model_copy(update={"verify": "chain"}))
    assert plain.verification == ""
