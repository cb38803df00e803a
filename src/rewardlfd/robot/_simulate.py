"""Playing joint targets on the simulated HOAP-3 and reading its sensors like the robot's.

The sole COP of each foot is what the robot's own force sensors give: the four pad forces
weighted by the pads' fixed sagittal positions in the ankle frame,
``cop = Σ f_i x_i / Σ f_i`` (m); the recordings' ZMP is the mean of the two feet's values
(README of the recordings), and so is :attr:`Simulation.cop_mean`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.robot._model import PAD_NAMES, RobotModel

__all__ = ["Simulation", "simulate"]

FloatArray = NDArray[np.float64]

# A foot carrying less than this share of the weight has no defined COP (the ratio is noise).
_COP_MIN_SHARE = 0.02


@dataclass(frozen=True)
class Simulation:
    """What the simulated robot did, one row per target sample.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times (s).
    pad_forces : ndarray, shape (n, 2, 4)
        Normal force of each pad (N), feet (right, left), pads :data:`PAD_NAMES`.
    seat_force : ndarray, shape (n,)
        Normal force on the seat (N).
    cop : ndarray, shape (n, 2)
        Sagittal COP of each foot in its ankle frame (m); NaN when the foot is unloaded.
    com : ndarray, shape (n, 3)
        Whole-body centre of mass (m).
    trunk_pitch : ndarray, shape (n,)
        Forward lean of the trunk from the vertical (rad).
    ankle_xy : ndarray, shape (n, 2, 2)
        Horizontal position of each ankle (m).
    sole_tilt : ndarray, shape (n, 2)
        Angle of each sole from the horizontal (rad).
    torque : ndarray, shape (n, 20)
        Motor torques (N·m).
    tracking_error : ndarray, shape (n, 20)
        Target minus joint value (rad).
    qpos : ndarray, shape (n, nq)
        MuJoCo's generalised positions (for drawing frames).
    weight : float
        The robot's weight (N).
    diverged_at : int or None
        First sample at which the physics became unstable (then the run stopped), else None.
    """

    t: FloatArray
    pad_forces: FloatArray
    seat_force: FloatArray
    cop: FloatArray
    com: FloatArray
    trunk_pitch: FloatArray
    ankle_xy: FloatArray
    sole_tilt: FloatArray
    torque: FloatArray
    tracking_error: FloatArray
    qpos: FloatArray
    weight: float
    diverged_at: int | None

    @property
    def cop_mean(self) -> FloatArray:
        """Mean of the two feet's COP (m), the recordings' convention; shape (n,)."""
        return np.asarray(np.mean(self.cop, axis=1), dtype=float)

    @property
    def cop_both(self) -> FloatArray:
        """COP of both feet weighted by their loads (m); shape (n,)."""
        x = np.where(np.isnan(self.cop), 0.0, self.cop)
        load = self.pad_forces.sum(axis=2)
        total = load.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = (x * load).sum(axis=1) / total
        return np.asarray(np.where(total > _COP_MIN_SHARE * self.weight, out, np.nan), dtype=float)


def simulate(
    model: RobotModel, t: FloatArray, targets: FloatArray, mj_model: Any = None
) -> Simulation:
    """Drive the seated robot's servos through joint targets and record its sensors.

    Parameters
    ----------
    model : RobotModel
        From :func:`~rewardlfd.robot.build_model`.
    t : ndarray, shape (n,)
        Uniform target times from 0 (s).
    targets : ndarray, shape (n, 20)
        Joint targets (rad), linearly interpolated between samples at the physics step.
    mj_model : mujoco.MjModel, optional
        The compiled model, to reuse a compilation.

    Returns
    -------
    Simulation
        Rows up to the last sample, or up to divergence (a physically unstable run is stopped
        and reported, not raised).
    """
    from rewardlfd.robot._gl import import_mujoco

    mujoco = import_mujoco()

    m = mj_model if mj_model is not None else model.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = model.initial_qpos
    d.ctrl[:] = targets[0]
    mujoco.mj_forward(m, d)
    n = len(t)
    period = float(t[1] - t[0])
    substeps = max(1, round(period / m.opt.timestep))
    nj = len(model.joints)
    pads = np.full((n, 2, 4), np.nan)
    seat = np.full(n, np.nan)
    com = np.full((n, 3), np.nan)
    pitch = np.full(n, np.nan)
    ankle = np.full((n, 2, 2), np.nan)
    tilt = np.full((n, 2), np.nan)
    torque = np.full((n, nj), np.nan)
    err = np.full((n, nj), np.nan)
    qpos = np.full((n, m.nq), np.nan)
    pad_ids = [[m.sensor(f"{f}_{p}").adr[0] for p in PAD_NAMES] for f in ("right", "left")]
    seat_id = m.sensor("seat").adr[0]
    foot_ids = [m.body(f"{f}_leg_ankle_roll").id for f in ("right", "left")]
    trunk_id = m.body("trunk").id
    qadr = np.array([m.joint(j.name).qposadr[0] for j in model.joints])
    up_local = model.trunk_up_local
    # The sole's normal in the foot frame: the foot is flat in the initial placement.
    normals = [d.xmat[i].reshape(3, 3).T @ np.array([0.0, 0.0, 1.0]) for i in foot_ids]
    diverged: int | None = None
    for k in range(n):
        if k > 0:
            for s in range(substeps):
                w = (s + 1) / substeps
                d.ctrl[:] = (1 - w) * targets[k - 1] + w * targets[k]
                mujoco.mj_step(m, d)
            if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0 or not np.all(
                np.isfinite(d.qpos)
            ):
                diverged = k
                break
        pads[k] = d.sensordata[pad_ids]
        seat[k] = d.sensordata[seat_id]
        com[k] = d.subtree_com[trunk_id]
        up = d.xmat[trunk_id].reshape(3, 3) @ up_local
        pitch[k] = math.atan2(up[0], up[2])
        for f, i in enumerate(foot_ids):
            ankle[k, f] = d.xpos[i][:2]
            nz = (d.xmat[i].reshape(3, 3) @ normals[f])[2]
            tilt[k, f] = math.acos(min(1.0, max(-1.0, nz)))
        torque[k] = d.actuator_force
        err[k] = d.ctrl - d.qpos[qadr]
        qpos[k] = d.qpos
    stop = n if diverged is None else diverged
    weight = float(np.sum(m.body_mass) * -m.opt.gravity[2])
    load = pads[:stop].sum(axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = (pads[:stop] * model.pad_x[None]).sum(axis=2) / load
    cop = np.where(load > _COP_MIN_SHARE * weight, cop, np.nan)
    return Simulation(
        t=np.asarray(t[:stop], dtype=float),
        pad_forces=pads[:stop],
        seat_force=seat[:stop],
        cop=cop,
        com=com[:stop],
        trunk_pitch=pitch[:stop],
        ankle_xy=ankle[:stop],
        sole_tilt=tilt[:stop],
        torque=torque[:stop],
        tracking_error=err[:stop],
        qpos=qpos[:stop],
        weight=weight,
        diverged_at=diverged,
    )
