"""Atomic writes (a crash or Ctrl-C never leaves a half-written result) and the project's tables."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "TMP_SUFFIX",
    "atomic_open",
    "atomic_replace",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "figure_formats",
    "json_ready",
    "save_figure",
    "write_table",
]


TMP_SUFFIX = ".rewardlfd.tmp"
"""Suffix of the temporary files of :func:`atomic_open` (a killed run's are removed later)."""


def _default_mode() -> int:
    """Permissions a plain ``open`` would give a new file (0666 less the umask)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def atomic_replace(tmp: str | Path, path: str | Path) -> None:
    """Give ``tmp`` ordinary file permissions and move it over ``path`` in one step."""
    os.chmod(tmp, _default_mode())
    os.replace(tmp, path)


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` and move it into place only on success.

    Parameters
    ----------
    path : str or Path
        The final destination.
    mode : {"w", "wb"}
        Text or binary mode.
    **kwargs
        Passed to :func:`open` (e.g. ``encoding``, ``newline``).

    Yields
    ------
    file object
        The temporary file; it replaces ``path`` when the block ends without an exception.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', not {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if mode == "w":
        kwargs.setdefault("encoding", "utf-8")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TMP_SUFFIX, dir=path.parent)
    try:
        with os.fdopen(fd, mode, **kwargs) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        atomic_replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8) and return the path."""
    with atomic_open(path, "w") as handle:
        handle.write(text)
    return Path(path)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)
    return Path(path)


def json_ready(obj: Any) -> Any:
    """Return ``obj`` as plain JSON data: numpy arrays and scalars to Python, NaN/inf to None.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, numpy arrays and scalars.

    Returns
    -------
    object
        The same tree with string keys, lists for tuples and arrays, and only finite floats.
    """
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, np.generic):
        return json_ready(obj.item())
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    return obj


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON (keys in insertion order) atomically; return the path."""
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def write_table(
    path: str | Path,
    columns: Sequence[str],
    data: ArrayLike,
    provenance: dict[str, Any] | None = None,
    fmt: str = "%.10g",
    sidecar: str | Path | None = None,
    extra: dict[str, Any] | None = None,
) -> list[Path]:
    """Write a numeric table as a plain CSV that ``pandas.read_csv`` reads as it is.

    The CSV has one header line of column names, which carry their units
    (``ankle_rad``, ``tau_knee_Nm``, ``zmp_m``), and no comment lines; what the numbers are and
    where they come from goes into the sidecar ``<stem>.json`` beside it (``columns`` and
    ``provenance``).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    columns : sequence of str
        Column names with units, one per column of ``data``.
    data : array-like, shape (n_rows, n_columns)
        The values.
    provenance : dict, optional
        Anything that says what the table is (source, generated or recorded, settings).
    fmt : str, optional
        ``numpy.savetxt`` format of one value.
    sidecar : str or Path, optional
        The JSON beside the CSV; default ``<stem>.json``.
    extra : dict, optional
        More top-level keys of the sidecar (e.g. the numbers of the result the table belongs to).

    Returns
    -------
    list of Path
        The CSV and the sidecar JSON.
    """
    import numpy as np

    table = np.asarray(data, dtype=float)
    names = list(columns)
    if table.ndim != 2 or table.shape[1] != len(names):
        raise ValueError(f"data must have shape (n_rows, {len(names)}), got {table.shape}")
    target = Path(path)
    with atomic_open(target, "w", newline="") as handle:
        np.savetxt(handle, table, delimiter=",", header=",".join(names), comments="", fmt=fmt)
    meta = atomic_write_json(
        target.with_suffix(".json") if sidecar is None else Path(sidecar),
        json_ready(
            {"file": target.name, "columns": names, "provenance": provenance or {}, **(extra or {})}
        ),
    )
    return [target, meta]


_FORMATS: ContextVar[tuple[str, ...]] = ContextVar("figure_formats", default=("png", "svg"))


@contextmanager
def figure_formats(formats: Sequence[str]) -> Iterator[None]:
    """Within the block, :func:`save_figure` called without ``formats`` writes these formats.

    Parameters
    ----------
    formats : sequence of {"png", "svg"}
        E.g. ``("png",)`` for a run whose configuration leaves SVG out (``[output] svg``).
    """
    token = _FORMATS.set(tuple(formats))
    try:
        yield
    finally:
        _FORMATS.reset(token)


def save_figure(
    fig: Figure, out_dir: str | Path, name: str, formats: Sequence[str] | None = None
) -> list[Path]:
    """Save a matplotlib figure as ``name.png`` (and ``name.svg``) atomically and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    out_dir : str or Path
        The folder (created if missing).
    name : str
        The file stem, e.g. ``"fig05_zmp"``.
    formats : sequence of {"png", "svg"}, optional
        The files to write, in this order (PNG at 130 dpi); default those of the enclosing
        :func:`figure_formats` block, else both.

    Returns
    -------
    list of Path
        The paths written, one per format.
    """
    import matplotlib.pyplot as plt

    if formats is None:
        formats = _FORMATS.get()
    unknown = set(formats) - {"png", "svg"}
    if unknown:
        raise ValueError(f"save_figure: formats must be 'png' or 'svg', not {sorted(unknown)}")
    out = Path(out_dir)
    written = []
    for ext in formats:
        dpi: float | str = 130 if ext == "png" else "figure"  # "figure": matplotlib's default
        target = out / f"{name}.{ext}"
        with atomic_open(target, "wb") as handle:
            fig.savefig(handle, format=ext, bbox_inches="tight", dpi=dpi)
        written.append(target)
    plt.close(fig)
    return written
