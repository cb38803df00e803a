"""Demonstration sets: trials of a folder of C3D files, exclusions, time normalisation, cache."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rewardlfd.demos._c3d import read_c3d
from rewardlfd.demos._generate import GENERATED_MARKER_FILE, GENERATOR_VERSION, generate_dataset
from rewardlfd.demos._participants import Participant, parse_trial_name, read_participants
from rewardlfd.demos._process import Kinematics, sagittal_kinematics, segment_motion
from rewardlfd.demos._settings import DemoSettings
from rewardlfd.errors import InputError
from rewardlfd.model import Chain, human_chain

__all__ = [
    "CACHE_ENV",
    "DemoSet",
    "Excluded",
    "Trial",
    "default_cache_dir",
    "default_dataset",
    "input_files",
    "load_demonstrations",
    "recording_angles",
    "scan_demonstrations",
    "time_normalise",
]

Array = NDArray[np.float64]
CACHE_ENV = "REWARDLFD_CACHE_DIR"


@dataclass(frozen=True)
class Trial:
    """One usable demonstration, cropped to the movement (SPEC §3).

    Parameters
    ----------
    file : str
        The C3D file.
    participant : int
        Participant id.
    rate_hz : float
        Frame rate (Hz).
    t : ndarray, shape (n,)
        Time from the movement onset (s); ``t[0] == 0``.
    q, qd, qdd : ndarray, shape (n, 3)
        Relative joint angles (rad), velocities (rad/s), accelerations (rad/s²).
    chain : Chain
        The participant's chain: NASA mass fractions of their weight, link lengths = median over
        the participant's usable trials of each trial's median marker distances.
    foot_m : tuple of float
        ``(heel_x, toe_x)`` of the support in the ankle frame (m): toe = metatarsal heads (mean of
        MT1 and MT5 after seat-off), heel = toe - ``heel_to_metatarsal_fraction`` ·
        ``foot_length_fraction`` · height (no heel marker; see :class:`DemoSettings`).
    onset_s, end_s : float
        Movement onset and end in the recording's own time (s).
    seat_off : int
        Index into ``t`` of the first sample after which the pelvis rises (lift-off).
    trial : int
        Trial number from the file name.
    lengths_m : ndarray, shape (3,)
        This trial's median ankle-knee, knee-hip, hip-chest distances (m).
    """

    file: str
    participant: int
    rate_hz: float
    t: Array
    q: Array
    qd: Array
    qdd: Array
    chain: Chain
    foot_m: tuple[float, float]
    onset_s: float
    end_s: float
    seat_off: int
    trial: int = 0
    lengths_m: Array = field(default_factory=lambda: np.zeros(3))

    def zmp(self) -> Array:
        """ZMP (16) of the participant's chain along the trial, shape (n,), m (ankle frame)."""
        return np.asarray(self.chain.zmp(self.q, self.qd, self.qdd), dtype=float)

    def torques(self) -> Array:
        """Joint torques (21) of the chain (both legs lumped), shape (n, 3), N·m."""
        return np.asarray(self.chain.inverse_dynamics(self.q, self.qd, self.qdd), dtype=float)


@dataclass(frozen=True)
class Excluded:
    """A trial that could not be used, and why.

    Parameters
    ----------
    file : str
        The file.
    participant : int or None
        Participant id if the file name gave one.
    reason : str
        What was wrong and what was expected.
    """

    file: str
    participant: int | None
    reason: str


@dataclass(frozen=True)
class DemoSet:
    """The usable trials of a folder, the excluded ones, and the participants.

    Parameters
    ----------
    trials : tuple of Trial
        Usable trials, sorted by participant and trial number.
    excluded : tuple of Excluded
        Every trial that was not used, with its reason (nothing is dropped silently).
    participants : dict of int to Participant
        The participants table.
    generated : bool
        True when the folder holds generated data (a ``GENERATED.txt`` marker file).
    source : str
        The folder.
    """

    trials: tuple[Trial, ...]
    excluded: tuple[Excluded, ...]
    participants: dict[int, Participant]
    generated: bool
    source: str

    def describe(self) -> str:
        """One line saying what the set is, including whether it is generated."""
        kind = "GENERATED demonstrations (not recorded)" if self.generated else "demonstrations"
        n_people = len({t.participant for t in self.trials})
        return (
            f"{kind} from {self.source}: {len(self.trials)} usable trials of {n_people} "
            f"participants, {len(self.excluded)} excluded"
        )

    def by_participant(self) -> dict[int, tuple[Trial, ...]]:
        """Usable trials grouped by participant id."""
        groups: dict[int, list[Trial]] = {}
        for trial in self.trials:
            groups.setdefault(trial.participant, []).append(trial)
        return {pid: tuple(trials) for pid, trials in sorted(groups.items())}

    def zmp_limits(self, participant: int | None = None) -> tuple[float, float]:
        """ZMP limits: mean over the trials of the feet support (Sec. 5.5).

        Parameters
        ----------
        participant : int, optional
            Restrict to one participant (default: all trials).

        Returns
        -------
        tuple of float
            ``(heel_x, toe_x)`` (m, ankle frame).
        """
        feet = np.array(
            [t.foot_m for t in self.trials if participant is None or t.participant == participant]
        )
        if feet.size == 0:
            raise ValueError(f"no usable trial of participant {participant}")
        lo, hi = feet.mean(axis=0)
        return float(lo), float(hi)

    def torque_limits(self, from_seat_off: bool = False) -> dict[int, Array]:
        """Human torque limits: per participant and joint, the maximum |tau| over their trials.

        Sec. 5.5 takes the maximum torque of a participant's demonstrations as their limit, over
        the whole motion, as the human behaviour stage does by default
        (:class:`rewardlfd.behaviour.RtpmSettings`). The chair is not modelled, so before
        seat-off the chain "holds" the seated body in the air and that phase sets the maximum;
        ``from_seat_off=True`` counts only the samples from seat-off on.

        Parameters
        ----------
        from_seat_off : bool, optional
            Ignore the samples before seat-off (default False).

        Returns
        -------
        dict of int to ndarray, shape (3,)
            ``{participant: (ankle, knee, hip)}`` limits (N·m, positive).
        """
        limits: dict[int, Array] = {}
        for pid, trials in self.by_participant().items():
            peaks = [
                np.max(np.abs(t.torques()[t.seat_off if from_seat_off else 0 :]), axis=0)
                for t in trials
            ]
            limits[pid] = np.max(peaks, axis=0)
        return limits


def time_normalise(arrays: Sequence[NDArray[np.float64]]) -> Array:
    """Bring trials to the length of the longest by holding the final sample (Sec. 5.5).

    "We took the slowest movement as the basis and stretch the other trajectories as if the
    human is still": each shorter trial is padded with copies of its last sample.

    Parameters
    ----------
    arrays : sequence of ndarray, each shape (n_i, k) or (n_i,)
        Trials, time first; all with the same trailing shape.

    Returns
    -------
    ndarray, shape (n_trials, n_max, k) or (n_trials, n_max)
        The stacked, padded trials.
    """
    if len(arrays) == 0:
        raise ValueError("time_normalise needs at least one trial")
    items = [np.asarray(a, dtype=float) for a in arrays]
    tail = items[0].shape[1:]
    if any(a.shape[1:] != tail or a.shape[0] == 0 for a in items):
        raise ValueError("all trials must be non-empty and share their trailing shape")
    n_max = max(a.shape[0] for a in items)
    out = np.empty((len(items), n_max, *tail))
    for i, a in enumerate(items):
        out[i, : a.shape[0]] = a
        out[i, a.shape[0] :] = a[-1]
    return out


def recording_angles(path: str | Path, settings: DemoSettings | None = None) -> tuple[Array, Array]:
    """Chain angles of every frame of one C3D recording.

    Parameters
    ----------
    path : str or Path
        The C3D file.
    settings : DemoSettings, optional
        Processing settings.

    Returns
    -------
    t : ndarray, shape (n,)
        The recording's own time (s).
    q : ndarray, shape (n, 3)
        Relative joint angles ``(ankle, knee, hip)`` (rad).
    """
    kin = sagittal_kinematics(read_c3d(path), settings or DemoSettings())
    return kin.t, kin.q


@dataclass(frozen=True)
class _Processed:
    file: str
    participant: int
    trial: int
    kin: Kinematics
    onset: int
    end: int
    seat_off: int
    toe_x: float


def _process_file(
    path: Path, participants: dict[int, Participant], settings: DemoSettings
) -> _Processed:
    pid, trial = parse_trial_name(path)
    if pid not in participants:
        raise InputError(
            path,
            "participant",
            f"participant {pid} in {settings.participants_file}",
            f"only ids {sorted(participants)}",
        )
    kin = sagittal_kinematics(read_c3d(path), settings)
    events = segment_motion(kin, settings)
    toe_rel = kin.points[:, 0, 0] - kin.points[:, 1, 0]
    toe_x = float(np.median(toe_rel[events.seat_off : events.end + 1]))
    return _Processed(str(path), pid, trial, kin, events.onset, events.end, events.seat_off, toe_x)


def _make_trial(p: _Processed, chain: Chain, heel_x: float) -> Trial:
    crop = slice(p.onset, p.end + 1)
    kin = p.kin
    return Trial(
        file=p.file,
        participant=p.participant,
        rate_hz=kin.rate_hz,
        t=kin.t[crop] - kin.t[p.onset],
        q=kin.q[crop],
        qd=kin.qd[crop],
        qdd=kin.qdd[crop],
        chain=chain,
        foot_m=(heel_x, p.toe_x),
        onset_s=float(kin.t[p.onset]),
        end_s=float(kin.t[p.end]),
        seat_off=p.seat_off - p.onset,
        trial=p.trial,
        lengths_m=kin.lengths_m,
    )


def input_files(folder: str | Path, settings: DemoSettings | None = None) -> list[Path]:
    """List every file :func:`load_demonstrations` reads from a folder.

    Parameters
    ----------
    folder : str or Path
        The demonstrations folder.
    settings : DemoSettings, optional
        Processing settings (they name the participants table).

    Returns
    -------
    list of Path
        The C3D files (extension in any case), sorted, then the participants table if present.
    """
    settings = settings or DemoSettings()
    root = Path(folder)
    files = sorted(p for p in root.iterdir() if p.suffix.lower() == ".c3d" and p.is_file())
    table = root / settings.participants_file
    return files + ([table] if table.is_file() else [])


def scan_demonstrations(folder: str | Path, settings: DemoSettings | None = None) -> DemoSet:
    """Process every C3D file of a folder; bad trials are excluded with their reason.

    Parameters
    ----------
    folder : str or Path
        Folder with ``P<id>_T<trial>.c3d`` files and the participants table.
    settings : DemoSettings, optional
        Processing settings.

    Returns
    -------
    DemoSet
        Possibly with no usable trial (see :func:`load_demonstrations`).

    Raises
    ------
    InputError
        The folder does not exist, has no C3D file, or the participants table is bad.
    """
    settings = settings or DemoSettings()
    root = Path(folder)
    if not root.is_dir():
        raise InputError(root, "folder", "a folder of C3D files", "no such folder")
    files = sorted(p for p in root.iterdir() if p.suffix.lower() == ".c3d" and p.is_file())
    if not files:
        raise InputError(root, "C3D files", "at least one *.c3d file", "none")
    participants = read_participants(root / settings.participants_file)
    processed: list[_Processed] = []
    excluded: list[Excluded] = []
    for path in files:
        try:
            processed.append(_process_file(path, participants, settings))
        except InputError as exc:
            try:
                pid: int | None = parse_trial_name(path)[0]
            except InputError:
                pid = None
            excluded.append(Excluded(str(path), pid, str(exc)))
    trials: list[Trial] = []
    for pid in sorted({p.participant for p in processed}):
        mine = [p for p in processed if p.participant == pid]
        lengths = np.median([p.kin.lengths_m for p in mine], axis=0)
        person = participants[pid]
        chain = human_chain(person.weight_kg, lengths)
        support = settings.heel_to_metatarsal_fraction * settings.foot_length_fraction
        for p in sorted(mine, key=lambda item: (item.trial, item.file)):
            trials.append(_make_trial(p, chain, p.toe_x - support * person.height_m))
    return DemoSet(
        trials=tuple(trials),
        excluded=tuple(excluded),
        participants=participants,
        generated=(root / GENERATED_MARKER_FILE).is_file(),
        source=str(root),
    )


def load_demonstrations(folder: str | Path, settings: DemoSettings | None = None) -> DemoSet:
    """Load the demonstrations of a folder (SPEC §3).

    Parameters
    ----------
    folder : str or Path
        Folder with ``P<id>_T<trial>.c3d`` files and ``participants.csv``
        (see :mod:`rewardlfd.demos._participants` for the convention).
    settings : DemoSettings, optional
        Processing settings.

    Returns
    -------
    DemoSet
        Usable trials (no NaN) and the excluded ones with their reasons.

    Raises
    ------
    InputError
        No trial is usable (the message lists the reasons), or the folder/table is bad.
    """
    demos = scan_demonstrations(folder, settings)
    if not demos.trials:
        reasons = "; ".join(e.reason for e in demos.excluded[:5])
        more = f" (and {len(demos.excluded) - 5} more)" if len(demos.excluded) > 5 else ""
        raise InputError(folder, "trials", "at least one usable trial", f"none: {reasons}{more}")
    return demos


def default_cache_dir() -> Path:
    """Return the cache folder of generated data.

    Returns
    -------
    Path
        ``$REWARDLFD_CACHE_DIR``, else ``$XDG_CACHE_HOME/rewardlfd``, else ``~/.cache/rewardlfd``.
    """
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "rewardlfd"


def default_dataset(cache_dir: str | Path | None = None, seed: int = 0) -> Path:
    """Return the folder of the generated default dataset, generating it on first use.

    The dataset is GENERATED, not recorded. It is cached under
    ``<cache_dir>/demos-generated-v<GENERATOR_VERSION>-seed<seed>``; it is generated in a
    temporary folder and moved into place when complete, so an interrupted run leaves nothing
    that looks complete.

    Parameters
    ----------
    cache_dir : str or Path, optional
        Cache root (default :func:`default_cache_dir`).
    seed : int, optional
        Generator seed.

    Returns
    -------
    Path
        The dataset folder.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    target = root / f"demos-generated-v{GENERATOR_VERSION}-seed{seed}"
    if (target / GENERATED_MARKER_FILE).is_file():
        return target
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=root))
    try:
        generate_dataset(tmp, seed=seed)
        if target.exists() and not (target / GENERATED_MARKER_FILE).is_file():
            shutil.rmtree(target)  # an incomplete folder from an older, interrupted layout
        try:
            os.replace(tmp, target)
        except OSError:
            if not (target / GENERATED_MARKER_FILE).is_file():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return target
