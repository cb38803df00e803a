"""OpenSim TRC marker files, read with OpenSim's own ``TimeSeriesTableVec3``.

The parsing is OpenSim's (``opensim.TimeSeriesTableVec3``, the reference reader of the format;
pyomeca 2026.0.2 fails on both OpenCap recordings). Checks are added around it, because OpenSim
accepts files that are not what their header says: the header's ``NumFrames`` and
``NumMarkers`` against the rows and columns read (a truncated file is otherwise read as a short
recording), ``Units`` (``mm``, ``cm``, ``dm`` or ``m``; anything else or nothing is refused),
``DataRate`` against the ``Time`` column. Missing values (empty fields) become NaN; the empty
trailing field some exporters write is ignored by OpenSim. Any OpenSim failure becomes an
:class:`~rewardlfd.errors.InputError` naming the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rewardlfd.errors import InputError
from rewardlfd.mocap._c3d import UNIT_SCALES, C3DMarkers

__all__ = ["Markers", "read_trc"]

Markers = C3DMarkers
"""Marker trajectories of one recording in metres, whatever the file format (C3D or TRC)."""


def _opensim() -> Any:
    """Import OpenSim with its console logging off (it would print to stdout)."""
    import opensim

    opensim.Logger.setLevelString("off")
    return opensim


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    message = " ".join(line.strip() for line in text if line.strip())
    return message.replace("std::exception in ", "")[:300]


def _meta(table: Any, key: str) -> str | None:
    keys = set(table.getTableMetaDataKeys())
    return str(table.getTableMetaDataAsString(key)).strip() if key in keys else None


def _check_header(path: Path) -> None:
    """Name a missing header value before OpenSim reports only "keys and values do not match"."""
    with path.open("rb") as handle:
        head = [handle.readline() for _ in range(3)]
    try:
        lines = [line.decode("utf-8").rstrip("\r\n") for line in head]
    except UnicodeDecodeError:
        raise InputError(path, "TRC header", "text lines", "binary data") from None
    if len(lines) < 3 or not lines[1].startswith("DataRate"):
        raise InputError(
            path,
            "TRC header",
            "a second line 'DataRate CameraRate NumFrames ...'",
            repr(lines[1]) if len(lines) > 1 else "fewer than two lines",
        )
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    for key, value in zip(keys, values + [""] * len(keys), strict=False):
        if key.strip() in ("DataRate", "NumFrames", "NumMarkers", "Units") and not value.strip():
            raise InputError(path, f"header {key.strip()}", "a value", "an empty field")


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
        The file is missing, empty or unreadable; the header's ``Units`` is missing or unknown,
        its ``DataRate`` is not positive or disagrees with the ``Time`` column, or its
        ``NumFrames``/``NumMarkers`` disagree with the data (a truncated file).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "an existing TRC file", "no such file")
    if path.stat().st_size == 0:
        raise InputError(path, "file", "an OpenSim TRC marker file", "an empty file")
    _check_header(path)
    osim = _opensim()
    try:
        table = osim.TimeSeriesTableVec3(str(path))
    except Exception as exc:  # OpenSim raises RuntimeError for every bad file
        raise InputError(
            path, "TRC file", "a readable OpenSim TRC marker file", _first_line(exc)
        ) from exc
    units = _meta(table, "Units")
    if not units or units.lower() not in UNIT_SCALES:
        raise InputError(
            path, "header Units", f"one of {', '.join(UNIT_SCALES)}", repr(units or "")
        )
    rate_text = _meta(table, "DataRate") or ""
    try:
        rate = float(rate_text)
    except ValueError:
        rate = float("nan")
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(path, "header DataRate", "a positive frame rate (Hz)", repr(rate_text))
    n_rows, n_markers = int(table.getNumRows()), int(table.getNumColumns())
    for key, read in (("NumFrames", n_rows), ("NumMarkers", n_markers)):
        announced = _meta(table, key)
        if announced is None or not announced.isdigit() or int(announced) != read:
            what = "data rows" if key == "NumFrames" else "markers"
            raise InputError(
                path,
                f"header {key}",
                f"the number of {what} in the file",
                f"{key} = {announced!r} but {read} {what} (a truncated or edited file?)",
            )
    if n_rows < 2 or n_markers == 0:
        raise InputError(path, "data", "at least two frames of markers", f"{n_rows} frames")
    flat = table.flatten()  # keep the table alive while its matrix is viewed
    matrix = flat.getMatrix()
    data = np.array(matrix.to_numpy(), dtype=float, copy=True)
    time = np.array(list(table.getIndependentColumn()), dtype=float)
    steps = np.diff(time)
    if not (np.all(np.isfinite(time)) and np.all(np.abs(steps - 1.0 / rate) < 0.5 / rate)):
        worst = float(np.max(np.abs(steps - 1.0 / rate))) if steps.size else float("nan")
        raise InputError(
            path,
            "Time column",
            f"samples every {1.0 / rate:g} s (DataRate {rate:g} Hz)",
            f"steps deviating by up to {worst:.4g} s",
        )
    points = data.reshape(n_rows, n_markers, 3) * UNIT_SCALES[units.lower()]
    labels = tuple(str(label).strip() for label in table.getColumnLabels())
    return Markers(
        file=str(path),
        labels=labels,
        points=points,
        rate_hz=rate,
        first_frame=round(time[0] * rate),
        units=units,
        descriptions=(),
    )
