"""``rewardlfd run``: every stage from the recordings to a robot trajectory, figures and report.

Stages, in order (each timed; the expensive ones cached under ``<out>/.cache`` by a key of all
their inputs, so a re-run reuses them when nothing they depend on has changed):

1. ``demonstrations`` — the user's C3D folder, or the generated default dataset (cached);
2. ``ingest`` — :func:`rewardlfd.mocap.load_demonstrations` (trials used and excluded);
3. ``rtpm`` — :func:`rewardlfd.human.human_behaviour` (rewards, RTPM, Appendix A);
4. ``identify`` — :func:`rewardlfd.hoap3.identify_hoap3` on the HOAP-3 recordings; the robot
   chain is chosen by :func:`rewardlfd.hoap3.robot_chain` (Table 1 when they are not found, said
   in the output);
5. ``imitation``, ``innovation`` — :func:`rewardlfd.optimise.imitate` and
   :func:`~rewardlfd.optimise.innovate`;
6. ``study`` — the 35-posture generality study (Sec. 6.4), its imitations as
   ``dask.distributed`` tasks (:func:`rewardlfd.app.sweep.study_tasks`);
7. ``objective`` — does the imitation fitness prefer held-out human motion over non-human
   motion (:func:`rewardlfd.evaluation.validate_objective`, skipped with one participant); the
   baselines and the imitation-innovation front
   (:func:`rewardlfd.evaluation._baselines.compare_methods`);
8. ``fullbody`` — the recording replayed and every plan (imitation, innovation, the study's
   postures) executed on a full-body HOAP-3 in MuJoCo (:func:`rewardlfd.fullbody.execute_run`);
   needs ``mass_properties.json`` (skipped, and said, without it); not cached (it keeps whole
   simulations for the report's frames);
9. ``outputs`` — trajectories, figures, animation, ``summary.json``, ``report.html``.

Work that does not wait for the stage before it runs beside it, on the machine's other cores:
the identification starts with the run (it needs only the HOAP-3 recordings), the study's dask
cluster opens and warms up beside the stages from the human RTPM to the study, the full-body
execution runs beside the objective stage, and each figure is drawn as soon as the results it
shows exist, in processes forked at the start of the run (:class:`_Jobs`). The results are the
same as one after the other; a stage's time is the time the run spent in it, so for the
identification and the full-body stage it is the wait for their result.

A cache entry that cannot be read, names a type that is not a result, or holds another
stage's result is discarded with a note and recomputed (:func:`rewardlfd.util.cache.cached`). The
result files are written into a staging folder and published as one unit
(:mod:`rewardlfd.util.outdir`).

``summary.json`` holds every headline number; all timings live under its ``timings_s`` key, so
two runs with the same seed and configuration give identical files apart from that key.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from rewardlfd import __version__
from rewardlfd.app.cached_types import ALLOWED
from rewardlfd.app.config import RunConfig, check_config, config_toml
from rewardlfd.app.verify import fullbody_verifier
from rewardlfd.errors import InputError
from rewardlfd.util import cache
from rewardlfd.util.cache import cache_key

if TYPE_CHECKING:
    from rewardlfd.app.config import OutputConfig
    from rewardlfd.app.outputs import Figures, Pending
    from rewardlfd.evaluation import ObjectiveValidation
    from rewardlfd.evaluation._baselines import MethodComparison
    from rewardlfd.fullbody import FullBodyResult
    from rewardlfd.hoap3 import Identification, Recordings
    from rewardlfd.mocap import DemoSet
    from rewardlfd.model import Chain, RobotLimits
    from rewardlfd.optimise import HumanTemplate, MotionResult, StudyResult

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


class _Later:
    """A job run in this process when its result is asked for (no worker processes)."""

    def __init__(self, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
        self.fn, self.args = fn, args

    def result(self) -> Any:
        return self.fn(*self.args)


class _Failed:
    """An :class:`InputError` of a job, in a form that crosses the process boundary."""

    def __init__(self, exc: InputError) -> None:
        self.fields = (exc.file, exc.field, exc.expected, exc.found)


def _call(fn: Callable[..., Any], *args: Any) -> Any:
    try:
        return fn(*args)
    except InputError as exc:  # its constructor's arguments are not its pickled state
        return _Failed(exc)


class _Returned:
    """A job's result, with the :class:`InputError` it raised re-raised here."""

    def __init__(self, future: Any) -> None:
        self.future = future

    def result(self) -> Any:
        value = self.future.result()
        if isinstance(value, _Failed):
            raise InputError(*value.fields)
        return value


class _Jobs:
    """Independent jobs of a run in worker processes forked when the run starts.

    The workers are forked before any other thread of the run exists (the study's cluster, the
    compiled engine's threads), one per core up to four; a job's arguments and result are
    pickled. Where ``fork`` is not available or there is one core, :meth:`submit` returns a job
    that runs in this process when its result is asked for.
    """

    def __init__(self) -> None:
        import multiprocessing as mp

        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
        self.workers = min(cores, 4) if "fork" in mp.get_all_start_methods() else 1
        self._pool: Any = None
        if self.workers >= 2:
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"))
            self._pool.submit(int)  # forks every worker now (a fork pool starts them all at once)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Pending:
        """Start ``fn(*args)``; the returned job's ``result()`` waits for it."""
        if self._pool is None:
            return _Later(fn, args)
        return _Returned(self._pool.submit(_call, fn, *args))

    def close(self) -> None:
        """Wait for the jobs that are running; drop those that have not started."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


@dataclass
class _Started:
    """A stage whose result is being computed elsewhere (or was found in the cache)."""

    name: str
    key: str | None
    job: Pending | None
    result: Any = None
    hit: bool = False


@dataclass
class _Stages:
    """The stages of one run: each timed, its result cached under ``cache_dir`` by its key."""

    log: _Log
    cache_dir: Path
    refresh: bool

    def _note(self, text: str) -> None:
        self.log.info(f"  note: {text}")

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
            result, hit = cache.cached(
                None if key is None else self.cache_dir,
                name,
                key or "",
                lambda: compute(update),
                expected,
                allowed=ALLOWED,
                refresh=self.refresh,
                note=self._note,
            )
            self.log.cache_hits[name] = hit
        return result

    def start(
        self,
        name: str,
        key: str | None,
        expected: type,
        jobs: _Jobs,
        fn: Callable[..., Any],
        *args: Any,
    ) -> _Started:
        """Start stage ``name`` as a job unless its result is cached; :meth:`finish` it later."""
        folder = None if key is None else self.cache_dir
        hit, result = cache.lookup(
            folder,
            name,
            key or "",
            expected,
            allowed=ALLOWED,
            refresh=self.refresh,
            note=self._note,
        )
        if hit:
            return _Started(name, None, None, result, hit=True)
        return _Started(name, key, jobs.submit(fn, *args))

    def finish(self, started: _Started, what: str) -> Any:
        """Time stage ``started.name`` as the wait for its job; cache what the job returned."""
        with self.log.stage(started.name, what):
            if started.job is None:
                result = started.result
            else:
                result = started.job.result()
                if started.key is not None:
                    cache.store(
                        self.cache_dir,
                        started.name,
                        started.key,
                        result,
                        allowed=ALLOWED,
                        note=self._note,
                    )
            self.log.cache_hits[started.name] = started.hit
        return result

    def may_hit(self, name: str) -> bool:
        """Whether the cache holds any entry of stage ``name`` that this run may use."""
        return not self.refresh and any(self.cache_dir.glob(f"{name}-*.npz"))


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
    (:mod:`rewardlfd.util.outdir`), so the folder never mixes the files of two runs.

    Parameters
    ----------
    config : RunConfig
        The validated configuration (:func:`rewardlfd.app.config.load_config`).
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
    from rewardlfd.util.outdir import (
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
    with ExitStack() as stack:
        jobs = _Jobs()  # forked first, before the study's cluster starts its threads
        stack.callback(jobs.close)
        return _stages_with(config, data_dir, staged, stages, jobs, stack)


def _stages_with(
    config: RunConfig,
    data_dir: str | Path | None,
    staged: Path,
    stages: _Stages,
    jobs: _Jobs,
    stack: ExitStack,
) -> dict[str, Any]:
    from rewardlfd import hoap3
    from rewardlfd import human as behaviour
    from rewardlfd import mocap as demos
    from rewardlfd import optimise as engine
    from rewardlfd.app import sweep
    from rewardlfd.report import outputs

    log = stages.log
    notes: list[str] = []
    figures = outputs.Figures(staged, config.output, jobs.submit)

    # 4. robot identification, started now: it needs only the HOAP-3 recordings ------------------
    hoap3_folder, rec = hoap3.find_recordings(config.robot.hoap3_dir)
    if rec is None:
        identify = _Started("identify", None, None)
    else:
        identify = stages.start(
            "identify",
            cache_key(
                "identify",
                _fingerprint(rec.folder, rec.files()),
                config.identify.model_dump(mode="json"),
            ),
            hoap3.Identification,
            jobs,
            rec.identify,
            config.identify,
        )
    study_tasks = stack.enter_context(sweep.StudyTasks(config.engine))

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
    figures.human(human)
    if not stages.may_hit("study"):
        # the study's cluster opens and warms up beside the stages up to the study (from the
        # start of the run it would compete with the ingest and the identification)
        study_tasks.start()
    if human.groups is not None:
        g = human.groups
        log.info(f"  group split: e = {g.e:.4f}, Pe = {100 * g.pe:.4f} %, p = {g.p_value:.3f}")

    # 4. robot identification (its result) ----------------------------------------------------
    identification = stages.finish(identify, "robot identification")
    figures.identification(identification)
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
        lambda _: engine.imitate(
            template, config.engine, chain, limits, verify=fullbody_verifier(config.engine)
        ),
        engine.MotionResult,
    )
    innovation = stages.run(
        "innovation",
        "innovation (differential evolution)",
        robot_key,
        lambda _: engine.innovate(
            imitation, template, config.engine, verify=fullbody_verifier(config.engine)
        ),
        engine.MotionResult,
    )
    figures.animation(demo_set.trials[0], demo_set.generated, imitation, innovation)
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
            map_tasks=study_tasks,
            verify=fullbody_verifier(config.engine),
        ),
        engine.StudyResult,
    )
    study_tasks.release()  # the cluster closes in the background
    log.info(
        f"  robot vs human RTPM: e = {study.e:.4f}, Pe = {100 * study.pe:.4f} %"
        + (f", p = {study.p_value:.3f}" if study.p_value is not None else "")
    )

    # 8. full-body physics, started now: it runs beside the objective stage --------------------
    fullbody_job = None
    if rec is not None and rec.mass_properties is not None:
        fullbody_job = jobs.submit(
            _fullbody, rec, identification, imitation, innovation, study, staged, config.output
        )
    figures.robot(imitation, innovation, study, human.generated)

    # 7. the objective, baselines and the front (not cached: they keep whole simulations) ------
    with log.stage("objective", "objective validation, baselines and the front"):
        validation, comparison = _objective_stage(
            config, demo_set, template, chain, limits, imitation, innovation, notes, log
        )

    # 8. full-body physics (its result) -----------------------------------------------------------
    with log.stage("fullbody", "plans executed on a full-body HOAP-3 (MuJoCo)"):
        fullbody = _fullbody_stage(fullbody_job, figures, len(study.results), notes, log)

    # 9. outputs --------------------------------------------------------------------------------
    with log.stage("outputs", "figures, trajectories, animation, report"):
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
            figures=figures,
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
    from rewardlfd import evaluation as objective
    from rewardlfd.evaluation._baselines import compare_methods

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
        verify=fullbody_verifier(config.engine),
    )
    return validation, comparison


def _fullbody(
    rec: Recordings,
    identification: Identification | None,
    imitation: MotionResult,
    innovation: MotionResult,
    study: StudyResult,
    out: Path,
    output: OutputConfig,
) -> tuple[FullBodyResult, list[Path]]:
    """Replay the recording, execute every plan in MuJoCo and draw the stage's figures (a job)."""
    from rewardlfd import fullbody as robot
    from rewardlfd.app.outputs import fullbody_figures
    from rewardlfd.model import hoap3_table1

    chain_zmp = None
    chains = None
    if identification is not None:
        chain_zmp = {
            "identified": identification.zmp_identified,
            "table1": identification.zmp_table1,
        }
        # the replay compares the full-body COM with both chains' (standing and seated)
        chains = {"identified": identification.chain, "table1": hoap3_table1()}
    result = robot.execute_run(
        imitation,
        innovation,
        study.results,
        chain_zmp=chain_zmp,
        chains=chains,
        mass_properties=rec.mass_properties,
        recordings=rec.folder,
    )
    return result, fullbody_figures(result, out, output)


def _fullbody_stage(
    job: Pending | None, figures: Figures, n_postures: int, notes: list[str], log: _Log
) -> FullBodyResult | None:
    """Wait for the full-body job; without the mass properties note that it was skipped."""
    if job is None:
        notes.append(
            "full-body execution skipped: the HOAP-3 mass properties (mass_properties.json) "
            "were not found"
        )
        log.info(f"  note: {notes[-1]}")
        return None
    result, paths = job.result()
    figures.include(paths)
    outcomes = {o.name: o for o in result.outcomes}
    for name in ("imitation", "innovation"):
        if name in outcomes:
            log.info(f"  full-body physics: {name} {outcomes[name].outcome}")
    stood = sum(o.stood for name, o in outcomes.items() if name.startswith("posture_"))
    log.info(f"  full-body physics: {stood} of {n_postures} study postures stood")
    return result
