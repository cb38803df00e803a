"""OpenSim TRC marker files, read by a small tab-separated text reader of this package.

The format: line 1 ``PathFileType 4 (X/Y/Z) <path>`` (free text), line 2 the header names
(``DataRate CameraRate NumFrames NumMarkers Units ...``), line 3 their values, line 4
``Frame# Time`` then one marker name every third column, line 5 ``X1 Y1 Z1 X2 ...``, then one
row per frame (blank lines are skipped). The file is read in one pass and checked against its
header: ``NumFrames`` and ``NumMarkers`` against the rows and markers read (a truncated file is
otherwise read as a short recording), ``Units`` (``mm``, ``cm``, ``dm`` or ``m``; anything else
or nothing is refused), ``DataRate`` against the ``Time`` column, every row's width against the
markers. Empty fields are missing values (NaN); empty trailing fields are ignored; any other
field that is not a decimal number is refused. A UTF-8 byte-order mark is accepted, and line 1
(a path written by the exporter) may be Latin-1; a NUL byte makes the file binary. Every problem
is an :class:`~rewardlfd.errors.InputError` naming the file, the field, what was expected and
what was found.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rewardlfd.errors import InputError
from rewardlfd.mocap._c3d import UNIT_SCALES, C3DMarkers

__all__ = ["Markers", "read_trc"]

Markers = C3DMarkers
"""Marker trajectories of one recording in metres, whatever the file format (C3D or TRC)."""

_HEADER_LINES = 5
_NUMBER = r" *[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[nN][aA][nN]|[iI][nN][fF]) *"
_NUMBER_RE = re.compile(_NUMBER, re.ASCII)
_COUNT_RE = re.compile(r"[0-9]+", re.ASCII)
_BOM = b"\xef\xbb\xbf"


def _text_lines(path: Path, what: str, free: int) -> list[str]:
    """Split a text file into lines (LF or CRLF ends) decoded as UTF-8.

    Parameters
    ----------
    path : Path
        The file.
    what : str
        The format, for messages (e.g. ``"TRC file"``).
    free : int
        The first ``free`` lines are free text: Latin-1 is accepted there when they are not
        UTF-8.

    Returns
    -------
    list of str
        The lines without their line ends; a UTF-8 byte-order mark is dropped.

    Raises
    ------
    InputError
        The file holds a NUL byte (binary data) or a line past the free ones is not UTF-8.
    """
    raw = path.read_bytes()
    nul = raw.find(b"\x00")
    if nul >= 0:
        raise InputError(path, what, "text lines", f"binary data (a NUL byte at offset {nul})")
    if raw.startswith(_BOM):
        raw = raw[len(_BOM) :]
    lines = []
    for number, line in enumerate(raw.split(b"\n"), start=1):
        line = line.removesuffix(b"\r")
        try:
            lines.append(line.decode("utf-8"))
        except UnicodeDecodeError as exc:
            if number <= free:
                lines.append(line.decode("latin-1"))
                continue
            raise InputError(
                path,
                f"{what} line {number}",
                "UTF-8 text",
                f"the byte 0x{line[exc.start]:02x} at column {exc.start + 1}",
            ) from None
    if lines and lines[-1] == "":
        lines.pop()  # the final line end
    return lines


def _numeric_rows(
    path: Path,
    rows: Sequence[tuple[int, str]],
    width: int,
    column: Callable[[int], str],
    required: int,
) -> NDArray[np.float64]:
    """Parse tab-separated rows of decimal numbers into an array (empty fields are NaN).

    Parameters
    ----------
    path : Path
        The file, for messages.
    rows : sequence of (int, str)
        Line number (from 1) and text of each data row.
    width : int
        Fields of a row; empty fields past them are ignored.
    column : callable
        The name of column ``j``, for messages.
    required : int
        The first ``required`` columns may not be empty.

    Returns
    -------
    ndarray, shape (len(rows), width)
        The values; NaN where a field is empty.

    Raises
    ------
    InputError
        A row has fewer fields than ``width`` (a truncated row), more non-empty fields, an empty
        required field, or a field that is not a decimal number.
    """
    row_re = re.compile(rf"(?:{_NUMBER})?(?:\t(?:{_NUMBER})?)*[\t ]*", re.ASCII)
    cells: list[list[str]] = []
    for number, text in rows:
        fields = text.split("\t")
        if len(fields) < width:
            raise InputError(
                path,
                f"line {number}",
                f"{width} tab-separated fields",
                f"{len(fields)} (a truncated row?)",
            )
        if len(fields) > width:
            extra = [f for f in fields[width:] if f.strip()]
            if extra:
                raise InputError(
                    path,
                    f"line {number}",
                    f"{width} tab-separated fields",
                    f"{width + len(fields[width:])} with values past the last column "
                    f"({extra[0].strip()[:20]!r})",
                )
            fields = fields[:width]
        if not row_re.fullmatch(text):
            for j, field in enumerate(fields):
                if field.strip() and not _NUMBER_RE.fullmatch(field):
                    raise InputError(
                        path,
                        f"line {number}, {column(j)}",
                        "a decimal number or an empty field (missing)",
                        repr(field.strip()[:40]),
                    )
        for j in range(required):
            if not fields[j].strip():
                raise InputError(path, f"line {number}, {column(j)}", "a number", "an empty field")
        cells.append([f if f.strip() else "nan" for f in fields])
    if not cells:
        return np.empty((0, width))
    return np.array(cells, dtype=str).astype(np.float64)


def _check_count(path: Path, key: str, announced: str | None, read: int, what: str) -> None:
    if announced is None or not _COUNT_RE.fullmatch(announced) or int(announced) != read:
        raise InputError(
            path,
            f"header {key}",
            f"the number of {what} in the file",
            f"{key} = {announced!r} but {read} {what} (a truncated or edited file?)",
        )


def _header(path: Path, lines: list[str]) -> dict[str, str]:
    """Check the header's shape and return the values of line 3 by the names of line 2."""
    if len(lines) < _HEADER_LINES:
        raise InputError(
            path,
            "TRC header",
            f"{_HEADER_LINES} header lines (PathFileType, names, values, Frame# Time, X1 Y1 Z1)",
            f"{len(lines)} line{'s' if len(lines) != 1 else ''}",
        )
    if not lines[1].startswith("DataRate"):
        raise InputError(
            path, "TRC header", "a second line 'DataRate CameraRate NumFrames ...'", repr(lines[1])
        )
    keys = [key.strip() for key in lines[1].split("\t")]
    values = [value.strip() for value in lines[2].split("\t")]
    header = dict(zip(keys, values + [""] * len(keys), strict=False))
    for key in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if key not in header:
            raise InputError(path, f"header {key}", "a column of line 2", "none")
        if not header[key]:
            raise InputError(path, f"header {key}", "a value", "an empty field")
    return header


def _labels(path: Path, line: str) -> list[str]:
    """Marker names of line 4 (``Frame# Time`` then a name every third column)."""
    fields = [field.strip() for field in line.split("\t")]
    if len(fields) < 2 or fields[0] != "Frame#" or fields[1].lower() != "time":
        raise InputError(
            path,
            "TRC line 4",
            "'Frame#', 'Time', then the marker names",
            repr(line[:60]),
        )
    while fields and not fields[-1]:
        fields.pop()
    names = fields[2:]
    for j, name in enumerate(names):
        if bool(name) != (j % 3 == 0):
            raise InputError(
                path,
                f"TRC line 4, column {j + 3}",
                "a marker name every third column (X, Y, Z under each)",
                repr(name) if name else "an empty field",
            )
    return names[::3]


def read_trc(path: str | Path) -> Markers:
    """Read an OpenSim TRC marker file and convert it to metres.

    Parameters
    ----------
    path : str or Path
        The ``.trc`` file (tab separated; header ``DataRate … NumFrames NumMarkers Units …``).

    Returns
    -------
    Markers
        Labels, points of shape (n_frames, n_markers, 3) in metres in the lab frame (NaN where a
        value is missing), rate and first frame; ``units`` as written in the header.

    Raises
    ------
    InputError
        The file is missing, empty, binary or shorter than its five header lines; the header's
        ``Units`` is missing or unknown, its ``DataRate`` is not positive or disagrees with the
        ``Time`` column, or its ``NumFrames``/``NumMarkers`` disagree with the data (a truncated
        file); a row is truncated or holds a field that is not a number.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "an existing TRC file", "no such file")
    if path.stat().st_size == 0:
        raise InputError(path, "file", "an OpenSim TRC marker file", "an empty file")
    lines = _text_lines(path, "TRC header", free=1)
    header = _header(path, lines)
    units = header["Units"]
    if units.lower() not in UNIT_SCALES:
        raise InputError(path, "header Units", f"one of {', '.join(UNIT_SCALES)}", repr(units))
    rate_text = header["DataRate"]
    rate = float(rate_text) if _NUMBER_RE.fullmatch(rate_text) else float("nan")
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(path, "header DataRate", "a positive frame rate (Hz)", repr(rate_text))
    labels = _labels(path, lines[3])
    _check_count(path, "NumMarkers", header["NumMarkers"], len(labels), "markers")
    rows = [(i + 1, line) for i, line in enumerate(lines) if i >= _HEADER_LINES and line.strip()]
    _check_count(path, "NumFrames", header["NumFrames"], len(rows), "data rows")
    n_rows, n_markers = len(rows), len(labels)
    if n_rows < 2 or n_markers == 0:
        raise InputError(path, "data", "at least two frames of markers", f"{n_rows} frames")

    def column(j: int) -> str:
        if j < 2:
            return ("Frame#", "Time")[j]
        return f"marker {labels[(j - 2) // 3]} {'XYZ'[(j - 2) % 3]}"

    data = _numeric_rows(path, rows, 2 + 3 * n_markers, column, required=2)
    time = data[:, 1]
    steps = np.diff(time)
    if not (np.all(np.isfinite(time)) and np.all(np.abs(steps - 1.0 / rate) < 0.5 / rate)):
        worst = float(np.max(np.abs(steps - 1.0 / rate))) if steps.size else float("nan")
        raise InputError(
            path,
            "Time column",
            f"samples every {1.0 / rate:g} s (DataRate {rate:g} Hz)",
            f"steps deviating by up to {worst:.4g} s",
        )
    points = data[:, 2:].reshape(n_rows, n_markers, 3) * UNIT_SCALES[units.lower()]
    return Markers(
        file=str(path),
        labels=tuple(labels),
        points=points,
        rate_hz=rate,
        first_frame=round(time[0] * rate),
        units=units,
        descriptions=(),
    )
