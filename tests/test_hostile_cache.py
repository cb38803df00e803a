"""Stage cache entries holding NaN or inf where their result cannot hold them are recomputed."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.app.cached_types import ALLOWED
from rewardlfd.hoap3 import Identification, IdentifySettings, identify, savgol_derivatives
from rewardlfd.mocap import DemoSet, generate_dataset, scan_demonstrations
from rewardlfd.model import Chain
from rewardlfd.util import cache


def _round_trip(
    tmp_path: Path, stage: str, result: object, expected: type
) -> tuple[bool, list[str]]:
    notes: list[str] = []
    cache.store(tmp_path, stage, "k", result, allowed=ALLOWED)
    hit, _ = cache.lookup(tmp_path, stage, "k", expected, allowed=ALLOWED, note=notes.append)
    return hit, notes


def test_an_ingest_entry_with_nan_angles_is_discarded_with_a_note(tmp_path: Path) -> None:
    demos = scan_demonstrations(generate_dataset(tmp_path / "d", participants=[2], n_trials=2))
    assert _round_trip(tmp_path, "ingest", demos, DemoSet) == (True, [])
    trial = demos.trials[0]
    poisoned = replace(demos, trials=(replace(trial, q=np.full_like(trial.q, np.nan)),))
    hit, notes = _round_trip(tmp_path, "ingest", poisoned, DemoSet)
    assert not hit
    assert len(notes) == 1 and "Trial.q" in notes[0] and "recomputed" in notes[0]


@pytest.mark.slow
def test_an_identify_entry_with_nan_masses_is_discarded_with_a_note(tmp_path: Path) -> None:
    n, dt = 200, 0.004
    t = np.arange(n) * dt
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])
    q = np.array([0.48, -1.41, 1.13]) + s[:, None] * np.array([0.0, 0.62, -0.83])
    qd, qdd = savgol_derivatives(q, dt)
    zmp = Chain(masses=(0.6, 0.9, 4.0), lengths=(0.15, 0.22, 0.25)).zmp(q, qd, qdd)
    quick = IdentifySettings(
        segment="whole", seed=3, popsize=6, maxiter=10, profile_points=3, compare_segments=False
    )
    result = identify(t, q, zmp, quick, robot_mass=8.8)
    assert _round_trip(tmp_path, "identify", result, Identification) == (True, [])
    poisoned = replace(result, masses_kg=(float("nan"),) * 3)
    hit, notes = _round_trip(tmp_path, "identify", poisoned, Identification)
    assert not hit and "Identification.masses_kg" in notes[0]
