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

from rewardlfd.fullbody._gl import import_mujoco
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
    "ChairPlacement",
    "RobotModel",
    "RobotSettings",
    "build_model",
    "buttock_heights",
    "joint_values_from_counts",
    "kinematic_pose",
    "seated_values",
    "servo_targets",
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
        Depth of the chair's seat plate behind its front edge (m).
    impratio : float
        Ratio of frictional to normal constraint impedance (MuJoCo ``impratio``). At 1 the
        friction constraint is as soft as the contact and a standing robot creeps under a
        horizontal push well inside its friction cone; at 10 it holds (the push test of
        :func:`rewardlfd.fullbody.push_test`).
    noslip_iterations : int
        Iterations of MuJoCo's no-slip post-solver (0: off), which removes the remaining
        creep of the soft friction constraint.
    seat_edge_clearance_m : float
        Horizontal clearance between the chair's front edge and the point where the thighs'
        undersides come down to the seat's height in the recorded seated posture (m): the
        thighs overhang the edge by this much and never rest on it, the buttocks rest on the
        plate behind it.
    chair_offset_m : float
        Chair height above the one fitted to the seated posture (m): an uncertain chair. A
        higher chair starts the robot raised by as much (it settles onto the chair, its feet
        then hang until the plan brings them down); a lower one lets it settle down onto it.
    settle_s : float
        The robot holds the log's first row under its servos on the chair this long before the
        log's clock starts (s): every run starts from the settled seated statics, not a drop.
    flat_soles : bool
        Hold hip and ankle roll at zero. The recording holds them constant at a small offset
        (0.2° hip, −1.6° ankle) that rolls each sole by ~1.8° and lifts its inner pads off the
        floor in this rigid-sole model; zero roll keeps every pad on the floor.
    trunk_com_back_m : float
        The chest link's frame placed this far behind the waist joint (m). The manual's COM
        of body link 1 is read in a frame on the waist joint (0) or, as in the author's static
        model, one ``BODY_LINK2`` (35 mm) further back; the two readings move the whole-body
        COM by ~13 mm.
    thigh_radius_m : float
        Radius of the thighs' collision capsules (m).
    buttock_radius_m : float
        Radius of the buttocks' collision capsule across the pelvis (m).
    leg_pitch_offsets_rad : tuple of 6 float
        Offset of each leg pitch joint from its encoder (rad), right hip, knee, ankle, then
        left: the joint turns to the commanded value plus this.
    seat_stiffness_n_per_m : float
        0: a rigid seat (MuJoCo's default contact). Positive: a cushioned seat of this
        stiffness (N/m, critically damped for the robot's mass), whose top is where the
        buttocks leave it; a higher chair then compresses the cushion in the seated posture
        instead of lifting the robot off its feet.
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
    impratio: float = 10.0
    noslip_iterations: int = 3
    seat_edge_clearance_m: float = 0.01
    chair_offset_m: float = 0.0
    settle_s: float = 0.5
    flat_soles: bool = True
    trunk_com_back_m: float = 0.0
    thigh_radius_m: float = 0.018
    buttock_radius_m: float = 0.02
    leg_pitch_offsets_rad: tuple[float, ...] = (0.0,) * 6
    seat_stiffness_n_per_m: float = 0.0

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
        for name, value in (
            ("impratio", self.impratio),
            ("thigh_radius_m", self.thigh_radius_m),
            ("buttock_radius_m", self.buttock_radius_m),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"RobotSettings.{name} must be positive, got {value}")
        for name, value in (
            ("seat_edge_clearance_m", self.seat_edge_clearance_m),
            ("settle_s", self.settle_s),
            ("noslip_iterations", float(self.noslip_iterations)),
            ("trunk_com_back_m", self.trunk_com_back_m),
            ("seat_stiffness_n_per_m", self.seat_stiffness_n_per_m),
        ):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"RobotSettings.{name} must be >= 0, got {value}")
        if not math.isfinite(self.chair_offset_m) or abs(self.chair_offset_m) > 0.05:
            raise ValueError(
                f"RobotSettings.chair_offset_m must be within ±0.05 m, got {self.chair_offset_m}"
            )
        if len(self.leg_pitch_offsets_rad) != 6 or not all(
            math.isfinite(v) for v in self.leg_pitch_offsets_rad
        ):
            raise ValueError(
                "RobotSettings.leg_pitch_offsets_rad must be 6 finite numbers, got "
                f"{self.leg_pitch_offsets_rad}"
            )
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
    chair : ChairPlacement, optional
        The chair's placement under the seated posture.
    """

    xml: str
    joints: tuple[JointSpec, ...]
    pad_x: FloatArray
    initial_qpos: FloatArray
    trunk_up_local: FloatArray
    mass: float
    settings: RobotSettings
    seat_top_z: float
    chair: ChairPlacement | None = None

    def compile(self) -> Any:
        """Compile the MJCF.

        Returns
        -------
        mujoco.MjModel
            The model.
        """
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


# Leg link indices of the roll and pitch joints (hip roll, ankle roll; hip, knee, ankle pitch).
_ROLLS = (1, 5)
_PITCHES = (2, 3, 4)


def servo_targets(
    joints: tuple[JointSpec, ...], counts: NDArray[Any], settings: RobotSettings
) -> FloatArray:
    """Joint values the servos are driven to from log rows: flat soles and joint offsets applied.

    Parameters
    ----------
    joints : tuple of JointSpec
        The hinges.
    counts : ndarray, shape (..., 25)
        Log rows (encoder counts).
    settings : RobotSettings
        ``flat_soles`` zeroes hip and ankle roll; ``leg_pitch_offsets_rad`` are added to the
        leg pitch joints (right hip, knee, ankle, then left).

    Returns
    -------
    ndarray, shape (..., len(joints))
        rad.
    """
    values = joint_values_from_counts(joints, counts).copy()
    offsets = iter(settings.leg_pitch_offsets_rad)
    for limb in ("right_leg", "left_leg"):
        for k, j in enumerate(joints):
            if j.limb != limb:
                continue
            if settings.flat_soles and j.index in _ROLLS:
                values[..., k] = 0.0
            if j.index in _PITCHES:
                values[..., k] += next(offsets)
    return values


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


def _trunk_inertial(
    props: MassProperties, chest_back_m: float = 0.0
) -> tuple[float, FloatArray, FloatArray]:
    """Mass, COM and inertia about the COM of everything the trunk carries (trunk frame).

    Body links 1-2 and head links 1-2, each placed in its own frame
    (:func:`~rewardlfd.fullbody._tree.trunk_link_frames`) and combined with the parallel-axis
    theorem; ``chest_back_m`` moves the chest's (body link 1) frame that far back
    (:attr:`RobotSettings.trunk_com_back_m`).
    """
    frames = dict(trunk_link_frames(props.lengths))
    rot, origin = frames["body[0]"]
    frames["body[0]"] = (rot, origin - np.array([chest_back_m, 0.0, 0.0]))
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
_SEAT_OFFSET = np.array([-0.015, 0.0, -0.030])
_SEAT_HALF_WIDTH = 0.035
_CHAIR_THICKNESS = 0.02
_CHAIR_HALF_WIDTH = 0.1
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
    mass: float = 0.0

    @property
    def seated(self) -> dict[str, tuple[FloatArray, FloatArray]]:
        """World pose of the trunk and every link in the seated placement."""
        return _forward(self.joints, self.values, self.base_r, self.base_p)

    @property
    def seat_axes(self) -> FloatArray:
        """The world's axes in trunk coordinates (as columns), upright."""
        return self.base_r0.T


def _layout(props: MassProperties, first_row: FloatArray, settings: RobotSettings) -> _Layout:
    """Lay out the upright zero posture and the seated posture of the first row."""
    lengths = props.lengths
    joints = hoap3_tree(lengths)
    values = servo_targets(joints, np.asarray(first_row, dtype=float), settings)
    pads = _pads_local(joints, lengths, settings)
    base_r0, base_p0 = _upright_base(lengths)
    upright = _forward(joints, np.zeros(len(joints)), base_r0, base_p0)
    hips = np.mean([upright[f"{f}_leg_hip_pitch"][1] for f in _FEET], axis=0)
    # The buttocks' capsule axis, its lowest point on the seat offset below the hips.
    axis = hips + _SEAT_OFFSET + np.array([0.0, 0.0, settings.buttock_radius_m])
    seat_local = base_r0.T @ (axis - base_p0)
    base_r, base_p = _place(joints, lengths, values, pads, settings.pad_radius_m)
    return _Layout(
        joints,
        lengths,
        values,
        pads,
        base_r0,
        base_p0,
        upright,
        base_r,
        base_p,
        hips,
        seat_local,
        props.total_mass,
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
        impratio=f"{settings.impratio:.9g}",
        noslip_iterations=str(int(settings.noslip_iterations)),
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


@dataclass(frozen=True)
class ChairPlacement:
    """Where the chair goes, from the recorded seated posture (world frame, m).

    Parameters
    ----------
    top_z : float
        Seat height: the buttocks' lowest point in the seated posture, plus
        :attr:`RobotSettings.chair_offset_m`.
    front_x : float
        The seat's front edge: :attr:`RobotSettings.seat_edge_clearance_m` behind the point
        where the thighs' undersides come down to the seat's height.
    buttock_x : float
        Where the buttocks rest on the seat (their lowest point).
    thigh_cross_x : float
        Where the thighs' undersides reach the seat's height.
    """

    top_z: float
    front_x: float
    buttock_x: float
    thigh_cross_x: float

    @property
    def edge_distance_m(self) -> float:
        """How far behind the front edge the buttocks rest (m)."""
        return self.front_x - self.buttock_x


def _chair_placement(lay: _Layout, settings: RobotSettings) -> ChairPlacement:
    """Place the chair under the recorded seated posture (:class:`ChairPlacement`)."""
    seated = lay.seated
    r_trunk, p_trunk = seated["trunk"]
    centre = r_trunk @ lay.seat_local + p_trunk
    top = float(centre[2] - settings.buttock_radius_m)
    cross = []
    for foot in _FEET:
        hip = seated[f"{foot}_leg_hip_pitch"][1]
        knee = seated[f"{foot}_leg_knee_pitch"][1]
        # The underside of the thigh capsule, sphere by sphere along its axis.
        s = np.linspace(0.0, 1.0, 201)
        points = hip[None] + s[:, None] * (knee - hip)[None]
        under = points[:, 2] - settings.thigh_radius_m
        above = under >= top
        # Forward along the thigh until its underside comes down to the seat.
        k = int(np.argmin(above)) if not above.all() else len(s) - 1
        cross.append(float(points[max(k - 1, 0), 0]) if above[0] else float(hip[0]))
    thigh_cross = min(cross)
    return ChairPlacement(
        top_z=top + settings.chair_offset_m,
        front_x=thigh_cross - settings.seat_edge_clearance_m,
        buttock_x=float(centre[0]),
        thigh_cross_x=thigh_cross,
    )


def _add_chair(world: ET.Element, lay: _Layout, settings: RobotSettings) -> ChairPlacement:
    """Add the chair: a seat plate on a rear support, placed by :func:`_chair_placement`."""
    place = _chair_placement(lay, settings)
    half = np.array([settings.seat_depth_m / 2, _CHAIR_HALF_WIDTH, _CHAIR_THICKNESS / 2])
    y = float(lay.seated["trunk"][1][1])
    attrs: dict[str, str] = {}
    k = settings.seat_stiffness_n_per_m
    if k > 0:
        # Direct stiffness and damping (MuJoCo's negative solref), critically damped for
        # the robot's mass resting on the seat.
        attrs["solref"] = _fmt([-k, -2.0 * math.sqrt(k * lay.mass)])
        attrs["solimp"] = "0.99 0.99 0.001"
    attrs.update(
        name="chair",
        type="box",
        size=_fmt(half),
        pos=_fmt([place.front_x - half[0], y, place.top_z - half[2]]),
        contype="2",
        conaffinity="2",
        friction=_friction(settings),
        rgba=".55 .35 .2 1",
    )
    ET.SubElement(world, "geom", attrs)
    # The support, at the back of the plate (behind the feet); drawn, not colliding.
    leg_half = np.array([0.01, _CHAIR_HALF_WIDTH, (place.top_z - _CHAIR_THICKNESS) / 2])
    ET.SubElement(
        world,
        "geom",
        type="box",
        size=_fmt(leg_half),
        pos=_fmt([place.front_x - settings.seat_depth_m + leg_half[0], y, leg_half[2]]),
        contype="0",
        conaffinity="0",
        rgba=".55 .35 .2 1",
    )
    return place


def _add_trunk(
    world: ET.Element, props: MassProperties, lay: _Layout, settings: RobotSettings
) -> ET.Element:
    """Add the floating trunk with the inertia it carries and its torso and head shapes."""
    trunk = ET.SubElement(
        world, "body", name="trunk", pos=_fmt(lay.base_p0), quat=_fmt(_quat(lay.base_r0))
    )
    ET.SubElement(trunk, "freejoint", name="root")
    _inertial(trunk, *_trunk_inertial(props, settings.trunk_com_back_m))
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
    """Add the buttocks: a capsule across the pelvis under the hips, resting on the seat."""
    lateral = lay.seat_axes[:, 1] * _SEAT_HALF_WIDTH
    ET.SubElement(
        trunk,
        "geom",
        name="seat_contact",
        type="capsule",
        size=f"{settings.buttock_radius_m:.9g}",
        fromto=_fmt(np.concatenate([lay.seat_local - lateral, lay.seat_local + lateral])),
        contype="2",
        conaffinity="0",
        friction=_friction(settings),
        rgba=".3 .3 .3 1",
    )


def _add_thigh(body: ET.Element, knee: FloatArray, side: str, settings: RobotSettings) -> None:
    """Add a thigh's collision capsule, hip to knee, which rests on the chair if it comes down."""
    ET.SubElement(
        body,
        "geom",
        name=f"{side}_thigh",
        type="capsule",
        size=f"{settings.thigh_radius_m:.9g}",
        fromto=_fmt(np.concatenate([np.zeros(3), knee])),
        contype="2",
        conaffinity="0",
        friction=_friction(settings),
        rgba=".6 .6 .7 1",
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
        if j.limb.endswith("leg") and j.index == 2:
            (knee,) = children[j.name]
            _add_thigh(body, knee.offset, j.limb.split("_")[0], settings)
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
    # Net force of the chair on the robot and of the floor on each foot, world axes (N).
    ET.SubElement(
        sensors,
        "contact",
        name="seat",
        subtree1="trunk",
        geom2="chair",
        data="force",
        reduce="netforce",
    )
    for foot in _FEET:
        ET.SubElement(
            sensors,
            "contact",
            name=f"{foot}_grf",
            body1=f"{foot}_leg_ankle_roll",
            geom2="floor",
            data="force",
            reduce="netforce",
        )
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
    chair = _add_chair(world, lay, settings)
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
        initial_qpos=np.concatenate(
            [
                lay.base_p
                + np.array(
                    [
                        0.0,
                        0.0,
                        max(settings.chair_offset_m, 0.0)
                        if settings.seat_stiffness_n_per_m == 0
                        else 0.0,
                    ]
                ),
                _quat(lay.base_r),
                lay.values,
            ]
        ),
        trunk_up_local=lay.base_r0.T @ np.array([0.0, 0.0, 1.0]),
        mass=props.total_mass,
        settings=settings,
        seat_top_z=chair.top_z,
        chair=chair,
    )


def buttock_heights(
    props: MassProperties, counts: NDArray[Any], settings: RobotSettings | None = None
) -> FloatArray:
    """Height of the buttocks' lowest point along a log, soles flat on the floor (m).

    From kinematics alone (the placement of :func:`build_model` row by row): while the robot
    sits, a rise of this height is the hips lifting the buttocks off a rigid seat.

    Parameters
    ----------
    props : MassProperties
        Mass properties (link lengths).
    counts : ndarray, shape (n, 25)
        Log rows (encoder counts).
    settings : RobotSettings, optional
        Sole geometry, flat soles, buttock radius.

    Returns
    -------
    ndarray, shape (n,)
        Heights above the floor (m).
    """
    settings = settings or RobotSettings()
    rows = np.atleast_2d(np.asarray(counts, dtype=float))
    lay = _layout(props, rows[0], settings)
    out = np.empty(len(rows))
    for k, row in enumerate(rows):
        values = servo_targets(lay.joints, row, settings)
        base_r, base_p = _place(lay.joints, lay.lengths, values, lay.pads, settings.pad_radius_m)
        out[k] = (base_r @ lay.seat_local + base_p)[2] - settings.buttock_radius_m
    return out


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
    mass, com, _ = _trunk_inertial(props, settings.trunk_com_back_m)
    total = mass * (base_r @ com + base_p)
    for j in joints:
        rot, pos = poses[j.name]
        link = props.links[j.limb][j.index]
        total += link.mass * (rot @ link.com + pos)
    base_r0, _ = _upright_base(props.lengths)
    up = base_r @ base_r0.T @ np.array([0.0, 0.0, 1.0])
    return total / props.total_mass, math.atan2(up[0], up[2])
