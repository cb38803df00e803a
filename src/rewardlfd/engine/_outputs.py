"""Files of the engine: trajectories as CSV and HOAP-3 logs, result JSON, and the commands' steps.

Written per motion ``NAME`` (``imitation`` or ``innovation``) into a folder:

* ``NAME.csv`` — ``t, q_ankle, q_knee, q_hip, qd_*, qdd_*, tau_*, zmp, reward`` at the simulation
  step (SI units: s, rad, rad/s, rad/s², N·m, m, reward in [0, 1]);
* ``NAME_hoap3.csv`` — the simulated joint angles as a HOAP-3 joint log at the log's period
  (:func:`rewardlfd.hoap3.write_log`; the other columns held from the bundled recording when it
  is available);
* ``NAME.json`` — fitness, mean reward, limit margins, feasible flag, chain, limits, lift-off,
  evaluations, seconds, the via point and the resampled reward profile (so that innovation can
  start from a stored imitation).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rewardlfd.engine._fitness import HumanTemplate, make_problem
from rewardlfd.engine._optimise import MotionResult, _result, imitate, innovate, summary
from rewardlfd.engine._settings import EngineSettings
from rewardlfd.engine._simulate import evaluate_reference
from rewardlfd.errors import InputError

__all__ = [
    "CSV_COLUMNS",
    "HumanSource",
    "human_template",
    "load_motion",
    "motion_table",
    "run_imitation",
    "run_innovation",
    "write_motion",
    "write_study",
]

_JOINTS = ("ankle", "knee", "hip")
CSV_COLUMNS: tuple[str, ...] = (
    "t",
    *(f"q_{j}" for j in _JOINTS),
    *(f"qd_{j}" for j in _JOINTS),
    *(f"qdd_{j}" for j in _JOINTS),
    *(f"tau_{j}" for j in _JOINTS),
    "zmp",
    "reward",
)
"""Columns of the trajectory CSV (SI units)."""


@dataclass(frozen=True)
class HumanSource:
    """The human template and where it came from.

    Attributes
    ----------
    template : HumanTemplate
        RTPM, edges, steps, reward definition and resampled profiles.
    generated : bool
        The demonstrations are the generated default dataset (not recorded).
    source : str
        Folder of the demonstrations.
    n_trials : int
        Trials in the RTPM.
    """

    template: HumanTemplate
    generated: bool
    source: str
    n_trials: int

    @property
    def label(self) -> str:
        """``"generated"`` or ``"recorded"``."""
        return "generated" if self.generated else "recorded"


def human_template(
    folder: str | Path | None = None, rtpm_settings: Any = None, demo_settings: Any = None
) -> HumanSource:
    """Build the human RTPM from demonstrations (the behaviour stage's rewards and RTPM).

    Parameters
    ----------
    folder : str or Path, optional
        Demonstrations (C3D + participants table); default the generated default dataset
        (:func:`rewardlfd.demos.default_dataset`).
    rtpm_settings : rewardlfd.behaviour.RtpmSettings, optional
        States, steps and reward definition.
    demo_settings : rewardlfd.demos.DemoSettings, optional
        Ingest settings (label map, marker set).

    Returns
    -------
    HumanSource
        The template and its provenance.
    """
    from rewardlfd.behaviour import RtpmSettings, build_rtpm, human_signals, reward_profiles
    from rewardlfd.demos import default_dataset, load_demonstrations

    settings = RtpmSettings() if rtpm_settings is None else rtpm_settings
    path = default_dataset() if folder is None else Path(folder)
    demos = load_demonstrations(path, demo_settings)
    signals = human_signals(demos, settings.zmp_limits)
    spec = settings.spec
    model = build_rtpm(reward_profiles(signals, spec), spec, settings.n_states, settings.n_steps)
    return HumanSource(
        template=HumanTemplate.from_rtpm(model),
        generated=bool(demos.generated),
        source=str(demos.source),
        n_trials=int(model.resampled.shape[0]),
    )


def motion_table(result: MotionResult) -> np.ndarray:
    """Return the trajectory as one array with the columns of :data:`CSV_COLUMNS`, (n, 15)."""
    return np.column_stack(
        [result.t, result.q, result.qd, result.qdd, result.tau, result.zmp, result.reward]
    )


def write_motion(
    result: MotionResult, out_dir: str | Path, name: str, extra: dict[str, Any] | None = None
) -> list[Path]:
    """Write ``NAME.csv``, ``NAME_hoap3.csv`` and ``NAME.json`` (see the module docstring).

    Parameters
    ----------
    result : MotionResult
        The motion.
    out_dir : str or Path
        Destination folder (created).
    name : str
        File stem, e.g. ``"imitation"``.
    extra : dict, optional
        More keys for the JSON (e.g. the data provenance).

    Returns
    -------
    list of Path
        The files written.
    """
    from rewardlfd.io import atomic_open, atomic_write_json, json_ready

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / f"{name}.csv"
    with atomic_open(csv_path, "w", newline="\n") as handle:
        handle.write(",".join(CSV_COLUMNS) + "\n")
        np.savetxt(handle, motion_table(result), delimiter=",", fmt="%.10g")
    written = [csv_path]
    log_path = _write_hoap3(result, out / f"{name}_hoap3.csv")
    if log_path is not None:
        written.append(log_path)
    data = summary(result)
    data["hoap3_log"] = None if log_path is None else log_path.name
    data["resampled_reward"] = [float(v) for v in result.resampled]
    data["predicted_reward"] = [float(v) for v in result.predicted]
    if extra:
        data.update(extra)
    written.append(atomic_write_json(out / f"{name}.json", json_ready(data)))
    return written


def _write_hoap3(result: MotionResult, path: Path) -> Path | None:
    """Write the simulated angles as a HOAP-3 log at the log's period (None if impossible)."""
    from rewardlfd import hoap3
    from rewardlfd.paths import hoap3_file

    step = round(hoap3.LOG_PERIOD_S / float(result.t[1] - result.t[0]))
    if step < 1 or not np.all(np.isfinite(result.q)):
        return None
    t = result.t[::step]
    q = result.q[::step]
    recording = hoap3_file("levantate.csv")
    template = hoap3.read_log(recording) if recording is not None else None
    return hoap3.write_log(path, t, q, template)


def load_motion(
    out_dir: str | Path, name: str, template: HumanTemplate, settings: EngineSettings
) -> MotionResult | None:
    """Rebuild a stored motion from ``NAME.json`` by re-simulating its via point (reference path).

    Parameters
    ----------
    out_dir : str or Path
        Folder of a previous run.
    name : str
        ``"imitation"`` (or another stem written by :func:`write_motion`).
    template : HumanTemplate
        The human RTPM.
    settings : EngineSettings
        Engine parameters (must match the stored run's).

    Returns
    -------
    MotionResult or None
        The motion, or None when the folder holds no ``NAME.json``.

    Raises
    ------
    InputError
        If the JSON lacks a field or is not JSON.
    """
    from rewardlfd.model import Chain, RobotLimits

    path = Path(out_dir) / f"{name}.json"
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(path, "(file)", "JSON", str(exc)) from exc
    try:
        chain = Chain(
            masses=tuple(data["masses_kg"]),
            lengths=tuple(data["lengths_m"]),
            com_fractions=tuple(data.get("com_fractions", (1.0, 1.0, 1.0))),
            inertias=tuple(data.get("inertias_kgm2", (0.0, 0.0, 0.0))),
            gravity=float(data.get("gravity_m_s2", 9.81)),
        )
        limits = RobotLimits(
            zmp_m=tuple(data["zmp_limits_m"]),
            torque_nm=tuple(data["torque_limits_Nm"]),
            joint_min_rad=tuple(data["joint_min_rad"]),
            joint_max_rad=tuple(data["joint_max_rad"]),
        )
        q0 = np.asarray(data["q0_rad"], dtype=float)
        q_end = np.asarray(data["q_end_rad"], dtype=float)
        via = np.asarray(data["q_via_rad"], dtype=float)
        t_via = float(data["t_via_s"])
        evaluations = int(data["evaluations"])
        generations = int(data["generations"])
        seconds = float(data["seconds"])
        kind = str(data["kind"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(path, str(exc), "a result written by rewardlfd imitate") from exc
    fixed = settings.model_copy(update={"optimise_via_time": False})
    problem = make_problem(kind, template, fixed, chain, limits, q0, q_end, base_t_via=t_via)  # type: ignore[arg-type]
    ev = evaluate_reference(problem, via)
    engine = float(problem.fitness(via[None])[0])
    return _result(problem, via, ev, engine, evaluations, generations, seconds, "loaded")


def run_imitation(
    out_dir: str | Path,
    human: HumanSource,
    settings: EngineSettings | None = None,
) -> MotionResult:
    """Imitate (Alg. 2) and write ``imitation.csv``, ``imitation_hoap3.csv``, ``imitation.json``.

    Parameters
    ----------
    out_dir : str or Path
        Destination folder.
    human : HumanSource
        The human RTPM and its provenance.
    settings : EngineSettings, optional
        Engine parameters.

    Returns
    -------
    MotionResult
        The imitation.
    """
    s = EngineSettings() if settings is None else settings
    result = imitate(human.template, s)
    write_motion(result, out_dir, "imitation", _provenance(human))
    return result


def run_innovation(
    out_dir: str | Path,
    human: HumanSource,
    settings: EngineSettings | None = None,
) -> tuple[MotionResult, MotionResult, bool]:
    """Innovate (Alg. 3) from the imitation in ``out_dir`` (imitating first if there is none).

    Parameters
    ----------
    out_dir : str or Path
        Folder: read ``imitation.json`` if present; write ``innovation.*`` (and ``imitation.*``
        when the imitation had to be run).
    human : HumanSource
        The human RTPM and its provenance.
    settings : EngineSettings, optional
        Engine parameters.

    Returns
    -------
    imitation, innovation : MotionResult
        Both motions.
    reused : bool
        Whether the imitation came from ``out_dir``.
    """
    s = EngineSettings() if settings is None else settings
    imitation = load_motion(out_dir, "imitation", human.template, s)
    reused = imitation is not None
    if imitation is None:
        imitation = run_imitation(out_dir, human, s)
    innovation = innovate(imitation, human.template, s)
    write_motion(innovation, out_dir, "innovation", _provenance(human))
    return imitation, innovation, reused


def _provenance(human: HumanSource) -> dict[str, Any]:
    return {
        "demonstrations": human.label,
        "demonstrations_source": human.source,
        "human_trials": human.n_trials,
        "rtpm_states": human.template.n_states,
        "rtpm_steps": human.template.n_steps,
        "reward": f"{human.template.kind}, {human.template.weights} weights",
    }


def write_study(study: Any, out_dir: str | Path, human: HumanSource) -> dict[str, Any]:
    """Write ``study.json`` (numbers, postures, both RTPMs) of the posture study (Sec. 6.4).

    Parameters
    ----------
    study : rewardlfd.engine.StudyResult
        The posture study.
    out_dir : str or Path
        Folder.
    human : HumanSource
        Provenance of the human RTPM.

    Returns
    -------
    dict
        The summary written (without the matrices).
    """
    from rewardlfd.io import atomic_write_json, json_ready

    data = study.summary()
    data.update(_provenance(human))
    full = dict(data)
    full["pairs_rad"] = study.pairs.tolist()
    full["feasible"] = study.feasible.tolist()
    full["T_human"] = study.T_human.tolist()
    full["T_robot"] = study.T_robot.tolist()
    full["edges"] = study.edges.tolist()
    atomic_write_json(Path(out_dir) / "study.json", json_ready(full))
    return data
