"""``rewardlfd run --robot``: the whole method for a robot given as an MJCF plus a map."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rewardlfd import fullbody
from rewardlfd.app.config import OutputConfig, load_config
from rewardlfd.app.robot import hoap3_reduction, human_travel, run_robot, seating_limits
from rewardlfd.app.run import _robot_fullbody_join, _robot_fullbody_part, _shares
from rewardlfd.app.transfer import format_transfer, read_transfer_row
from rewardlfd.cli import main
from rewardlfd.errors import InputError
from rewardlfd.hoap3 import read_log
from rewardlfd.human import human_behaviour_from_folder
from rewardlfd.mocap import generate_dataset, load_demonstrations
from rewardlfd.optimise import HumanTemplate, imitate, synthetic_template
from rewardlfd.util.paths import hoap3_file

mujoco = pytest.importorskip("mujoco", reason="the robots need the 'fullbody' extra (mujoco)")

from rewardlfd import robots  # noqa: E402 - after the skip: the package needs mujoco on use

pytestmark = pytest.mark.slow  # whole runs of the pipeline

# The imitation keeps the default search: the seated posture is the closest one from which it
# finds a rise within the limits, and a shortened search finds none.
REDUCED = """
seed = 3
[rtpm]
n_permutations = 60
sensitivity_states = [35]
sensitivity_steps = [100]
sensitivity_permutations = 30
[engine]
study_pairs = 2
n_permutations = 60
[fullbody]
variants = 1
[output]
animation = false
"""


def _op3_folder() -> Path:
    try:
        return robots.find_robots_dir()
    except Exception as exc:  # the folder is configurable; without it there is nothing to run
        pytest.skip(f"the robots folder is not present ({exc})")


@pytest.fixture(scope="module")
def op3_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = _op3_folder()
    if not (folder / "robotis_op3" / "op3.xml").is_file():
        pytest.skip(f"the OP3 model is not in {folder / 'robotis_op3'}")
    root = tmp_path_factory.mktemp("op3")
    data = generate_dataset(root / "demos", seed=0, n_trials=3)
    config = root / "reduced.toml"
    config.write_text(REDUCED + f'[robot]\nrobots_dir = "{folder}"\n', encoding="utf-8")
    out = root / "out"
    argv = ["run", "--config", str(config), "--data", str(data), "--out", str(out), "--quiet"]
    assert main([*argv, "--robot", "op3"]) == 0
    return {"root": root, "data": data, "out": out, "folder": folder}


def test_the_op3_run_plans_for_the_op3_and_says_so(op3_run: dict[str, Path]) -> None:
    summary = json.loads((op3_run["out"] / "summary.json").read_text())
    robot = summary["robot"]
    assert robot["name"] == "op3"
    assert robot["mjcf"].endswith("op3.xml")
    assert robot["chain"].startswith("reduced from the model")
    model = robots.load_robot(robots.robot_map("op3", op3_run["folder"]))
    reduction = robots.reduce_chain(model)
    assert robot["masses_kg"] == pytest.approx(list(reduction.chain.masses))
    assert robot["torque_limits_Nm"] == pytest.approx(list(reduction.limits.torque_nm))
    # the plans start from the seated posture the run chose and end standing as the map says
    for name in ("imitation", "innovation"):
        assert np.degrees(summary[name]["q0_rad"]) == pytest.approx(robot["seated_deg"])
        assert summary[name]["q_end_rad"] == pytest.approx(list(model.standing_chain()), abs=1e-9)
    tried = robot["seated_choice"]["tried"]
    assert tried[-1]["plannable"] and not any(t["plannable"] for t in tried[:-1])
    assert tried[-1]["q_deg"] == pytest.approx(robot["seated_deg"])
    # the gains scale keeps the PD loop's frequency: kp / λ_min as on the HOAP-3
    assert 0 < robot["gain_scale"] < 1  # the OP3's chain is lighter than the HOAP-3's
    # the full-body stage executed every plan on the OP3's own MJCF
    assert summary["fullbody"]["available"]
    assert (op3_run["out"] / "figures" / "fullbody_frames_imitation.png").is_file()  # drawn
    names = [p["name"] for p in summary["fullbody"]["plans"]]
    assert (
        names[:2] == ["imitation", "innovation"] and len(names) == 2 + summary["study"]["n_pairs"]
    )
    report = (op3_run["out"] / "report.html").read_text()
    assert "op3" in report and "reduced from the model op3.xml" in report
    # the plans were shared out over the run's workers (one per core up to four), side by side
    parts = min(len(os.sched_getaffinity(0)), 4, len(names) - 1)
    if parts > 1:
        assert summary["timings_s"]["fullbody"]["jobs"] == parts
        assert f"in the background as {parts} jobs side by side" in report
    else:
        assert "jobs" not in summary["timings_s"]["fullbody"]


def test_the_op3_plans_are_written_per_actuator_not_as_hoap3_logs(op3_run: dict[str, Path]) -> None:
    traj = op3_run["out"] / "trajectories"
    assert not list(traj.glob("*_hoap3.csv"))
    model = robots.load_robot(robots.robot_map("op3", op3_run["folder"]))
    m = model.model
    log = traj / "imitation_op3.csv"
    header = log.read_text().splitlines()[0].split(",")
    assert header == ["t_s", *(f"{m.actuator(a).name}_rad" for a in range(m.nu))]
    table = np.loadtxt(log, delimiter=",", skiprows=1)
    plan = np.loadtxt(traj / "imitation.csv", delimiter=",", skiprows=1)
    step = round((table[1, 0] - table[0, 0]) / (plan[1, 0] - plan[0, 0]))
    expected = model.qpos(plan[::step, 1:4])
    for a in range(m.nu):
        joint = int(m.actuator_trnid[a, 0])
        assert table[:, 1 + a] == pytest.approx(expected[:, int(m.jnt_qposadr[joint])], abs=1e-8)
    # the log's chain angles come back from the joint values (both legs agree)
    qpos = expected.copy()
    assert model.chain_angles(qpos) == pytest.approx(plan[::step, 1:4], abs=1e-9)
    sidecar = json.loads((traj / "imitation.json").read_text())
    assert sidecar["robot_log"] == "imitation_op3.csv" and sidecar["hoap3_log"] is None


def test_the_plans_shared_out_over_workers_give_what_one_worker_gives(
    op3_run: dict[str, Path],
) -> None:
    traj = op3_run["out"] / "trajectories"
    names = ["imitation", "innovation", "study/posture_01", "study/posture_02"]
    motions = []
    for name in names:
        plan = np.loadtxt(traj / f"{name}.csv", delimiter=",", skiprows=1)
        motion = SimpleNamespace(t=plan[:, 0], q=plan[:, 1:4], zmp=plan[:, 13], feasible=True)
        motions.append((name.removeprefix("study/"), motion))
    robot_map = robots.robot_map("op3", op3_run["folder"])
    settings = fullbody.FullBodySettings(variants=1)
    whole = _robot_fullbody_part(robot_map, motions, settings)
    shares = _shares(len(motions), 2, settings.variants + 1)
    assert len(shares) == 2
    parts = [_robot_fullbody_part(robot_map, [motions[i] for i in s], settings) for s in shares]
    out = op3_run["root"] / "shared-out"
    out.mkdir()
    joined, _ = _robot_fullbody_join(motions, shares, 1, out, OutputConfig(), parts)
    assert [r.name for r in joined.robustness] == [name for name, _ in motions]

    def same(a: fullbody.Outcome, b: fullbody.Outcome) -> bool:  # all but the time (NaN = NaN)
        return repr(replace(a, seconds=0.0)) == repr(replace(b, seconds=0.0))

    for one, shared in zip(whole.checked, joined.robustness, strict=True):
        assert same(one.nominal, shared.nominal)
        assert len(shared.outcomes) == len(one.outcomes) == 1
        assert all(same(a, b) for a, b in zip(one.outcomes, shared.outcomes, strict=True))
    assert set(joined.executions) == {"imitation", "innovation"}


def test_the_transfer_table_reads_a_run_and_its_trajectories(op3_run: dict[str, Path]) -> None:
    out = op3_run["out"]
    row = read_transfer_row(out)
    summary = json.loads((out / "summary.json").read_text())
    assert row.robot == "op3" and row.generated
    assert row.imitation_reward == summary["imitation"]["mean_reward"]
    assert row.e == summary["study"]["e"]
    plan = np.loadtxt(out / "trajectories" / "imitation.csv", delimiter=",", skiprows=1)
    k = int(np.searchsorted(plan[:, 0], summary["imitation"]["liftoff_s"]))
    assert row.imitation_trunk_deg == pytest.approx(np.degrees(plan[k, 1:4].sum()))
    heel, toe = summary["robot"]["zmp_limits_m"]
    assert row.imitation_zmp_sole == pytest.approx((plan[k, 13] - heel) / (toe - heel))
    text = format_transfer([row, row])
    assert "| sole / leg |" in text and f"{row.sole_to_leg:.3f}" in text
    # the finding compares what it prints: a difference below the 0.1° shown is none
    small = replace(row, robot="small feet", sole_to_leg=row.sole_to_leg / 2)
    level = replace(row, imitation_trunk_deg=row.imitation_trunk_deg + 0.01)
    assert "does not rise straighter" in format_transfer([small, level])
    upright = replace(
        row,
        imitation_trunk_deg=row.imitation_trunk_deg - 5,
        imitation_max_trunk_deg=row.imitation_max_trunk_deg - 5,
    )
    assert "it rises straighter" in format_transfer([small, upright])


def _map_file(folder: Path, h: robots.SyntheticHumanoid | None = None) -> Path:
    """Write a synthetic humanoid and its map as a TOML file, as a user would."""
    built = robots.write_synthetic(folder, h)
    mjcf = Path(built.mjcf_path())
    lines = ['name = "synthetic"', f'mjcf = "{mjcf.name}"']
    for side in ("left", "right"):
        leg = built.leg(side)
        lines.append(f"[{side}]")
        for key in ("ankle", "knee", "hip", "ankle_sign", "knee_sign", "hip_sign", "foot"):
            value = getattr(leg, key)
            lines.append(f'{key} = "{value}"' if isinstance(value, str) else f"{key} = {value}")
    for table in ("standing", "fixed"):
        lines.append(f"[{table}]")
        lines += [f"{k} = {v!r}" for k, v in getattr(built, table).items()]
    map_file = folder / "synthetic.toml"
    map_file.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return map_file


def test_a_synthetic_humanoid_by_configuration_alone_imitates(tmp_path: Path) -> None:
    map_file = _map_file(tmp_path)
    config = load_config(robot=str(map_file))
    data = generate_dataset(tmp_path / "demos", seed=0, n_trials=3)
    trials = load_demonstrations(data, config.demos).trials
    human = human_behaviour_from_folder(data, config.rtpm, config.demos)
    template = HumanTemplate.from_rtpm(human.rtpm)
    robot = run_robot(config, None, None, [t.q for t in trials], template=template)
    assert robot.name == "synthetic" and robot.model is not None
    _, up, down = human_travel([t.q for t in trials])
    room = seating_limits(robot.limits, up, down)
    assert np.all(robot.q0 >= np.asarray(room.joint_min_rad) - 1e-9)
    assert np.all(robot.q0 <= np.asarray(room.joint_max_rad) + 1e-9)
    motion = imitate(template, robot.settings, robot.chain, robot.limits, robot.q0, robot.q_end)
    assert motion.q[0] == pytest.approx(robot.q0, abs=1e-9)
    assert motion.q[-1] == pytest.approx(robot.q_end, abs=5e-3)  # tracked to a few mrad
    assert motion.feasible  # the seated posture is one the planner rises from


def test_a_robot_too_weak_to_sit_and_rise_is_one_error_naming_its_map(tmp_path: Path) -> None:
    map_file = _map_file(tmp_path, robots.SyntheticHumanoid(torque_nm=0.3))
    config = load_config(robot=str(map_file))
    data = generate_dataset(tmp_path / "demos", seed=0, n_trials=1)
    trials = load_demonstrations(data, config.demos).trials
    with pytest.raises(InputError) as info:
        run_robot(config, None, None, [t.q for t in trials], template=synthetic_template())
    assert info.value.file == str(map_file) and info.value.field == "seated posture"
    assert info.value.found == "no admissible seated posture"


def test_the_hoap3_is_also_an_mjcf_robot_whose_reduced_chain_is_checked() -> None:
    props_file, log_file = hoap3_file("mass_properties.json"), hoap3_file("levantate.csv")
    if props_file is None or log_file is None:
        pytest.skip("HOAP-3 recordings not present")
    props = fullbody.read_mass_properties(props_file)
    reduction, check = hoap3_reduction(props, read_log(log_file))
    chain = reduction.chain
    # the whole robot is the chain plus its feet, as the mass properties say
    assert reduction.mass_kg == pytest.approx(props.total_mass)
    assert chain.total_mass + reduction.feet_mass_kg == pytest.approx(props.total_mass)
    # the shank and thigh are the mass properties' leg links (LEG_LINK2, LEG_LINK3)
    assert chain.lengths[:2] == pytest.approx(
        (props.lengths["LEG_LINK2"], props.lengths["LEG_LINK3"])
    )
    # its check against MuJoCo is computed (and reported beside the identified chain)
    assert 0 < check.max_zmp_error_m < 0.005 and 0 < check.relative_torque_error < 0.05
    assert np.all(np.abs(reduction.com_offsets_m[:2]) > 0)  # why the chain misses: COMs off line
    # the standing posture is the log's last row: the ankle and knee as the recording says
    last = read_log(log_file).q[-1]
    assert np.degrees(check.postures[-1][:2]) == pytest.approx(np.degrees(last[:2]), abs=0.1)
