"""The HOAP-3 kinematic tree: 6 joints per leg, 4 per arm, all hinges about their frame's z.

The tree follows the robot's manual as the first author's public dynamics model describes it
(``miguelgfierro/hoap3_dynamics``): each link frame is the link's DH frame, reached from its
parent by a translation ``r`` (parent coordinates) and a coordinate rotation ``E`` (parent to
child), and the joint turns the child about its local z. Mass properties of
``mass_properties.json`` are given in exactly these frames, so they are used untouched.

The tree's own world has z up, x to the robot's left and −y forward; :data:`WORLD_FROM_TREE`
turns it into this project's frame (x forward, y left, z up; SPEC §1).

Joint values are ``sign × counts / 209`` degrees of the log column that drives the joint; the
signs are those of the author's model, and they make the left leg's pitch joints equal to the
right leg's on every row of the recording (the log mirrors them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LEG_JOINTS",
    "LEG_RANGES_DEG",
    "WORLD_FROM_TREE",
    "JointSpec",
    "coordinate_rotation",
    "hoap3_tree",
    "trunk_frame",
    "trunk_link_frames",
]

FloatArray = NDArray[np.float64]

LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee_pitch", "ankle_pitch", "ankle_roll")
"""Leg joints 1-6 in the order of the log's columns."""

LEG_RANGES_DEG: tuple[tuple[float, float], ...] = (
    (-91.0, 31.0),
    (-31.0, 21.0),
    (-71.0, 82.0),
    (-1.0, 130.0),
    (-61.0, 61.0),
    (-25.0, 25.0),
)
"""Ranges of right-leg joints 1-6 in encoder degrees (log signs), README of the recordings; the
left leg's are mirrored (its counts are the negative of the right's)."""

WORLD_FROM_TREE: FloatArray = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
"""Rotation from the tree's world (x left, −y forward, z up) to the project's (x forward)."""

# 0-based log columns of the first joint of each limb (README of the recordings).
_RIGHT_LEG_COL, _RIGHT_ARM_COL, _LEFT_LEG_COL, _LEFT_ARM_COL = 2, 8, 12, 18
# Joint signs of the author's model, limb by limb in log order.
_SIGNS = {
    "right_leg": (1, 1, -1, 1, 1, -1),
    "right_arm": (1, 1, -1, -1),
    "left_leg": (1, 1, 1, -1, -1, -1),
    "left_arm": (-1, 1, -1, 1),
}


def coordinate_rotation(axis: str, angle: float) -> FloatArray:
    """Coordinate transform of a frame turned by ``angle`` about ``axis`` (parent → child).

    Parameters
    ----------
    axis : {"x", "y", "z"}
        The axis.
    angle : float
        rad.

    Returns
    -------
    ndarray, shape (3, 3)
        ``E`` with ``v_child = E @ v_parent`` (the transpose of the active rotation).
    """
    c, s = math.cos(angle), math.sin(angle)
    if axis == "x":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
    if axis == "y":
        return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    if axis == "z":
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")


def _rot(*turns: tuple[str, float]) -> FloatArray:
    out = np.eye(3)
    for axis, angle in turns:
        out = out @ coordinate_rotation(axis, angle)
    return out


@dataclass(frozen=True)
class JointSpec:
    """One hinge of the tree and the link it moves.

    Parameters
    ----------
    name : str
        ``<limb>_<joint>``, e.g. ``right_leg_knee_pitch``.
    limb : str
        ``right_leg``, ``left_leg``, ``right_arm`` or ``left_arm``.
    index : int
        Link index within the limb (0-based; the mass properties' list index).
    parent : str or None
        Name of the parent joint's link; ``None`` for the trunk.
    rotation : ndarray, shape (3, 3)
        ``E``: parent → child coordinates.
    offset : ndarray, shape (3,)
        ``r``: child origin in parent coordinates (m).
    column : int
        0-based column of the log that drives it.
    sign : int
        Joint value = ``sign × counts`` (in degrees after /209).
    range_deg : (float, float) or None
        Encoder range in degrees of the log's own signs, when the README gives one.
    """

    name: str
    limb: str
    index: int
    parent: str | None
    rotation: FloatArray
    offset: FloatArray
    column: int
    sign: int
    range_deg: tuple[float, float] | None

    @property
    def range_rad(self) -> tuple[float, float] | None:
        """Range of the model's joint value (rad), or ``None`` when unknown."""
        if self.range_deg is None:
            return None
        ends = sorted(self.sign * math.radians(v) for v in self.range_deg)
        return (ends[0], ends[1])


def trunk_frame(lengths: dict[str, float]) -> tuple[FloatArray, FloatArray]:
    """Return the trunk (waist) frame in the tree's world.

    Parameters
    ----------
    lengths : dict of str to float
        ``link_lengths_m`` (m).

    Returns
    -------
    E : ndarray, shape (3, 3)
        World → trunk coordinates.
    r : ndarray, shape (3,)
        Trunk origin in the world (m).
    """
    return _rot(("z", -math.pi / 2), ("y", -math.pi / 2)), np.array(
        [0.0, -lengths["BODY_LINK2"], 0.0]
    )


def trunk_link_frames(lengths: dict[str, float]) -> dict[str, tuple[FloatArray, FloatArray]]:
    """Frames of the links the trunk carries rigidly, in the trunk (waist joint) frame.

    The trunk frame is the waist joint's: origin on the waist pitch axis, x forward, y up,
    z to the robot's right; the hips lie ``WAIST_LINK2`` behind and ``WAIST_LINK1`` below it,
    the shoulders ``BODY_LINK2`` behind and ``BODY_LINK1`` above it (the tree above). The
    manual gives each of these links' COM and inertia in its own frame:

    * body link 1 (chest) in the chest's axes (x forward, y left, z up) with its origin on the
      waist joint — the body mesh of the robot's CAD description has its origin there, and
      the waist frame is the joint's, so no further shift applies;
    * body link 2 in the waist joint's frame itself;
    * head link 1 (pan) in the chest's axes at the neck, midway between the shoulders;
    * head link 2 (tilt) in the waist joint's axes (z along the tilt axis), ``HEAD_LINK1``
      above and ``HEAD_LINK2`` in front of the neck.

    The waist and head joints are held at zero (the log holds them within 2°).

    Parameters
    ----------
    lengths : dict of str to float
        ``link_lengths_m`` (m).

    Returns
    -------
    dict of str to (ndarray, ndarray)
        ``"body[0]"``, ``"body[1]"``, ``"head[0]"``, ``"head[1]"``: the rotation taking the
        link's coordinates to the trunk's (shape (3, 3)) and the link frame's origin in the
        trunk frame (m).
    """
    chest_axes = coordinate_rotation("x", -math.pi / 2).T  # chest (z up) → trunk (y up)
    neck = np.array([-lengths["BODY_LINK2"], lengths["BODY_LINK1"], 0.0])
    tilt = neck + np.array([lengths["HEAD_LINK2"], lengths["HEAD_LINK1"], 0.0])
    return {
        "body[0]": (chest_axes, np.zeros(3)),
        "body[1]": (np.eye(3), np.zeros(3)),
        "head[0]": (chest_axes, neck),
        "head[1]": (np.eye(3), tilt),
    }


def hoap3_tree(lengths: dict[str, float]) -> tuple[JointSpec, ...]:
    """Every actuated hinge of the HOAP-3, limb by limb from the trunk outwards.

    Parameters
    ----------
    lengths : dict of str to float
        ``link_lengths_m`` of ``mass_properties.json`` (m).

    Returns
    -------
    tuple of JointSpec
        Right leg, left leg (6 each), right arm, left arm (4 each).
    """
    half_pi = math.pi / 2
    zero = np.zeros(3)
    specs: list[JointSpec] = []
    for side, lateral in (("right", 1.0), ("left", -1.0)):
        limb = f"{side}_leg"
        chain: tuple[tuple[FloatArray, FloatArray], ...] = (
            (
                _rot(("y", half_pi), ("z", half_pi)),
                np.array(
                    [
                        -lengths["WAIST_LINK2"],
                        -lengths["WAIST_LINK1"],
                        lateral * lengths["LEG_LINK1"],
                    ]
                ),
            ),
            (_rot(("z", half_pi), ("x", half_pi)), zero),
            (_rot(("x", half_pi)), zero),
            (np.eye(3), np.array([-lengths["LEG_LINK2"], 0.0, 0.0])),
            (np.eye(3), np.array([-lengths["LEG_LINK3"], 0.0, 0.0])),
            (_rot(("x", -half_pi)), zero),
        )
        first = _RIGHT_LEG_COL if side == "right" else _LEFT_LEG_COL
        for i, (rot, off) in enumerate(chain):
            lo, hi = LEG_RANGES_DEG[i]
            specs.append(
                JointSpec(
                    name=f"{limb}_{LEG_JOINTS[i]}",
                    limb=limb,
                    index=i,
                    parent=None if i == 0 else specs[-1].name,
                    rotation=rot,
                    offset=off,
                    column=first + i,
                    sign=_SIGNS[limb][i],
                    range_deg=(lo, hi) if side == "right" else (-hi, -lo),
                )
            )
    for side, lateral in (("right", 1.0), ("left", -1.0)):
        limb = f"{side}_arm"
        arm_chain = (
            (
                _rot(("x", math.pi)),
                np.array(
                    [-lengths["BODY_LINK2"], lengths["BODY_LINK1"], lateral * lengths["ARM_LINK1"]]
                ),
            ),
            (_rot(("z", half_pi), ("x", half_pi)), zero),
            (_rot(("x", half_pi), ("y", -half_pi)), zero),
            (_rot(("x", half_pi)), np.array([0.0, 0.0, lengths["ARM_LINK2"]])),
        )
        first = _RIGHT_ARM_COL if side == "right" else _LEFT_ARM_COL
        for i, (rot, off) in enumerate(arm_chain):
            specs.append(
                JointSpec(
                    name=f"{limb}_{i + 1}",
                    limb=limb,
                    index=i,
                    parent=None if i == 0 else specs[-1].name,
                    rotation=rot,
                    offset=off,
                    column=first + i,
                    sign=_SIGNS[limb][i],
                    range_deg=None,
                )
            )
    return tuple(specs)
