"""Where the project finds data that is not part of the repository.

The HOAP-3 recordings (``levantate.csv``, ``ZMP_left_leg``, ``ZMP_right_leg``,
``mass_properties.json``) are not ours to commit. A run takes the folder of its configuration
(``[robot] hoap3_dir``) when one is set; otherwise, and for the commands without a
configuration, they are looked up here, in this order:

1. the environment variable ``REWARDLFD_HOAP3_DIR``;
2. ``../shared/data/hoap3`` relative to the current working directory.

Never by the location of the installed package: after ``pip install .`` that is inside the
virtual environment, where no data lives.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["HOAP3_ENV", "HOAP3_FILES", "hoap3_dir", "hoap3_file", "hoap3_searched"]

HOAP3_ENV = "REWARDLFD_HOAP3_DIR"
HOAP3_FILES = ("levantate.csv", "ZMP_left_leg", "ZMP_right_leg", "mass_properties.json")


def _candidates() -> list[Path]:
    found: list[Path] = []
    env = os.environ.get(HOAP3_ENV)
    if env:
        found.append(Path(env))
    found.append(Path.cwd().parent / "shared" / "data" / "hoap3")
    return found


def hoap3_searched() -> str:
    """Return where the HOAP-3 recordings are looked for, in words (for a message).

    Returns
    -------
    str
        The candidate folders in order, and the environment variable that adds one.
    """
    env = os.environ.get(HOAP3_ENV)
    folders = ", ".join(str(folder) for folder in _candidates())
    return f"looked in {folders}" + ("" if env else f"; {HOAP3_ENV} is not set")


def hoap3_dir() -> Path | None:
    """Return the folder holding the HOAP-3 recordings, or ``None`` if there is none.

    Returns
    -------
    Path or None
        The first candidate folder that contains ``levantate.csv``.
    """
    for folder in _candidates():
        if (folder / "levantate.csv").is_file():
            return folder
    return None


def hoap3_file(name: str) -> Path | None:
    """Return the path of one HOAP-3 file, or ``None`` when the data folder is not there.

    Parameters
    ----------
    name : str
        One of :data:`HOAP3_FILES`.

    Returns
    -------
    Path or None
        The file's path, if the folder and the file exist.
    """
    if name not in HOAP3_FILES:
        raise ValueError(f"unknown HOAP-3 file {name!r}; expected one of {HOAP3_FILES}")
    folder = hoap3_dir()
    if folder is None or not (folder / name).is_file():
        return None
    return folder / name
