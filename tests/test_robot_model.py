"""The full-body HOAP-3 model: mass properties at the border, the MJCF build, kinematics."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from rewardlfd.errors import InputError
from rewardlfd.fullbody import (
    RobotSettings,
    build_model,
    hoap3_tree,
    kinematic_pose,
    read_mass_properties,
)
from rewardlfd.fullbody._mass import LIMB_LINKS, REQUIRED_LENGTHS
from rewardlfd.fullbody._model import PAD_NAMES, joint_values_from_counts, servo_targets
from rewardlfd.hoap3 import ROBOT_MASS_KG, read_log

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is a dependency: pip install -e .")


def synthetic_properties() -> dict:
    """A well-formed file with made-up (not the robot's) numbers, for the error paths."""
    link = {"mass": 0.2, "com": [1.0, 2.0, 3.0], "inertia": [[50, 1, 0], [1, 60, 0], [0, 0, 70]]}
    return {
        "link_lengths_m": {name: 0.05 for name in REQUIRED_LENGTHS},
        "links": {limb: [dict(link) for _ in range(n)] for limb, n in LIMB_LINKS.items()},
        "total_mass_kg": 0.2 * sum(LIMB_LINKS.values()),
    }


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "mass_properties.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


@pytest.fixture
def props(hoap3_data: Path):
    return read_mass_properties(hoap3_data / "mass_properties.json")


@pytest.fixture
def log(hoap3_data: Path):
    return read_log(hoap3_data / "levantate.csv")


def test_synthetic_file_reads_in_si(tmp_path: Path) -> None:
    p = read_mass_properties(write(tmp_path, synthetic_properties()))
    link = p.links["right_leg"][2]
    assert link.com == pytest.approx([1e-3, 2e-3, 3e-3])  # mm → m
    assert link.inertia[1, 1] == pytest.approx(60e-6)  # kg·mm² → kg·m²
    assert p.total_mass == pytest.approx(0.2 * 24)


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["links"]["right_leg"][2].pop("inertia"), r"links\.right_leg\[2\]\.inertia"),
        (lambda d: d["links"].pop("head"), r"links\.head"),
        (lambda d: d["links"]["body"].pop(), r"links\.body.*2 links"),
        (lambda d: d["link_lengths_m"].pop("LEG_LINK4"), r"link_lengths_m\.LEG_LINK4"),
        (lambda d: d["links"]["left_arm"][0].update(mass=-1.0), r"left_arm\[0\]\.mass"),
        (lambda d: d["links"]["left_arm"][1].update(com=[1, 2]), r"left_arm\[1\]\.com"),
        (
            lambda d: d["links"]["left_leg"][0].update(inertia=[[1, 0, 0], [0, 1, 0], [0, 0, 5]]),
            r"left_leg\[0\]\.inertia.*triangle",
        ),
        (lambda d: d.update(total_mass_kg=99.0), r"total_mass_kg"),
    ],
)
def test_malformed_properties_name_the_key(tmp_path: Path, mutate, field: str) -> None:
    data = synthetic_properties()
    mutate(data)
    with pytest.raises(InputError, match=field):
        read_mass_properties(write(tmp_path, data))


def test_missing_and_invalid_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="file"):
        read_mass_properties(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(InputError, match="valid JSON"):
        read_mass_properties(bad)


def test_tree_has_the_robots_joints(tmp_path: Path) -> None:
    joints = hoap3_tree(read_mass_properties(write(tmp_path, synthetic_properties())).lengths)
    limbs = [j.limb for j in joints]
    assert limbs.count("right_leg") == limbs.count("left_leg") == 6
    assert limbs.count("right_arm") == limbs.count("left_arm") == 4
    # Log columns 3-22 (1-based) drive the 20 hinges, each exactly once.
    assert sorted(j.column for j in joints) == list(range(2, 22))


def test_model_compiles_with_the_robots_mass(props, log) -> None:
    model = build_model(props, log.raw[0])
    m = model.compile()
    assert m.nu == 20 and m.njnt == 21  # 20 servos and the floating base
    # The file's links sum to its stated 8.8024 kg; the robot's documented mass is 8.80 kg.
    assert float(np.sum(m.body_mass)) == pytest.approx(props.total_mass, rel=1e-9)
    assert float(np.sum(m.body_mass)) == pytest.approx(ROBOT_MASS_KG, abs=0.01)
    assert np.all(m.actuator_forcerange[:, 1] == model.settings.torque_limit_nm)


def test_straight_legs_hang_by_the_link_lengths(props, log) -> None:
    m = build_model(props, log.raw[0]).compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # qpos0: trunk upright, every joint at zero
    for side in ("right", "left"):
        hip = d.body(f"{side}_leg_hip_pitch").xpos
        knee = d.body(f"{side}_leg_knee_pitch").xpos
        ankle = d.body(f"{side}_leg_ankle_pitch").xpos
        # Exactly vertical links: only rounding of the frame rotations (1e-12 m) remains.
        assert hip - knee == pytest.approx([0, 0, props.lengths["LEG_LINK2"]], abs=1e-9)
        assert knee - ankle == pytest.approx([0, 0, props.lengths["LEG_LINK3"]], abs=1e-9)
    # The right leg is on the robot's right (−y, with x forward and z up).
    assert d.body("right_leg_hip_pitch").xpos[1] < 0 < d.body("left_leg_hip_pitch").xpos[1]


def test_standing_com_matches_the_mass_properties(props, log) -> None:
    """MuJoCo's COM of the last row's posture equals the link-by-link sum of the file."""
    model = build_model(props, log.raw[-1])
    m = model.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = model.initial_qpos
    mujoco.mj_forward(m, d)
    values = servo_targets(model.joints, log.raw[-1], model.settings)
    com, pitch = kinematic_pose(props, values)
    # Two independent summations of the same data agree to floating-point rounding.
    assert d.subtree_com[1] == pytest.approx(com, abs=1e-9)
    # Standing: COM over the soles, at the HOAP-3's hip-height scale, trunk near upright.
    lo, hi = model.settings.sole_x_m
    assert lo < com[0] < hi
    assert 0.25 < com[2] < 0.35
    assert abs(np.degrees(pitch)) < 5.0


def test_seated_on_the_chair_with_flat_feet(props, log) -> None:
    model = build_model(props, log.raw[0])
    m = model.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = model.initial_qpos
    mujoco.mj_forward(m, d)
    values = servo_targets(model.joints, log.raw[0], model.settings)
    raw = joint_values_from_counts(model.joints, log.raw[0])
    # Flat soles: hip and ankle roll zeroed (the recording holds them at 0.2° and −1.6°).
    rolls = [k for k, j in enumerate(model.joints) if j.limb.endswith("leg") and j.index in (1, 5)]
    assert np.all(values[rolls] == 0.0) and np.any(raw[rolls] != 0.0)
    others = [k for k in range(len(values)) if k not in rolls]
    assert d.qpos[7:] == pytest.approx(values) and values[others] == pytest.approx(raw[others])
    pads = [m.geom(f"{f}_{p}").id for f in ("right", "left") for p in PAD_NAMES]
    # Every pad centre one radius above the floor: all eight touch.
    heights = d.geom_xpos[pads, 2] - model.settings.pad_radius_m
    assert np.all(np.abs(heights) < 1e-9)
    # The chair's top meets the buttocks (no gap, no overlap) ...
    gap = mujoco.mj_geomDistance(
        m, d, m.geom("seat_contact").id, m.geom("chair").id, 0.01, np.zeros(6)
    )
    assert abs(gap) < 1e-6
    assert 0.05 < model.seat_top_z < 0.25
    # ... behind its front edge, which the thighs clear by the documented clearance; the
    # chair overlaps neither thighs nor feet.
    chair = model.chair
    assert chair is not None
    assert chair.edge_distance_m > 0.01
    assert chair.front_x == pytest.approx(
        chair.thigh_cross_x - model.settings.seat_edge_clearance_m
    )
    for name in ("right_thigh", "left_thigh", *(mujoco.mj_id2name(m, 5, g) for g in pads)):
        distance = mujoco.mj_geomDistance(
            m, d, m.geom(name).id, m.geom("chair").id, 0.05, np.zeros(6)
        )
        assert distance > 0.0, name
    # Seated, the COM is further back than standing up (the hips behind the ankles).
    seated = kinematic_pose(props, values)[0][0]
    standing = kinematic_pose(props, joint_values_from_counts(model.joints, log.raw[-1]))[0][0]
    assert seated < standing - 0.01


def test_trunk_carries_body_and_head_in_their_own_frames(props, log) -> None:
    """Body links 1-2 and head links 1-2 combined: mass, COM and inertia of the trunk body."""
    from rewardlfd.fullbody._model import _trunk_inertial
    from rewardlfd.fullbody._tree import trunk_link_frames

    mass, com, inertia = _trunk_inertial(props)
    parts = [link for limb in ("body", "head") for link in props.links[limb]]
    assert mass == pytest.approx(sum(link.mass for link in parts))
    lengths = props.lengths
    # Trunk frame: x forward, y up, origin on the waist joint; the hips and shoulders lie
    # WAIST_LINK2 = BODY_LINK2 behind it. The chest's COM (manual: 49.5 mm behind the waist
    # joint) puts the upper body's COM within 2 cm of the hip–shoulder line, between the hips
    # and the shoulders.
    assert abs(com[0] + lengths["BODY_LINK2"]) < 0.02
    assert -lengths["WAIST_LINK1"] < com[1] < lengths["BODY_LINK1"]
    # Head link 2 sits HEAD_LINK1 above the neck: the head raises the COM above the chest's.
    chest_up = props.links["body"][0].com[2]
    assert com[1] > chest_up
    # Parallel axes: the combination is stiffer than its parts about their own COMs.
    frames = trunk_link_frames(lengths)
    own = sum(
        np.trace(frames[f"{limb}[{i}]"][0] @ link.inertia @ frames[f"{limb}[{i}]"][0].T)
        for limb in ("body", "head")
        for i, link in enumerate(props.links[limb])
    )
    assert np.trace(inertia) > own
    assert np.all(np.linalg.eigvalsh(inertia) > 0)
    m = build_model(props, log.raw[0]).compile()
    assert m.body("trunk").mass[0] == pytest.approx(mass)


# SHA-256 of ``build_model(props, log.raw[0]).xml`` (UTF-8) for the default settings, with
# ``props`` and ``log`` read from the shared ``mass_properties.json`` and ``levantate.csv``:
# the model with the seat plate placed from the seated posture, buttock and thigh collision,
# flat soles and the friction model of impratio 10 with no-slip iterations. Numbers are
# written to 9 significant digits, so another NumPy or BLAS could in principle move a last
# digit: if only this assertion fails, compare the XML before suspecting the build.
DEFAULT_SEATED_XML_SHA256 = "4fd5b01be57dbe4d652c01a04637fa8cf817a3516376b501133886a65141592b"


def test_default_mjcf_is_unchanged(props, log) -> None:
    xml = build_model(props, log.raw[0]).xml
    assert hashlib.sha256(xml.encode()).hexdigest() == DEFAULT_SEATED_XML_SHA256


@pytest.mark.parametrize(
    "settings",
    [
        RobotSettings(),
        RobotSettings(kp_nm_per_rad=60.0, kv_nms_per_rad=0.0, armature_kgm2=0.0, friction=0.7),
        RobotSettings(sole_x_m=(-0.03, 0.07), pad_radius_m=0.003, seat_depth_m=0.12),
    ],
)
@pytest.mark.parametrize("row", [0, -1])
def test_mjcf_parts_are_all_there(hoap3_data: Path, props, log, settings, row: int) -> None:
    """Names and counts of bodies, joints, servos and sensors; the file's mass; it compiles."""
    model = build_model(props, log.raw[row], settings)
    m = model.compile()
    names = [j.name for j in model.joints]
    assert len(names) == len(set(names)) == 20

    def named(kind: str, n: int) -> list[str]:
        return [mujoco.mj_id2name(m, kind, i) for i in range(n)]

    assert named(mujoco.mjtObj.mjOBJ_BODY, m.nbody) == ["world", "trunk", *names]
    assert named(mujoco.mjtObj.mjOBJ_JOINT, m.njnt) == ["root", *names]
    assert named(mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu) == names
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in m.actuator_trnid[:, 0]] == (
        names
    )
    feet = ("right", "left")
    pads = [f"{f}_{p}" for f in feet for p in PAD_NAMES]
    assert named(mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor) == [
        *pads,
        *(f"{n}_torque" for n in names),
        "seat",
        "right_grf",
        "left_grf",
        "com",
        "trunk_quat",
        *(f"{f}_foot_{what}" for f in feet for what in ("pos", "quat")),
    ]
    geoms = [g for g in named(mujoco.mjtObj.mjOBJ_GEOM, m.ngeom) if g]
    contacts = ["floor", "chair", "seat_contact", "right_thigh", "left_thigh", *pads]
    assert sorted(geoms) == sorted(contacts)
    # Nothing else collides: the floor, the chair, buttocks, thighs and the pads.
    touching = {
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in np.flatnonzero(m.geom_contype)
    }
    assert touching == set(contacts)
    # The bodies carry exactly the links of the file, mass by mass.
    data = json.loads((hoap3_data / "mass_properties.json").read_text(encoding="utf-8"))
    file_mass = sum(link["mass"] for links in data["links"].values() for link in links)
    assert float(np.sum(m.body_mass)) == pytest.approx(file_mass, rel=1e-12)
    assert model.mass == pytest.approx(file_mass, rel=1e-12)
    assert m.opt.timestep == settings.timestep_s
    assert np.all(m.actuator_gainprm[:, 0] == settings.kp_nm_per_rad)
    d = mujoco.MjData(m)
    d.qpos[:] = model.initial_qpos
    mujoco.mj_forward(m, d)
    assert np.all(np.isfinite(d.sensordata))


def test_settings_refuse_nonsense() -> None:
    with pytest.raises(ValueError, match="kp_nm_per_rad"):
        RobotSettings(kp_nm_per_rad=0.0)
    with pytest.raises(ValueError, match="sole_x_m"):
        RobotSettings(sole_x_m=(0.01, 0.05))
