"""The participants table and the rules that join recordings to participants.

Convention
----------
A folder of demonstrations holds one C3D or TRC file per recording, named freely (any case of
the suffix). The participant of a recording is found, in this order:

1. a row of the participants table (default ``participants.csv``) whose ``file`` column (or
   ``pattern``, the same thing) matches the file name: an exact name or a glob pattern
   (``subject4_*``), several separated by ``;``, compared without case;
2. the file name: ``P<id>_T<trial>`` (e.g. ``P03_T07.c3d`` = participant 3, trial 7), else the
   **stem up to the first** ``_`` (:func:`name_rule`; ``subject4_STSweakLegs1.trc`` is
   participant ``subject4``, whose id is the number it ends with, 4). Without a ``file`` column
   the table's row is the one with that id.

The table has the header ``id,weight_kg,height_m`` and optionally ``file`` (or ``pattern``);
further columns are ignored. A blank ``weight_kg`` or ``height_m`` asks for the value to be
estimated from the recordings (see :mod:`rewardlfd.mocap._scan`); a value in the table always
wins over an estimate. Two files naming the same participant and trial (``P02_T01.c3d``,
``P2_T1.C3D``) are an error for both. The table may be UTF-8 (with or without a byte-order
mark), UTF-16 with a byte-order mark, or Latin-1.
"""

from __future__ import annotations

import csv
import fnmatch
import io
import math
import re
import stat
from dataclasses import dataclass
from pathlib import Path

from rewardlfd.errors import InputError
from rewardlfd.util.io import atomic_write_text

__all__ = [
    "FILE_COLUMNS",
    "FORCE_NAME_PATTERN",
    "PARTICIPANT_COLUMNS",
    "TRIAL_NAME_PATTERN",
    "Participant",
    "name_rule",
    "parse_trial_name",
    "read_participants",
    "trial_file_name",
    "write_participants",
]

PARTICIPANT_COLUMNS = ("id", "weight_kg", "height_m")
FILE_COLUMNS = ("file", "pattern")
"""Optional column of the participants table naming the recordings of each row."""
TRIAL_NAME_PATTERN = re.compile(r"^P([0-9]+)_T([0-9]+)\.(c3d|trc)$", re.IGNORECASE | re.ASCII)
"""File names of recordings: ``P<participant id>_T<trial number>.c3d`` (or ``.trc``)."""
FORCE_NAME_PATTERN = re.compile(r"^P([0-9]+)_T([0-9]+)_grf\.(mot|sto)$", re.IGNORECASE | re.ASCII)
"""File names of the forces of a TRC recording: ``P<id>_T<trial>_grf.mot`` (or ``.sto``)."""

_EXTRA = "\x00extra"
_WEIGHT_RANGE_KG = (20.0, 300.0)
_HEIGHT_RANGE_M = (1.0, 2.5)


@dataclass(frozen=True)
class Participant:
    """A person recorded: one row of the participants table, or one found from file names.

    Parameters
    ----------
    id : int
        Participant number (the table's ``id``, or the number the file-name participant ends
        with, see :func:`name_rule`).
    weight_kg : float
        Body mass (kg); NaN in a table row whose cell is blank (to be estimated).
    height_m : float
        Body height (m); NaN in a table row whose cell is blank (to be estimated).
    name : str, optional
        How the recordings name the person (e.g. ``"subject4"``); empty for table rows.
    files : tuple of str, optional
        The table's ``file``/``pattern`` entries of this row (names or glob patterns).
    estimated : tuple of str, optional
        Which of ``"weight_kg"``, ``"height_m"`` were estimated from the recordings rather than
        given by a participants table.
    notes : tuple of str, optional
        How the person and the estimated values were found, one line each.
    """

    id: int
    weight_kg: float
    height_m: float
    name: str = ""
    files: tuple[str, ...] = ()
    estimated: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """How messages name the person: ``name`` when there is one, else ``participant <id>``."""
        return self.name or f"participant {self.id}"

    def matches(self, path: str | Path) -> bool:
        """Whether the table row's ``file``/``pattern`` entries match a recording's file name."""
        name = Path(path).name.lower()
        return any(fnmatch.fnmatchcase(name, pattern.lower()) for pattern in self.files)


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


def name_rule(path: str | Path) -> tuple[str, int | None, int | None]:
    """Return the participant and trial a file name gives, when no table row names it.

    ``P<id>_T<trial>.<c3d|trc>`` gives ``("P<id>", id, trial)``. Any other name gives the
    stem up to the first ``_`` (the whole stem without one) as the participant's name, its
    id the number that name ends with (``None`` without one) and no trial number.

    Parameters
    ----------
    path : str or Path
        The recording.

    Returns
    -------
    tuple
        ``(name, id or None, trial or None)``.

    Examples
    --------
    >>> name_rule("subject4_STSweakLegs1.trc")
    ('subject4', 4, None)
    >>> name_rule("P03_T07.c3d")
    ('P03', 3, 7)
    >>> name_rule("walk.trc")
    ('walk', None, None)
    """
    path = Path(path)
    match = TRIAL_NAME_PATTERN.match(path.name)
    if match is not None:
        return path.name.split("_")[0], int(match.group(1)), int(match.group(2))
    name = path.stem.split("_")[0] or path.stem
    digits = re.search(r"([0-9]+)$", name, re.ASCII)
    return name, (int(digits.group(1)) if digits else None), None


def _number(
    path: Path, row: int, column: str, text: str, bounds: tuple[float, float], blank: bool = False
) -> float:
    if blank and text == "":
        return math.nan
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


MAX_TABLE_BYTES = 10 * 1024 * 1024
"""Largest participants table read (bytes): a table of people, not a data file."""


def _read_table_bytes(path: Path) -> bytes:
    """Return a regular file's bytes, at most :data:`MAX_TABLE_BYTES` (never a pipe or device)."""
    expected = f"a readable CSV file (a regular file of at most {MAX_TABLE_BYTES // 2**20} MiB)"
    try:
        info = path.stat()  # follows a symbolic link to what it names
    except OSError as exc:
        raise InputError(path, "participants table", expected, str(exc.strerror)) from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "a pipe, device or socket"
        raise InputError(path, "participants table", expected, f"not a regular file ({kind})")
    if info.st_size > MAX_TABLE_BYTES:
        raise InputError(path, "participants table", expected, f"{info.st_size} bytes")
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_TABLE_BYTES + 1)
    except OSError as exc:
        raise InputError(path, "participants table", expected, str(exc.strerror)) from None
    if len(raw) > MAX_TABLE_BYTES:
        raise InputError(path, "participants table", expected, "a file that keeps growing")
    return raw


def read_participants(path: str | Path) -> dict[int, Participant]:
    """Read the participants table.

    Parameters
    ----------
    path : str or Path
        CSV with the columns ``id, weight_kg, height_m`` (kg, m) and optionally ``file`` (or
        ``pattern``): the recordings of the row, names or glob patterns separated by ``;``.

    Returns
    -------
    dict of int to Participant
        Keyed by participant id.

    Raises
    ------
    InputError
        The file is missing or unreadable, not a regular file (a pipe, a device), larger than
        :data:`MAX_TABLE_BYTES`, not text, a column is missing, a row has more fields
        than the header, a value is not a plausible number (weight 20-300 kg, height 1.0-2.5 m;
        NaN is rejected; a blank cell, which asks for an estimate, only in a table with a
        ``file`` column or for a participant whose recordings give the value), or an id repeats.
    """
    path = Path(path)
    raw = _read_table_bytes(path)
    text = _decode(path, raw)
    reader = csv.DictReader(io.StringIO(text), restkey=_EXTRA)
    header = [name.strip() for name in (reader.fieldnames or [])]
    missing = [name for name in PARTICIPANT_COLUMNS if name not in header]
    if missing:
        raise InputError(
            path, "header", f"the columns {', '.join(PARTICIPANT_COLUMNS)}", ", ".join(header)
        )
    file_column = next((name for name in FILE_COLUMNS if name in header), None)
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
        weight = _number(path, row_number, "weight_kg", row["weight_kg"], _WEIGHT_RANGE_KG, True)
        height = _number(path, row_number, "height_m", row["height_m"], _HEIGHT_RANGE_M, True)
        files: tuple[str, ...] = ()
        if file_column is not None:
            files = tuple(part.strip() for part in row[file_column].split(";") if part.strip())
            if not files:
                raise InputError(
                    path,
                    f"row {row_number}, column {file_column}",
                    "the row's recordings: file names or glob patterns separated by ';'",
                    "an empty cell",
                )
        table[pid] = Participant(pid, weight, height, files=files)
    if not table:
        raise InputError(path, "rows", "at least one participant", "none")
    return table


def write_participants(path: str | Path, participants: dict[int, Participant]) -> Path:
    """Write the participants table atomically (columns ``id, weight_kg, height_m``).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    participants : dict of int to Participant
        The rows.

    Returns
    -------
    Path
        The file written.
    """
    lines = [",".join(PARTICIPANT_COLUMNS)]
    for pid in sorted(participants):
        p = participants[pid]
        lines.append(f"{p.id},{p.weight_kg:g},{p.height_m:g}")
    return atomic_write_text(path, "\n".join(lines) + "\n")
