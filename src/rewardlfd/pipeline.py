"""``rewardlfd run``: every stage from the recordings to a robot trajectory, figures and report.

Stages, in order (each timed; the expensive ones cached under ``<out>/.cache`` by a key of all
their inputs, so a re-run reuses them when nothing they depend on has changed):

1. ``demonstrations`` — the user's C3D folder, or the generated default dataset (cached);
2. ``ingest`` — :func:`rewardlfd.demos.load_demonstrations` (trials used and excluded);
3. ``rtpm`` — :func:`rewardlfd.behaviour.human_behaviour` (rewards, RTPM, Appendix A);
4. ``identify`` — :func:`rewardlfd.hoap3.identify_hoap3` on the HOAP-3 recordings, or Table 1
   when they are not found (said in the output);
5. ``imitation``, ``innovation`` — :func:`rewardlfd.engine.imitate` and
   :func:`~rewardlfd.engine.innovate`;
6. ``study`` — the 35-posture generality study (Sec. 6.4);
7. ``outputs`` — trajectories, figures, animation, ``summary.json``, ``report.html``.

``summary.json`` holds every headline number; all timings live under its ``timings_s`` key, so
two runs with the same seed and configuration give identical files apart from that key.
"""

from __future__ import annotations

import hashlib
import platform
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, TypeVar

from rewardlfd import __version__
from rewardlfd.cache import cache_key, cached
from rewardlfd.config import RunConfig, config_toml
from rewardlfd.errors import InputError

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

        self.console = Console(stderr=True, quiet=self.quiet, highlight=False, soft_wrap=True)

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


def _fingerprint(folder: Path, patterns: tuple[str, ...]) -> list[tuple[str, str]]:
    """Content hashes of the input files of a folder (names relative to it)."""
    rows = []
    for pattern in patterns:
        for path in sorted(folder.glob(pattern)):
            if path.is_file():
                digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
                rows.append((path.relative_to(folder).as_posix(), digest))
    return rows


def _cached(log: _Log, cache_dir: Path | None, stage: str, key: str, compute: Callable[[], T]) -> T:
    result, hit = cached(cache_dir, stage, key, compute)
    log.cache_hits[stage] = hit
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
        Reuse stage results cached under ``out_dir/.cache`` when their inputs are unchanged.

    Returns
    -------
    RunResult
        The summary and the files written.
    """
    from rewardlfd import behaviour, demos, engine, hoap3
    from rewardlfd.model import hoap3_limits, hoap3_table1
    from rewardlfd.paths import HOAP3_ENV, hoap3_dir

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cache_dir = out / ".cache" if use_cache else None
    log = _Log(quiet=quiet, verbose=verbose)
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
        fingerprint = _fingerprint(folder, ("*.c3d", "*.C3D", config.demos.participants_file))
        log.detail(f"{folder}: {len(fingerprint)} files")

    # 2. ingest -------------------------------------------------------------------------------
    with log.stage("ingest", "ingest C3D trials"):
        ingest_key = cache_key("ingest", fingerprint, config.demos.model_dump(mode="json"))
        demo_set = _cached(
            log,
            cache_dir,
            "ingest",
            ingest_key,
            lambda: demos.load_demonstrations(folder, config.demos),
        )
    kind = "GENERATED" if demo_set.generated else "recorded"
    log.info(
        f"  demonstrations ({kind}): {len(demo_set.trials)} trials used, "
        f"{len(demo_set.excluded)} excluded — {folder}"
    )
    for ex in demo_set.excluded:
        log.detail(f"excluded {ex.file}: {ex.reason}")

    # 3. human behaviour ------------------------------------------------------------------------
    with log.stage("rtpm", "rewards and RTPM of the humans"):
        rtpm_key = cache_key("rtpm", ingest_key, config.rtpm.model_dump(mode="json"))
        human = _cached(
            log,
            cache_dir,
            "rtpm",
            rtpm_key,
            lambda: behaviour.human_behaviour(demo_set, config.rtpm),
        )
    if human.groups is not None:
        g = human.groups
        log.info(f"  group split: e = {g.e:.4f}, Pe = {100 * g.pe:.4f} %, p = {g.p_value:.3f}")

    # 4. robot identification ---------------------------------------------------------------------
    with log.stage("identify", "robot identification"):
        identification = None
        folder_hoap3 = Path(config.robot.hoap3_dir) if config.robot.hoap3_dir else hoap3_dir()
        have_data = folder_hoap3 is not None and (folder_hoap3 / "levantate.csv").is_file()
        if have_data:
            assert folder_hoap3 is not None
            inputs = {
                n: folder_hoap3 / n for n in ("levantate.csv", "ZMP_left_leg", "ZMP_right_leg")
            }
            props = folder_hoap3 / "mass_properties.json"
            ident_key = cache_key(
                "identify",
                _fingerprint(folder_hoap3, ("levantate.csv", "ZMP_*", "mass_properties.json")),
                config.identify.model_dump(mode="json"),
            )
            identification = _cached(
                log,
                cache_dir,
                "identify",
                ident_key,
                lambda: hoap3.identify_hoap3(
                    inputs["levantate.csv"],
                    inputs["ZMP_left_leg"],
                    inputs["ZMP_right_leg"],
                    config.identify,
                    props if props.is_file() else None,
                ),
            )
        else:
            notes.append(
                "HOAP-3 recordings not found (set "
                f"{HOAP3_ENV} or place them in ../shared/data/hoap3): the robot chain is the "
                "paper's Table 1 and no identification was run"
            )
            log.info(f"  note: {notes[-1]}")
        if identification is not None and config.robot.chain == "identified":
            chain = identification.chain
            torque = identification.torque_limit_nm
            chain_name = "identified from the HOAP-3 recordings"
        else:
            chain = hoap3_table1()
            props_file = folder_hoap3 / "mass_properties.json" if folder_hoap3 else None
            robot_mass = hoap3.robot_mass_kg(props_file)
            torque = hoap3.lumped_torque_limits(
                chain.total_mass,
                robot_mass,
                config.identify.per_motor_torque_nm,
                config.identify.motors_per_joint,
            )
            chain_name = "Table 1 of the paper"
        limits = hoap3_limits(torque)
    if identification is not None:
        log.info(
            f"  identification: ZMP RMSE {1000 * identification.zmp_rmse_m:.1f} mm "
            f"(Table 1: {1000 * identification.table1_zmp_rmse_m:.1f} mm)"
        )
    log.info(f"  robot chain: {chain_name}; torque limits {torque[0]:.2f} N·m per joint")

    # 5. imitation and innovation --------------------------------------------------------------
    template = engine.HumanTemplate.from_rtpm(human.rtpm)
    robot_key = cache_key(
        "robot", rtpm_key, repr(chain), repr(limits), config.engine.model_dump(mode="json")
    )
    with log.stage("imitation", "imitation (differential evolution)"):
        imitation = _cached(
            log,
            cache_dir,
            "imitation",
            robot_key,
            lambda: engine.imitate(template, config.engine, chain, limits),
        )
    with log.stage("innovation", "innovation (differential evolution)"):
        innovation = _cached(
            log,
            cache_dir,
            "innovation",
            robot_key,
            lambda: engine.innovate(imitation, template, config.engine),
        )
    for res in (imitation, innovation):
        state = "feasible" if res.feasible else "INFEASIBLE"
        log.info(f"  {res.kind}: mean reward {res.mean_reward:.4f}, {state}")

    # 6. generality study -----------------------------------------------------------------------
    with log.stage("study", f"{config.engine.study_pairs}-posture study") as update:
        study = _cached(
            log,
            cache_dir,
            "study",
            robot_key,
            lambda: engine.posture_study(
                template,
                config.engine,
                chain,
                limits,
                progress=lambda done, total: update(f"imitation {done} of {total}"),
            ),
        )
    log.info(
        f"  robot vs human RTPM: e = {study.e:.4f}, Pe = {100 * study.pe:.4f} %"
        + (f", p = {study.p_value:.3f}" if study.p_value is not None else "")
    )

    # 7. outputs --------------------------------------------------------------------------------
    with log.stage("outputs", "figures, trajectories, animation, report"):
        from rewardlfd.report import outputs

        summary = {
            "rewardlfd": __version__,
            "seed": config.seed,
            "demonstrations": {
                "generated": bool(demo_set.generated),
                "label": "GENERATED (not recorded)" if demo_set.generated else "recorded",
                "folder": str(folder),
                "n_files": len(fingerprint),
            },
            "notes": notes,
        }
        files = outputs.write_all(
            out,
            config=config,
            config_text=config_toml(config),
            summary=summary,
            demo_set=demo_set,
            human=human,
            identification=identification,
            chain_name=chain_name,
            imitation=imitation,
            innovation=innovation,
            study=study,
            timings=log.timings,
            cache_hits=log.cache_hits,
            versions=_versions(),
        )
    # the outputs stage's own time is known only now; rewrite summary.json with it
    final = outputs.finish_summary(out, log.timings, log.cache_hits)
    log.info(f"wrote {len(files)} files into {out}")
    return RunResult(out, final, tuple(files))
