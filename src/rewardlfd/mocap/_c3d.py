"""C3D reading and writing through ezc3d, with units converted to metres at the border.

ezc3d does the parsing. Two checks are added around it: a truncated file (ezc3d silently reads the
frames that are there and rewrites its header to match) is detected by comparing the frame count
and data size announced in the file's own 512-byte header with the file's size, and any ezc3d
failure becomes an :class:`~rewardlfd.errors.InputError` naming the file.

Generated data carries its label inside the file: the parameter group ``REWARDLFD``
(:data:`LABEL_GROUP`) with ``GENERATED = 1`` and the generator's name, version and seed as
strings. :func:`read_c3d` reads back only these parameters (:data:`LABEL_FIELDS`), as text; a file
without the group, or with ``GENERATED`` other than 1, is a recording.
"""

from __future__ import annotations

import os
import struct
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.errors import InputError

__all__ = ["LABEL_FIELDS", "LABEL_GROUP", "UNIT_SCALES", "C3DMarkers", "read_c3d", "write_c3d"]

UNIT_SCALES: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "dm": 1e-1, "m": 1.0}
"""Metres per unit of ``POINT:UNITS``."""

LABEL_GROUP = "REWARDLFD"
"""C3D parameter group that labels a file as generated (``GENERATED = 1``)."""

LABEL_FIELDS = ("GENERATOR", "VERSION", "SEED", "NOTE")
"""Text parameters of :data:`LABEL_GROUP` describing the generator; nothing else is read."""

_BLOCK = 512
_INTEL, _DEC = 84, 85


@dataclass(frozen=True)
class C3DMarkers:
    """Marker trajectories of one C3D file, in metres.

    Parameters
    ----------
    file : str
        The file they were read from.
    labels : tuple of str
        ``POINT:LABELS`` (stripped).
    points : ndarray, shape (n_frames, n_markers, 3)
        Lab coordinates (m); NaN where the marker was not seen (ezc3d's NaN or a negative residual).
    rate_hz : float
        ``POINT:RATE``.
    first_frame : int
        Index of the first frame (0-based), so frame ``i`` is at ``(first_frame + i) / rate_hz`` s.
    units : str
        ``POINT:UNITS`` as written in the file.
    descriptions : tuple of str
        ``POINT:DESCRIPTIONS`` (may be empty).
    generated : bool
        True when the file carries the generated-data label (``REWARDLFD:GENERATED = 1``).
    generator : dict of str to str
        The label's :data:`LABEL_FIELDS` that the file has (e.g. ``{"VERSION": "2", "SEED":
        "0"}``); empty for a recording.
    """

    file: str
    labels: tuple[str, ...]
    points: NDArray[np.float64]
    rate_hz: float
    first_frame: int
    units: str
    descriptions: tuple[str, ...] = ()
    generated: bool = False
    generator: dict[str, str] = field(default_factory=dict)

    @property
    def time(self) -> NDArray[np.float64]:
        """Time of every frame in the recording's own clock (s), shape (n_frames,)."""
        n = self.points.shape[0]
        return (self.first_frame + np.arange(n)) / self.rate_hz


def _check_not_truncated(path: Path, n_frames_read: int) -> None:
    """Compare the frames announced by the raw C3D header with the file's size."""
    size = path.stat().st_size
    with path.open("rb") as handle:
        header = handle.read(_BLOCK)
        if len(header) < _BLOCK:
            raise InputError(path, "C3D header", "a complete 512-byte header", f"{size} bytes")
        param_block = header[0]
        handle.seek(max(param_block - 1, 0) * _BLOCK)
        param_head = handle.read(4)
    processor = param_head[3] if len(param_head) == 4 else 0
    if processor not in (_INTEL, _DEC):
        return  # big-endian (MIPS) headers: rely on ezc3d alone
    n_points, n_analog, first, last = struct.unpack("<hhHH", header[2:10])
    scale = struct.unpack("<f", header[12:16])[0] if processor == _INTEL else -1.0
    data_start = struct.unpack("<H", header[16:18])[0]
    if last >= 65535 or last < first:
        return  # frame count held in parameters only (long recordings)
    announced = last - first + 1
    word = 4 if scale < 0 else 2
    expected = (data_start - 1) * _BLOCK + announced * (4 * n_points + n_analog) * word
    if n_frames_read < announced or size < expected:
        raise InputError(
            path,
            "C3D data",
            f"{announced} frames ({expected} bytes) as announced in the header",
            f"a truncated file: {size} bytes, {n_frames_read} complete frames",
        )


def _param(c3d: Any, group: str, name: str, default: Any) -> Any:
    try:
        value = c3d["parameters"][group][name]["value"]
    except KeyError:
        return default
    return value


def _generated_label(c3d: Any) -> tuple[bool, dict[str, str]]:
    """Read the generated-data label (:data:`LABEL_GROUP`) as plain text, nothing else."""
    group = c3d["parameters"].get(LABEL_GROUP)
    if not isinstance(group, dict):
        return False, {}
    flag = np.asarray(group.get("GENERATED", {}).get("value", []), dtype=object).ravel()
    try:
        generated = flag.size == 1 and float(flag[0]) == 1.0
    except (TypeError, ValueError):
        generated = False
    generator: dict[str, str] = {}
    for name in LABEL_FIELDS:
        value = group.get(name, {}).get("value")
        if value is not None and len(value):
            generator[name] = " ".join(str(v).strip() for v in np.ravel(value))
    return generated, generator


def read_c3d(path: str | Path) -> C3DMarkers:
    """Read the marker trajectories of a C3D file with ezc3d and convert them to metres.

    Parameters
    ----------
    path : str or Path
        The C3D file.

    Returns
    -------
    C3DMarkers
        Labels, points (m, NaN where missing), rate and timing, and whether the file carries
        the generated-data label.

    Raises
    ------
    InputError
        The file is missing, empty, not a C3D file, truncated, has no markers, no valid
        ``POINT:RATE`` or an unknown ``POINT:UNITS``.
    """
    import ezc3d

    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "an existing C3D file", "no such file")
    try:
        c3d = ezc3d.c3d(str(path), extract_forceplat_data=False)
    except Exception as exc:  # ezc3d raises OSError/RuntimeError/... for bad files
        raise InputError(
            path, "C3D file", "a readable C3D file", f"{type(exc).__name__}: {exc}"
        ) from exc
    raw = np.asarray(c3d["data"]["points"], dtype=float)
    if raw.ndim != 3 or raw.shape[1] == 0 or raw.shape[2] == 0:
        raise InputError(path, "POINT", "marker trajectories", f"array of shape {raw.shape}")
    _check_not_truncated(path, raw.shape[2])
    labels = tuple(str(label).strip() for label in _param(c3d, "POINT", "LABELS", []))
    if len(labels) < raw.shape[1]:
        labels = labels + tuple(f"unlabelled_{i}" for i in range(len(labels), raw.shape[1]))
    descriptions = tuple(str(d).strip() for d in _param(c3d, "POINT", "DESCRIPTIONS", []))
    units_value = _param(c3d, "POINT", "UNITS", [])
    units = str(units_value[0]).strip() if len(units_value) else ""
    if units.lower() not in UNIT_SCALES:
        raise InputError(path, "POINT:UNITS", f"one of {', '.join(UNIT_SCALES)}", repr(units))
    rate_value = _param(c3d, "POINT", "RATE", [])
    rate = float(np.asarray(rate_value, dtype=float).ravel()[0]) if len(rate_value) else 0.0
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(path, "POINT:RATE", "a positive frame rate (Hz)", repr(rate_value))
    points = raw[:3].transpose(2, 1, 0) * UNIT_SCALES[units.lower()]
    residuals = c3d["data"]["meta_points"].get("residuals")
    if residuals is not None and np.shape(residuals)[-1] == points.shape[0]:
        bad = np.asarray(residuals, dtype=float)[0].T < 0
        points[bad] = np.nan
    first_frame = int(c3d["header"]["points"].get("first_frame", 0))
    generated, generator = _generated_label(c3d)
    return C3DMarkers(
        file=str(path),
        labels=labels[: raw.shape[1]],
        points=points,
        rate_hz=rate,
        first_frame=first_frame,
        units=units,
        descriptions=descriptions,
        generated=generated,
        generator=generator,
    )


def write_c3d(
    path: str | Path,
    labels: Sequence[str],
    points_m: NDArray[np.float64],
    rate_hz: float,
    units: str = "mm",
    descriptions: Sequence[str] | None = None,
    generator: Mapping[str, str] | None = None,
) -> Path:
    """Write marker trajectories to a C3D file with ezc3d, atomically.

    Parameters
    ----------
    path : str or Path
        Destination.
    labels : sequence of str, length n_markers
        ``POINT:LABELS``.
    points_m : ndarray, shape (n_frames, n_markers, 3)
        Lab coordinates (m); NaN marks an occluded sample (ezc3d stores it as invalid).
    rate_hz : float
        ``POINT:RATE``.
    units : str, optional
        ``POINT:UNITS`` of the file; coordinates are converted from metres.
    descriptions : sequence of str, optional
        ``POINT:DESCRIPTIONS``.
    generator : mapping of str to str, optional
        Marks the file as generated data: writes ``REWARDLFD:GENERATED = 1`` and these
        :data:`LABEL_FIELDS` as text parameters. None (default) writes no label.

    Returns
    -------
    Path
        The written file.
    """
    import ezc3d

    path = Path(path)
    points_m = np.asarray(points_m, dtype=float)
    n_frames, n_markers, _ = points_m.shape
    if len(labels) != n_markers:
        raise ValueError(f"{len(labels)} labels for {n_markers} markers")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(rate_hz)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c3d["parameters"]["POINT"]["DESCRIPTIONS"]["value"] = list(descriptions or [""] * n_markers)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = [units]
    data = np.ones((4, n_markers, n_frames))
    data[:3] = points_m.transpose(2, 1, 0) / UNIT_SCALES[units.lower()]
    c3d["data"]["points"] = data
    if generator is not None:
        unknown = set(generator) - set(LABEL_FIELDS)
        if unknown:
            raise ValueError(f"generator label fields {sorted(unknown)}; expected {LABEL_FIELDS}")
        c3d.add_parameter(LABEL_GROUP, "GENERATED", [1], "1: generated data, not recorded")
        for name, value in generator.items():
            c3d.add_parameter(LABEL_GROUP, name, [str(value)])
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp.c3d", dir=path.parent)
    os.close(fd)
    try:
        c3d.write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
