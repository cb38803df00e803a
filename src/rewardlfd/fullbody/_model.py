"""The full-body HOAP-3 as a MuJoCo model, built from the mass properties at run time.

Notation
--------
==============  =========================================================================
name            meaning (units)
==============  =========================================================================
``values``      joint values of the 20 hinges, model signs, shape (..., 20), rad
``counts``      log rows, shape (..., 25), encoder counts (column 1 the period in ms)
``pads``        the four sole force sensors of a foot (heel/toe × outer/inner)
==============  =========================================================================

Build: :func:`build_model` writes an MJCF string with :mod:`xml.etree` from a
:class:`~rewardlfd.fullbody._mass.MassProperties` and the tree of :mod:`rewardlfd.fullbody._tree`,
one function per part (``_add_options``, ``_add_floor``, ``_add_chair``, ``_add_trunk``,
``_add_seat``, ``_add_limbs`` with ``_add_link`` and ``_add_foot``, ``_add_actuators``,
``_add_sensors``) on the poses of ``_layout``:

* the trunk is the floating base and carries body, waist and head (the manual's body links 1-2
  and head links 1-2), each placed in its own frame and combined into one rigid body
  (:func:`~rewardlfd.fullbody._tree.trunk_link_frames`); the waist and head joints are held at
  zero, not actuated;
* every leg and arm link has its own mass, COM and inertia in its DH frame;
* each sole is a box spanning the sagittal stable zone with four force-sensing pads at its
  corners: the only contacts with the floor; the sensors are MuJoCo touch sensors;
* a seat contact under the hips and a chair box whose top and position put the robot in the
  first row of the log with both soles flat on the floor;
* position servos on all 20 hinges (gains :class:`RobotSettings`), torque saturated at the
  motor limit.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.fullbody._mass import MassProperties
from rewardlfd.fullbody._tree import (
    WORLD_FROM_TREE,
    JointSpec,
    coordinate_rotation,
    hoap3_tree,
    trunk_frame,
    trunk_link_frames,
)
from rewardlfd.hoap3 import COUNTS_PER_DEGREE, PAPER_LUMPED_TORQUE_NM
from rewardlfd.model import hoap3_limits

__all__ = [
    "PAD_NAMES",
    "RobotModel",
    "RobotSettings",
    "build_model",
    "joint_values_from_counts",
    "kinematic_pose",
    "seated_values",
]

FloatArray = NDArray[np.float64]

PAD_NAMES = ("heel_out", "heel_in", "toe_out", "toe_in")
"""The four sole sensors of each foot."""

_FEET = ("right", "left")


@dataclass(frozen=True)
class RobotSettings:
    """Parameters of the simulated robot that the mass properties do not give.

    Parameters
    ----------
    timestep_s : float
        Physics step (s); the log's 2 ms samples are interpolated linearly between steps.
    kp_nm_per_rad : float
        Position gain of every servo (N·m/rad). The encoder log records where the joints
        were, so the servos must follow it closely: at 300 N·m/rad the replay of the recording
        tracks every joint within 0.7°, at 60 N·m/rad it lags by up to 2.9°.
    kv_nms_per_rad : float
        Velocity gain (N·m·s/rad), integrated implicitly (stable at the 1 ms step).
    armature_kgm2 : float
        Reflected rotor inertia of each geared servo (kg·m²).
    torque_limit_nm : float
        Motor torque limit of every joint (N·m); the per-motor value behind the lumped chain's
        limit (:data:`rewardlfd.hoap3.PAPER_LUMPED_TORQUE_NM`).
    sole_x_m : (float, float)
        Sagittal extent of the sole in the ankle frame (m): the stable zone of the recordings.
    sole_half_width_m : float
        Lateral half width of the sole about the ankle (m).
    pad_radius_m : float
        Radius of each sensing pad (m).
    friction : float
        Sole-floor and seat friction coefficient.
    seat_depth_m : float
        Seat depth behind the front of the hip contact (m).
    """

    timestep_s: float = 0.001
    kp_nm_per_rad: float = 300.0
    kv_nms_per_rad: float = 3.0
    armature_kgm2: float = 0.002
    torque_limit_nm: float = PAPER_LUMPED_TORQUE_NM
    sole_x_m: tuple[float, float] = field(default_factory=lambda: hoap3_limits().zmp_m)
    sole_half_width_m: float = 0.03
    pad_radius_m: float = 0.002
    friction: float = 1.0
    seat_depth_m: float = 0.08

    def __post_init__(self) -> None:
        positive = {
            "timestep_s": self.timestep_s,
            "kp_nm_per_rad": self.kp_nm_per_rad,
            "torque_limit_nm": self.torque_limit_nm,
            "sole_half_width_m": self.sole_half_width_m,
            "pad_radius_m": self.pad_radius_m,
            "friction": self.friction,
            "seat_depth_m": self.seat_depth_m,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"RobotSettings.{name} must be positive, got {value}")
        for name, value in (
            ("kv_nms_per_rad", self.kv_nms_per_rad),
            ("armature_kgm2", self.armature_kgm2),
        ):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"RobotSettings.{name} must be >= 0, got {value}")
        if not self.sole_x_m[0] < 0 < self.sole_x_m[1]:
            raise ValueError(f"RobotSettings.sole_x_m must straddle the ankle, got {self.sole_x_m}")


@dataclass(frozen=True)
class RobotModel:
    """A built model and what the simulation needs to read it.

    Parameters
    ----------
    xml : str
        The MJCF.
    joints : tuple of JointSpec
        The 20 hinges in actuator order.
    pad_x : ndarray, shape (2, 4)
        Sagittal position of each foot's pads in its ankle frame (m), feet (right, left).
    initial_qpos : ndarray, shape (nq,)
        The seated state of the first log row.
    trunk_up_local : ndarray, shape (3,)
        The trunk's upward axis in its own frame (trunk upright when it points up).
    mass : float
        Total mass (kg).
    settings : RobotSettings
        Its parameters.
    seat_top_z : float
        Height of the chair's seat (m).
    """

    xml: str
    joints: tuple[JointSpec, ...]
    pad_x: FloatArray
    initial_qpos: FloatArray
    trunk_up_local: FloatArray
    mass: float
    settings: RobotSettings
    seat_top_z: float

    def compile(self) -> Any:
        """Compile the MJCF.

        Returns
        -------
        mujoco.MjModel
            The model.
        """
        from rewardlfd.fullbody._gl import import_mujoco

        return import_mujoco().MjModel.from_xml_string(self.xml)


def joint_values_from_counts(joints: tuple[JointSpec, ...], counts: NDArray[Any]) -> FloatArray:
    """Joint values of the model from log rows.

    Parameters
    ----------
    joints : tuple of JointSpec
        The hinges.
    counts : ndarray, shape (..., 25)
        Integer fields of log rows (encoder counts).

    Returns
    -------
    ndarray, shape (..., len(joints))
        ``sign × counts / 209`` in rad.
    """
    raw = np.asarray(counts, dtype=float)
    cols = [j.column for j in joints]
    signs = np.array([j.sign for j in joints], dtype=float)
    return np.asarray(np.deg2rad(signs * raw[..., cols] / COUNTS_PER_DEGREE), dtype=float)


def _forward(
    joints: tuple[JointSpec, ...], values: FloatArray, base_r: FloatArray, base_p: FloatArray
) -> dict[str, tuple[FloatArray, FloatArray]]:
    """World pose (axes as columns, origin) of the trunk and of every link."""
    poses: dict[str, tuple[FloatArray, FloatArray]] = {"trunk": (base_r, base_p)}
    for j, value in zip(joints, values, strict=True):
        r_parent, p_parent = poses[j.parent or "trunk"]
        p = p_parent + r_parent @ j.offset
        r = r_parent @ j.rotation.T @ coordinate_rotation("z", float(value)).T
        poses[j.name] = (r, p)
    return poses


def _upright_base(lengths: dict[str, float]) -> tuple[FloatArray, FloatArray]:
    rot, pos = trunk_frame(lengths)
    return WORLD_FROM_TREE @ rot.T, WORLD_FROM_TREE @ pos


def _trunk_inertial(props: MassProperties) -> tuple[float, FloatArray, FloatArray]:
    """Mass, COM and inertia about the COM of everything the trunk carries (trunk frame).

    Body links 1-2 and head links 1-2, each placed in its own frame
    (:func:`~rewardlfd.fullbody._tree.trunk_link_frames`) and combined with the parallel-axis
    theorem.
    """
    frames = trunk_link_frames(props.lengths)
    parts = [
        (link, frames[f"{limb}[{i}]"])
        for limb in ("body", "head")
        for i, link in enumerate(props.links[limb])
    ]
    mass = sum(link.mass for link, _ in parts)
    com = sum(link.mass * (rot @ link.com + origin) for link, (rot, origin) in parts) / mass
    inertia = np.zeros((3, 3))
    for link, (rot, origin) in parts:
        d = rot @ link.com + origin - com
        shift = float(d @ d) * np.eye(3) - np.outer(d, d)
        inertia += rot @ link.inertia @ rot.T + link.mass * shift
    return float(mass), np.asarray(com, dtype=float), inertia


def _fmt(values: Any) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _inertial(parent: ET.Element, mass: float, com: FloatArray, inertia: FloatArray) -> None:
    ET.SubElement(
        parent,
        "inertial",
        pos=_fmt(com),
        mass=f"{mass:.9g}",
        fullinertia=_fmt(
            [
                inertia[0, 0],
                inertia[1, 1],
                inertia[2, 2],
                inertia[0, 1],
                inertia[0, 2],
                inertia[1, 2],
            ]
        ),
    )


def _foot_axes(
    joints: tuple[JointSpec, ...], lengths: dict[str, float]
) -> dict[str, tuple[FloatArray, FloatArray, FloatArray]]:
    """Forward, left and up of the world at the upright zero pose, in each foot's frame."""
    base_r, base_p = _upright_base(lengths)
    poses = _forward(joints, np.zeros(len(joints)), base_r, base_p)
    out = {}
    for foot in _FEET:
        rot = poses[f"{foot}_leg_ankle_roll"][0]
        out[foot] = (
            rot.T @ np.array([1.0, 0, 0]),
            rot.T @ np.array([0, 1.0, 0]),
            rot.T @ np.array([0, 0, 1.0]),
        )
    return out


def _pads_local(
    joints: tuple[JointSpec, ...], lengths: dict[str, float], settings: RobotSettings
) -> dict[str, FloatArray]:
    """Pad centres of each foot in its ankle-roll link frame (m), order :data:`PAD_NAMES`."""
    lo, hi = settings.sole_x_m
    half = settings.sole_half_width_m
    out = {}
    for foot, (fwd, left, up) in _foot_axes(joints, lengths).items():
        outward = -1.0 if foot == "right" else 1.0
        rows = []
        for x, side in ((lo, outward), (lo, -outward), (hi, outward), (hi, -outward)):
            rows.append(
                fwd * x + left * side * half + up * (settings.pad_radius_m - lengths["LEG_LINK4"])
            )
        out[foot] = np.array(rows)
    return out


def _place(
    joints: tuple[JointSpec, ...],
    lengths: dict[str, float],
    values: FloatArray,
    pads: dict[str, FloatArray],
    pad_radius: float,
) -> tuple[FloatArray, FloatArray]:
    """Trunk pose putting both soles flat on the floor with the ankles over the origin."""
    base_r0, base_p0 = _upright_base(lengths)
    flat = _forward(joints, np.zeros(len(joints)), base_r0, base_p0)
    now = _forward(joints, values, base_r0, base_p0)
    total = np.zeros((3, 3))
    for foot in _FEET:
        name = f"{foot}_leg_ankle_roll"
        # Base rotation that makes this foot as flat as at the zero pose.
        total += flat[name][0] @ now[name][0].T @ base_r0
    u, _, vt = np.linalg.svd(total)
    base_r = u @ vt
    placed = _forward(joints, values, base_r, np.zeros(3))
    centres = np.vstack(
        [
            (placed[f"{f}_leg_ankle_roll"][0] @ pads[f].T).T + placed[f"{f}_leg_ankle_roll"][1]
            for f in _FEET
        ]
    )
    ankles = np.array([placed[f"{f}_leg_ankle_roll"][1] for f in _FEET])
    shift = np.array([-ankles[:, 0].mean(), -ankles[:, 1].mean(), pad_radius - centres[:, 2].min()])
    return base_r, shift


def seated_values(joints: tuple[JointSpec, ...], first_row: FloatArray) -> FloatArray:
    """Joint values of the first log row, refusing a row the model cannot sit in.

    Parameters
    ----------
    joints : tuple of JointSpec
        The hinges.
    first_row : ndarray, shape (25,)
        The log's first row (encoder counts).

    Returns
    -------
    ndarray, shape (20,)
        rad.
    """
    return joint_values_from_counts(joints, np.asarray(first_row, dtype=float))


def _quat(rot: FloatArray) -> FloatArray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(rot).as_quat()
    return np.array([w, x, y, z])


# Seat contact under the hips, in the upright zero pose's world axes (m): the hips' midpoint
# plus this offset is its centre, with these half sizes. The HOAP-3 sits on its hip blocks.
_SEAT_OFFSET = np.array([-0.015, 0.0, -0.025])
_SEAT_HALF = np.array([0.025, 0.05, 0.005])
_LINK_RADIUS = 0.012


@dataclass(frozen=True)
class _Layout:
    """Where the parts of the model go: the upright zero pose and the seated placement.

    ``base_r0, base_p0`` place the trunk upright with every joint at zero (the bodies' frames
    are built in it), ``upright`` holds every link's world pose there; ``base_r, base_p`` place
    the trunk in the seated posture ``values`` with both soles flat on the floor. ``seat_local``
    is the seat contact's centre in the trunk frame.
    """

    joints: tuple[JointSpec, ...]
    lengths: dict[str, float]
    values: FloatArray
    pads: dict[str, FloatArray]
    base_r0: FloatArray
    base_p0: FloatArray
    upright: dict[str, tuple[FloatArray, FloatArray]]
    base_r: FloatArray
    base_p: FloatArray
    hips: FloatArray
    seat_local: FloatArray

    @property
    def seat_axes(self) -> FloatArray:
        """The world's axes in trunk coordinates (as columns), upright."""
        return self.base_r0.T


def _layout(props: MassProperties, first_row: FloatArray, settings: RobotSettings) -> _Layout:
    """Lay out the upright zero posture and the seated posture of the first row."""
    lengths = props.lengths
    joints = hoap3_tree(lengths)
    values = seated_values(joints, first_row)
    pads = _pads_local(joints, lengths, settings)
    base_r0, base_p0 = _upright_base(lengths)
    upright = _forward(joints, np.zeros(len(joints)), base_r0, base_p0)
    hips = np.mean([upright[f"{f}_leg_hip_pitch"][1] for f in _FEET], axis=0)
    seat_local = base_r0.T @ (hips + _SEAT_OFFSET - base_p0)
    base_r, base_p = _place(joints, lengths, values, pads, settings.pad_radius_m)
    return _Layout(
        joints, lengths, values, pads, base_r0, base_p0, upright, base_r, base_p, hips, seat_local
    )


def _friction(settings: RobotSettings) -> str:
    """Return the sliding, torsional and rolling friction of soles, seat and floor."""
    return f"{settings.friction:.9g} 0.005 0.0001"


def _add_options(root: ET.Element, settings: RobotSettings) -> None:
    """Add the compiler settings, the integrator and the offscreen buffer."""
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(
        root,
        "option",
        timestep=f"{settings.timestep_s:.9g}",
        integrator="implicitfast",
        cone="elliptic",
    )
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="640", offheight="480")


def _add_floor(root: ET.Element, settings: RobotSettings) -> ET.Element:
    """Add the floor's material and the world body with a light and the floor; return it."""
    asset = ET.SubElement(root, "asset")
    ET.SubElement(
        asset,
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        width="256",
        height="256",
        rgb1=".85 .85 .85",
        rgb2=".7 .7 .7",
    )
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="0.3 -0.5 1.2", dir="-0.3 0.5 -1", directional="true")
    ET.SubElement(
        world,
        "geom",
        name="floor",
        type="plane",
        size="1 1 0.05",
        material="grid",
        contype="1",
        conaffinity="1",
        friction=_friction(settings),
    )
    return world


def _add_chair(world: ET.Element, lay: _Layout, settings: RobotSettings) -> float:
    """Add the chair, its top under the seated seat contact; return the top's height (m)."""
    seat_now = lay.base_r @ lay.seat_local + lay.base_p
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corner_world = (lay.base_r @ lay.seat_axes @ (corners * _SEAT_HALF).T).T + seat_now
    seat_top = float(corner_world[:, 2].min())
    front = float(corner_world[:, 0].max())
    chair_half = np.array([settings.seat_depth_m / 2, 0.1, seat_top / 2])
    ET.SubElement(
        world,
        "geom",
        name="chair",
        type="box",
        size=_fmt(chair_half),
        pos=_fmt([front - chair_half[0], seat_now[1], seat_top / 2]),
        contype="2",
        conaffinity="2",
        friction=_friction(settings),
        rgba=".55 .35 .2 1",
    )
    return seat_top


def _add_trunk(
    world: ET.Element, props: MassProperties, lay: _Layout, settings: RobotSettings
) -> ET.Element:
    """Add the floating trunk with the inertia it carries and its torso and head shapes."""
    trunk = ET.SubElement(
        world, "body", name="trunk", pos=_fmt(lay.base_p0), quat=_fmt(_quat(lay.base_r0))
    )
    ET.SubElement(trunk, "freejoint", name="root")
    _inertial(trunk, *_trunk_inertial(props))
    world_axes = _fmt(np.concatenate([lay.seat_axes[:, 0], lay.seat_axes[:, 1]]))
    shoulders = np.mean([lay.upright[f"{f}_arm_1"][1] for f in _FEET], axis=0)
    torso_mid = (lay.hips + shoulders) / 2 + np.array([0.0, 0.0, 0.02])
    ET.SubElement(
        trunk,
        "geom",
        type="box",
        contype="0",
        conaffinity="0",
        rgba=".8 .8 .85 1",
        pos=_fmt(lay.base_r0.T @ (torso_mid - lay.base_p0)),
        xyaxes=world_axes,
        size=_fmt([0.04, 0.07, (shoulders[2] - lay.hips[2]) / 2 + 0.02]),
    )
    head = shoulders + np.array([lay.lengths["HEAD_LINK2"], 0.0, lay.lengths["HEAD_LINK1"]])
    ET.SubElement(
        trunk,
        "geom",
        type="sphere",
        size="0.045",
        contype="0",
        conaffinity="0",
        pos=_fmt(lay.base_r0.T @ (head - lay.base_p0)),
        rgba=".8 .8 .85 1",
    )
    return trunk


def _add_seat(trunk: ET.Element, lay: _Layout, settings: RobotSettings) -> None:
    """Add the seat contact under the hips and the site of its touch sensor."""
    world_axes = _fmt(np.concatenate([lay.seat_axes[:, 0], lay.seat_axes[:, 1]]))
    ET.SubElement(
        trunk,
        "geom",
        name="seat_contact",
        type="box",
        size=_fmt(_SEAT_HALF),
        pos=_fmt(lay.seat_local),
        xyaxes=world_axes,
        contype="2",
        conaffinity="0",
        friction=_friction(settings),
        rgba=".3 .3 .3 1",
    )
    ET.SubElement(
        trunk,
        "site",
        name="seat_sensor",
        type="box",
        size=_fmt(_SEAT_HALF + 0.003),
        pos=_fmt(lay.seat_local),
        xyaxes=world_axes,
        rgba="0 0 0 0",
    )


def _is_foot(j: JointSpec) -> bool:
    """Tell whether a hinge moves the ankle-roll link, which carries the sole."""
    return j.limb.endswith("leg") and j.index == 5


def _add_capsule(body: ET.Element, start: Any, end: Any) -> None:
    """Add a link's visual capsule (no contact) between two points of its frame."""
    ET.SubElement(
        body,
        "geom",
        type="capsule",
        size=f"{_LINK_RADIUS}",
        fromto=_fmt(np.concatenate([start, end])),
        contype="0",
        conaffinity="0",
        rgba=".75 .75 .8 1",
    )


def _add_link(
    parent: ET.Element, j: JointSpec, props: MassProperties, settings: RobotSettings
) -> ET.Element:
    """Add the body of one leg or arm link in its DH frame, with its hinge and inertia."""
    body = ET.SubElement(
        parent,
        "body",
        name=j.name,
        pos=_fmt(j.offset),
        xyaxes=_fmt(np.concatenate([j.rotation[0], j.rotation[1]])),
    )
    attrs = {
        "name": j.name,
        "type": "hinge",
        "axis": "0 0 1",
        "armature": f"{settings.armature_kgm2:.9g}",
    }
    rng = j.range_rad
    if rng is not None:
        attrs["range"] = _fmt(rng)
    ET.SubElement(body, "joint", attrs)
    link = props.links[j.limb][j.index]
    _inertial(body, link.mass, link.com, link.inertia)
    return body


def _add_foot(body: ET.Element, j: JointSpec, lay: _Layout, settings: RobotSettings) -> None:
    """Add the sole box, the ankle capsule and the four pads (contact spheres, sensor sites)."""
    foot = j.limb.split("_")[0]
    fwd, left, up = _foot_axes(lay.joints, lay.lengths)[foot]
    lo, hi = settings.sole_x_m
    ankle = lay.lengths["LEG_LINK4"]
    ET.SubElement(
        body,
        "geom",
        type="box",
        contype="0",
        conaffinity="0",
        rgba=".35 .35 .45 1",
        pos=_fmt(fwd * (lo + hi) / 2 + up * (-ankle + 0.004)),
        xyaxes=_fmt(np.concatenate([fwd, left])),
        size=_fmt([(hi - lo) / 2, settings.sole_half_width_m, 0.004]),
    )
    _add_capsule(body, np.zeros(3), -up * ankle)
    for name, centre in zip(PAD_NAMES, lay.pads[foot], strict=True):
        ET.SubElement(
            body,
            "geom",
            name=f"{foot}_{name}",
            type="sphere",
            size=f"{settings.pad_radius_m:.9g}",
            pos=_fmt(centre),
            contype="1",
            conaffinity="0",
            friction=_friction(settings),
            rgba=".9 .2 .2 1",
        )
        ET.SubElement(
            body,
            "site",
            name=f"{foot}_{name}_sensor",
            type="sphere",
            size=f"{2 * settings.pad_radius_m:.9g}",
            pos=_fmt(centre),
            rgba="0 0 0 0",
        )


def _add_limbs(
    trunk: ET.Element, props: MassProperties, lay: _Layout, settings: RobotSettings
) -> None:
    """Add the legs and arms under the trunk, link by link, with their shapes and the feet."""
    children: dict[str, list[JointSpec]] = {}
    for j in lay.joints:
        children.setdefault(j.parent or "trunk", []).append(j)
    elements = {"trunk": trunk}
    for j in lay.joints:
        body = _add_link(elements[j.parent or "trunk"], j, props, settings)
        for child in children.get(j.name, []):
            if np.linalg.norm(child.offset) > 0:
                _add_capsule(body, np.zeros(3), child.offset)
        if j.limb.endswith("arm") and j.index == 3:
            _add_capsule(body, [0, 0, 0], [0, lay.lengths["ARM_LINK3"], 0])
        if _is_foot(j):
            _add_foot(body, j, lay, settings)
        elements[j.name] = body


def _add_actuators(
    root: ET.Element, joints: tuple[JointSpec, ...], settings: RobotSettings
) -> None:
    """Add a position servo on every hinge, its torque saturated at the motor limit."""
    actuators = ET.SubElement(root, "actuator")
    limit = settings.torque_limit_nm
    for j in joints:
        ET.SubElement(
            actuators,
            "position",
            name=j.name,
            joint=j.name,
            kp=f"{settings.kp_nm_per_rad:.9g}",
            kv=f"{settings.kv_nms_per_rad:.9g}",
            forcerange=_fmt([-limit, limit]),
        )


def _add_sensors(root: ET.Element, joints: tuple[JointSpec, ...]) -> None:
    """Add the sensors: pad and seat touch, servo torques, COM, trunk and foot poses."""
    sensors = ET.SubElement(root, "sensor")
    for foot in (j.limb.split("_")[0] for j in joints if _is_foot(j)):
        for name in PAD_NAMES:
            ET.SubElement(sensors, "touch", name=f"{foot}_{name}", site=f"{foot}_{name}_sensor")
    for j in joints:
        ET.SubElement(sensors, "actuatorfrc", name=f"{j.name}_torque", actuator=j.name)
    ET.SubElement(sensors, "touch", name="seat", site="seat_sensor")
    ET.SubElement(sensors, "subtreecom", name="com", body="trunk")
    ET.SubElement(sensors, "framequat", name="trunk_quat", objtype="xbody", objname="trunk")
    for foot in _FEET:
        sole_link = f"{foot}_leg_ankle_roll"
        ET.SubElement(
            sensors, "framepos", name=f"{foot}_foot_pos", objtype="xbody", objname=sole_link
        )
        ET.SubElement(
            sensors, "framequat", name=f"{foot}_foot_quat", objtype="xbody", objname=sole_link
        )


def build_model(
    props: MassProperties, first_row: FloatArray, settings: RobotSettings | None = None
) -> RobotModel:
    """Build the MJCF of the robot seated in the posture of a log's first row.

    Parameters
    ----------
    props : MassProperties
        From :func:`~rewardlfd.fullbody.read_mass_properties`.
    first_row : ndarray, shape (25,)
        The first row of the log to play (encoder counts): the seated posture the chair is
        built for.
    settings : RobotSettings, optional
        Servo gains, limits, sole and chair geometry.

    Returns
    -------
    RobotModel
        The MJCF and its bookkeeping; ``.compile()`` gives the ``mujoco.MjModel``.
    """
    settings = settings or RobotSettings()
    lay = _layout(props, first_row, settings)
    root = ET.Element("mujoco", model="hoap3")
    _add_options(root, settings)
    world = _add_floor(root, settings)
    seat_top = _add_chair(world, lay, settings)
    trunk = _add_trunk(world, props, lay, settings)
    _add_seat(trunk, lay, settings)
    _add_limbs(trunk, props, lay, settings)
    _add_actuators(root, lay.joints, settings)
    _add_sensors(root, lay.joints)
    lo, hi = settings.sole_x_m
    return RobotModel(
        xml=ET.tostring(root, encoding="unicode"),
        joints=lay.joints,
        pad_x=np.array([[lo] * 2 + [hi] * 2] * 2),
        initial_qpos=np.concatenate([lay.base_p, _quat(lay.base_r), lay.values]),
        trunk_up_local=lay.base_r0.T @ np.array([0.0, 0.0, 1.0]),
        mass=props.total_mass,
        settings=settings,
        seat_top_z=seat_top,
    )


def kinematic_pose(
    props: MassProperties, values: FloatArray, settings: RobotSettings | None = None
) -> tuple[FloatArray, float]:
    """Whole-body COM and trunk lean of a posture standing flat-footed, from kinematics alone.

    The COM is summed link by link from the mass properties (``Σ m_i (R_i c_i + p_i) / M``),
    independently of MuJoCo; it is the recorded kinematics a simulation is compared with.

    Parameters
    ----------
    props : MassProperties
        Mass properties.
    values : ndarray, shape (20,)
        Joint values (rad).
    settings : RobotSettings, optional
        Sole geometry (the placement puts the pads on the floor).

    Returns
    -------
    com : ndarray, shape (3,)
        Centre of mass, ankles over the origin, soles on the floor (m).
    trunk_pitch : float
        Forward lean of the trunk from the vertical (rad).
    """
    settings = settings or RobotSettings()
    joints = hoap3_tree(props.lengths)
    pads = _pads_local(joints, props.lengths, settings)
    base_r, base_p = _place(joints, props.lengths, values, pads, settings.pad_radius_m)
    poses = _forward(joints, values, base_r, base_p)
    mass, com, _ = _trunk_inertial(props)
    total = mass * (base_r @ com + base_p)
    for j in joints:
        rot, pos = poses[j.name]
        link = props.links[j.limb][j.index]
        total += link.mass * (rot @ link.com + pos)
    base_r0, _ = _upright_base(props.lengths)
    up = base_r @ base_r0.T @ np.array([0.0, 0.0, 1.0])
    return total / props.total_mass, math.atan2(up[0], up[2])
