"""The participants table and the convention that joins trials to participants.

Convention
----------
A folder of demonstrations holds one C3D or TRC file per recording, named
``P<id>_T<trial>.c3d`` or ``P<id>_T<trial>.trc`` (case-insensitive, ASCII digits only, e.g.
``P03_T07.c3d`` = participant 3, trial 7), forces of a TRC recording beside it as
``P<id>_T<trial>_grf.mot`` (or ``.sto``), and a CSV table (default ``participants.csv``) with
the header ``id,weight_kg,height_m`` (further columns are ignored). ``<id>`` of the file name
must be an ``id`` of the table. Two files naming the same participant and trial
(``P02_T01.c3d``, ``P2_T1.C3D``) are an error for both. The table may be UTF-8 (with or without
a byte-order mark), UTF-16 with a byte-order mark, or Latin-1.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

from rewardlfd.errors import InputError
from rewardlfd.util.io import atomic_write_text

__all__ = [
    "FORCE_NAME_PATTERN",
    "PARTICIPANT_COLUMNS",
    "TRIAL_NAME_PATTERN",
    "Participant",
    "parse_trial_name",
    "read_participants",
    "trial_file_name",
    "write_participants",
]

PARTICIPANT_COLUMNS = ("id", "weight_kg", "height_m")
TRIAL_NAME_PATTERN = re.compile(r"^P([0-9]+)_T([0-9]+)\.(c3d|trc)$", re.IGNORECASE | re.ASCII)
"""File names of recordings: ``P<participant id>_T<trial number>.c3d`` (or ``.trc``)."""
FORCE_NAME_PATTERN = re.compile(r"^P([0-9]+)_T([0-9]+)_grf\.(mot|sto)$", re.IGNORECASE | re.ASCII)
"""File names of the forces of a TRC recording: ``P<id>_T<trial>_grf.mot`` (or ``.sto``)."""

_EXTRA = "\x00extra"
_WEIGHT_RANGE_KG = (20.0, 300.0)
_HEIGHT_RANGE_M = (1.0, 2.5)


@dataclass(frozen=True)
class Participant:
    """One row of the participants table.

    Parameters
    ----------
    id : int
        Participant number, as in the trial file names.
    weight_kg : float
        Body mass (kg).
    height_m : float
        Body height (m).
    """

    id: int
    weight_kg: float
    height_m: float


def trial_file_name(participant: int, trial: int) -> str:
    """Return the file name of a trial, e.g. ``trial_file_name(3, 7) == "P03_T07.c3d"``."""
    return f"P{participant:02d}_T{trial:02d}.c3d"


def parse_trial_name(path: str | Path) -> tuple[int, int]:
    """Return ``(participant id, trial number)`` from a recording's file name.

    Raises
    ------
    InputError
        The name does not follow ``P<id>_T<trial>.c3d`` (or ``.trc``) with ASCII digits.
    """
    match = TRIAL_NAME_PATTERN.match(Path(path).name)
    if match is None:
        raise InputError(
            path,
            "file name",
            "P<participant id>_T<trial>.c3d (or .trc, ASCII digits), e.g. P03_T07.c3d",
            Path(path).name,
        )
    return int(match.group(1)), int(match.group(2))


def _number(path: Path, row: int, column: str, text: str, bounds: tuple[float, float]) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and bounds[0] <= value <= bounds[1]):
        raise InputError(
            path,
            f"row {row}, column {column}",
            f"a number in [{bounds[0]:g}, {bounds[1]:g}]",
            repr(text),
        )
    return value


def _decode(path: Path, raw: bytes) -> str:
    """Text of the table: UTF-16 with a byte-order mark, UTF-8 (optional mark), else Latin-1."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError as exc:
            raise InputError(
                path, "encoding", "UTF-8, UTF-16 or Latin-1 text", f"invalid UTF-16: {exc}"
            ) from exc
    if b"\x00" in raw:
        raise InputError(
            path, "encoding", "UTF-8, UTF-16 (with a byte-order mark) or Latin-1 text", "NUL bytes"
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def read_participants(path: str | Path) -> dict[int, Participant]:
    """Read the participants table.

    Parameters
    ----------
    path : str or Path
        CSV with the columns ``id, weight_kg, height_m`` (kg, m).

    Returns
    -------
    dict of int to Participant
        Keyed by participant id.

    Raises
    ------
    InputError
        The file is missing or unreadable, not text, a column is missing, a row has more fields
        than the header, a value is not a plausible number (weight 20-300 kg, height 1.0-2.5 m;
        NaN is rejected), or an id repeats.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(path, "participants table", "a readable CSV file", str(exc)) from exc
    text = _decode(path, raw)
    reader = csv.DictReader(io.StringIO(text), restkey=_EXTRA)
    header = [name.strip() for name in (reader.fieldnames or [])]
    missing = [name for name in PARTICIPANT_COLUMNS if name not in header]
    if missing:
        raise InputError(
            path, "header", f"the columns {', '.join(PARTICIPANT_COLUMNS)}", ", ".join(header)
        )
    table: dict[int, Participant] = {}
    for row_number, row_raw in enumerate(reader, start=2):
        extra = [v for v in row_raw.pop(_EXTRA, []) if v.strip()]
        row = {(k or "").strip(): (v or "").strip() for k, v in row_raw.items()}
        if not any(row.values()) and not extra:
            continue
        if extra:
            raise InputError(
                path,
                f"row {row_number}",
                f"{len(header)} fields as in the header ({', '.join(header)})",
                f"{len(header) + len(extra)} fields (extra: {', '.join(map(repr, extra))})",
            )
        if re.fullmatch(r"[0-9]+", row["id"]) is None:
            raise InputError(
                path, f"row {row_number}, column id", "a whole number (ASCII digits)", row["id"]
            )
        pid = int(row["id"])
        if pid in table:
            raise InputError(path, f"row {row_number}, column id", "unique ids", f"{pid} again")
        weight = _number(path, row_number, "weight_kg", row["weight_kg"], _WEIGHT_RANGE_KG)
        height = _number(path, row_number, "height_m", row["height_m"], _HEIGHT_RANGE_M)
        table[pid] = Participant(pid, weight, height)
    if not table:
        raise InputError(path, "rows", "at least one participant", "none")
    return table


def write_participants(path: str | Path, participants: dict[int, Participant]) -> Path:
    """Write the participants table atomically (columns ``id, weight_kg, height_m``)."""
    lines = [",".join(PARTICIPANT_COLUMNS)]
    for pid in sorted(participants):
        p = participants[pid]
        lines.append(f"{p.id},{p.weight_kg:g},{p.height_m:g}")
    return atomic_write_text(path, "\n".join(lines) + "\n")
