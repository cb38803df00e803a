"""A synthetic full-body run for the classification tests (no MuJoCo needed to build it)."""

from __future__ import annotations

import numpy as np

from rewardlfd.fullbody import PhysicsRun

SOLE = (-0.040, 0.068)
WEIGHT = 86.3


def fake_run(n: int = 200, **arrays: np.ndarray) -> PhysicsRun:
    """A motionless stand with the weight on four pads; keyword arrays override fields."""
    fields = {
        "t": np.arange(n) * 0.002,
        "pad_forces": np.full((n, 2, 4), WEIGHT / 8),
        "seat_force": np.where(np.arange(n) < 50, 30.0, 0.0),
        "cop": np.full((n, 2), 0.014),
        "com": np.tile([0.01, 0.0, 0.29], (n, 1)),
        "trunk_pitch": np.zeros(n),
        "ankle_xy": np.zeros((n, 2, 2)),
        "sole_tilt": np.zeros((n, 2)),
        "torque": np.ones((n, 20)),
        "tracking_error": np.zeros((n, 20)),
        "qpos": np.zeros((n, 27)),
    }
    fields.update(arrays)
    return PhysicsRun(weight=WEIGHT, diverged_at=None, **fields)
