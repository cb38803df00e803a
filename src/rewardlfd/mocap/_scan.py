"""Loading a folder of recordings: files, rises, seat-off, forces, exclusions (SPEC §3).

A folder holds C3D and TRC recordings ``P<id>_T<trial>.<c3d|trc>`` (any case), forces of a TRC
recording beside it as ``P<id>_T<trial>_grf.mot`` (or ``.sto``; a C3D recording's own force
platforms are read from it), and the participants table. :func:`input_files` lists exactly the
files the loader reads. Every recording is split into its rises (:func:`segment_rises`); each
usable rise becomes a :class:`Trial`, each unusable one an :class:`Excluded` naming the file,
the rise and the reason, and so does every file that cannot be read (broken or looping symbolic
links too) — nothing is dropped silently. :func:`load_recording` loads one recording, whatever
its name; the folder loader calls it for each of its files and gives each participant one chain.
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rewardlfd.errors import InputError
from rewardlfd.mocap._c3d import C3DMarkers, read_c3d
from rewardlfd.mocap._dataset import DemoSet, Excluded, Trial
from rewardlfd.mocap._forces import (
    GroundReaction,
    ground_reaction,
    read_c3d_forces,
    read_forces,
)
from rewardlfd.mocap._participants import (
    _HEIGHT_RANGE_M,
    _WEIGHT_RANGE_KG,
    FORCE_NAME_PATTERN,
    Participant,
    parse_trial_name,
    read_participants,
)
from rewardlfd.mocap._process import Kinematics, sagittal_kinematics, segment_rises
from rewardlfd.mocap._settings import DemoSettings
from rewardlfd.mocap._trc import read_trc
from rewardlfd.model import GRAVITY, Chain, human_chain

__all__ = [
    "RECORDING_SUFFIXES",
    "input_files",
    "load_demonstrations",
    "load_recording",
    "read_recording",
    "recording_angles",
    "scan_demonstrations",
]

Array = NDArray[np.float64]
RECORDING_SUFFIXES = (".c3d", ".trc")
"""File suffixes of recordings (compared without case)."""
_FORCE_SUFFIXES = (".mot", ".sto")


def read_recording(path: str | Path) -> C3DMarkers:
    """Read the markers of a C3D or TRC recording (by its suffix, any case), in metres.

    Parameters
    ----------
    path : str or Path
        The ``.c3d`` or ``.trc`` file.

    Returns
    -------
    Markers
        Labels, points (m) and timing.

    Raises
    ------
    InputError
        The suffix is neither, or the file cannot be read (see :func:`read_c3d`,
        :func:`read_trc`).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".c3d":
        return read_c3d(path)
    if suffix == ".trc":
        return read_trc(path)
    raise InputError(path, "file", "a .c3d or .trc recording", f"a {path.suffix or 'bare'} file")


def recording_angles(path: str | Path, settings: DemoSettings | None = None) -> tuple[Array, Array]:
    """Chain angles of every frame of one C3D or TRC recording.

    Parameters
    ----------
    path : str or Path
        The recording.
    settings : DemoSettings, optional
        Processing settings (label map, marker set, filter).

    Returns
    -------
    t : ndarray, shape (n,)
        The recording's own time (s).
    q : ndarray, shape (n, 3)
        Relative joint angles ``(ankle, knee, hip)`` (rad).
    """
    kin = sagittal_kinematics(read_recording(path), settings or DemoSettings())
    return kin.t, kin.q


def _is_recording(path: Path) -> bool:
    return path.suffix.lower() in RECORDING_SUFFIXES


def _is_force_file(path: Path) -> bool:
    return path.suffix.lower() in _FORCE_SUFFIXES and path.stem.lower().endswith("_grf")


def _unreadable(path: Path) -> str | None:
    """Why a directory entry cannot be read as a file (None when it can)."""
    if path.is_file():
        return None
    if path.is_symlink():
        try:
            path.resolve(strict=True)
        except FileNotFoundError:
            return "a broken symbolic link (its target does not exist)"
        except (RuntimeError, OSError):
            return "a symbolic link loop"
    return "not a regular file"


def input_files(folder: str | Path, settings: DemoSettings | None = None) -> list[Path]:
    """Exactly the files :func:`scan_demonstrations` reads from a folder, sorted.

    Every recording (``.c3d``, ``.trc`` in any case), every force file (``*_grf.mot``,
    ``*_grf.sto``) and the participants table, when they are readable files (whether data are
    generated is read from inside each file). A result cache fingerprints this list.

    Parameters
    ----------
    folder : str or Path
        The demonstrations folder.
    settings : DemoSettings, optional
        For the participants table's name.

    Returns
    -------
    list of Path
        The files (absent ones left out).
    """
    settings = settings or DemoSettings()
    root = Path(folder)
    if not root.is_dir():
        return []
    names = {settings.participants_file}
    return sorted(
        p
        for p in root.iterdir()
        if (_is_recording(p) or _is_force_file(p) or p.name in names) and p.is_file()
    )


@dataclass(frozen=True)
class _Rise:
    file: str
    participant: int
    trial: int
    rise: int
    kin: Kinematics
    onset: int
    end: int
    seat_off: int
    seat_off_source: str
    toe_x: float
    heel_x: float | None
    grf: GroundReaction | None
    generated: bool
    notes: tuple[str, ...]


def _forces_of(path: Path, kin: Kinematics, force_file: Path | None) -> GroundReaction | None:
    if force_file is not None:
        plates = read_forces(force_file)
    elif path.suffix.lower() == ".c3d":
        found = read_c3d_forces(path)
        if found is None:
            return None
        plates = found
    else:
        return None
    return ground_reaction(plates, kin.t, kin.up, kin.forward, kin.origin, kin.ankles_lab)


def _rises(
    path: Path,
    person: Participant,
    trial: int,
    settings: DemoSettings,
    force_file: Path | None,
) -> tuple[list[_Rise], list[Excluded], bool]:
    """Split one recording into rises: usable, excluded, and whether it says it is generated."""
    pid = person.id
    markers = read_recording(path)
    kin = sagittal_kinematics(markers, settings)
    grf = _forces_of(path, kin, force_file)
    weight_n = person.weight_kg * GRAVITY
    rises: list[_Rise] = []
    excluded: list[Excluded] = []
    toe_rel = kin.points[:, 0, 0] - kin.points[:, 1, 0]
    heel = kin.markers.get("R_HEE"), kin.markers.get("L_HEE")
    for rise in segment_rises(kin, settings):
        if rise.events is None:
            excluded.append(
                Excluded(str(path), pid, f"{path}: rise {rise.number}: {rise.reason}", rise.number)
            )
            continue
        ev = rise.events
        notes = list(kin.notes)
        seat_off, source = ev.seat_off, "kinematic"
        if grf is not None:
            notes.extend(grf.notes)
            rise_fz = grf.fz[ev.onset : ev.end + 1]
            reached = np.flatnonzero(rise_fz >= settings.seat_off_force_fraction * weight_n)
            if reached.size:
                seat_off, source = ev.onset + int(reached[0]), "force"
            else:
                notes.append(
                    f"the feet never carry {settings.seat_off_force_fraction:g} x the body "
                    f"weight ({weight_n:.0f} N) during the rise (at most "
                    f"{np.nanmax(rise_fz):.0f} N): seat-off from kinematics"
                )
        after = slice(seat_off, ev.end + 1)
        heel_x = None
        if heel[0] is not None and heel[1] is not None:
            heel_rel = 0.5 * (heel[0][:, 0] + heel[1][:, 0]) - kin.points[:, 1, 0]
            heel_x = float(np.median(heel_rel[after]))
        rises.append(
            _Rise(
                str(path),
                pid,
                trial,
                rise.number,
                kin,
                ev.onset,
                ev.end,
                seat_off,
                source,
                float(np.median(toe_rel[after])),
                heel_x,
                grf,
                markers.generated,  # the label inside the file (the C3D group REWARDLFD)
                tuple(notes),
            )
        )
    return rises, excluded, markers.generated


def _crop_grf(grf: GroundReaction | None, crop: slice) -> GroundReaction | None:
    if grf is None:
        return None
    arrays = {
        f.name: getattr(grf, f.name)[crop]
        for f in dataclasses.fields(grf)
        if isinstance(getattr(grf, f.name), np.ndarray)
    }
    return dataclasses.replace(grf, **arrays)


def _make_trial(p: _Rise, chain: Chain, person: Participant, heel_x: float) -> Trial:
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
        rise=p.rise,
        markers={role: xz[crop] for role, xz in kin.markers.items()},
        grf=_crop_grf(p.grf, crop),
        seat_off_source=p.seat_off_source,
        generated=p.generated,
        weight_kg=person.weight_kg,
        height_m=person.height_m,
        notes=p.notes,
        marker_set=kin.marker_set,
    )


def _trial_number(path: Path) -> int:
    try:
        return parse_trial_name(path)[1]
    except InputError:
        return 1


def _check_person(path: Path, person: Participant) -> None:
    for field, value, (lo, hi), unit in (
        ("weight_kg", person.weight_kg, _WEIGHT_RANGE_KG, "kg"),
        ("height_m", person.height_m, _HEIGHT_RANGE_M, "m"),
    ):
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(
                path,
                f"{field} of participant {person.id}",
                f"a number in [{lo:g}, {hi:g}] {unit}",
                f"{value:g}",
            )


def load_recording(
    path: str | Path,
    participant: Participant,
    settings: DemoSettings | None = None,
    forces: str | Path | None = None,
    *,
    trial: int | None = None,
) -> DemoSet:
    """Load one C3D or TRC recording: its rises as trials, and the rises that are not usable.

    The recording is split into rises and processed as in a folder
    (:func:`scan_demonstrations`, which calls this function for each of its files); its file
    name need not follow ``P<id>_T<trial>``.

    Parameters
    ----------
    path : str or Path
        The ``.c3d`` or ``.trc`` recording (suffix in any case).
    participant : Participant
        The person recorded: id, body mass (20-300 kg) and height (1.0-2.5 m).
    settings : DemoSettings, optional
        Processing settings (label map, marker set, filter, segmentation).
    forces : str or Path, optional
        The recording's force file (``.mot``/``.sto``); without it, the force platforms of a
        C3D recording, and no forces for a TRC one (seat-off from the kinematics).
    trial : int, optional
        Trial number of the trials (default: from a ``P<id>_T<trial>`` file name, else 1).

    Returns
    -------
    DemoSet
        One trial per usable rise (the chain built from this recording's segment lengths), the
        excluded rises with their reasons, the participant, and ``source`` the recording.

    Raises
    ------
    InputError
        A file is missing or cannot be read, or the mass or height is not plausible; the
        message names the file.
    """
    settings = settings or DemoSettings()
    path = Path(path)
    force_file = None if forces is None else Path(forces)
    for file, what in ((path, "recording"), (force_file, "force file")):
        if file is not None and not file.is_file():
            raise InputError(file, what, "an existing file")
    _check_person(path, participant)
    number = _trial_number(path) if trial is None else trial
    rises, excluded, generated = _rises(path, participant, number, settings, force_file)
    trials = _trials(rises, participant, settings) if rises else []
    return DemoSet(
        trials=tuple(trials),
        excluded=tuple(sorted(excluded, key=lambda x: x.rise or 0)),
        participants={participant.id: participant},
        generated=generated,
        source=str(path),
    )


def _chain_of(lengths: list[Array], person: Participant) -> Chain:
    """Build the chain of a person from the median segment lengths of their rises."""
    return human_chain(person.weight_kg, np.median(lengths, axis=0))


def _trials(rises: list[_Rise], person: Participant, settings: DemoSettings) -> list[Trial]:
    """Make the trials of one recording's rises, sorted, with the chain of its lengths."""
    chain = _chain_of([p.kin.lengths_m for p in rises], person)
    support = settings.heel_to_metatarsal_fraction * settings.foot_length_fraction
    trials = []
    for p in sorted(rises, key=lambda item: (item.trial, item.file, item.rise)):
        heel = p.heel_x if p.heel_x is not None else p.toe_x - support * person.height_m
        trials.append(_make_trial(p, chain, person, heel))
    return trials


def _pid_or_none(path: Path) -> int | None:
    try:
        return parse_trial_name(path)[0]
    except InputError:
        return None


def _identities(files: list[Path], excluded: list[Excluded]) -> list[Path]:
    """Files with a unique trial identity; duplicates are excluded, all of them."""
    groups: dict[tuple[int, int], list[Path]] = defaultdict(list)
    keep: list[Path] = []
    for path in files:
        try:
            groups[parse_trial_name(path)].append(path)
        except InputError as exc:
            excluded.append(Excluded(str(path), None, str(exc)))
    for (pid, trial), paths in sorted(groups.items()):
        if len(paths) == 1:
            keep.append(paths[0])
            continue
        names = ", ".join(p.name for p in paths)
        for path in paths:
            excluded.append(
                Excluded(
                    str(path),
                    pid,
                    str(
                        InputError(
                            path,
                            "file name",
                            f"one file per participant and trial (participant {pid}, trial "
                            f"{trial})",
                            f"a duplicate trial identity: {names}",
                        )
                    ),
                )
            )
    return keep


def _force_files(
    root: Path, entries: list[Path], recordings: list[Path], excluded: list[Excluded]
) -> dict[Path, Path]:
    """Match ``P<id>_T<trial>_grf.mot`` files to their recordings; list the orphans."""
    by_id = {parse_trial_name(p): p for p in recordings}
    matched: dict[Path, Path] = {}
    for path in entries:
        if not _is_force_file(path):
            continue
        why = _unreadable(path)
        match = FORCE_NAME_PATTERN.match(path.name)
        ident = (int(match.group(1)), int(match.group(2))) if match else None
        if why is not None:
            excluded.append(Excluded(str(path), ident[0] if ident else None, f"{path}: {why}"))
        elif ident is None:
            excluded.append(
                Excluded(str(path), None, f"{path}: file name: expected P<id>_T<trial>_grf.mot")
            )
        elif ident not in by_id or by_id[ident] in matched:
            excluded.append(
                Excluded(
                    str(path),
                    ident[0],
                    f"{path}: forces: expected a recording P{ident[0]}_T{ident[1]}.trc/.c3d "
                    "beside them (and one force file per recording), found none"
                    if ident not in by_id
                    else f"{path}: forces: a second force file for {by_id[ident].name}",
                )
            )
        else:
            matched[by_id[ident]] = path
    return matched


def scan_demonstrations(folder: str | Path, settings: DemoSettings | None = None) -> DemoSet:
    """Process every recording of a folder; bad trials and rises are excluded with their reason.

    Parameters
    ----------
    folder : str or Path
        Folder with ``P<id>_T<trial>.<c3d|trc>`` recordings (forces as
        ``P<id>_T<trial>_grf.mot``) and the participants table.
    settings : DemoSettings, optional
        Processing settings.

    Returns
    -------
    DemoSet
        One trial per usable rise; possibly none (see :func:`load_demonstrations`).

    Raises
    ------
    InputError
        The folder does not exist, has no recording, or the participants table is bad.
    """
    settings = settings or DemoSettings()
    root = Path(folder)
    if not root.is_dir():
        raise InputError(root, "folder", "a folder of C3D or TRC recordings", "no such folder")
    entries = sorted(root.iterdir())
    candidates = [p for p in entries if _is_recording(p)]
    if not candidates:
        raise InputError(root, "recordings", "at least one *.c3d or *.trc file", "none")
    participants = read_participants(root / settings.participants_file)
    excluded: list[Excluded] = []
    readable: list[Path] = []
    for path in candidates:
        why = _unreadable(path)
        if why is None:
            readable.append(path)
        else:
            excluded.append(Excluded(str(path), _pid_or_none(path), f"{path}: {why}"))
    files = _identities(readable, excluded)
    forces = _force_files(root, entries, files, excluded)
    loaded: list[Trial] = []
    for path in files:
        try:
            pid, _ = parse_trial_name(path)
            if pid not in participants:
                raise InputError(
                    path,
                    "participant",
                    f"participant {pid} in {settings.participants_file}",
                    f"only ids {sorted(participants)}",
                )
            one = load_recording(path, participants[pid], settings, forces.get(path))
        except InputError as exc:
            excluded.append(Excluded(str(path), _pid_or_none(path), str(exc)))
            continue
        loaded.extend(one.trials)
        excluded.extend(one.excluded)
    trials: list[Trial] = []
    for pid in sorted({t.participant for t in loaded}):
        # One chain per participant, from the segment lengths of all their recordings.
        mine = [t for t in loaded if t.participant == pid]
        chain = _chain_of([t.lengths_m for t in mine], participants[pid])
        for t in sorted(mine, key=lambda item: (item.trial, item.file, item.rise)):
            trials.append(dataclasses.replace(t, chain=chain))
    excluded.sort(key=lambda x: (x.file, x.rise or 0))
    return DemoSet(
        trials=tuple(trials),
        excluded=tuple(excluded),
        participants=participants,
        generated=any(t.generated for t in trials),
        source=str(root),
    )


def load_demonstrations(folder: str | Path, settings: DemoSettings | None = None) -> DemoSet:
    """Load the demonstrations of a folder (SPEC §3).

    Parameters
    ----------
    folder : str or Path
        Folder with ``P<id>_T<trial>.<c3d|trc>`` recordings and ``participants.csv``
        (see :mod:`rewardlfd.mocap._participants` for the convention).
    settings : DemoSettings, optional
        Processing settings.

    Returns
    -------
    DemoSet
        Usable trials (no NaN in the kinematics) and the excluded ones with their reasons.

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
