"""Executing chain plans on any MJCF humanoid with its own actuators (issue 23).

A plan (times and chain angles, the planner's output) becomes the targets of the model's
position servos: both legs' ankle, knee and hip pitch from the chain angles through the map's
signs, every other actuated joint held at its fixed value (:meth:`Scene.targets`), linear
between samples at the physics step. The robot starts settled on its chair
(:func:`~rewardlfd.robots._scene.settle`). What the full-body HOAP-3's classification reads is
recorded at every sample into a :class:`~rewardlfd.fullbody.PhysicsRun` and classified by
:func:`~rewardlfd.fullbody.classify` with the same :class:`~rewardlfd.fullbody.OutcomeThresholds`:

* each foot's COP from the floor's contact forces on its sole geoms, in the ankle pitch joint's
  frame (``Σ f_i x_i / Σ f_i``, m); ``pad_forces`` holds each foot's normal force (one "pad");
* the seat's vertical force, the net floor force on each foot (friction demand), the trunk's
  lean (the floating base's up axis), the ankles' horizontal positions (slip), the soles' tilt
  (from their placed, flat orientation), the joint torques and every servo's tracking error.

The scene's sensors give all but the COP, which comes from the contacts (the contact sensor's
centre is not the normal-force-weighted one: up to 9 mm from it along the OP3's imitation);
``simulate(..., reference=True)`` reads
everything from MuJoCo's contacts and kinematics instead, and a test keeps the two equal.

:func:`verify` runs plans nominally and in seeded variants drawn by
:func:`~rewardlfd.fullbody.draw_variants` (the HOAP-3's uncertainty of issue 20), applied to the
compiled model by :func:`apply_variant`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rewardlfd.errors import InputError
from rewardlfd.fullbody import (
    Outcome,
    OutcomeThresholds,
    PhysicsRun,
    Plan,
    Robustness,
    Variant,
    VariantSpread,
    classify,
    draw_variants,
    not_run,
)
from rewardlfd.fullbody._gl import import_mujoco
from rewardlfd.robots._scene import (
    SENSOR_PREFIX,
    SIDES,
    Scene,
    SceneSettings,
    build_scene,
    copy_model,
    legs_of,
    robot_bodies,
    settle,
    sole_geoms,
)

__all__ = [
    "apply_variant",
    "contact_forces",
    "contact_forces_reference",
    "execute",
    "resample",
    "robot_spread",
    "simulate",
    "verify",
]

FloatArray = NDArray[np.float64]

# A foot carrying less than this share of the weight has no defined COP (the HOAP-3's rule).
_COP_MIN_SHARE = 0.02


def robot_spread(spread: VariantSpread | None = None) -> VariantSpread:
    """Return the uncertainty of issue 20 without the HOAP-3's own terms.

    The trunk COM's two readings and the force sensors' offsets belong to the HOAP-3's
    documentation and sensors; a robot from its MJCF has neither, so they are drawn as zero.

    Parameters
    ----------
    spread : VariantSpread, optional
        Ranges to start from (defaults: masses ±5 %, μ 0.6–1.0, servo gains ±20 %, chair
        ±5 mm, leg pitch offsets ±0.5°).

    Returns
    -------
    VariantSpread
        The same, with ``trunk_com_back_m = (0, 0)`` and ``sensor_offset_m = 0``.
    """
    base = spread or VariantSpread()
    return VariantSpread(
        mass_rel=base.mass_rel,
        friction=base.friction,
        servo_rel=base.servo_rel,
        chair_m=base.chair_m,
        pitch_offset_deg=base.pitch_offset_deg,
        trunk_com_back_m=(0.0, 0.0),
        sensor_offset_m=0.0,
    )


_VARIED = (
    "body_mass",
    "body_inertia",
    "geom_friction",
    "actuator_gainprm",
    "actuator_biasprm",
    "dof_damping",
    "body_pos",
)
"""The model's fields :func:`apply_variant` changes."""


def apply_variant(
    scene: Scene, variant: Variant, into: Any | None = None
) -> tuple[Any, FloatArray, FloatArray]:
    """Return a copy of the scene's model changed by a variant, its start and target offsets.

    * each robot body's mass and inertia by its factor (bodies in id order; the draw's factors
      beyond them are unused);
    * the sliding friction of every colliding geom (floor, chair, robot) set to the variant's;
    * the servos' position gain (``gainprm[0]``, ``-biasprm[1]``) by ``kp_scale``; their
      velocity gain (``-biasprm[2]``) and the damping of the actuated joints, which is the
      servo's velocity feedback in a model whose position actuators have none, by ``kv_scale``;
    * the chair moved up by ``chair_offset_m``; a higher chair starts the robot as much higher;
    * the six leg pitch joints (right hip, knee, ankle, then left) turned to their targets plus
      the variant's offsets.

    Parameters
    ----------
    scene : Scene
        The nominal scene.
    variant : Variant
        From :func:`~rewardlfd.fullbody.draw_variants`.
    into : mujoco.MjModel, optional
        A copy of the scene's model to change instead of a new copy (a copy costs about as
        much as a run's physics); its varied fields are first reset to the scene's.

    Returns
    -------
    model : mujoco.MjModel
        The varied copy.
    qpos0 : ndarray, shape (nq,)
        Its start before settling.
    target_offset : ndarray, shape (nu,)
        Added to every target of the plan (actuator length: gear × rad).
    """
    base = scene.model
    if into is None:
        m = copy_model(base)
    else:
        m = into
        for field in _VARIED:
            getattr(m, field)[:] = getattr(base, field)
    bodies = robot_bodies(m)
    scales = np.ones(len(bodies))
    k = min(len(bodies), len(variant.mass_scales))
    scales[:k] = variant.mass_scales[:k]
    m.body_mass[bodies] *= scales
    m.body_inertia[bodies] *= scales[:, None]
    for g in range(m.ngeom):
        if m.geom_contype[g] or m.geom_conaffinity[g]:
            m.geom_friction[g, 0] = variant.friction
    m.actuator_gainprm[:, 0] *= variant.kp_scale
    m.actuator_biasprm[:, 1] *= variant.kp_scale
    m.actuator_biasprm[:, 2] *= variant.kv_scale
    for a in range(m.nu):
        m.dof_damping[m.jnt_dofadr[m.actuator_trnid[a, 0]]] *= variant.kv_scale
    chair = m.body("chair").id
    m.body_pos[chair, 2] += variant.chair_offset_m
    qpos0 = scene.qpos0.copy()
    if variant.chair_offset_m > 0:
        free = int(np.flatnonzero(m.jnt_type == import_mujoco().mjtJoint.mjJNT_FREE)[0])
        qpos0[m.jnt_qposadr[free] + 2] += variant.chair_offset_m
    offset = np.zeros(m.nu)
    legs = scene.legs
    order = [legs.joints[side][i] for side in SIDES for i in (2, 1, 0)]
    by_joint = {int(m.actuator_trnid[a, 0]): a for a in range(m.nu)}
    for name, value in zip(order, variant.leg_pitch_offsets_rad, strict=True):
        servo = by_joint.get(m.joint(name).id)
        if servo is not None:
            offset[servo] = value * m.actuator_gear[servo, 0]
    return m, qpos0, offset


def _check_plan(scene: Scene, t: FloatArray, q: FloatArray) -> None:
    if t.ndim != 1 or q.shape != (len(t), 3) or len(t) < 2:
        raise ValueError(
            f"a plan needs times (n,) and chain angles (n, 3), got {t.shape}, {q.shape}"
        )
    step = np.diff(t)
    if not np.allclose(step, step[0], rtol=1e-6, atol=1e-9) or step[0] <= 0:
        raise ValueError("a plan's times must be uniform and increasing")
    if np.max(np.abs(q[0] - scene.q0)) > 1e-6:
        raise ValueError(
            f"the plan starts at {np.degrees(q[0]).round(3).tolist()}° but the scene is seated at "
            f"{np.degrees(scene.q0).round(3).tolist()}°"
        )


def simulate(
    scene: Scene,
    t: ArrayLike,
    q_chain: ArrayLike,
    variant: Variant | None = None,
    *,
    reference: bool = False,
    into: Any | None = None,
) -> PhysicsRun:
    """Settle the robot on its chair, then track a chain plan with its servos.

    Parameters
    ----------
    scene : Scene
        From :func:`~rewardlfd.robots.build_scene` for the plan's first posture.
    t : array-like, shape (n,)
        Uniform plan times from 0 (s).
    q_chain : array-like, shape (n, 3)
        Chain angles (rad).
    variant : Variant, optional
        Run on this variant of the scene (:func:`apply_variant`).
    reference : bool, optional
        Read MuJoCo's contacts and kinematics instead of the scene's sensors (the reference
        of the sensors' reading; slower).
    into : mujoco.MjModel, optional
        A copy of the scene's model for the variant to change (:func:`apply_variant`).

    Returns
    -------
    PhysicsRun
        One row every ``scene.settings.sample_s`` from 0 to the plan's end (at the plan's
        samples when they are sparser; module docstring), up to divergence if the physics
        became unstable (reported, not raised); ``pad_forces`` has one column, the foot's normal
        force.
    """
    mujoco = import_mujoco()
    times = np.asarray(t, dtype=float)
    q = np.asarray(q_chain, dtype=float)
    _check_plan(scene, times, q)
    if variant is None:
        m, qpos0, offset = scene.model, scene.qpos0, np.zeros(scene.model.nu)
    else:
        m, qpos0, offset = apply_variant(scene, variant, into)
    targets = scene.targets(q) + offset
    # The servos follow the plan, linear between its samples at every physics step; the robot
    # is recorded every ``sample_s`` (or at the plan's samples when they are sparser).
    record, _, _ = resample(times, q, None, scene.settings.sample_s)
    per_record = max(1, round(float(record[1] - record[0]) / m.opt.timestep))
    step_t = np.arange(1, (len(record) - 1) * per_record + 1) * (record[1] - record[0]) / per_record
    ctrl = np.column_stack([np.interp(step_t, times, targets[:, a]) for a in range(m.nu)])
    at_record = np.column_stack([np.interp(record, times, targets[:, a]) for a in range(m.nu)])
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    # MuJoCo's own handler appends warnings to MUJOCO_LOG.TXT in the working directory.
    mujoco.set_mju_user_warning(messages.append)
    try:
        d = settle(m, qpos0, targets[0], scene.settings.settle_s)
        probe = _Probe(m, scene)
        rows, diverged = _track(mujoco, m, d, probe, ctrl.reshape(-1, per_record, m.nu), reference)
    finally:
        mujoco.set_mju_user_warning(previous)
    return _physics_run(m, scene, record, at_record, rows, diverged, tuple(messages))


class _Probe:
    """Ids and sensor addresses the recording reads, resolved once per model."""

    def __init__(self, m: Any, scene: Scene) -> None:
        mujoco = import_mujoco()
        legs = scene.legs
        soles = sole_geoms(m, legs)
        self.foot_of = np.full(m.ngeom, -1, dtype=np.intp)  # per geom: 0 right, 1 left, -1
        for f, side in enumerate(SIDES):
            self.foot_of[soles[side]] = f
        self.floor = m.geom("floor").id
        self.chair = m.geom("chair_seat").id
        self.ankles = [m.joint(legs.joints[s][0]).id for s in SIDES]
        self.feet = [m.body(legs.feet[s]).id for s in SIDES]
        self.base = int(m.jnt_bodyid[np.flatnonzero(m.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0]])
        self.qadr = np.array([m.jnt_qposadr[int(m.actuator_trnid[a, 0])] for a in range(m.nu)])
        self.gear = m.actuator_gear[:, 0].copy()
        self.elliptic = bool(m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC)
        d = mujoco.MjData(m)
        d.qpos[:] = scene.qpos0
        mujoco.mj_kinematics(m, d)
        # Each sole's normal in its foot's frame: the soles are flat in the placed posture.
        self.normal = [d.xmat[b].reshape(3, 3)[2] for b in self.feet]

        def at(name: str) -> slice:
            sensor = m.sensor(SENSOR_PREFIX + name)
            return slice(int(sensor.adr[0]), int(sensor.adr[0] + sensor.dim[0]))

        self.grf = [at(f"{s}_grf") for s in SIDES]
        self.ankle = [at(f"{s}_ankle") for s in SIDES]
        self.foot_quat = [at(f"{s}_foot_quat") for s in SIDES]
        self.seat, self.com, self.base_quat = at("seat"), at("com"), at("base_quat")
        self.force = np.array([at(f"force{a}").start for a in range(m.nu)])


def _tilt(rot: FloatArray, normal: FloatArray) -> float:
    """Angle of a sole from the horizontal: its normal ``rot @ normal`` against +z (rad)."""
    return math.acos(min(1.0, max(-1.0, float((rot @ normal)[2]))))


def _read(mujoco: Any, m: Any, d: Any, p: _Probe) -> dict[str, FloatArray]:
    """One sample of what :func:`classify` needs, from the scene's sensors."""
    sd = d.sensordata
    # The COP from the contacts themselves: the sensor's centre weights them otherwise.
    geoms, pos, world = (
        _elliptic_contact_forces(d) if p.elliptic else contact_forces_reference(m, d)
    )
    other = np.where(geoms[:, 0] == p.floor, geoms[:, 1], geoms[:, 0])
    foot_of = p.foot_of[other]
    use = np.any(geoms == p.floor, axis=1) & (foot_of >= 0)
    fz = np.where(geoms[use, 1] == other[use], 1.0, -1.0) * world[use, 2]
    quat = np.empty(9)
    pads, moment, foot, tilt = np.zeros((2, 1)), np.zeros(2), np.zeros((2, 3)), np.zeros(2)
    ankle = np.zeros((2, 2))
    for f in range(2):
        grf = sd[p.grf[f]]
        foot[f] = -grf[:3]  # the sensor gives the foot's force on the floor
        pads[f, 0] = foot[f, 2]
        ankle[f] = sd[p.ankle[f]][:2]
        mine = foot_of[use] == f
        moment[f] = float(np.sum(fz[mine] * (pos[use][mine, 0] - ankle[f, 0])))
        mujoco.mju_quat2Mat(quat, sd[p.foot_quat[f]])
        tilt[f] = _tilt(quat.reshape(3, 3), p.normal[f])
    mujoco.mju_quat2Mat(quat, sd[p.base_quat])
    up = quat.reshape(3, 3)[:, 2]
    return {
        "pads": pads,
        "moment": moment,
        "foot": foot,
        "seat": np.array(abs(float(sd[p.seat][2]))),
        "com": sd[p.com].copy(),
        "trunk": np.array(math.atan2(up[0], up[2])),
        "ankle": ankle,
        "tilt": tilt,
        "torque": sd[p.force] * p.gear,
        "length": d.qpos[p.qadr] * p.gear,
        "qpos": d.qpos.copy(),
    }


def _read_reference(mujoco: Any, m: Any, d: Any, p: _Probe) -> dict[str, FloatArray]:
    """:func:`_read` from MuJoCo's contacts and kinematics instead of its sensors."""
    geoms, pos, world = contact_forces_reference(m, d)
    seat = float(np.sum(np.abs(world[np.any(geoms == p.chair, axis=1), 2])))
    other = np.where(geoms[:, 0] == p.floor, geoms[:, 1], geoms[:, 0])
    foot_of = p.foot_of[other]
    use = np.any(geoms == p.floor, axis=1) & (foot_of >= 0)
    on_foot = np.where(geoms[:, 1] == other, 1.0, -1.0)[use, None] * world[use]
    f = foot_of[use]
    ankle_x = np.array([d.xanchor[j][0] for j in p.ankles])
    foot = np.zeros((2, 3))
    np.add.at(foot, f, on_foot)
    moment = np.zeros(2)
    np.add.at(moment, f, on_foot[:, 2] * (pos[use, 0] - ankle_x[f]))
    up = d.xmat[p.base].reshape(3, 3)[:, 2]
    return {
        "pads": foot[:, 2:3].copy(),
        "moment": moment,
        "foot": foot,
        "seat": np.array(seat),
        "com": d.subtree_com[p.base].copy(),
        "trunk": np.array(math.atan2(up[0], up[2])),
        "ankle": np.array([d.xanchor[j][:2] for j in p.ankles]),
        "tilt": np.array(
            [_tilt(d.xmat[b].reshape(3, 3), n) for b, n in zip(p.feet, p.normal, strict=True)]
        ),
        "torque": d.actuator_force * p.gear,
        "length": d.qpos[p.qadr] * p.gear,
        "qpos": d.qpos.copy(),
    }


def contact_forces(m: Any, d: Any) -> tuple[NDArray[np.intp], FloatArray, FloatArray]:
    """Every active contact's geoms, position and force on its second geom (world axes).

    Reads the constraint forces directly (the elliptic cones of the scene store each contact's
    force in its frame, normal first); :func:`contact_forces_reference` is the same through
    ``mj_contactForce``, one contact at a time.

    Parameters
    ----------
    m : mujoco.MjModel
        The scene (elliptic friction cones).
    d : mujoco.MjData
        After a step or ``mj_forward``.

    Returns
    -------
    geoms : ndarray of int, shape (ncon, 2)
        ``geom1``, ``geom2``.
    pos : ndarray, shape (ncon, 3)
        Contact points (m).
    force : ndarray, shape (ncon, 3)
        Force of ``geom1`` on ``geom2``, world axes (N).
    """
    if m.opt.cone != import_mujoco().mjtCone.mjCONE_ELLIPTIC:
        return contact_forces_reference(m, d)
    return _elliptic_contact_forces(d)


def _elliptic_contact_forces(d: Any) -> tuple[NDArray[np.intp], FloatArray, FloatArray]:
    """:func:`contact_forces` of a model with elliptic cones."""
    n = d.ncon
    con = d.contact
    geoms = np.column_stack([con.geom1[:n], con.geom2[:n]]).astype(np.intp)
    adr = np.asarray(con.efc_address[:n])
    dim = np.asarray(con.dim[:n])
    local = np.zeros((n, 3))
    on = adr >= 0
    local[on, 0] = d.efc_force[adr[on]]
    tangent = on & (dim >= 3)
    local[tangent, 1] = d.efc_force[adr[tangent] + 1]
    local[tangent, 2] = d.efc_force[adr[tangent] + 2]
    frame = np.asarray(con.frame[:n]).reshape(n, 3, 3)
    force = np.einsum("nji,nj->ni", frame, local)
    return geoms, np.asarray(con.pos[:n], dtype=float).reshape(n, 3), force


def contact_forces_reference(m: Any, d: Any) -> tuple[NDArray[np.intp], FloatArray, FloatArray]:
    """:func:`contact_forces` through ``mj_contactForce``, contact by contact (reference).

    Parameters
    ----------
    m : mujoco.MjModel
        The scene.
    d : mujoco.MjData
        After a step or ``mj_forward``.

    Returns
    -------
    geoms, pos, force : ndarray
        As :func:`contact_forces`.
    """
    mujoco = import_mujoco()
    n = d.ncon
    geoms = np.zeros((n, 2), dtype=np.intp)
    pos = np.zeros((n, 3))
    force = np.zeros((n, 3))
    buf = np.zeros(6)
    for i in range(n):
        c = d.contact[i]
        geoms[i] = (c.geom1, c.geom2)
        pos[i] = c.pos
        mujoco.mj_contactForce(m, d, i, buf)
        force[i] = c.frame.reshape(3, 3).T @ buf[:3]
    return geoms, pos, force


def _track(
    mujoco: Any, m: Any, d: Any, probe: _Probe, ctrl: FloatArray, reference: bool
) -> tuple[list[dict[str, FloatArray]], int | None]:
    """Step from the settled state ``d``; ``ctrl`` (records − 1, steps, nu); one reading each."""
    read = _read_reference if reference else _read
    rows = [read(mujoco, m, d, probe)]
    bad = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    for k, steps in enumerate(ctrl, start=1):
        for step in steps:
            d.ctrl[:] = step
            mujoco.mj_step(m, d)
        if bad.number > 0 or not np.all(np.isfinite(d.qpos)):
            return rows, k
        rows.append(read(mujoco, m, d, probe))
    return rows, None


def _physics_run(
    m: Any,
    scene: Scene,
    t: FloatArray,
    targets: FloatArray,
    rows: list[dict[str, FloatArray]],
    diverged: int | None,
    warnings: tuple[str, ...],
) -> PhysicsRun:
    def stack(key: str) -> FloatArray:
        return np.asarray(np.stack([r[key] for r in rows]), dtype=float)

    pads, moment = stack("pads"), stack("moment")
    weight = float(np.sum(m.body_mass[robot_bodies(m)]) * -m.opt.gravity[2])
    load = pads.sum(axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.where(load > _COP_MIN_SHARE * weight, moment / load, np.nan)
    n = len(rows)
    return PhysicsRun(
        t=t[:n].copy(),
        pad_forces=pads,
        seat_force=stack("seat"),
        cop=cop,
        com=stack("com"),
        trunk_pitch=stack("trunk"),
        ankle_xy=stack("ankle"),
        sole_tilt=stack("tilt"),
        torque=stack("torque"),
        tracking_error=(targets[:n] - stack("length")) / m.actuator_gear[:, 0],
        qpos=stack("qpos"),
        weight=weight,
        diverged_at=diverged,
        warnings=warnings,
        foot_force=np.abs(stack("foot")),
    )


def resample(
    t: ArrayLike, q_chain: ArrayLike, zmp: ArrayLike | None, period_s: float
) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Interpolate a plan sampled finer than ``period_s`` linearly onto that period.

    Parameters
    ----------
    t : array-like, shape (n,)
        Plan times from 0 (s).
    q_chain : array-like, shape (n, 3)
        Chain angles (rad).
    zmp : array-like, shape (n,), optional
        The chain's ZMP (m).
    period_s : float
        Recording period (s).

    Returns
    -------
    t, q, zmp : ndarray
        On ``0, period_s, …`` up to the plan's end; the plan itself when it is not finer.
    """
    times = np.asarray(t, dtype=float)
    q = np.asarray(q_chain, dtype=float)
    z = None if zmp is None else np.asarray(zmp, dtype=float)
    if len(times) < 2 or times[1] - times[0] >= period_s * (1 - 1e-9):
        return times, q, z
    grid = np.arange(0.0, times[-1] + 1e-9, period_s)
    q_grid = np.column_stack([np.interp(grid, times, q[:, j]) for j in range(q.shape[1])])
    return grid, q_grid, None if z is None else np.interp(grid, times, z)


def _torque_limit(m: Any) -> float:
    """Return the smallest actuator force limit times gear over the servos (N·m)."""
    limited = m.actuator_forcelimited.astype(bool)
    if not limited.any():
        return float("inf")
    return float(np.min(np.abs(m.actuator_forcerange[limited, 1] * m.actuator_gear[limited, 0])))


def execute(
    robot: Any,
    scene: Scene,
    t: ArrayLike,
    q_chain: ArrayLike,
    thresholds: OutcomeThresholds | None = None,
    *,
    name: str = "",
    zmp: ArrayLike | None = None,
    variant: Variant | None = None,
    into: Any | None = None,
) -> Outcome:
    """Execute a chain plan on the robot in its scene and classify the outcome.

    Parameters
    ----------
    robot : Robot or RobotMap or Legs
        The robot the scene was built for (its legs must match the scene's).
    scene : Scene
        From :func:`~rewardlfd.robots.build_scene` at the plan's first posture.
    t : array-like, shape (n,)
        Uniform plan times from 0 (s).
    q_chain : array-like, shape (n, 3)
        Chain angles (ankle, knee, hip), rad.
    thresholds : OutcomeThresholds, optional
        The HOAP-3's when omitted.
    name : str, optional
        Label of the run.
    zmp : array-like, shape (n,), optional
        The chain's ZMP of the plan (m), compared with the simulated COP.
    variant : Variant, optional
        Run on this variant of the scene.
    into : mujoco.MjModel, optional
        A copy of the scene's model for the variant to change (:func:`apply_variant`).

    Returns
    -------
    Outcome
        Stood, or how it failed, with the margins (:func:`~rewardlfd.fullbody.classify`).
    """
    start = time.perf_counter()
    legs = legs_of(robot)
    if legs.joints != scene.legs.joints:
        raise ValueError("the scene was built for another robot (its leg joints differ)")
    sim = simulate(scene, t, q_chain, variant, into=into)
    _, _, plan_zmp = resample(t, q_chain, zmp, scene.settings.sample_s)
    m = scene.model
    return classify(
        sim,
        scene.sole_x_m,
        plan_zmp,
        thresholds,
        name=name,
        torque_limit_nm=_torque_limit(m),
        joint_names=[m.joint(int(m.actuator_trnid[a, 0])).name for a in range(m.nu)],
        seconds=time.perf_counter() - start,
    )


def verify(
    robot: Any,
    plans: Iterable[Plan],
    variants: int = 20,
    seed: int = 0,
    *,
    spread: VariantSpread | None = None,
    settings: SceneSettings | None = None,
    thresholds: OutcomeThresholds | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Robustness]:
    """Execute plans nominally and in ``variants`` variants of the robot and its chair.

    Every plan's scene is built for its first posture (once for plans seated alike one after
    the other); every plan meets the same variants (one draw of ``(variants, seed)`` by
    :func:`~rewardlfd.fullbody.draw_variants` within :func:`robot_spread`). A plan whose scene
    cannot be built (its seated posture overlaps the chair or itself) is reported as not
    executed, nominally and in every variant, and the others go on.

    Parameters
    ----------
    robot : Robot or RobotMap or Legs
        The robot.
    plans : iterable of Plan
        Times (s) and chain angles (rad) of each plan, its ZMP optionally.
    variants : int, optional
        How many variants beside the nominal run.
    seed : int, optional
        Seed of the draw.
    spread : VariantSpread, optional
        Ranges of the draw (the HOAP-3-only terms are dropped, :func:`robot_spread`).
    settings : SceneSettings, optional
        The scene's parameters.
    thresholds : OutcomeThresholds, optional
        Outcome thresholds.
    progress : callable, optional
        ``progress(done, total)`` after each plan.

    Returns
    -------
    list of Robustness
        One per plan, in order.
    """
    legs = legs_of(robot)
    plans = list(plans)
    out = []
    # Plans seated alike one after the other (imitation and innovation) share one scene; only
    # the latest is kept (a model with meshes takes tens of MB, twice with its copy).
    latest: tuple[tuple[float, ...], tuple[Scene, Any] | InputError] | None = None
    for plan in plans:
        start = time.perf_counter()
        key = tuple(float(v) for v in np.asarray(plan.q[0], dtype=float))
        if latest is None or latest[0] != key:
            latest = None  # the previous scene freed before the next is built
            try:
                built = build_scene(legs, plan.q[0], settings)
                latest = (key, (built, copy_model(built.model)))
            except InputError as exc:
                latest = (key, exc)
        found = latest[1]
        if isinstance(found, InputError):
            missed = not_run(plan.name, f"not executed ({found})")
            out.append(Robustness(plan.name, missed, (missed,) * variants, (), 0.0))
            if progress is not None:
                progress(len(out), len(plans))
            continue
        scene, work = found
        draws = draw_variants(variants, seed, robot_spread(spread), len(robot_bodies(scene.model)))
        runs: Sequence[Variant | None] = [None, *draws]
        outcomes = [
            execute(
                legs,
                scene,
                plan.t,
                plan.q,
                thresholds,
                name=plan.name,
                zmp=plan.zmp,
                variant=v,
                into=work,
            )
            for v in runs
        ]
        per_run = (time.perf_counter() - start) / len(runs)
        out.append(Robustness(plan.name, outcomes[0], tuple(outcomes[1:]), draws, per_run))
        if progress is not None:
            progress(len(out), len(plans))
    return out
