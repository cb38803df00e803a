"""Playing joint targets on the simulated HOAP-3 and reading its sensors like the robot's.

The sole COP of each foot is what the robot's own force sensors give: the four pad forces
weighted by the pads' fixed sagittal positions in the ankle frame,
``cop = Σ f_i x_i / Σ f_i`` (m); the recordings' ZMP is the mean of the two feet's values
(README of the recordings), and so is :attr:`Simulation.cop_mean`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.robot._model import PAD_NAMES, RobotModel

__all__ = ["Simulation", "simulate"]

FloatArray = NDArray[np.float64]

# A foot carrying less than this share of the weight has no defined COP (the ratio is noise).
_COP_MIN_SHARE = 0.02
_FEET = ("right", "left")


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
    warnings : tuple of str
        MuJoCo's warnings during the run.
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
    warnings: tuple[str, ...] = ()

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
    substeps = max(1, round(float(t[1] - t[0]) / m.opt.timestep))
    # Controls of every physics step: linear between samples, the sample's own on its step.
    w = np.arange(1, substeps + 1) / substeps
    ctrl = targets[:-1, None, :] * (1 - w)[None, :, None] + targets[1:, None, :] * w[None, :, None]
    sensors = np.full((n, m.nsensordata), np.nan)
    qpos = np.full((n, m.nq), np.nan)
    torque = np.full((n, len(model.joints)), np.nan)
    bad_qacc = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    diverged: int | None = None
    messages: list[str] = []
    # MuJoCo's own handler appends warnings to MUJOCO_LOG.TXT in the working directory; they
    # are collected here instead and returned with the run.
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        for k in range(n):
            if k > 0:
                for step in ctrl[k - 1]:
                    d.ctrl[:] = step
                    mujoco.mj_step(m, d)
                if bad_qacc.number > 0:
                    diverged = k
                    break
            sensors[k] = d.sensordata
            qpos[k] = d.qpos
            torque[k] = d.actuator_force
    finally:
        mujoco.set_mju_user_warning(previous)
    finite = np.all(np.isfinite(qpos), axis=1) | np.isnan(qpos[:, 0])
    if not finite.all():
        diverged = int(np.argmin(finite)) if diverged is None else diverged
    stop = n if diverged is None else diverged
    sensors, qpos, torque = sensors[:stop], qpos[:stop], torque[:stop]

    def read(name: str) -> FloatArray:
        adr, dim = m.sensor(name).adr[0], m.sensor(name).dim[0]
        return np.asarray(sensors[:, adr : adr + dim], dtype=float)

    pads = np.stack(
        [np.column_stack([read(f"{f}_{p}")[:, 0] for p in PAD_NAMES]) for f in _FEET], axis=1
    )
    weight = float(np.sum(m.body_mass) * -m.opt.gravity[2])
    load = pads.sum(axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = (pads * model.pad_x[None]).sum(axis=2) / load
    cop = np.where(load > _COP_MIN_SHARE * weight, cop, np.nan)
    trunk_up = _rotations(read("trunk_quat")) @ model.trunk_up_local
    tilt = []
    for f in _FEET:
        rot = _rotations(read(f"{f}_foot_quat"))
        # The sole's normal in the foot frame: the foot is flat in the initial placement.
        normal = rot[0].T @ np.array([0.0, 0.0, 1.0])
        tilt.append(np.arccos(np.clip((rot @ normal)[:, 2], -1.0, 1.0)))
    qadr = np.array([m.joint(j.name).qposadr[0] for j in model.joints])
    return Simulation(
        t=np.asarray(t[:stop], dtype=float),
        pad_forces=pads,
        seat_force=read("seat")[:, 0],
        cop=cop,
        com=read("com"),
        trunk_pitch=np.arctan2(trunk_up[:, 0], trunk_up[:, 2]),
        ankle_xy=np.stack([read(f"{f}_foot_pos")[:, :2] for f in _FEET], axis=1),
        sole_tilt=np.column_stack(tilt),
        torque=torque,
        tracking_error=targets[:stop] - qpos[:, qadr],
        qpos=qpos,
        weight=weight,
        diverged_at=diverged,
        warnings=tuple(messages),
    )


def _rotations(quat: FloatArray) -> FloatArray:
    """Rotation matrices, shape (n, 3, 3), of MuJoCo quaternions (w, x, y, z), shape (n, 4)."""
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix(), dtype=float)
