"""``rewardlfd run``: every stage from the recordings to a robot trajectory, figures and report.

Stages, in order (each timed; the expensive ones cached under ``<out>/.cache`` by a key of all
their inputs, so a re-run reuses them when nothing they depend on has changed):

1. ``demonstrations`` — the user's C3D folder, or the generated default dataset (cached);
2. ``ingest`` — :func:`rewardlfd.demos.load_demonstrations` (trials used and excluded);
3. ``rtpm`` — :func:`rewardlfd.behaviour.human_behaviour` (rewards, RTPM, Appendix A);
4. ``identify`` — :func:`rewardlfd.hoap3.identify_hoap3` on the HOAP-3 recordings; the robot
   chain is chosen by :func:`rewardlfd.hoap3.robot_chain` (Table 1 when they are not found, said
   in the output);
5. ``imitation``, ``innovation`` — :func:`rewardlfd.engine.imitate` and
   :func:`~rewardlfd.engine.innovate`;
6. ``study`` — the 35-posture generality study (Sec. 6.4), its imitations as
   ``dask.distributed`` tasks (:func:`rewardlfd.sweep.study_tasks`);
7. ``objective`` — does the imitation fitness prefer held-out human motion over non-human
   motion (:func:`rewardlfd.objective.validate_objective`, skipped with one participant); the
   baselines and the imitation-innovation front
   (:func:`rewardlfd.engine._baselines.compare_methods`);
8. ``fullbody`` — the recording replayed and every plan (imitation, innovation, the study's
   postures) executed on a full-body HOAP-3 in MuJoCo (:func:`rewardlfd.robot.execute_run`);
   needs ``mass_properties.json`` (skipped, and said, without it); not cached (it keeps whole
   simulations for the report's frames);
9. ``outputs`` — trajectories, figures, animation, ``summary.json``, ``report.html``.

A cache entry that cannot be read, names a type that is not a result, or holds another
stage's result is discarded with a note and recomputed (:func:`rewardlfd.cache.cached`). The
result files are written into a staging folder and published as one unit
(:mod:`rewardlfd.outdir`).

``summary.json`` holds every headline number; all timings live under its ``timings_s`` key, so
two runs with the same seed and configuration give identical files apart from that key.
"""

from __future__ import annotations

import hashlib
import platform
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from rewardlfd import __version__
from rewardlfd.cache import cache_key, cached
from rewardlfd.config import RunConfig, check_config, config_toml
from rewardlfd.errors import InputError

if TYPE_CHECKING:
    from rewardlfd.demos import DemoSet
    from rewardlfd.engine import HumanTemplate, MotionResult, StudyResult
    from rewardlfd.engine._baselines import MethodComparison
    from rewardlfd.hoap3 import Identification, Recordings
    from rewardlfd.model import Chain, RobotLimits
    from rewardlfd.objective import ObjectiveValidation
    from rewardlfd.robot import FullBodyResult

__all__ = ["STAGES", "RunResult", "run"]

T = TypeVar("T")

STAGES = (
    "demonstrations",
    "ingest",
    "rtpm",
    "identify",
    "imitation",
    "innovation",
    "study",
    "objective",
    "fullbody",
    "outputs",
)


@dataclass
class _Log:
    """Progress and messages of a run: a live status on a terminal, quiet otherwise."""

    quiet: bool = False
    verbose: bool = False
    timings: dict[str, float] = field(default_factory=dict)
    cache_hits: dict[str, bool] = field(default_factory=dict)
    console: Any = None

    def __post_init__(self) -> None:
        from rich.console import Console

        # markup off: paths and labels from the user's files are printed as they are
        self.console = Console(
            stderr=True, quiet=self.quiet, highlight=False, markup=False, soft_wrap=True
        )

    def info(self, message: str) -> None:
        self.console.print(message)

    def detail(self, message: str) -> None:
        if self.verbose:
            self.console.print(f"  {message}", style="dim")

    @contextmanager
    def stage(self, name: str, what: str) -> Iterator[Callable[[str], None]]:
        """Time a stage; on a terminal show a live status, which the yielded function updates."""
        start = time.perf_counter()
        number = STAGES.index(name) + 1
        label = f"[{number}/{len(STAGES)}] {what}"
        if self.console.is_terminal and not self.quiet:
            with self.console.status(label, spinner="dots") as status:
                yield lambda detail: status.update(f"{label} — {detail}")
        else:
            yield lambda detail: None
        seconds = time.perf_counter() - start
        self.timings[name] = self.timings.get(name, 0.0) + seconds
        hit = " (cached)" if self.cache_hits.get(name) else ""
        self.info(f"{label} — {seconds:.1f} s{hit}")


@dataclass(frozen=True)
class RunResult:
    """What :func:`run` wrote and computed.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    summary : dict
        The content of ``summary.json``.
    files : tuple of Path
        Every file written (besides the cache).
    """

    out_dir: Path
    summary: dict[str, Any]
    files: tuple[Path, ...]


def _versions() -> dict[str, str]:
    out = {"rewardlfd": __version__, "python": platform.python_version()}
    for name in ("numpy", "scipy", "numba", "ezc3d", "matplotlib", "pydantic"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def _fingerprint(folder: Path, files: list[Path]) -> list[tuple[str, str]]:
    """Content hashes of the input files (names relative to ``folder``)."""
    rows = []
    for path in files:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        rows.append((path.relative_to(folder).as_posix(), digest))
    return rows


@dataclass
class _Stages:
    """The stages of one run: each timed, its result cached under ``cache_dir`` by its key."""

    log: _Log
    cache_dir: Path
    refresh: bool

    def run(
        self,
        name: str,
        what: str,
        key: str | None,
        compute: Callable[[Callable[[str], None]], T],
        expected: type,
    ) -> T:
        """Time stage ``name`` and return its cached (unless ``key`` is None) or computed result.

        ``compute`` receives a function that updates the stage's live status.
        """
        with self.log.stage(name, what) as update:
            result, hit = cached(
                None if key is None else self.cache_dir,
                name,
                key or "",
                lambda: compute(update),
                expected,
                refresh=self.refresh,
                note=lambda text: self.log.info(f"  note: {text}"),
            )
            self.log.cache_hits[name] = hit
        return result


def run(
    config: RunConfig,
    out_dir: str | Path = "rewardlfd-out",
    data_dir: str | Path | None = None,
    *,
    quiet: bool = False,
    verbose: bool = False,
    use_cache: bool = True,
) -> RunResult:
    """Run the whole method and write every output into ``out_dir``.

    The output folder is checked and locked before any work (a second run into it is refused);
    the result is written into a hidden staging folder and published as one unit at the end
    (:mod:`rewardlfd.outdir`), so the folder never mixes the files of two runs.

    Parameters
    ----------
    config : RunConfig
        The validated configuration (:func:`rewardlfd.config.load_config`).
    out_dir : str or Path, optional
        Output folder (created).
    data_dir : str or Path, optional
        A folder of C3D trials; overrides ``config.data.folder``. Without either, the generated
        default dataset is used (and labelled as generated everywhere).
    quiet, verbose : bool, optional
        No progress output at all / more detail per stage.
    use_cache : bool, optional
        Reuse stage results cached under ``out_dir/.cache`` when their inputs are unchanged;
        ``False`` recomputes every stage and overwrites its cache entry.

    Returns
    -------
    RunResult
        The summary and the files written.

    Raises
    ------
    InputError
        If the output folder cannot be written or is in use, or an input is bad.
    """
    from rewardlfd.outdir import (
        JOURNAL,
        check_output_dir,
        output_lock,
        publish,
        recover,
        staging_dir,
    )

    check_config(config)
    out = check_output_dir(out_dir, "output folder")
    log = _Log(quiet=quiet, verbose=verbose)
    with output_lock(out):
        for line in recover(out):
            log.info(f"  note: {line}")
        stages = _Stages(log, out / ".cache", refresh=not use_cache)
        staged = staging_dir(out)
        try:
            summary = _run_stages(config, data_dir, staged, stages)
            files = publish(staged, out)
        finally:
            # kept while a publication is under way: the next run completes it from there
            if staged.exists() and not (out / JOURNAL).exists():
                shutil.rmtree(staged, ignore_errors=True)
    log.info(f"wrote {len(files)} files into {out}")
    return RunResult(out, summary, tuple(files))


def _run_stages(
    config: RunConfig, data_dir: str | Path | None, staged: Path, stages: _Stages
) -> dict[str, Any]:
    """Every stage of :func:`run`, writing the result files into ``staged``."""
    from rewardlfd import behaviour, demos, engine, hoap3, sweep

    log = stages.log
    notes: list[str] = []

    # 1. demonstrations ---------------------------------------------------------------------
    with log.stage("demonstrations", "demonstrations"):
        folder_text = str(data_dir) if data_dir is not None else config.data.folder
        if folder_text:
            folder = Path(folder_text)
            if not folder.is_dir():
                raise InputError(folder, "data folder", "a folder of C3D trials")
        else:
            cache_root = config.data.cache_dir or None
            folder = demos.default_dataset(cache_root, seed=config.data.generator_seed)
        inputs = demos.input_files(folder, config.demos)
        fingerprint = _fingerprint(folder, inputs)
        n_trial_files = sum(1 for p in inputs if p.name != config.demos.participants_file)
        log.detail(f"{folder}: {n_trial_files} trial files")

    # 2. ingest -------------------------------------------------------------------------------
    ingest_key = cache_key("ingest", fingerprint, config.demos.model_dump(mode="json"))
    demo_set = stages.run(
        "ingest",
        "ingest the trials",
        ingest_key,
        lambda _: demos.load_demonstrations(folder, config.demos),
        demos.DemoSet,
    )
    kind = "GENERATED" if demo_set.generated else "recorded"
    log.info(
        f"  demonstrations ({kind}): {len(demo_set.trials)} trials used, "
        f"{len(demo_set.excluded)} excluded — {folder}"
    )
    for ex in demo_set.excluded:
        log.detail(f"excluded {ex.file}: {ex.reason}")

    # 3. human behaviour ------------------------------------------------------------------------
    rtpm_key = cache_key(
        "rtpm",
        ingest_key,
        {**config.rtpm.model_dump(mode="json"), "human": config.human.model_dump(mode="json")},
    )
    human = stages.run(
        "rtpm",
        "rewards and RTPM of the humans",
        rtpm_key,
        lambda _: behaviour.human_behaviour(demo_set, config.rtpm, config.human),
        behaviour.BehaviourResult,
    )
    if human.groups is not None:
        g = human.groups
        log.info(f"  group split: e = {g.e:.4f}, Pe = {100 * g.pe:.4f} %, p = {g.p_value:.3f}")

    # 4. robot identification ---------------------------------------------------------------------
    hoap3_folder, rec = hoap3.find_recordings(config.robot.hoap3_dir)
    identification = stages.run(
        "identify",
        "robot identification",
        None
        if rec is None
        else cache_key(
            "identify",
            _fingerprint(rec.folder, rec.files()),
            config.identify.model_dump(mode="json"),
        ),
        lambda _: None if rec is None else rec.identify(config.identify),
        hoap3.Identification,
    )
    robot = hoap3.robot_chain(config.robot.chain, config.identify, identification, hoap3_folder)
    if robot.note is not None:
        notes.append(robot.note)
        log.info(f"  note: {robot.note}")
    if identification is not None:
        log.info(
            f"  identification: ZMP RMSE {1000 * identification.zmp_rmse_m:.1f} mm "
            f"(Table 1: {1000 * identification.table1_zmp_rmse_m:.1f} mm)"
        )
    chain, limits = robot.chain, robot.limits
    log.info(f"  robot chain: {robot.name}; torque limits {limits.torque_nm[0]:.2f} N·m per joint")

    # 5. imitation and innovation --------------------------------------------------------------
    template = engine.HumanTemplate.from_rtpm(human.rtpm)
    robot_key = cache_key(
        "robot", rtpm_key, repr(chain), repr(limits), config.engine.model_dump(mode="json")
    )
    imitation = stages.run(
        "imitation",
        "imitation (differential evolution)",
        robot_key,
        lambda _: engine.imitate(template, config.engine, chain, limits),
        engine.MotionResult,
    )
    innovation = stages.run(
        "innovation",
        "innovation (differential evolution)",
        robot_key,
        lambda _: engine.innovate(imitation, template, config.engine),
        engine.MotionResult,
    )
    for res in (imitation, innovation):
        state = "feasible" if res.feasible else "INFEASIBLE"
        log.info(f"  {res.kind}: mean reward {res.mean_reward:.4f}, {state}")

    # 6. generality study -----------------------------------------------------------------------
    study = stages.run(
        "study",
        f"{config.engine.study_pairs}-posture study",
        robot_key,
        lambda update: engine.posture_study(
            template,
            config.engine,
            chain,
            limits,
            progress=lambda done, total: update(f"imitation {done} of {total}"),
            map_tasks=sweep.study_tasks(config.engine),
        ),
        engine.StudyResult,
    )
    log.info(
        f"  robot vs human RTPM: e = {study.e:.4f}, Pe = {100 * study.pe:.4f} %"
        + (f", p = {study.p_value:.3f}" if study.p_value is not None else "")
    )

    # 7. the objective, baselines and the front (not cached: they keep whole simulations) ------
    with log.stage("objective", "objective validation, baselines and the front"):
        validation, comparison = _objective_stage(
            config, demo_set, template, chain, limits, imitation, innovation, notes, log
        )

    # 8. full-body physics ------------------------------------------------------------------------
    with log.stage("fullbody", "plans executed on a full-body HOAP-3 (MuJoCo)"):
        fullbody = _fullbody_stage(rec, identification, imitation, innovation, study, notes, log)

    # 9. outputs --------------------------------------------------------------------------------
    with log.stage("outputs", "figures, trajectories, animation, report"):
        from rewardlfd.report import outputs

        summary = {
            "rewardlfd": __version__,
            "seed": config.seed,
            "demonstrations": {
                "generated": bool(demo_set.generated),
                "label": "GENERATED (not recorded)" if demo_set.generated else "recorded",
                "folder": str(folder),
                "n_files": n_trial_files,
                "trials": [
                    {
                        "file": Path(t.file).name,
                        "rise": t.rise,
                        "participant": t.participant,
                        "data": "generated" if t.generated else "recorded",
                        "onset_s": t.onset_s,
                        "seat_off_s": float(t.t[t.seat_off]),
                        "seat_off_source": t.seat_off_source,
                        "duration_s": float(t.t[-1]),
                    }
                    for t in demo_set.trials
                ],
            },
            "notes": notes,
        }
        outputs.write_all(
            staged,
            config=config,
            config_text=config_toml(config),
            summary=summary,
            demo_set=demo_set,
            human=human,
            identification=identification,
            chain_name=robot.name,
            imitation=imitation,
            innovation=innovation,
            study=study,
            fullbody=fullbody,
            validation=validation,
            comparison=comparison,
            timings=log.timings,
            cache_hits=log.cache_hits,
            versions=_versions(),
        )
    # the outputs stage's own time is known only now; rewrite summary.json with it
    return outputs.finish_summary(staged, log.timings, log.cache_hits)


def _objective_stage(
    config: RunConfig,
    demo_set: DemoSet,
    template: HumanTemplate,
    chain: Chain,
    limits: RobotLimits,
    imitation: MotionResult,
    innovation: MotionResult,
    notes: list[str],
    log: _Log,
) -> tuple[ObjectiveValidation | None, MethodComparison]:
    """Validate the objective (two or more participants), compare the methods, sweep the front."""
    from rewardlfd import objective
    from rewardlfd.engine._baselines import compare_methods

    validation = None
    if len({t.participant for t in demo_set.trials}) >= 2:
        validation = objective.validate_objective(
            demo_set, config.rtpm, config.objective, config.human, config.engine
        )
        for row in validation.rows:
            if row.horizon == config.engine.horizon:
                log.info(
                    f"  objective '{validation.fitness}' at the run's horizon {row.horizon}: "
                    f"rank AUC {row.auc:.3f} "
                    f"human vs non-human, {100 * row.better_than_median:.0f} % of non-human "
                    "motions better than the median human"
                )
    else:
        notes.append("objective validation skipped: it leaves one participant out of two or more")
        log.info(f"  note: {notes[-1]}")
    comparison = compare_methods(
        [t.q for t in demo_set.trials],
        template,
        config.engine,
        chain,
        limits,
        imitation,
        innovation,
        config.front,
        config.baselines,
    )
    return validation, comparison


def _fullbody_stage(
    rec: Recordings | None,
    identification: Identification | None,
    imitation: MotionResult,
    innovation: MotionResult,
    study: StudyResult,
    notes: list[str],
    log: _Log,
) -> FullBodyResult | None:
    """Replay the recording and execute every plan in MuJoCo (needs the mass properties)."""
    if rec is None or rec.mass_properties is None:
        notes.append(
            "full-body execution skipped: the HOAP-3 mass properties (mass_properties.json) "
            "were not found"
        )
        log.info(f"  note: {notes[-1]}")
        return None
    from rewardlfd import robot

    chain_zmp = None
    if identification is not None:
        chain_zmp = {
            "identified": identification.zmp_identified,
            "table1": identification.zmp_table1,
        }
    result = robot.execute_run(
        imitation,
        innovation,
        study.results,
        chain_zmp=chain_zmp,
        mass_properties=rec.mass_properties,
        recordings=rec.folder,
    )
    outcomes = {o.name: o for o in result.outcomes}
    for name in ("imitation", "innovation"):
        if name in outcomes:
            log.info(f"  full-body physics: {name} {outcomes[name].outcome}")
    stood = sum(o.stood for name, o in outcomes.items() if name.startswith("posture_"))
    log.info(f"  full-body physics: {stood} of {len(study.results)} study postures stood")
    return result
