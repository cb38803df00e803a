"""``rewardlfd run``: every stage from the recordings to a robot trajectory, figures and report.

The stages are declared as data (:data:`_TABLE`, one :class:`Stage` each) and run by one loop
(:func:`_execute`) that times each stage, looks up and stores its cache entry, starts the
background stages on the run's executor and waits on what a stage needs. In order (the expensive
ones cached under ``<out>/.cache`` by a key of all their inputs, so a re-run reuses them when
nothing they depend on has changed):

1. ``demonstrations`` — the user's C3D folder, or the generated default dataset (cached);
2. ``ingest`` — :func:`rewardlfd.mocap.load_demonstrations` (trials used and excluded);
3. ``rtpm`` — :func:`rewardlfd.human.human_behaviour` (rewards, RTPM, Appendix A);
4. ``identify`` — :func:`rewardlfd.hoap3.identify_hoap3` on the HOAP-3 recordings;
5. ``kernel`` — the compiled kernel made ready in a process of its own from the start of the
   run (:func:`rewardlfd.optimise.prepare_kernel_elsewhere`): numba compiles it on a first run
   into its cache, which this process and the workers then load;
6. ``robot`` — the robot (:func:`rewardlfd.app.robot.run_robot`): the HOAP-3's chain chosen by
   :func:`rewardlfd.hoap3.robot_chain` (Table 1 when its recordings are not found, said in the
   output), or another robot's reduced from its MJCF, with its seated posture and chair;
7. ``imitation``, ``innovation`` — :func:`rewardlfd.optimise.imitate` and
   :func:`~rewardlfd.optimise.innovate`;
8. ``study`` — the 35-posture generality study (Sec. 6.4), its imitations as tasks on the run's
   executor (:meth:`rewardlfd.util.jobs.Jobs.map_tasks`), or on the ``dask.distributed``
   scheduler at ``engine.study_scheduler`` (:func:`rewardlfd.app.sweep.study_tasks`);
9. ``objective`` — does the imitation fitness prefer held-out human motion over non-human
   motion (:func:`rewardlfd.evaluation.validate_objective`, skipped with one participant); the
   baselines and the imitation-innovation front
   (:func:`rewardlfd.evaluation._baselines.compare_methods`);
10. ``fullbody`` — the recording replayed and every plan (imitation, innovation, the study's
   postures) executed on a full-body HOAP-3 in MuJoCo (:func:`rewardlfd.fullbody.execute_run`);
   needs ``mass_properties.json`` (skipped, and said, without it); for another robot, every
   plan on its own MJCF (:func:`rewardlfd.robots.verify`), the plans shared out over the
   workers side by side; not cached (it keeps whole simulations for the report's frames);
11. ``outputs`` — trajectories, figures, animation, ``summary.json``, ``report.html``.

Work that does not wait for the stage before it runs beside it, on the machine's other cores, in
the worker processes of the run's one executor (:class:`rewardlfd.util.jobs.Jobs`, forked at the
start of the run): the identification and the kernel's compilation start with the run (they
need only the HOAP-3 recordings and the settings), the study's searches are its tasks, the
full-body execution runs beside the objective stage, and each figure is drawn as soon as the
results it shows exist. The results are the same as one after the other. A stage's time is its
work's wall-clock and CPU time: the time the run spent in it, or for a background stage the time
its job took in its worker (beside the wait for its result; for parts side by side, the longest
part and then their join). Long work shows its progress on stderr
(:mod:`rewardlfd.util.progress`): DE generations, posture pairs, values of ``ρ``; the
background identification reports its generations through the progress relay.

A cache entry that cannot be read, names a type that is not a result, holds another stage's
result, or holds NaN or inf where its result cannot (:data:`rewardlfd.app.cached_types.FINITE`)
is discarded with a note and recomputed (:func:`rewardlfd.util.cache.cached`). The
result files are written into a staging folder and published as one unit
(:mod:`rewardlfd.util.outdir`).

``summary.json`` holds every headline number; all timings live under its ``timings_s`` key, so
two runs with the same seed and configuration give identical files apart from that key.
"""

from __future__ import annotations

import hashlib
import json
import platform
import shutil
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property, partial
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from rewardlfd import __version__, hoap3, robots
from rewardlfd import evaluation as objective
from rewardlfd import fullbody as physics
from rewardlfd import human as behaviour
from rewardlfd import mocap as demos
from rewardlfd import optimise as engine
from rewardlfd.app import outputs, sweep
from rewardlfd.app.cached_types import ALLOWED, FINITE
from rewardlfd.app.config import OutputConfig, RunConfig, check_config
from rewardlfd.app.outputs import Demonstrations, Figures, RunResults
from rewardlfd.app.robot import RunRobot, run_robot
from rewardlfd.app.verify import fullbody_verifier
from rewardlfd.errors import InputError
from rewardlfd.evaluation._baselines import compare_methods
from rewardlfd.model import hoap3_table1
from rewardlfd.util import cache
from rewardlfd.util.cache import cache_key
from rewardlfd.util.extras import MissingExtra
from rewardlfd.util.io import json_ready
from rewardlfd.util.jobs import Jobs, Joined, Pending
from rewardlfd.util.outdir import (
    JOURNAL,
    check_output_dir,
    output_lock,
    publish,
    recover,
    staging_dir,
)
from rewardlfd.util.progress import Callback, Display, Relay, StageTime, stage_time, timed_call

__all__ = ["STAGES", "RunResult", "Stage", "run"]

Status = Callable[[str], None]
"""Updates the live status line of the stage under way."""

_HEARTBEAT_S = 30.0
"""How often a wait for background work says how long that work has run (not on a terminal)."""


@dataclass
class _Log:
    """Messages, progress and the time of every stage of a run (:mod:`rewardlfd.util.progress`).

    ``timings`` holds the wall-clock and CPU time of each stage's work: for a foreground stage
    the time the run spent in it (CPU: this process and the worker tasks it ran); for a
    background stage the time its job took in the worker that ran it, and ``waited`` the time
    the run then waited for it.
    """

    quiet: bool = False
    verbose: bool = False
    timings: dict[str, StageTime] = field(default_factory=dict)
    waited: dict[str, float] = field(default_factory=dict)
    jobs: dict[str, int] = field(default_factory=dict)
    cache_hits: dict[str, bool] = field(default_factory=dict)
    display: Display = field(init=False)

    def __post_init__(self) -> None:
        self.display = Display(quiet=self.quiet)

    def info(self, message: str) -> None:
        self.display.print(message)

    def note(self, message: str) -> None:
        self.info(f"  note: {message}")

    def detail(self, message: str) -> None:
        if self.verbose:
            self.display.print(f"  {message}", style="dim")

    @contextmanager
    def stage(self, name: str, what: str, background: bool = False) -> Iterator[_StageLog]:
        """Time a stage and show its live line; say its time when it ends."""
        number = STAGES.index(name) + 1
        label = f"[{number}/{len(STAGES)}] {what}"
        with self.display.status(label) as status, stage_time() as spent:
            handle = _StageLog(status)
            yield handle
        took = spent()
        hit = self.cache_hits.get(name, False)
        if background and handle.job is not None:
            self.waited[name] = took.wall_s
            took = handle.job
            side = ""
            if handle.parts > 1:
                self.jobs[name] = handle.parts
                side = f", {handle.parts} jobs side by side"
            self.info(
                f"{label} — {took.wall_s:.1f} s in the background{side} (CPU "
                f"{took.cpu_s:.1f} s); waited {self.waited[name]:.1f} s for it"
            )
        else:
            took = StageTime(took.wall_s, took.cpu_s + handle.worker_cpu_s)
            self.info(
                f"{label} — {took.wall_s:.1f} s (CPU {took.cpu_s:.1f} s)"
                + (" (cached)" if hit else "")
            )
        self.timings[name] = took


@dataclass
class _StageLog:
    """What a stage under way reports: its live line, the time of its job and worker tasks."""

    status: Status
    job: StageTime | None = None
    worker_cpu_s: float = 0.0
    parts: int = 1


class _TimedTask:
    """A task of :meth:`~rewardlfd.util.jobs.Jobs.map_tasks` returning its time with its result."""

    def __init__(self, fn: Callable[..., Any]) -> None:
        self.fn = fn

    def __call__(self, item: Any, *args: Any) -> tuple[Any, StageTime]:
        return timed_call(self.fn, item, *args)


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
class _Run:
    """What the stages of one run share: its settings, executor, figures and results so far."""

    config: RunConfig
    data_dir: str | Path | None
    staged: Path
    log: _Log
    jobs: Jobs
    cache_dir: Path
    refresh: bool
    figures: Figures
    hoap3_folder: Path | None
    recordings: hoap3.Recordings | None
    relay: Relay
    done: dict[str, Any] = field(default_factory=dict)
    current: _StageLog | None = None
    keys: dict[str, str | None] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)

    def note(self, text: str) -> None:
        """Say ``text`` now and keep it in the summary's notes."""
        self.notes.append(text)
        self.log.note(text)

    @cached_property
    def template(self) -> engine.HumanTemplate:
        """The human RTPM as the optimiser's template."""
        return engine.HumanTemplate.from_rtpm(self.done["rtpm"].rtpm)

    @cached_property
    def verify(self) -> engine.Verifier | None:
        """The full-body check ``[engine] verify`` asks for, built once for every search."""
        return fullbody_verifier(self.config.engine, self.config.fullbody)

    @cached_property
    def robot(self) -> RunRobot:
        """The robot of the run (chain, limits, postures, gains), once identification is done."""
        trials = self.done["ingest"].trials
        human_q = [t.q for t in trials]
        if self.config.robot.is_hoap3:
            return run_robot(
                self.config, self.done["identify"], self.hoap3_folder, human_q,
                recordings=self.recordings,
            )  # fmt: skip
        with self.log.display.counter("seated postures tried by the planner") as progress:
            return run_robot(
                self.config, None, None, human_q, template=self.template, progress=progress
            )

    def map_study(self) -> Callable[..., list[Any]]:
        """How the study maps its searches: the run's executor, or the configured scheduler.

        On the executor every search is timed where it ran, and its CPU time is added to the
        stage's (a scheduler's workers are not counted).
        """
        if self.config.engine.study_scheduler:
            return sweep.study_tasks(self.config.engine)
        return self.timed_map

    def timed_map(
        self,
        fn: Callable[..., Any],
        items: Sequence[Any],
        *args: Any,
        progress: Callable[[int, int], None] | None = None,
    ) -> list[Any]:
        """:meth:`Jobs.map_tasks`, each task's CPU time added to the stage under way."""
        out = []
        for done in self.jobs.map_tasks(_TimedTask(fn), items, *args, progress=progress):
            if isinstance(done, BaseException):
                out.append(done)
                continue
            result, took = done
            if self.current is not None:
                self.current.worker_cpu_s += took.cpu_s
            out.append(result)
        return out


@dataclass(frozen=True)
class Stage:
    """One stage of a run, as :func:`_execute` runs it.

    Attributes
    ----------
    name : str
        Its name in :data:`STAGES`, the timings and the cache.
    what : str
        What it does, in words (``{pairs}``: the study's posture pairs).
    compute : callable
        ``compute(run, status)``: the stage's result; for a background stage, the job to start
        as ``(fn, args)``, its parts to run side by side (:class:`_Parts`), a job on a thread
        of this process (:class:`_Thread`), or None for no job (its result is None).
    key : callable, optional
        ``key(run)``: the cache key of the stage from the results so far (None: not cached).
    expected : type, optional
        The type of its result; None: the stage is never cached.
    needs : tuple of str
        The stages whose results it uses (each declared before it).
    background : bool
        Started on the executor as soon as what it needs is done; its time is the wait for its
        result at its place in the table.
    then : callable, optional
        ``then(run, result)``: what the run says and starts once the result is there; returns
        the value kept as the stage's result.
    """

    name: str
    what: str
    compute: Callable[[_Run, Status], Any]
    key: Callable[[_Run], str | None] | None = None
    expected: type | None = None
    needs: tuple[str, ...] = ()
    background: bool = False
    then: Callable[[_Run, Any], Any] | None = None


@dataclass(frozen=True)
class _Parts:
    """A background stage's work as jobs side by side on the executor, joined in this process.

    Attributes
    ----------
    calls : tuple of (callable, tuple)
        Each part as ``(fn, args)``.
    join : callable
        ``join(results)``: the stage's result from the parts' results, in order.
    """

    calls: tuple[tuple[Callable[..., Any], tuple[Any, ...]], ...]
    join: Callable[[list[Any]], Any]


@dataclass(frozen=True)
class _Thread:
    """A background stage's job on a thread of this process (it waits on another process).

    ``fn(*args)`` returns the result and its :class:`~rewardlfd.util.progress.StageTime`.
    """

    fn: Callable[..., tuple[Any, StageTime]]
    args: tuple[Any, ...]


@dataclass
class _Started:
    """A background stage whose result is being computed (or was found in the cache)."""

    key: str | None
    job: Pending | None
    result: Any = None
    hit: bool = False
    started: float = 0.0
    join: Callable[[list[Any]], Any] | None = None


def _execute(run: _Run, table: tuple[Stage, ...]) -> None:
    """Run the stages of ``table`` in order, each timed, cached and started as it declares."""
    started: dict[str, _Started] = {}

    def start_ready() -> None:
        for stage in table:
            if stage.background and stage.name not in started:
                if all(need in run.done for need in stage.needs):
                    started[stage.name] = _start(run, stage)

    start_ready()
    for stage in table:
        missing = [need for need in stage.needs if need not in run.done]
        if missing:
            raise RuntimeError(f"stage {stage.name} needs {missing}, declared after it")
        robot = "HOAP-3" if run.config.robot.is_hoap3 else run.config.robot.name
        what = stage.what.format(pairs=run.config.engine.study_pairs, robot=robot)
        with run.log.stage(stage.name, what, stage.background) as handle:
            run.current = handle
            if stage.background:
                result = _finish(run, stage, started[stage.name], handle)
            else:
                result = _compute(run, stage, handle.status)
            run.current = None
        run.done[stage.name] = result
        if stage.then is not None:
            run.done[stage.name] = stage.then(run, result)
        start_ready()


def _compute(run: _Run, stage: Stage, status: Status) -> Any:
    """Return a foreground stage's result: from its cache entry, or computed (and stored)."""
    key = None if stage.key is None else stage.key(run)
    run.keys[stage.name] = key
    if stage.expected is None:
        return stage.compute(run, status)
    result, hit = cache.cached(
        None if key is None else run.cache_dir,
        stage.name,
        key or "",
        lambda: stage.compute(run, status),
        stage.expected,
        allowed=ALLOWED,
        finite=FINITE,
        refresh=run.refresh,
        note=run.log.note,
    )
    run.log.cache_hits[stage.name] = hit
    return result


def _start(run: _Run, stage: Stage) -> _Started:
    """Start a background stage on the executor unless its result is cached (or it has no job)."""
    key = None if stage.key is None else stage.key(run)
    run.keys[stage.name] = key
    hit, result = cache.lookup(
        None if key is None else run.cache_dir,
        stage.name,
        key or "",
        stage.expected,
        allowed=ALLOWED,
        finite=FINITE,
        refresh=run.refresh,
        note=run.log.note,
    )
    if hit:
        return _Started(None, None, result, hit=True)
    call = stage.compute(run, lambda detail: None)
    if call is None:
        return _Started(key, None)
    if isinstance(call, _Thread):
        job = run.jobs.submit_thread(call.fn, *call.args)
        return _Started(key, job, started=time.monotonic())
    if isinstance(call, _Parts):
        parts = Joined([run.jobs.submit(timed_call, fn, *args) for fn, args in call.calls])
        return _Started(key, parts, started=time.monotonic(), join=call.join)
    return _Started(key, run.jobs.submit(timed_call, call[0], *call[1]), started=time.monotonic())


def _wait(run: _Run, started: _Started, status: Status) -> Any:
    """Wait for a job, saying how long it has run: on the live line, or every half minute."""
    job = started.job
    said = time.monotonic()
    while isinstance(job, Future | Joined):
        try:
            return job.result(timeout=1.0)
        except FutureTimeout:
            running = time.monotonic() - started.started
            status(f"running in the background for {running:.0f} s")
            if not run.log.display.live and time.monotonic() - said >= _HEARTBEAT_S:
                run.log.info(f"    still running in the background ({running:.0f} s)")
                said = time.monotonic()
    assert job is not None
    return job.result()


def _finish(run: _Run, stage: Stage, started: _Started, handle: _StageLog) -> Any:
    """Wait for a background stage's job; store what it returned in the cache."""
    result = started.result
    if started.job is not None:
        done = _wait(run, started, handle.status)
        run.relay.done(stage.name)
        if started.join is None:
            result, handle.job = done
        else:
            with stage_time() as spent:
                result = started.join([part for part, _ in done])
            # the parts ran side by side: the longest of them, then their join here
            handle.parts = len(done)
            handle.job = StageTime(
                max(took.wall_s for _, took in done) + spent().wall_s,
                sum(took.cpu_s for _, took in done) + spent().cpu_s,
            )
    if started.job is not None and started.key is not None:
        cache.store(
            run.cache_dir, stage.name, started.key, result, allowed=ALLOWED, note=run.log.note
        )
    if stage.expected is not None:
        run.log.cache_hits[stage.name] = started.hit
    return result


# -- 1. demonstrations ----------------------------------------------------------------------------


def _demonstrations(run: _Run, status: Status) -> Demonstrations:
    config = run.config
    folder_text = str(run.data_dir) if run.data_dir is not None else config.data.folder
    if folder_text:
        folder = Path(folder_text)
        if not folder.is_dir():
            raise InputError(folder, "data folder", "a folder of C3D trials")
    else:
        cache_root = config.data.cache_dir or None
        folder = demos.default_dataset(cache_root, seed=config.data.generator_seed)
    inputs = demos.input_files(folder, config.demos)
    n_files = sum(1 for p in inputs if p.name != config.demos.participants_file)
    run.log.detail(f"{folder}: {n_files} trial files")
    return Demonstrations(folder, tuple(_fingerprint(folder, inputs)), n_files)


# -- 2. ingest ------------------------------------------------------------------------------------


def _ingest_key(run: _Run) -> str:
    fingerprint = [list(row) for row in run.done["demonstrations"].fingerprint]
    return cache_key("ingest", fingerprint, run.config.demos.model_dump(mode="json"))


def _ingest(run: _Run, status: Status) -> demos.DemoSet:
    with run.log.display.counter("ingest: recordings processed") as progress:
        return demos.load_demonstrations(
            run.done["demonstrations"].folder, run.config.demos, progress
        )


def _said_ingest(run: _Run, demo_set: demos.DemoSet) -> demos.DemoSet:
    kind = "GENERATED" if demo_set.generated else "recorded"
    run.log.info(
        f"  demonstrations ({kind}): {len(demo_set.trials)} trials used, "
        f"{len(demo_set.excluded)} excluded — {run.done['demonstrations'].folder}"
    )
    for person in demo_set.participants.values():
        if person.estimated:
            for line in person.notes:
                run.log.info(f"  participant {person.id}: {line}")
    for ex in demo_set.excluded:
        reason = ex.reason.removeprefix(f"{ex.file}: ")
        run.log.info(f"  excluded {Path(ex.file).name}: {reason}")
    return demo_set


# -- 3. human behaviour ---------------------------------------------------------------------------


def _rtpm_key(run: _Run) -> str:
    config = run.config
    settings = {
        **config.rtpm.model_dump(mode="json"),
        "human": config.human.model_dump(mode="json"),
    }
    return cache_key("rtpm", run.keys["ingest"], settings)


def _rtpm(run: _Run, status: Status) -> behaviour.BehaviourResult:
    config = run.config
    return behaviour.human_behaviour(run.done["ingest"], config.rtpm, config.human)


def _said_rtpm(run: _Run, human: behaviour.BehaviourResult) -> behaviour.BehaviourResult:
    run.figures.human(human)
    if human.groups is not None:
        g = human.groups
        run.log.info(f"  group split: e = {g.e:.4f}, Pe = {100 * g.pe:.4f} %, p = {g.p_value:.3f}")
    return human


# -- 4. robot identification (a background stage: it needs only the HOAP-3 recordings) -----------


def _identify_key(run: _Run) -> str | None:
    rec = run.recordings
    if rec is None:
        return None
    fingerprint = _fingerprint(rec.folder, rec.files())
    return cache_key("identify", fingerprint, run.config.identify.model_dump(mode="json"))


def _identify(run: _Run, status: Status) -> tuple[Callable[..., Any], tuple[Any, ...]] | None:
    rec = run.recordings
    if rec is None:
        return None
    run.relay.show("identify", "robot identification (in the background): DE generation")
    return hoap3.identify_hoap3, (
        rec.log,
        rec.zmp_left,
        rec.zmp_right,
        run.config.identify,
        rec.mass_properties,
        run.relay.callback("identify"),
    )


def _said_identify(
    run: _Run, identification: hoap3.Identification | None
) -> hoap3.Identification | None:
    run.figures.identification(identification)
    if identification is not None:
        run.log.info(
            f"  identification: ZMP RMSE {1000 * identification.zmp_rmse_m:.1f} mm "
            f"(Table 1: {1000 * identification.table1_zmp_rmse_m:.1f} mm), DE seed "
            f"{identification.seed}"
        )
    return identification


# -- 5. the compiled kernel (a background stage from the start of the run) ---------------------


def _kernel_job(run: _Run, status: Status) -> _Thread:
    """Make the kernel ready in a process of its own while this one reads the demonstrations.

    numba keeps what it compiled in its cache on disk, so this process and the workers then
    load it: a first run computes what a warm run does. If that fails (a cache that cannot be
    written), the robot stage compiles it here.
    """
    return _Thread(_kernel_elsewhere, (run.config.engine,))


def _kernel_elsewhere(
    settings: engine.EngineSettings,
) -> tuple[engine.KernelStatus | str, StageTime]:
    start = time.perf_counter()
    try:
        status, cpu = engine.prepare_kernel_elsewhere(settings)
    except RuntimeError as exc:
        return str(exc), StageTime(time.perf_counter() - start, 0.0)
    return status, StageTime(time.perf_counter() - start, cpu)


def _said_kernel(run: _Run, status: engine.KernelStatus | str) -> engine.KernelStatus | str:
    if isinstance(status, str):
        run.note(f"{status}; the run compiles it itself")
    else:
        run.log.info(f"  {status.line()}, in a process of its own")
    return status


# -- 6. the robot ---------------------------------------------------------------------------------


def _robot(run: _Run, status: Status) -> RunRobot:
    """Load the kernel, then return the robot: its chain, limits and seated posture.

    A robot other than the HOAP-3 tries its seated postures with the planner, which needs the
    kernel; the kernel stage has compiled it (or found it in numba's cache) by now.
    """
    run.log.info(f"  {engine.prepare_kernel(run.config.engine).line()}")
    return run.robot


def _said_robot(run: _Run, robot: RunRobot) -> RunRobot:
    if robot.note is not None:
        run.note(robot.note)
    torque = robot.limits.torque_nm[0]
    run.log.info(f"  robot chain: {robot.origin}; torque limits {torque:.2f} N·m per joint")
    if robot.reduced is not None:
        run.log.info(
            f"  chain reduced from the HOAP-3's MJCF: {outputs.reduced_line(robot.reduced)}"
        )
    if not robot.is_hoap3:
        chain = robot.chain
        run.log.info(
            f"  robot {robot.name}: masses {_fmt(chain.masses, 3)} kg, lengths "
            f"{_fmt(chain.lengths, 3)} m, seated {_fmt(np.degrees(robot.q0), 1)}°, standing "
            f"{_fmt(np.degrees(robot.q_end), 1)}°, PD gains × {robot.gain_scale:.3g}"
        )
        if robot.seated is not None:
            tried = len(robot.seated.tried)
            run.log.info(
                f"  seated posture: the humans' {_fmt(np.degrees(robot.seated.human), 1)}° on "
                f"a chair raised {100 * robot.seated.raised:.0f} % of the way to standing, the "
                "lowest within the torques, seat load and joint travel"
                + (
                    ""
                    if tried == 1
                    else f" from which the planner rises (no rise from {tried - 1} lower "
                    + ("one)" if tried == 2 else "ones)")
                )
            )
    return robot


def _fmt(values: Any, digits: int) -> str:
    """Numbers as ``a / b / c`` with ``digits`` decimals."""
    return " / ".join(f"{float(v):.{digits}f}" for v in values)


# -- 7. imitation and innovation -----------------------------------------------------------------


def _robot_key(run: _Run) -> str:
    robot = run.robot
    settings = robot.settings.model_dump(mode="json")
    return cache_key(
        "robot", run.keys["rtpm"], json.dumps(json_ready(robot.summary()), sort_keys=True),
        repr(robot.chain), repr(robot.limits), settings,
    )  # fmt: skip


def _imitation(run: _Run, status: Status) -> engine.MotionResult:
    robot = run.robot
    settings = robot.settings
    verify = run.verify
    with run.log.display.counter("imitation: DE generation") as progress:
        return engine.imitate(
            run.template,
            settings,
            robot.chain,
            robot.limits,
            q0=robot.q0,
            q_end=robot.q_end,
            verify=verify,
            progress=progress,
        )


def _innovation(run: _Run, status: Status) -> engine.MotionResult:
    settings = run.robot.settings
    verify = run.verify
    with run.log.display.counter("innovation: DE generation") as progress:
        return engine.innovate(
            run.done["imitation"], run.template, settings, verify=verify, progress=progress
        )


def _said_motions(run: _Run, innovation: engine.MotionResult) -> engine.MotionResult:
    demo_set, imitation = run.done["ingest"], run.done["imitation"]
    run.figures.animation(demo_set.trials[0], demo_set.generated, imitation, innovation)
    for res in (imitation, innovation):
        state = "feasible" if res.feasible else "INFEASIBLE"
        run.log.info(f"  {res.kind}: mean reward {res.mean_reward:.4f}, {state}")
    return innovation


# -- 8. generality study -------------------------------------------------------------------------


def _study(run: _Run, status: Status) -> engine.StudyResult:
    robot, imitation = run.robot, run.done["imitation"]
    settings = robot.settings
    with run.log.display.counter("posture pairs imitated") as progress:
        return engine.posture_study(
            run.template,
            settings,
            robot.chain,
            robot.limits,
            q0=robot.q0,
            q_end=robot.q_end,
            progress=progress,
            map_tasks=run.map_study(),
            verify=run.verify,
            via=imitation.q_via,
            t_via=imitation.t_via,
        )


def _said_study(run: _Run, study: engine.StudyResult) -> engine.StudyResult:
    n, replaced = len(study.results), study.unplannable.shape[0]
    run.log.info(
        f"  posture study: {study.n_feasible} of {n} imitations within the limits"
        + (
            f"; {replaced} drawn pair{'s' * (replaced != 1)} had no rise within the limits "
            "and were replaced by fresh draws"
            if replaced
            else ""
        )
    )
    run.log.info(
        f"  robot vs human RTPM: e = {study.e:.4f}, Pe = {100 * study.pe:.4f} %"
        + (f", p = {study.p_value:.3f}" if study.p_value is not None else "")
    )
    human = run.done["rtpm"]
    # Fig. 12 waits for the full-body stage: it draws the simulated COP beside the ZMP
    run.figures.robot(
        run.done["imitation"], run.done["innovation"], study, human.generated, zmp=False
    )
    return study


# -- 9. the objective, baselines and the front (not cached: they keep whole simulations) --------


def _objective(
    run: _Run, status: Status
) -> tuple[objective.ObjectiveValidation | None, objective.MethodComparison]:
    """Validate the objective (two or more participants), compare the methods, sweep the front."""
    config, demo_set, robot = run.config, run.done["ingest"], run.robot
    validation = None
    if len({t.participant for t in demo_set.trials}) >= 2:
        validation = objective.validate_objective(
            demo_set, config.rtpm, config.objective, config.human, config.engine
        )
        for row in validation.rows:
            if row.horizon == config.engine.horizon:
                run.log.info(
                    f"  objective '{validation.fitness}' at the run's horizon {row.horizon}: "
                    f"rank AUC {row.auc:.3f} "
                    f"human vs non-human, {100 * row.better_than_median:.0f} % of non-human "
                    "motions better than the median human"
                )
    else:
        run.note("objective validation skipped: it leaves one participant out of two or more")
    with run.log.display.counter("front: values of rho searched") as progress:
        comparison = compare_methods(
            [t.q for t in demo_set.trials],
            run.template,
            robot.settings,
            robot.chain,
            robot.limits,
            run.done["imitation"],
            run.done["innovation"],
            config.front,
            config.baselines,
            verify=run.verify,
            progress=progress,
        )
    for text in comparison.notes:
        run.note(text)
    return validation, comparison


# -- 10. full-body physics (a background stage beside the objective) -----------------------------


def _fullbody_job(
    run: _Run, status: Status
) -> tuple[Callable[..., Any], tuple[Any, ...]] | _Parts | None:
    if not run.config.robot.is_hoap3:
        return _robot_fullbody_job(run)
    rec = run.recordings
    if rec is None or rec.mass_properties is None:
        run.skipped["fullbody"] = "the HOAP-3 mass properties (mass_properties.json) were not found"
        return None
    try:
        physics.import_mujoco()  # its offscreen OpenGL backend chosen before the first import
    except MissingExtra as exc:
        run.skipped["fullbody"] = str(exc)
        return None
    done = run.done
    config = run.config
    args = (done["imitation"], done["innovation"], done["study"], run.staged, config.output)
    run.relay.show("fullbody", "full-body physics (in the background): runs simulated")
    return _fullbody, (
        rec,
        done["identify"],
        *args,
        config.fullbody,
        run.relay.callback("fullbody"),
    )


def _robot_fullbody_job(run: _Run) -> _Parts | None:
    """Start the full-body stage of a robot other than the HOAP-3: its own MJCF and servos.

    The plans are shared out over the run's workers, side by side (:func:`_shares`); each plan
    meets the same variants wherever it runs, so the results are those of one worker.
    """
    try:
        physics.import_mujoco()  # its offscreen OpenGL backend chosen before the first import
    except MissingExtra as exc:
        run.skipped["fullbody"] = str(exc)
        return None
    done, config = run.done, run.config
    motions = [("imitation", done["imitation"]), ("innovation", done["innovation"])]
    motions += [(f"posture_{i + 1:02d}", m) for i, m in enumerate(done["study"].results)]
    shares = _shares(len(motions), run.jobs.workers, config.fullbody.variants + 1)
    run.relay.show("fullbody", "full-body physics (in the background): plans executed")
    callbacks = run.relay.callbacks("fullbody", [len(share) for share in shares])
    robot_map = run.robot.model.map
    calls = tuple(
        (_robot_fullbody_part, (robot_map, [motions[i] for i in share], config.fullbody, callback))
        for share, callback in zip(shares, callbacks, strict=True)
    )
    return _Parts(
        calls,
        partial(
            _robot_fullbody_join,
            motions,
            shares,
            config.fullbody.variants,
            run.staged,
            config.output,
        ),
    )


def _shares(n_plans: int, workers: int, runs: int) -> list[list[int]]:
    """Plans ``0 … n_plans - 1`` shared out over ``workers`` parts of about equal simulations.

    Plans 0 and 1 (imitation and innovation) stay together (they share a scene) and cost one
    simulation more each (their frames); every plan costs ``runs`` (nominal and variants). Each
    of the others goes to the part with the fewest simulations so far.
    """
    parts = max(1, min(workers, n_plans - 1))
    shares: list[list[int]] = [[] for _ in range(parts)]
    cost = [0] * parts
    first = list(range(min(2, n_plans)))
    shares[0] += first
    cost[0] += len(first) * (runs + 1)
    for plan in range(len(first), n_plans):
        part = cost.index(min(cost))
        shares[part].append(plan)
        cost[part] += runs
    return [share for share in shares if share]


@dataclass(frozen=True)
class _RobotPart:
    """What one part of a robot's full-body stage returns (:func:`_robot_fullbody_part`)."""

    checked: list[physics.Robustness]
    executions: dict[str, physics.Execution]
    seconds: float


def _robot_fullbody_part(
    robot_map: robots.RobotMap,
    motions: list[tuple[str, engine.MotionResult]],
    fullbody: physics.FullBodySettings,
    progress: Callback | None = None,
) -> _RobotPart:
    """Execute some plans on an MJCF robot, nominally and in the variants (a job)."""
    start = time.perf_counter()
    robot = robots.load_robot(robot_map)
    plans = [physics.Plan(name, m.t, m.q, m.zmp) for name, m in motions]
    checked = robots.verify(
        robot, plans, fullbody.variants, fullbody.seed, spread=fullbody.spread(), progress=progress
    )
    executions = {}
    for (name, motion), done in zip(motions, checked, strict=True):
        if name not in ("imitation", "innovation") or done.nominal.outcome.startswith(
            "not executed"
        ):
            continue
        # the two plans' frames for the report: their nominal runs again, recorded
        scene = robots.build_scene(robot, motion.q[0])
        sim = robots.simulate(scene, motion.t, motion.q)
        executions[name] = physics.Execution(done.nominal, sim, _SceneModel(scene.model), None)  # type: ignore[arg-type]
    return _RobotPart(checked, executions, time.perf_counter() - start)


def _robot_fullbody_join(
    motions: list[tuple[str, engine.MotionResult]],
    shares: list[list[int]],
    variants: int,
    out: Path,
    output: OutputConfig,
    parts: list[_RobotPart],
) -> tuple[physics.FullBodyResult, list[Path]]:
    """Return the stage's result from its parts, in the plans' order, and its figures."""
    start = time.perf_counter()
    by_plan: dict[int, physics.Robustness] = {}
    executions: dict[str, physics.Execution] = {}
    for share, part in zip(shares, parts, strict=True):
        by_plan.update(zip(share, part.checked, strict=True))
        executions.update(part.executions)
    checked = [by_plan[i] for i in range(len(motions))]
    result = physics.FullBodyResult(
        replay=None,
        outcomes=tuple(r.nominal for r in checked),
        chain_feasible={name: bool(m.feasible) for name, m in motions},
        seconds=max(part.seconds for part in parts) + time.perf_counter() - start,
        executions={name: executions[name] for name, _ in motions[:2] if name in executions},
        robustness=tuple(checked) if variants else (),
    )
    return result, outputs.fullbody_figures(result, out, output)


@dataclass(frozen=True)
class _SceneModel:
    """A robot's compiled scene where the frames expect a model to compile (``compile()``)."""

    model: Any

    def compile(self) -> Any:
        """Return the compiled model."""
        return self.model


def _fullbody(
    rec: hoap3.Recordings,
    identification: hoap3.Identification | None,
    imitation: engine.MotionResult,
    innovation: engine.MotionResult,
    study: engine.StudyResult,
    out: Path,
    output: OutputConfig,
    fullbody: physics.FullBodySettings,
    progress: Callback | None = None,
) -> tuple[physics.FullBodyResult, list[Path]]:
    """Replay the recording, execute every plan in MuJoCo and draw the stage's figures (a job)."""
    chain_zmp = None
    chains = None
    if identification is not None:
        chain_zmp = {
            "identified": identification.zmp_identified,
            "table1": identification.zmp_table1,
        }
        # the replay compares the full-body COM with both chains' (standing and seated)
        chains = {"identified": identification.chain, "table1": hoap3_table1()}
    result = physics.execute_run(
        imitation,
        innovation,
        study.results,
        chain_zmp=chain_zmp,
        chains=chains,
        mass_properties=rec.mass_properties,
        recordings=rec.folder,
        fullbody=fullbody,
        progress=progress,
    )
    return result, outputs.fullbody_figures(result, out, output)


def _said_fullbody(
    run: _Run, job: tuple[physics.FullBodyResult, list[Path]] | None
) -> physics.FullBodyResult | None:
    imitation, innovation = run.done["imitation"], run.done["innovation"]
    if job is None:
        run.note(f"full-body execution skipped: {run.skipped['fullbody']}")
        run.figures.zmp(imitation, innovation, None)
        return None
    result, paths = job
    run.figures.include(paths)
    run.figures.zmp(imitation, innovation, result)
    outcomes = {o.name: o for o in result.outcomes}
    for name in ("imitation", "innovation"):
        if name in outcomes:
            run.log.info(f"  full-body physics: {name} {outcomes[name].outcome}")
    stood = sum(o.stood for name, o in outcomes.items() if name.startswith("posture_"))
    n_postures = len(run.done["study"].results)
    run.log.info(f"  full-body physics: {stood} of {n_postures} study postures stood")
    return result


# -- 11. outputs ----------------------------------------------------------------------------------


def _results(run: _Run) -> RunResults:
    done = run.done
    validation, comparison = done["objective"]
    return RunResults(
        demonstrations=done["demonstrations"],
        demo_set=done["ingest"],
        human=done["rtpm"],
        identification=done["identify"],
        robot=run.robot,
        imitation=done["imitation"],
        innovation=done["innovation"],
        study=done["study"],
        validation=validation,
        comparison=comparison,
        fullbody=done["fullbody"],
        notes=tuple(run.notes),
    )


def _timings(log: _Log) -> dict[str, dict[str, float]]:
    """Each stage's wall-clock and CPU time and the wait for each background stage (s).

    ``jobs``: how many jobs side by side ran a stage split into parts.
    """
    return {
        name: {
            "wall": took.wall_s,
            "cpu": took.cpu_s,
            **({"waited": log.waited[name]} if name in log.waited else {}),
            **({"jobs": log.jobs[name]} if name in log.jobs else {}),
        }
        for name, took in log.timings.items()
    }


def _outputs(run: _Run, status: Status) -> list[Path]:
    log = run.log
    return outputs.write_all(
        _results(run),
        run.config,
        run.staged,
        timings=_timings(log),
        cache_hits=log.cache_hits,
        versions=_versions(),
        figures=run.figures,
        say=log.note,
    )


_TABLE: tuple[Stage, ...] = (
    Stage("demonstrations", "demonstrations", _demonstrations),
    Stage(
        "ingest", "ingest the trials", _ingest,
        key=_ingest_key, expected=demos.DemoSet, needs=("demonstrations",), then=_said_ingest,
    ),
    Stage(
        "rtpm", "rewards and RTPM of the humans", _rtpm,
        key=_rtpm_key, expected=behaviour.BehaviourResult, needs=("ingest",), then=_said_rtpm,
    ),
    Stage(
        "identify", "robot identification", _identify,
        key=_identify_key, expected=hoap3.Identification, background=True, then=_said_identify,
    ),
    Stage(
        "kernel", "the compiled kernel (numba: compiled once, then loaded)", _kernel_job,
        background=True, then=_said_kernel,
    ),
    Stage(
        "robot", "the robot: chain, limits, seated posture", _robot,
        needs=("rtpm", "identify", "kernel"), then=_said_robot,
    ),
    Stage(
        "imitation", "imitation (differential evolution)", _imitation,
        key=_robot_key, expected=engine.MotionResult, needs=("rtpm", "identify", "robot"),
    ),
    Stage(
        "innovation", "innovation (differential evolution)", _innovation,
        key=_robot_key, expected=engine.MotionResult, needs=("imitation",), then=_said_motions,
    ),
    Stage(
        "study", "{pairs}-posture study", _study,
        key=_robot_key, expected=engine.StudyResult,
        needs=("rtpm", "identify", "imitation", "innovation"),
        then=_said_study,
    ),
    Stage(
        "objective", "objective validation, baselines and the front", _objective,
        needs=("ingest", "rtpm", "identify", "imitation", "innovation"),
    ),
    Stage(
        "fullbody", "plans executed on a full-body {robot} (MuJoCo)", _fullbody_job,
        needs=("identify", "imitation", "innovation", "study"), background=True,
        then=_said_fullbody,
    ),
    Stage(
        "outputs", "figures, trajectories, animation, report", _outputs,
        needs=("demonstrations", "ingest", "rtpm", "identify", "imitation", "innovation",
               "study", "objective", "fullbody"),
    ),
)  # fmt: skip
"""The stages of a run, in the order they finish (the order of :data:`STAGES`)."""

STAGES = tuple(stage.name for stage in _TABLE)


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

    The configuration and the data folder are checked first: when they are bad, nothing is
    created. The output folder is then checked and locked (a second run into it is refused; the
    lock file is removed when the run ends, also on failure);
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
    check_config(config)
    folder_text = str(data_dir) if data_dir is not None else config.data.folder
    if folder_text:
        demos.check_recordings_folder(folder_text)  # before the output folder is created
    out = check_output_dir(out_dir, "output folder")
    log = _Log(quiet=quiet, verbose=verbose)
    with output_lock(out):
        for line in recover(out):
            log.note(line)
        staged = staging_dir(out)
        try:
            summary = _run_stages(
                config, data_dir, staged, log, out / ".cache", refresh=not use_cache
            )
            files = publish(staged, out)
        finally:
            # kept while a publication is under way: the next run completes it from there
            if staged.exists() and not (out / JOURNAL).exists():
                shutil.rmtree(staged, ignore_errors=True)
    total = summary["timings_s"]["total"]
    log.info(
        f"wrote {len(files)} files into {out} in {total['wall']:.1f} s (CPU {total['cpu']:.1f} s)"
    )
    return RunResult(out, summary, tuple(files))


def _run_stages(
    config: RunConfig,
    data_dir: str | Path | None,
    staged: Path,
    log: _Log,
    cache_dir: Path,
    refresh: bool,
) -> dict[str, Any]:
    """Every stage of :func:`run`, writing the result files into ``staged``."""
    start = time.perf_counter()
    # forked first, before any other thread of the run exists (the compiled engine's threads,
    # the progress relay's)
    with (
        Jobs(config.engine.study_workers or None) as jobs,
        Relay(log.display, active=jobs.workers >= 2) as relay,
        log.display.session(),
    ):
        hoap3_folder, recordings = hoap3.find_recordings(config.robot.hoap3_dir)
        if not config.robot.is_hoap3:  # the HOAP-3's recordings identify the HOAP-3 only
            hoap3_folder, recordings = None, None
        run = _Run(
            config=config,
            data_dir=data_dir,
            staged=staged,
            log=log,
            jobs=jobs,
            cache_dir=cache_dir,
            refresh=refresh,
            figures=Figures(staged, config.output, jobs.submit),
            hoap3_folder=hoap3_folder,
            recordings=recordings,
            relay=relay,
        )
        _execute(run, _TABLE)
    # the outputs stage's own time is known only now; rewrite summary.json with it
    total = time.perf_counter() - start
    return outputs.finish_summary(staged, _timings(log), log.cache_hits, total)
