"""The push test of the friction model: a standing robot pushed horizontally, its creep.

The robot stands in a log row's posture (the recording's last row) with its servos holding it,
no chair; after ``settle_s`` a horizontal force of ``share`` of its weight, split equally
between the two feet, pushes it forward for ``seconds``. Well inside the friction cone
(``share`` < μ) Coulomb friction holds the feet where they are; the travel of the ankles is
the friction model's creep.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.fullbody._gl import import_mujoco
from rewardlfd.fullbody._mass import MassProperties
from rewardlfd.fullbody._model import RobotSettings, build_model, servo_targets

__all__ = ["push_test"]

_FEET = ("right", "left")


def push_test(
    props: MassProperties,
    standing_row: NDArray[Any],
    settings: RobotSettings | None = None,
    *,
    share: float = 0.2,
    seconds: float = 2.0,
    settle_s: float = 0.5,
) -> float:
    """Return the horizontal creep of the feet under a push (m).

    Parameters
    ----------
    props : MassProperties
        Mass properties.
    standing_row : ndarray, shape (25,)
        A standing posture (log row, encoder counts).
    settings : RobotSettings, optional
        The model's settings (friction model among them).
    share : float, optional
        Push as a share of the weight.
    seconds : float, optional
        Duration of the push (s).
    settle_s : float, optional
        Standing still before the push (s).

    Returns
    -------
    float
        Largest horizontal travel of either ankle during the push (m).
    """
    mujoco = import_mujoco()
    settings = settings or RobotSettings()
    model = build_model(props, standing_row, dataclasses.replace(settings, settle_s=0.0))
    m = model.compile()
    chair = m.geom("chair").id
    m.geom_contype[chair] = m.geom_conaffinity[chair] = 0  # standing free
    d = mujoco.MjData(m)
    d.qpos[:] = model.initial_qpos
    d.ctrl[:] = servo_targets(model.joints, np.asarray(standing_row, float), settings)
    for _ in range(round(settle_s / m.opt.timestep)):
        mujoco.mj_step(m, d)
    feet = [m.body(f"{f}_leg_ankle_roll").id for f in _FEET]
    start = d.xpos[feet, :2].copy()
    force = share * float(np.sum(m.body_mass) * -m.opt.gravity[2]) / len(feet)
    creep = 0.0
    for _ in range(round(seconds / m.opt.timestep)):
        d.xfrc_applied[feet, 0] = force
        mujoco.mj_step(m, d)
        creep = max(creep, float(np.max(np.linalg.norm(d.xpos[feet, :2] - start, axis=1))))
    return creep
