"""Everything ``rewardlfd run`` writes: trajectories, figures, animation, summary and report.

Layout of the output folder::

    summary.json            every headline number; timings only under "timings_s"
    config.toml             the effective configuration
    report.html             self-contained report (figures embedded)
    animation.gif           a human demonstration and the robot standing up (``[output]
                            animation``)
    figures/                fig04 … fig17 as PNG, and SVG with ``[output] svg``
    trajectories/           imitation.csv, innovation.csv (units in the column names),
                            *_hoap3.csv (the robot's joint-log format), and their sidecars
                            imitation.json, innovation.json (columns, provenance, results)
    trajectories/study/     posture_01 … of the posture study, the same three files each
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rewardlfd import __version__
from rewardlfd import human as behaviour
from rewardlfd import optimise as engine
from rewardlfd.app.config import config_toml
from rewardlfd.app.motions import HumanSource
from rewardlfd.constants import (
    PAPER_GROUP_E,
    PAPER_GROUP_PE_PERCENT,
    PAPER_HUMAN_ROBOT_E,
    PAPER_HUMAN_ROBOT_PE_PERCENT,
)
from rewardlfd.mocap import N_TRIALS, TABLE2_PARTICIPANTS
from rewardlfd.model import hoap3_table1
from rewardlfd.report import fig_objective
from rewardlfd.report.animation import Motion, write_animation
from rewardlfd.report.fig_fullbody import (
    FIGURE_CAPTIONS,
    fullbody_report_parts,
    save_fullbody_figures,
)
from rewardlfd.report.fig_human import save_human_figures
from rewardlfd.report.fig_identify import save_identification_figure
from rewardlfd.report.fig_robot import save_robot_figures, save_zmp_figure
from rewardlfd.report.findings import against_the_method
from rewardlfd.report.html import Headline, render_report
from rewardlfd.util.io import atomic_write_json, atomic_write_text, figure_formats, json_ready
from rewardlfd.util.jobs import Later, Pending

if TYPE_CHECKING:
    from rewardlfd.app.config import OutputConfig, RunConfig
    from rewardlfd.app.robot import RunRobot
    from rewardlfd.evaluation import ObjectiveValidation
    from rewardlfd.evaluation._baselines import MethodComparison
    from rewardlfd.fullbody import FullBodyResult
    from rewardlfd.hoap3 import Identification
    from rewardlfd.human import BehaviourResult
    from rewardlfd.mocap import DemoSet, Trial
    from rewardlfd.optimise import MotionResult, StudyResult

__all__ = [
    "Figures",
    "RunResults",
    "finish_summary",
    "fullbody_cop",
    "fullbody_figures",
    "headline_cells",
    "plan_chain_rows",
    "reduced_line",
    "write_all",
]

_TIMING_KEYS = ("seconds", "elapsed_s", "seconds_per_execution", "seconds_per_run")


def _strip_timings(obj: Any) -> Any:
    """Drop wall-clock fields so that ``summary.json`` is reproducible; timings go elsewhere."""
    if isinstance(obj, dict):
        return {k: _strip_timings(v) for k, v in obj.items() if k not in _TIMING_KEYS}
    if isinstance(obj, list):
        return [_strip_timings(v) for v in obj]
    return obj


def _identification_summary(ident: Identification | None) -> dict[str, Any]:
    if ident is None:
        return {"available": False}
    return {
        "available": True,
        "source": ident.source,
        "masses_kg": list(ident.masses_kg),
        "lengths_m": list(ident.lengths_m),
        "zmp_rmse_m": ident.zmp_rmse_m,
        "table1_zmp_rmse_m": ident.table1_zmp_rmse_m,
        "rmse_m": ident.rmse_m,
        "segment": ident.segment,
        "seed": ident.seed,  # differential evolution's: the chain depends on it (a flat optimum)
        "mass_scale": ident.mass_scale,
        "total_mass_kg": ident.total_mass_kg,
        "torque_limit_Nm": list(ident.torque_limit_nm),
        "torque_peak_Nm": list(ident.torque_peak_nm),
        "scale_invariance_m": ident.scale_invariance_m,
        "notes": list(ident.notes),
    }


def _f(v: float | None, fmt: str) -> str:
    return "—" if v is None else format(v, fmt)


def _headline_rows(summary: Mapping[str, Any]) -> list[Headline]:
    """Rows of the headline table: each of this run's numbers beside the paper's.

    What happened on the robot (full-body physics) comes first.
    """
    rows = _fullbody_rows(summary) + _human_rows(summary)
    if summary["identification"]["available"]:
        rows += _identification_rows(summary["identification"])
    return rows + _robot_rows(summary)


def headline_cells(summary: Mapping[str, Any]) -> list[list[str]]:
    """Return the report's headline table as text: quantity, this run, paper, note per row.

    Parameters
    ----------
    summary : mapping
        A run's ``summary.json`` content.

    Returns
    -------
    list of list of str
        The cells of the table that opens ``report.html`` (what ``docs/report.png`` shows).
    """
    return [[h.name, h.value, h.paper, h.note] for h in _headline_rows(summary)]


def _human_rows(summary: Mapping[str, Any]) -> list[Headline]:
    d = summary["demonstrations"]
    rows = [
        Headline(
            "demonstration trials used / excluded",
            f"{d['n_used']} / {d['n_excluded']}",
            f"{len(TABLE2_PARTICIPANTS) * N_TRIALS} / —",
            "generated, not recorded" if d["generated"] else "recorded",
        )
    ]
    g = summary["human"].get("groups")
    if g:
        rows += [
            Headline("group split e (35)", _f(g["e"], ".4f"), _f(PAPER_GROUP_E, ".4f")),
            Headline(
                "group split Pe (36)",
                _f(g["pe_percent"], ".4f") + " %",
                _f(PAPER_GROUP_PE_PERCENT, ".4f") + " %",
                f"the paper's Pe is not its e/35 ({100 * PAPER_GROUP_E / 35:.4f} %)",
            ),
            Headline(
                "group split permutation p (trials / participants)",
                f"{_f(g['p_value'], '.3f')} / {_f(g['p_value_participants'], '.3f')}",
                "no test",
                "H0: both groups share one RTPM; with these groups the participant-level p "
                f"cannot go below {_f(g.get('p_value_participants_min'), '.3f')}",
            ),
        ]
    return rows


def _identification_rows(ident: Mapping[str, Any]) -> list[Headline]:
    table1 = hoap3_table1()
    return [
        Headline(
            "identification ZMP RMSE, identified / Table 1",
            f"{1000 * ident['zmp_rmse_m']:.1f} / {1000 * ident['table1_zmp_rmse_m']:.1f} mm",
            "—",
            f"fitted {ident['segment'].replace('_', ' ')}",
        ),
        Headline(
            "identified masses (kg)",
            ", ".join(f"{m:.3f}" for m in ident["masses_kg"]),
            ", ".join(f"{m:.3f}" for m in table1.masses),
            f"mass scale fixed by '{ident['mass_scale']}' ({ident['total_mass_kg']:.3f} kg)",
        ),
        Headline(
            "identified lengths (m)",
            ", ".join(f"{v:.3f}" for v in ident["lengths_m"]),
            ", ".join(f"{v:.3f}" for v in table1.lengths),
        ),
    ]


def _fullbody_rows(summary: Mapping[str, Any]) -> list[Headline]:
    """Return the rows of the full-body outcome of the plans, first among the robot's rows."""
    block = summary.get("fullbody", {})
    if not block.get("available"):
        why = [n for n in summary.get("notes", []) if n.startswith("full-body execution skipped")]
        return [Headline("full-body physics", "not run", "—", why[0] if why else "")]
    plans = {row["name"]: row for row in block.get("plans", [])}
    rows = []
    for name in ("imitation", "innovation"):
        row = plans.get(name)
        if row is None:
            continue
        variants = (
            f"; stood in {row['variants_stood']} of {row['variants']} variants"
            if row.get("variants")
            else ""
        )
        worst = (row.get("worst") or {}).get("cop_margin_m", row.get("cop_margin_m"))
        rows.append(
            Headline(
                f"{name}: full-body physics",
                str(row["outcome"]),
                "stood (on the robot)",
                f"nominal model{variants}; worst COP margin "
                f"{_f(None if worst is None else 1000 * worst, '.1f')} mm",
            )
        )
    study = block.get("study")
    if study is not None:
        postures = [row for name, row in plans.items() if name.startswith("posture_")]
        robust = sum(
            1
            for row in postures
            if row.get("variants") and row["variants_stood"] == row["variants"]
        )
        n_var = max((row.get("variants") or 0 for row in postures), default=0)
        rows.append(
            Headline(
                "study plans standing in full-body physics",
                f"{study['stood_fullbody']} of {study['n']}",
                f"{study['n']} of {study['n']}",
                f"{study.get('feasible_chain', '?')} within the 3-link limits"
                + (f"; {robust} stood in all {n_var} variants" if n_var else ""),
            )
        )
    return rows


def _robot_rows(summary: Mapping[str, Any]) -> list[Headline]:
    rows = []
    for name in ("imitation", "innovation"):
        m = summary[name]
        state = "feasible" if m["feasible"] else "INFEASIBLE"
        margins = m["margins"]
        rows.append(
            Headline(
                f"{name}: mean reward",
                _f(m["mean_reward"], ".4f"),
                "—",
                f"{state}; margins ZMP {_f(margins.get('zmp_m'), '.4f')} m, torque "
                f"{_f(margins.get('torque_Nm'), '.3f')} N·m, joints "
                f"{_f(margins.get('joint_rad'), '.3f')} rad",
            )
        )
    s = summary["study"]
    return [
        *rows,
        Headline(
            "robot vs human RTPM e (35)",
            _f(s["e"], ".4f"),
            _f(PAPER_HUMAN_ROBOT_E, ".4f"),
            f"{s['n_feasible']} of {s['n_pairs']} posture pairs feasible"
            + (
                f" ({s['replaced_unplannable']} drawn pairs without a rise within the limits "
                "replaced)"
                if s.get("replaced_unplannable")
                else ""
            ),
        ),
        Headline(
            "robot vs human RTPM e over the states both visit",
            _f(s.get("e_common_states"), ".4f"),
            "—",
            "rows only one of them visits are self-loops for the other",
        ),
        Headline(
            "robot vs human RTPM Pe (36)",
            _f(s["pe_percent"], ".4f") + " %",
            _f(PAPER_HUMAN_ROBOT_PE_PERCENT, ".4f") + " %",
        ),
        Headline(
            "robot vs human permutation p",
            _f(s.get("p_value"), ".3f"),
            "no test",
            "H0: robot and humans share one RTPM",
        ),
    ]


@dataclass(frozen=True)
class Demonstrations:
    """Where the demonstrations of a run come from.

    Attributes
    ----------
    folder : Path
        The folder of C3D trials (the generated default dataset's, without one).
    fingerprint : tuple of (str, str)
        Every input file, relative to ``folder``, with a hash of its content.
    n_files : int
        Trial files read (besides the participants table).
    """

    folder: Path
    fingerprint: tuple[tuple[str, str], ...]
    n_files: int


@dataclass(frozen=True)
class RunResults:
    """Every stage's result of one run: what :func:`write_all` writes.

    Attributes
    ----------
    demonstrations : Demonstrations
        Where the trials come from.
    demo_set : rewardlfd.mocap.DemoSet
        The trials used and excluded.
    human : rewardlfd.human.BehaviourResult
        The human behaviour stage.
    identification : rewardlfd.hoap3.Identification or None
        The identification, if the recordings were found.
    robot : rewardlfd.app.robot.RunRobot
        The robot the run planned for: its chain, where it comes from, its postures.
    imitation, innovation : rewardlfd.optimise.MotionResult
        The two optimised motions.
    study : rewardlfd.optimise.StudyResult
        The posture study.
    validation : rewardlfd.evaluation.ObjectiveValidation or None
        The objective's validation on these demonstrations (None with one participant).
    comparison : rewardlfd.evaluation._baselines.MethodComparison
        The baselines and the imitation-innovation front.
    fullbody : rewardlfd.fullbody.FullBodyResult or None
        The plans executed in full-body physics (None when the stage was skipped).
    notes : tuple of str
        What the run says about its inputs (a chain it could not use, a stage skipped).
    """

    demonstrations: Demonstrations
    demo_set: DemoSet
    human: BehaviourResult
    identification: Identification | None
    robot: RunRobot
    imitation: MotionResult
    innovation: MotionResult
    study: StudyResult
    validation: ObjectiveValidation | None
    comparison: MethodComparison
    fullbody: FullBodyResult | None
    notes: tuple[str, ...]


def _all_figures(results: RunResults, out: Path, output: OutputConfig) -> Figures:
    """Every figure and the animation of ``results``, drawn one after the other."""
    figures = Figures(out, output)
    figures.human(results.human)
    figures.identification(results.identification)
    trial = results.demo_set.trials[0]
    figures.animation(trial, results.demo_set.generated, results.imitation, results.innovation)
    figures.robot(
        results.imitation, results.innovation, results.study, results.human.generated, zmp=False
    )
    figures.zmp(results.imitation, results.innovation, results.fullbody)
    if results.fullbody is not None:
        figures.include(fullbody_figures(results.fullbody, out, output))
    return figures


def write_all(
    results: RunResults,
    config: RunConfig,
    out: Path,
    *,
    timings: Mapping[str, Mapping[str, float]],
    cache_hits: Mapping[str, bool],
    versions: Mapping[str, str],
    figures: Figures | None = None,
    say: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write every output of a run (see the module docstring).

    Parameters
    ----------
    results : RunResults
        Every stage's result.
    config : RunConfig
        The effective configuration.
    out : Path
        Output folder.
    timings : mapping
        Per stage: ``wall`` and ``cpu`` time of its work (s), and for a background stage
        ``waited``, the time the run waited for it (s).
    cache_hits : mapping
        Per stage: whether its result came from the cache.
    versions : mapping
        Package versions.
    figures : Figures, optional
        The figures and the animation, already started stage by stage (the run's); default
        all of them drawn here, one after the other.
    say : callable, optional
        ``say(text)`` for what the run should print: a plan for which no robot log could be
        written (also kept in the summary's notes).

    Returns
    -------
    list of Path
        Files written.
    """
    if figures is None:
        figures = _all_figures(results, out, config.output)
    config_text = config_toml(config)
    written: list[Path] = [atomic_write_text(out / "config.toml", config_text)]
    summary = _summary(results, config, config_text, versions)
    demo_set, imitation, innovation = results.demo_set, results.imitation, results.innovation
    label = "generated" if demo_set.generated else "recorded"
    validations = {} if results.validation is None else {label: results.validation}
    objective_args = (validations, results.comparison.front, results.comparison.rows)
    horizon = config.engine.horizon
    summary["objective"] = json_ready(
        _strip_timings(fig_objective.objective_summary(*objective_args, horizon))
    )
    summary["timings_s"] = _rounded(timings)
    summary["cache"] = dict(cache_hits)

    traj = out / "trajectories"
    provenance = HumanSource.from_behaviour(results.human).provenance()
    log = results.robot.log
    plans = [("imitation", imitation, traj), ("innovation", innovation, traj)]
    plans += [  # each plan can be executed on its own
        (f"posture_{i + 1:02d}", motion, traj / "study")
        for i, motion in enumerate(results.study.results)
    ]
    for name, motion, folder in plans:
        files = engine.write_motion(motion, folder, name, provenance, log)
        written += files
        sidecar = json.loads(files[-1].read_text(encoding="utf-8"))
        why = sidecar.get("hoap3_log_missing" if log is None else "robot_log_missing")
        if why:
            text = f"{name}: no {'HOAP-3 joint' if log is None else 'actuator'} log written: {why}"
            summary["notes"].append(text)
            if say is not None:
                say(text)

    objective_figures: list[tuple[Path, str]] = []
    if config.output.figures:
        # drawn here while the figures started earlier are finished elsewhere
        with figure_formats(figures.formats):
            objective_figures = fig_objective.save_objective_figures(
                out / "figures", validations, results.comparison.front, imitation, innovation,
                results.comparison.rows, imitation.limits,
            )  # fmt: skip
    paths = figures.paths()
    written += paths
    captioned = [(p, _caption(p.stem)) for p in paths if p.suffix == ".png"]
    captioned += objective_figures
    written += [p for p, _ in objective_figures]
    if config.output.animation:
        captioned.append((out / "animation.gif", _animation_caption(demo_set.generated)))
    atomic_write_json(out / "summary.json", summary)
    written.append(out / "summary.json")
    if config.output.report:
        extra = (
            [
                *fig_objective.objective_sections(*objective_args, horizon),
                fig_objective.nested_note(config.engine.imitation_fitness),
            ],
            fig_objective.objective_tables(*objective_args),
        )
        written.append(
            _report(
                out,
                summary,
                demo_set,
                captioned,
                config_text,
                results.fullbody,
                extra,
                plan_chain_rows(results),
            )
        )
    return written


def _animation_caption(generated: bool) -> str:
    return (
        "Animation: a human demonstration"
        + (" (generated)" if generated else "")
        + ", the robot's imitation and its innovation, each over its own duration, "
        "drawn at one scale (true relative size), with the chair at the seated hip "
        "height and a scale bar."
    )


def _caption(stem: str) -> str:
    return _CAPTIONS.get(stem) or FIGURE_CAPTIONS.get(stem) or stem


_CAPTIONS = {
    "fig04_zmp_identification": "Fig. 4 — measured HOAP-3 ZMP vs the chain's ZMP (16), Table 1 "
    "and identified parameters, with the support limits.",
    "fig05_zmp_human": "Fig. 5 — ZMP of one participant's trials, mean ± sd and the ZMP limits.",
    "fig06_torque_human": "Fig. 6 — joint torques of the same trials.",
    "fig07_reward_functions": "Fig. 7 — the polynomial (28) and Gaussian-like (30) rewards.",
    "fig08_reward_human": "Fig. 8 — mean reward of each participant and of all trials ± sd.",
    "fig11_rtpm_human": "Fig. 11 — RTPM of all trials: (a) polynomial with weights (32)/(34), "
    "(b) Gaussian-like with constant weights.",
    "fig12_zmp_robot": "Fig. 12 — ZMP of the robot's imitation and innovation with the limits.",
    "fig13_torque_robot": "Fig. 13 — joint torques of imitation and innovation with the limits.",
    "fig14_reward_robot": "Fig. 14 — imitation reward, the RTPM's predicted reward, innovation "
    "reward.",
    "fig15_snapshots": "Fig. 15 — stick-figure snapshots of imitation and innovation.",
    "fig16_rtpm_human_robot": "Fig. 16 — human RTPM and the robot RTPM of the posture study.",
    "fig17_rtpm_groups": "Fig. 17 — RTPMs of the two groups of Appendix A.",
}


TRIAL_TIMES = (
    "onset_s and seat_off_s: seconds from the start of the recording; "
    "seat_off_after_onset_s and duration_s (onset to standing): seconds from the rise's onset"
)
"""What the times of ``summary.json``'s trials count from (said beside them)."""


def _demonstrations_summary(demonstrations: Demonstrations, demo_set: DemoSet) -> dict[str, Any]:
    """Say where the trials come from and which were used (``summary.json``'s block)."""
    return {
        "generated": bool(demo_set.generated),
        "label": "GENERATED (not recorded)" if demo_set.generated else "recorded",
        "folder": str(demonstrations.folder),
        "n_files": demonstrations.n_files,
        "trials": [
            {
                "file": Path(t.file).name,
                "rise": t.rise,
                "participant": t.participant,
                "data": "generated" if t.generated else "recorded",
                "onset_s": t.onset_s,
                "seat_off_s": t.onset_s + float(t.t[t.seat_off]),
                "seat_off_after_onset_s": float(t.t[t.seat_off]),
                "seat_off_source": t.seat_off_source,
                "duration_s": float(t.t[-1]),
            }
            for t in demo_set.trials
        ],
        "trial_times": TRIAL_TIMES,
        "n_used": len(demo_set.trials),
        "n_excluded": len(demo_set.excluded),
        "excluded": [
            {"file": x.file, "participant": x.participant, "reason": x.reason}
            for x in demo_set.excluded
        ],
        "participants": sorted(int(p) for p in demo_set.participants),
    }


def _summary(
    results: RunResults, config: RunConfig, config_text: str, versions: Mapping[str, str]
) -> dict[str, Any]:
    """Every stage's numbers for ``summary.json``: JSON-ready, without timings."""
    imitation, limits = results.imitation, results.imitation.limits
    fullbody = results.fullbody
    summary: dict[str, Any] = {
        "rewardlfd": __version__,
        "seed": config.seed,
        "demonstrations": _demonstrations_summary(results.demonstrations, results.demo_set),
        "notes": list(results.notes),
        "config_sha256": hashlib.sha256(config_text.encode("utf-8")).hexdigest(),
        "versions": dict(versions),
        "human": behaviour.behaviour_summary(results.human, include_matrices=False),
        "identification": _identification_summary(results.identification),
        "robot": {
            **results.robot.summary(),
            "chain": results.robot.origin,
            "masses_kg": list(imitation.chain.masses),
            "lengths_m": list(imitation.chain.lengths),
            "torque_limits_Nm": list(limits.torque_nm),
            "zmp_limits_m": list(limits.zmp_m),
            "joint_min_rad": list(limits.joint_min_rad),
            "joint_max_rad": list(limits.joint_max_rad),
        },
        "imitation": engine.motion_summary(imitation),
        "innovation": engine.motion_summary(results.innovation),
        "innovation_beats_imitation": bool(results.innovation.mean_reward > imitation.mean_reward),
        "study": results.study.summary(),
        "fullbody": {"available": False}
        if fullbody is None
        else {"available": True, **_fullbody_summary(fullbody, plan_chain_rows(results))},
    }
    ready: dict[str, Any] = json_ready(_strip_timings(summary))
    return ready


def plan_chain_rows(results: RunResults) -> dict[str, dict[str, Any]]:
    """Return the 3-link model's numbers of every plan the full-body stage executes, by name.

    Parameters
    ----------
    results : RunResults
        The run's results: ``imitation``, ``innovation`` and the study's ``posture_01`` ….

    Returns
    -------
    dict of str to dict
        ``feasible`` and the margins of :func:`rewardlfd.optimise.motion_summary`
        (``seated_hip_travel_m``, ``friction_demand``, ``zmp_m``, …) with ``liftoff_s``.
    """
    named = [("imitation", results.imitation), ("innovation", results.innovation)]
    named += [(f"posture_{i + 1:02d}", m) for i, m in enumerate(results.study.results)]
    rows: dict[str, dict[str, Any]] = {}
    for name, motion in named:
        data = engine.motion_summary(motion)
        rows[name] = {
            "feasible": bool(motion.feasible),
            "liftoff_s": float(motion.liftoff_s),
            **data["margins"],
        }
    return rows


def _fullbody_summary(
    fullbody: FullBodyResult, chain: Mapping[str, Mapping[str, Any]]
) -> dict[str, Any]:
    """Return the full-body block of ``summary.json``, each plan's row with the chain's numbers."""
    block = fullbody.summary()
    for row in block["plans"]:
        mine = chain.get(row["name"])
        if mine is not None:
            row["seated_hip_travel_m"] = mine["seated_hip_travel_m"]
            row["chain"] = dict(mine)
    return block


def fullbody_cop(
    fullbody: FullBodyResult | None,
) -> dict[str, tuple[Any, Any, float | None]] | None:
    """Return the simulated sole COP of imitation and innovation (Fig. 12 draws it by the ZMP).

    Parameters
    ----------
    fullbody : rewardlfd.fullbody.FullBodyResult or None
        The full-body stage's result.

    Returns
    -------
    dict or None
        By name: time (s), mean sole COP of both feet (m) and the simulated seat-off (s);
        None without the stage.
    """
    if fullbody is None:
        return None
    return {
        name: (ex.simulation.t, ex.simulation.cop_mean, ex.outcome.liftoff_s)
        for name, ex in fullbody.executions.items()
        if name in ("imitation", "innovation")
    }


def render(formats: tuple[str, ...], fn: Callable[..., list[Path]], *args: Any) -> list[Path]:
    """Run a figure function with ``formats`` for the figures it saves (a job of :class:`Figures`).

    Parameters
    ----------
    formats : tuple of str
        ``("png",)`` or ``("png", "svg")`` (:func:`rewardlfd.util.io.figure_formats`).
    fn : callable
        Returns the paths it wrote.
    *args
        Its arguments.

    Returns
    -------
    list of Path
        What ``fn`` wrote.
    """
    with figure_formats(formats):
        return fn(*args)


class Figures:
    """The figures and the animation of a run, each started as soon as what it shows exists.

    Every figure is an independent job: given ``submit`` (e.g. a process pool's), each job is
    handed to it when its method is called, so the figures are drawn beside the stages that
    follow; without it they are drawn one after the other by :meth:`paths`. What is drawn
    follows the ``[output]`` settings: PNG always, SVG with ``svg``, the GIF with ``animation``,
    nothing without ``figures`` (the animation still follows ``animation``).

    Parameters
    ----------
    out : Path
        The run's output folder (figures go into ``figures/``).
    output : rewardlfd.app.config.OutputConfig
        What to draw.
    submit : callable, optional
        ``submit(fn, *args)`` returns a :class:`Pending` whose result is ``fn(*args)``.
    """

    def __init__(
        self,
        out: Path,
        output: OutputConfig,
        submit: Callable[..., Pending] | None = None,
    ) -> None:
        self.folder = out / "figures"
        self.gif = out / "animation.gif"
        self.output = output
        self.formats: tuple[str, ...] = ("png", "svg") if output.svg else ("png",)
        self._submit = submit
        self._pending: list[Pending] = []
        self._done: list[Path] = []

    def _add(self, fn: Callable[..., list[Path]], *args: Any) -> None:
        job = (self.formats, fn, *args)
        self._pending.append(
            Later(render, job) if self._submit is None else self._submit(render, *job)
        )

    def human(self, human: BehaviourResult) -> None:
        """Figs. 5-8, 11 and 17 (:func:`rewardlfd.report.fig_human.save_human_figures`)."""
        if self.output.figures:
            self._add(save_human_figures, human, self.folder, None, self.formats)

    def identification(self, identification: Identification | None) -> None:
        """Fig. 4, when the robot was identified."""
        if self.output.figures and identification is not None:
            self._add(save_identification_figure, identification, self.folder, self.formats)

    def robot(
        self,
        imitation: MotionResult,
        innovation: MotionResult,
        study: StudyResult,
        generated: bool,
        zmp: bool = True,
    ) -> None:
        """Figs. 12-16 (:func:`rewardlfd.report.fig_robot.save_robot_figures`).

        With ``zmp=False`` Fig. 12 is left to :meth:`zmp` (drawn with the full-body COP).
        """
        if self.output.figures:
            self._add(save_robot_figures, imitation, innovation, study, generated, self.folder,
                      self.formats, zmp)  # fmt: skip

    def zmp(
        self, imitation: MotionResult, innovation: MotionResult, fullbody: FullBodyResult | None
    ) -> None:
        """Fig. 12 with the full-body sole COP beside the chain's ZMP (when the stage ran)."""
        if self.output.figures:
            self._add(save_zmp_figure, imitation, innovation, fullbody_cop(fullbody),
                      self.folder, self.formats)  # fmt: skip

    def animation(
        self, trial: Trial, generated: bool, imitation: MotionResult, innovation: MotionResult
    ) -> None:
        """``animation.gif``: the human ``trial``, the imitation and the innovation."""
        if self.output.animation:
            self._add(_animation, self.gif, trial, generated, imitation, innovation)

    def include(self, paths: list[Path]) -> None:
        """Count figures another job wrote (e.g. :func:`fullbody_figures`)."""
        self._done += paths

    def paths(self) -> list[Path]:
        """Wait for every job; return every file written, sorted.

        Returns
        -------
        list of Path
            The figures and the animation.
        """
        written = list(self._done)
        for job in self._pending:
            written += job.result()
        self._pending, self._done = [], written
        return sorted(set(written))


def fullbody_figures(fullbody: FullBodyResult, out: Path, output: OutputConfig) -> list[Path]:
    """Draw the figures of the full-body stage as ``output`` asks (none without ``figures``).

    Parameters
    ----------
    fullbody : rewardlfd.fullbody.FullBodyResult
        The stage's result.
    out : Path
        The run's output folder.
    output : rewardlfd.app.config.OutputConfig
        What to draw.

    Returns
    -------
    list of Path
        The files written.
    """
    if not output.figures:
        return []
    return render(("png", "svg") if output.svg else ("png",), save_fullbody_figures, fullbody,
                  out / "figures")  # fmt: skip


def _animation(
    path: Path, trial: Trial, generated: bool, imitation: MotionResult, innovation: MotionResult
) -> list[Path]:
    label = "generated human" if generated else "human"
    motions = [
        Motion(
            f"{label}: participant {trial.participant}",
            trial.chain,
            trial.t,
            trial.q,
            (float(trial.foot_m[0]), float(trial.foot_m[1])),
        ),
        *(
            Motion(f"robot: {m.kind}", m.chain, m.t, m.q, m.limits.zmp_m)
            for m in (imitation, innovation)
        ),
    ]
    return [write_animation(path, motions)]


def reduced_line(reduced: Mapping[str, Any]) -> str:
    """Describe a chain reduced from a model and its check against MuJoCo in words."""
    return (
        "masses "
        + " / ".join(f"{v:.3f}" for v in reduced["masses_kg"])
        + " kg, lengths "
        + " / ".join(f"{v:.3f}" for v in reduced["lengths_m"])
        + " m, COM fractions "
        + " / ".join(f"{v:.3f}" for v in reduced["com_fractions"])
        + f"; against MuJoCo: static ZMP within {1000 * reduced['max_zmp_error_m']:.2f} mm, "
        f"inverse-dynamics torques within {100 * reduced['relative_torque_error']:.2f} % of the "
        "largest (the run plans on the chain above)"
    )


def _robot_line(robot: Mapping[str, Any]) -> str:
    """Describe the robot in words: its name, model, mass, sole and postures."""
    parts = [str(robot.get("name", "hoap3"))]
    if robot.get("mjcf"):
        parts.append(f"model {robot['mjcf']}")
    if robot.get("mass_kg") is not None:
        parts.append(f"{robot['mass_kg']:.3f} kg")
    if robot.get("sole_length_m") is not None:
        parts.append(f"sole {1000 * robot['sole_length_m']:.1f} mm")
    for key, word in (("seated_deg", "seated"), ("standing_deg", "standing")):
        if robot.get(key):
            parts.append(f"{word} " + " / ".join(f"{v:.1f}" for v in robot[key]) + "°")
    if robot.get("gain_scale", 1.0) != 1.0:
        parts.append(f"PD gains × {robot['gain_scale']:.3g} of the HOAP-3's")
    return ", ".join(parts)


def _report(
    out: Path,
    summary: Mapping[str, Any],
    demo_set: DemoSet,
    figures: list[tuple[Path, str]],
    config_text: str,
    fullbody: FullBodyResult | None = None,
    objective: tuple[list[tuple[str, str]], list[tuple[str, list[str], list[list[str]]]]]
    | None = None,
    chain: Mapping[str, Mapping[str, Any]] | None = None,
) -> Path:
    d = summary["demonstrations"]
    provenance = {
        "human demonstrations": d["label"],
        "demonstrations folder": d["folder"],
        "files read": d["n_files"],
        "participants": ", ".join(str(p) for p in d["participants"]),
        "robot": _robot_line(summary["robot"]),
        "robot chain": summary["robot"]["chain"],
        **(
            {
                "robot chain reduced from its MJCF": reduced_line(
                    summary["robot"]["reduced_from_mjcf"]
                )
            }
            if summary["robot"].get("reduced_from_mjcf")
            else {}
        ),
        "HOAP-3 recordings": summary["identification"].get("source") or "not found",
        "seed": summary["seed"],
        "configuration sha256": summary["config_sha256"],
        **{f"version of {k}": v for k, v in summary["versions"].items()},
    }
    sections = []
    notes = [*summary["notes"], *summary["human"].get("notes", [])]
    if notes:
        sections.append(("Notes", "\n\n".join(notes)))
    ident = summary["identification"]
    if ident["available"] and ident["notes"]:
        sections.append(("What the HOAP-3 data determine", "\n\n".join(ident["notes"])))
    tables = []
    rows = summary["human"].get("sensitivity") or []
    if rows:
        tables.append(
            (
                "Sensitivity of the group comparison to the RTPM's states and steps\n\n"
                "e: the RMS difference (35) of the two groups' RTPMs; Pe (36): e divided by "
                "the number of states, in percent; p: a permutation p-value, the share of "
                "random relabellings of the trials (p (trials)) or of the participants "
                "(p (participants)) whose e is at least this one; null mean e: "
                "the mean e over those relabellings of the trials, what e of two groups that "
                "do not differ looks like at these group sizes.",
                ["states", "steps", "e", "Pe (%)", "p (trials)", "p (participants)", "null mean e"],
                [
                    [
                        r["n_states"],
                        r["n_steps"],
                        f"{r['e']:.4f}",
                        f"{r['pe_percent']:.4f}",
                        f"{r['p_value']:.3f}",
                        f"{r['p_value_participants']:.3f}",
                        f"{r['null_mean_e']:.4f}",
                    ]
                    for r in rows
                ],
            )
        )
    cop = summary["human"].get("cop_comparison")
    if cop:
        cop_rows = [
            {**r, "file": f"{Path(r['file']).name} rise {r['rise']}"} for r in cop["trials"]
        ]
        cop_rows += [
            {**r, "file": "all post-seat-off samples", "model": m} for m, r in cop["pooled"].items()
        ]
        tables.append(
            (
                "Human ZMP models against the measured centre of pressure (seat-off to standing)",
                ["trial", "model", "samples", "RMSE (cm)", "max (cm)", "outside support (%)"],
                [
                    [
                        r["file"],
                        r["model"],
                        r["n_samples"],
                        f"{100 * r['rmse_m']:.2f}",
                        f"{100 * r['max_m']:.2f}",
                        f"{100 * r['outside_share']:.1f}",
                    ]
                    for r in cop_rows
                ],
            )
        )
    if objective is not None:
        sections = [*objective[0], *sections]  # the headline sentence first
        tables += objective[1]
    against = against_the_method(summary)
    if against:  # first of all, beside the headline table
        sections.insert(0, ("Results that go against the method", "\n\n".join(against)))
    if fullbody is not None:
        section, (heading, columns, table_rows) = fullbody_report_parts(fullbody, chain)
        sections.append(section)
        tables.append((heading, list(columns), table_rows))
    trials = d.get("trials") or []
    if trials:
        tables.append(
            (
                "Demonstration trials used (one row per rise of a recording)\n\n"
                "Onset and seat-off in the recording's own time (from its first frame); "
                "seat-off after onset and the duration (onset to standing) from the rise's "
                "onset.",
                ["file", "rise", "participant", "data", "onset (s, recording)",
                 "seat-off (s, recording)", "seat-off after onset (s)", "seat-off from",
                 "duration from onset (s)"],
                [
                    [
                        t["file"], t["rise"], t["participant"], t["data"].upper()
                        if t["data"] == "generated" else t["data"], f"{t['onset_s']:.2f}",
                        f"{t['seat_off_s']:.2f}", f"{t['seat_off_after_onset_s']:.2f}",
                        t["seat_off_source"], f"{t['duration_s']:.2f}",
                    ]
                    for t in trials
                ],
            )
        )  # fmt: skip
    timings = summary.get("timings_s", {})
    if timings:
        tables.append(_stage_table(timings, summary.get("cache", {})))
    html_text = render_report(
        title="rewardlfd — a humanoid learns to stand up from human demonstrations",
        provenance=provenance,
        generated=bool(d["generated"]),
        headlines=_headline_rows(summary),
        sections=sections,
        figures=figures,
        tables=tables,
        excluded=d["excluded"],
        config_toml=config_text,
        summary=summary,
    )
    return atomic_write_text(out / "report.html", html_text)


def _rounded(timings: Mapping[str, Mapping[str, float]]) -> dict[str, dict[str, float]]:
    return {k: {kind: round(v, 3) for kind, v in t.items()} for k, t in timings.items()}


def _stage_table(
    timings: Mapping[str, Mapping[str, float]], cache: Mapping[str, bool]
) -> tuple[str, list[str], list[list[str]]]:
    """Return the report's table of stage times: wall-clock, CPU time and where each ran."""
    rows = []
    for name, t in timings.items():
        if name == "total":
            continue
        if cache.get(name):  # loading an entry is not the stage's time
            rows.append([name, "cached", "cached", f"from the cache, loaded in {t['wall']:.1f} s"])
            continue
        if "waited" in t:
            side = f" as {int(t['jobs'])} jobs side by side" if t.get("jobs", 1) > 1 else ""
            how = (
                f"in the background{side}, beside the stages before it; the run waited "
                f"{t['waited']:.1f} s"
            )
        else:
            how = "in the run's process"
        rows.append([name, f"{t['wall']:.1f}", f"{t['cpu']:.1f}", how])
    heading = (
        "Seconds per stage (before the outputs were written)\n\nWall: the wall-clock time of "
        "the stage's own work, also when it ran in the background beside the stages before it "
        "(in a worker, in several side by side, or in a process of its own; then the run's wait "
        "for it is said beside). CPU: the processor time of that work, all threads of the "
        "processes that did it and the worker tasks the stage ran (the study's searches), so it "
        "exceeds the wall time when several cores worked and falls below it "
        "when the machine was busy with other work."
    )
    return heading, ["stage", "wall (s)", "CPU (s)", "where it ran"], rows


def finish_summary(
    out: Path,
    timings: Mapping[str, Mapping[str, float]],
    cache_hits: Mapping[str, bool],
    total_s: float,
) -> dict[str, Any]:
    """Rewrite ``summary.json`` with the final per-stage timings and cache hits.

    Parameters
    ----------
    out : Path
        Output folder.
    timings : mapping
        Per stage ``wall``, ``cpu`` (and ``waited``) times (s), as for :func:`write_all`.
    cache_hits : mapping
        Per-stage cache use.
    total_s : float
        The run's wall-clock time (s); background work overlaps the other stages, so it is
        less than the sum of the stages' wall times.

    Returns
    -------
    dict
        The final summary.
    """
    path = out / "summary.json"
    summary: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    summary["timings_s"] = _rounded(timings)
    cpu = sum(t["cpu"] for t in timings.values())
    summary["timings_s"]["total"] = {"wall": round(total_s, 3), "cpu": round(cpu, 3)}
    summary["cache"] = dict(cache_hits)
    atomic_write_json(path, summary)
    return summary
