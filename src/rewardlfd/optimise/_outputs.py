"""Files of the engine: trajectories as CSV and HOAP-3 logs, result JSON, and the commands' steps.

Written per motion ``NAME`` (``imitation`` or ``innovation``) into a folder:

* ``NAME.csv`` — one header line and the samples at the simulation step, read as it is by
  ``pandas.read_csv``; the columns carry their units (:data:`CSV_COLUMNS`: ``t_s``,
  ``q_ankle_rad`` …, ``qd_*_rad_s``, ``qdd_*_rad_s2``, ``tau_*_Nm``, ``zmp_m``, ``reward``
  in [0, 1]);
* ``NAME_hoap3.csv`` — the simulated joint angles as a HOAP-3 joint log at the log's period
  (:func:`rewardlfd.hoap3.write_log`; the other columns held from the bundled recording when it
  is available);
* ``NAME.json`` — the CSV's sidecar (:func:`rewardlfd.util.io.write_table`): its ``file`` and
  ``columns``, the ``provenance`` of the human template (``"generated"`` or ``"recorded"``
  demonstrations, their folder, trials, states, steps, reward), and the result: fitness, mean
  reward, limit margins, feasible flag, chain, limits, lift-off, evaluations, seconds, the via
  point and the resampled reward profile (so that innovation can start from a stored imitation).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rewardlfd.errors import InputError
from rewardlfd.optimise._fitness import HumanTemplate, make_problem
from rewardlfd.optimise._optimise import (
    MotionResult,
    imitate,
    innovate,
    motion_result,
    motion_summary,
)
from rewardlfd.optimise._settings import EngineSettings
from rewardlfd.optimise._simulate import evaluate_reference

if TYPE_CHECKING:
    from rewardlfd.human import BehaviourResult, HumanSettings, RtpmSettings
    from rewardlfd.mocap import DemoSettings
    from rewardlfd.optimise._study import StudyResult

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
    "t_s",
    *(f"q_{j}_rad" for j in _JOINTS),
    *(f"qd_{j}_rad_s" for j in _JOINTS),
    *(f"qdd_{j}_rad_s2" for j in _JOINTS),
    *(f"tau_{j}_Nm" for j in _JOINTS),
    "zmp_m",
    "reward",
)
"""Columns of the trajectory CSV, units in the names (s, rad, rad/s, rad/s², N·m, m; reward 0-1)."""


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

    @classmethod
    def from_behaviour(cls, result: BehaviourResult) -> HumanSource:
        """Take the main RTPM of the behaviour stage as the template, with its provenance.

        Parameters
        ----------
        result : rewardlfd.human.BehaviourResult
            The human behaviour stage (``rewardlfd run`` builds it).

        Returns
        -------
        HumanSource
            ``result.rtpm`` as a template.
        """
        return cls(
            template=HumanTemplate.from_rtpm(result.rtpm),
            generated=bool(result.generated),
            source=str(result.source),
            n_trials=int(result.signals.n_trials),
        )

    def provenance(self) -> dict[str, Any]:
        """Where the template came from, for the files the engine writes.

        Returns
        -------
        dict
            ``demonstrations`` (``"generated"`` or ``"recorded"``), ``demonstrations_source``,
            ``human_trials``, ``rtpm_states``, ``rtpm_steps`` and ``reward``.
        """
        return {
            "demonstrations": self.label,
            "demonstrations_source": self.source,
            "human_trials": self.n_trials,
            "rtpm_states": self.template.n_states,
            "rtpm_steps": self.template.n_steps,
            "reward": f"{self.template.kind}, {self.template.weights} weights",
        }


def human_template(
    folder: str | Path | None = None,
    rtpm_settings: RtpmSettings | None = None,
    demo_settings: DemoSettings | None = None,
    human_settings: HumanSettings | None = None,
) -> HumanSource:
    """Build the human RTPM from demonstrations, as the behaviour stage does.

    The RTPM is :func:`rewardlfd.human.human_rtpm` of the demonstrations loaded with
    ``demo_settings``: the same settings give ``rewardlfd imitate`` the RTPM that
    ``rewardlfd run`` builds.

    Parameters
    ----------
    folder : str or Path, optional
        Demonstrations (C3D + participants table); default the generated default dataset
        (:func:`rewardlfd.mocap.default_dataset`).
    rtpm_settings : rewardlfd.human.RtpmSettings, optional
        Limits, states, steps and reward definition.
    demo_settings : rewardlfd.mocap.DemoSettings, optional
        C3D ingest and processing (label map, filter, seat-off detection).
    human_settings : rewardlfd.human.HumanSettings, optional
        The human ZMP model (default: the whole-body segment model).

    Returns
    -------
    HumanSource
        The template and its provenance.
    """
    from rewardlfd.human import human_rtpm
    from rewardlfd.mocap import default_dataset, load_demonstrations

    path = default_dataset() if folder is None else Path(folder)
    demos = load_demonstrations(path, demo_settings)
    signals, model = human_rtpm(demos, rtpm_settings, human_settings)
    return HumanSource(
        template=HumanTemplate.from_rtpm(model),
        generated=bool(demos.generated),
        source=str(demos.source),
        n_trials=int(signals.n_trials),
    )


def motion_table(result: MotionResult) -> np.ndarray:
    """Return the trajectory as one array with the columns of :data:`CSV_COLUMNS`, (n, 15)."""
    return np.column_stack(
        [result.t, result.q, result.qd, result.qdd, result.tau, result.zmp, result.reward]
    )


def write_motion(
    result: MotionResult,
    out_dir: str | Path,
    name: str,
    provenance: dict[str, Any] | None = None,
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
    provenance : dict, optional
        Where the human template came from (:meth:`HumanSource.provenance`), stored in the
        sidecar's ``provenance``.

    Returns
    -------
    list of Path
        The files written.
    """
    from rewardlfd.util.io import write_table

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log_path = _write_hoap3(result, out / f"{name}_hoap3.csv")
    data = motion_summary(result)
    data["hoap3_log"] = None if log_path is None else log_path.name
    data["resampled_reward"] = [float(v) for v in result.resampled]
    data["predicted_reward"] = [float(v) for v in result.predicted]
    csv_path, json_path = write_table(
        out / f"{name}.csv", CSV_COLUMNS, motion_table(result), provenance, extra=data
    )
    return [csv_path] + ([] if log_path is None else [log_path]) + [json_path]


def _write_hoap3(result: MotionResult, path: Path) -> Path | None:
    """Write the simulated angles as a HOAP-3 log at the log's period (None if impossible)."""
    from rewardlfd import hoap3
    from rewardlfd.util.paths import hoap3_file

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

    ``NAME.json`` is the sidecar :func:`write_motion` writes beside ``NAME.csv``; the motion is
    simulated again from the via point, chain, limits and postures it stores.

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
    return motion_result(problem, via, ev, engine, evaluations, generations, seconds, "loaded")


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
    write_motion(result, out_dir, "imitation", human.provenance())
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
    write_motion(innovation, out_dir, "innovation", human.provenance())
    return imitation, innovation, reused


def write_study(study: StudyResult, out_dir: str | Path, human: HumanSource) -> dict[str, Any]:
    """Write ``study.json`` (numbers, postures, both RTPMs) of the posture study (Sec. 6.4).

    Parameters
    ----------
    study : rewardlfd.optimise.StudyResult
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
    from rewardlfd.util.io import atomic_write_json, json_ready

    data = study.summary()
    data.update(human.provenance())
    full = dict(data)
    full["pairs_rad"] = study.pairs.tolist()
    full["feasible"] = study.feasible.tolist()
    full["T_human"] = study.T_human.tolist()
    full["T_robot"] = study.T_robot.tolist()
    full["edges"] = study.edges.tolist()
    atomic_write_json(Path(out_dir) / "study.json", json_ready(full))
    return data
