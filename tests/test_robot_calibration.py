"""The sensor-calibration diagnostic: fitted on one half after lift-off, tested on the other."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.fullbody import replay_summary, sensor_calibration
from rewardlfd.fullbody._calibration import MIN_HALF_SAMPLES

pytest.importorskip("mujoco", reason="MuJoCo is a dependency: pip install -e .")


def test_a_known_calibration_is_recovered(rng: np.random.Generator) -> None:
    n, a, b, noise = 1200, -0.020, 1.47, 0.001
    t = np.linspace(0.0, 2.4, n)
    sim = 0.02 * np.sin(2.0 * t) + 0.005 * t
    sim[100:110] = np.nan  # an unloaded foot: left out
    measured = a + b * sim + rng.normal(0.0, noise, n)
    chain = measured + 0.003
    out = sensor_calibration(sim, measured, {"chain": chain}, first_sample=50)
    assert out["samples"] == n - 10 and "skipped" not in out
    first, second = out["folds"]
    # Contiguous halves in time of the 1190 finite samples (595 each, the first half spanning
    # the 10 missing ones), swapped between the folds, in the log's sample numbers.
    assert first["fit_samples"] == second["test_samples"] == [50, 50 + 605]
    assert first["test_samples"] == second["fit_samples"] == [50 + 605, 50 + n]
    for fold in out["folds"]:
        assert fold["a_m"] == pytest.approx(a, abs=3e-4)
        assert fold["b"] == pytest.approx(b, abs=0.02)
        # Held out the calibrated COP is off by the noise alone, the raw one by far more.
        assert fold["calibrated"]["rmse_m"] == pytest.approx(noise, rel=0.15)
        assert fold["raw"]["rmse_m"] > 5 * noise
        assert fold["chain_rmse_m"]["chain"] == pytest.approx(0.003, rel=0.01)
    held = out["held_out"]
    assert held["calibrated"]["rmse_m"] == pytest.approx(noise, rel=0.1)
    ok = np.isfinite(sim)
    raw = sim[ok] - measured[ok]
    assert held["raw"]["rmse_m"] == pytest.approx(float(np.sqrt(np.mean(raw**2))))
    assert held["raw"]["max_m"] == pytest.approx(float(np.max(np.abs(raw))))
    assert out["in_sample"]["b"] == pytest.approx(b, abs=0.01)


def test_the_held_out_half_is_not_the_fitted_one() -> None:
    """A scale that changes between the halves: each fold's fit misses the other half."""
    x = np.linspace(-0.02, 0.04, 400)
    y = np.where(np.arange(400) < 200, 1.2 * x, 1.6 * x)
    out = sensor_calibration(x, y)
    first, second = out["folds"]
    assert first["b"] == pytest.approx(1.2) and second["b"] == pytest.approx(1.6)
    assert first["fit_rmse_m"] == pytest.approx(0.0, abs=1e-12)
    expected = np.sqrt(np.mean((1.2 * x[200:] - 1.6 * x[200:]) ** 2))
    assert first["calibrated"]["rmse_m"] == pytest.approx(expected)
    assert out["held_out"]["calibrated"]["rmse_m"] > out["in_sample"]["rmse_m"]


def test_too_few_samples_skip_the_diagnostic_with_a_reason() -> None:
    x = np.linspace(0.0, 0.01, 2 * MIN_HALF_SAMPLES - 1)
    out = sensor_calibration(x, x)
    assert out["samples"] == x.size and "folds" not in out
    assert out["skipped"].startswith("too few samples after lift-off for two folds")
    x = np.full(40, 0.01)
    assert "constant" in sensor_calibration(x, x)["skipped"]
    none = sensor_calibration(np.full(40, np.nan), np.zeros(40))
    assert none["samples"] == 0 and "too few" in none["skipped"]
    with pytest.raises(ValueError, match="one shape"):
        sensor_calibration(np.zeros(40), np.zeros(41))


@pytest.mark.slow
def test_the_replay_reports_the_calibration_beside_the_raw_numbers(hoap3_data: Path) -> None:
    from rewardlfd.fullbody import replay_recording

    replay = replay_recording()
    lift, n = replay.liftoff_index, len(replay.zmp_measured)
    sim = replay.execution.simulation
    cal = replay.calibration
    assert set(cal) == {"both", "right", "left"}
    series = {
        "both": (sim.cop_mean, replay.zmp_measured),
        "right": (sim.cop[:, 0], replay.zmp_measured_feet[:, 0]),
        "left": (sim.cop[:, 1], replay.zmp_measured_feet[:, 1]),
    }
    for key, (x, y) in series.items():
        c = cal[key]
        assert "skipped" not in c, c
        idx = lift + np.flatnonzero(np.isfinite(x[lift:]) & np.isfinite(y[lift:]))
        first, second = np.array_split(idx, [idx.size // 2])
        predicted = np.full(n, np.nan)
        for fold, fit, test in ((c["folds"][0], first, second), (c["folds"][1], second, first)):
            assert fold["fit_samples"] == [int(fit[0]), int(fit[-1]) + 1]
            assert fold["test_samples"] == [int(test[0]), int(test[-1]) + 1]
            # a, b come from the fitted half alone; they are applied to the other half.
            b, a = np.polyfit(x[fit], y[fit], 1)
            assert (fold["a_m"], fold["b"]) == pytest.approx((a, b))
            held = a + b * x[test] - y[test]
            assert fold["calibrated"]["rmse_m"] == pytest.approx(np.sqrt(np.mean(held**2)))
            assert fold["calibrated"]["rmse_m"] != pytest.approx(fold["fit_rmse_m"], rel=0.05)
            raw = x[test] - y[test]
            assert fold["raw"]["rmse_m"] == pytest.approx(np.sqrt(np.mean(raw**2)))
            predicted[test] = a + b * x[test]
        pooled = predicted[idx] - y[idx]
        assert c["held_out"]["calibrated"]["rmse_m"] == pytest.approx(np.sqrt(np.mean(pooled**2)))
        assert c["held_out"]["calibrated"]["rmse_m"] != pytest.approx(
            c["in_sample"]["rmse_m"], rel=0.02
        )
        # The two folds' own fits, not one fit reused.
        assert c["folds"][0]["b"] != pytest.approx(c["folds"][1]["b"], rel=1e-3)
    # The raw numbers stay the physical model's: the same as the replay's own.
    both = cal["both"]["held_out"]
    assert both["raw"]["rmse_m"] == pytest.approx(replay.cop_rmse_m)
    assert both["raw"]["max_m"] == pytest.approx(replay.cop_max_m)
    assert both["raw"]["mean_m"] == pytest.approx(replay.cop_bias_m)
    assert both["chain_rmse_m"] == pytest.approx(replay.chain_rmse_m)
    for foot in ("right", "left"):
        assert cal[foot]["held_out"]["raw"]["rmse_m"] == pytest.approx(replay.feet[foot]["rmse_m"])
    block = replay_summary(replay, [])["replay"]
    assert block["cop_rmse_m"] == replay.cop_rmse_m
    assert block["sensor_calibration"] is replay.calibration


@pytest.mark.slow
def test_execute_command_prints_the_calibration(hoap3_data: Path, capsys) -> None:
    from rewardlfd.cli import main

    log = str(hoap3_data / "levantate.csv")
    assert main(["execute", "--log", log, "--json"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)["executions"]
    cal = entry["replay"]["sensor_calibration"]
    assert [len(cal[k]["folds"]) for k in ("both", "right", "left")] == [2, 2, 2]
    assert cal["both"]["held_out"]["raw"]["rmse_m"] == pytest.approx(entry["replay"]["cop_rmse_m"])
    assert main(["execute", "--log", log]) == 0
    text = capsys.readouterr().out
    assert "sensor-calibration diagnostic" in text and "not the model's number" in text
    assert text.count("fold 1: fit on samples") == 3 and text.count("fold 2") == 3
