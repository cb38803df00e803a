"""Output folders: checked before any work, locked, written in a staging folder, published whole.

A run writes its result files into a hidden staging folder inside the output folder and only
then publishes them (:func:`publish`): the files of the previous run (listed in its manifest,
:data:`MANIFEST`) are removed first, the new ones moved in with ``summary.json`` last, and the new
manifest written. A journal (:data:`JOURNAL`) marks a publication in progress; if the process
dies during it, the next run into the folder completes it (:func:`recover`). So a folder holds
the files of one run, never a mix of two; a folder without ``summary.json`` holds no complete
run. :func:`output_lock` keeps a second run out of a folder in use, and :func:`recover` also
removes what a killed run left behind (its staging folder, temporary cache files).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rewardlfd.errors import InputError
from rewardlfd.util.io import TMP_SUFFIX, atomic_write_json

__all__ = [
    "JOURNAL",
    "LOCK_FILE",
    "MANIFEST",
    "STAGING_PREFIX",
    "check_output_dir",
    "check_output_file",
    "output_lock",
    "publish",
    "recover",
    "staging_dir",
]

LOCK_FILE = ".rewardlfd.lock"
"""Lock file of an output folder (held by the run writing into it)."""

MANIFEST = ".rewardlfd-files.json"
"""The files of the run last published into the folder, relative to it."""

JOURNAL = ".rewardlfd-publishing.json"
"""Present while a staged result is being moved into place: names the staging folder."""

STAGING_PREFIX = ".staging-"
"""Hidden folders in which a run writes its result before publishing it."""

_LAST = "summary.json"


def _probe(folder: Path, path: Path, what: str) -> None:
    """Create and remove a file in ``folder`` to show that it can be written."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".rewardlfd-probe.", suffix=TMP_SUFFIX, dir=folder)
    except OSError as exc:
        raise InputError(path, what, "a folder this user can write into", exc.strerror) from None
    os.close(fd)
    os.unlink(tmp)


def _first_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path.cwd()


def check_output_dir(path: str | Path, what: str = "output folder") -> Path:
    """Make sure results can be written into the folder ``path``, before any work is done.

    Parameters
    ----------
    path : str or Path
        The output folder; created (with its parents) when missing.
    what : str, optional
        How the error messages name it (e.g. ``"--out"``).

    Returns
    -------
    Path
        The folder, which now exists and is writable.

    Raises
    ------
    InputError
        If the path is a file, lies under a file, or cannot be created or written into.
    """
    folder = Path(path)
    existing = _first_existing(folder)
    if not existing.is_dir():
        found = "an existing file" if existing == folder else f"{existing} is a file"
        raise InputError(folder, what, "a folder (or a path where one can be created)", found)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(folder, what, "a folder this user can create", exc.strerror) from None
    _probe(folder, folder, what)
    return folder


def check_output_file(path: str | Path, what: str = "output file") -> Path:
    """Make sure the file ``path`` can be written, before any work is done.

    Parameters
    ----------
    path : str or Path
        The output file; its folder is created when missing.
    what : str, optional
        How the error messages name it (e.g. ``"--out"``).

    Returns
    -------
    Path
        The file's path.

    Raises
    ------
    InputError
        If the path is a folder, or its folder cannot be created or written into.
    """
    target = Path(path)
    if target.is_dir():
        raise InputError(target, what, "a file name", "a folder")
    check_output_dir(target.parent, what)
    return target


@contextmanager
def output_lock(folder: str | Path) -> Iterator[Path]:
    """Hold the folder's lock for the duration of a run; refuse if another run holds it.

    The lock file (:data:`LOCK_FILE`) exists only while the run holds it: it is removed when
    the run ends, normally or with an error.

    Parameters
    ----------
    folder : str or Path
        An existing output folder.

    Yields
    ------
    Path
        The folder.

    Raises
    ------
    InputError
        If another process is writing into the folder.
    """
    import fcntl

    root = Path(folder)
    lock_path = root / LOCK_FILE
    while True:
        handle = open(lock_path, "a+", encoding="utf-8")
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            owner = handle.read().strip() or "another process"
            handle.close()
            raise InputError(
                root,
                "output folder",
                "a folder no other rewardlfd run is writing into (wait for it, or choose "
                "another --out)",
                f"in use by process {owner}",
            ) from None
        # the lock file is removed on exit: a lock taken on a file another run has just
        # removed guards nothing, so take the one now at the path
        try:
            same = os.stat(lock_path).st_ino == os.fstat(handle.fileno()).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        handle.close()
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        yield root
    finally:
        # removed while still held, so no run can take it between removal and release
        try:
            lock_path.unlink()
        except FileNotFoundError:
            pass
        handle.close()


def staging_dir(folder: Path) -> Path:
    """Create a fresh hidden staging folder inside the output folder ``folder``."""
    return Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=folder))


def _relative_files(root: Path) -> list[str]:
    files = [p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()]
    return sorted(files, key=lambda name: (name == _LAST, name))


def _previous_files(folder: Path) -> list[str]:
    try:
        names = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [n for n in names if isinstance(n, str)]


def _inside(folder: Path, name: str) -> Path | None:
    path = folder / name
    try:
        path.resolve().relative_to(folder.resolve())
    except ValueError:
        return None
    return path


def publish(staged: Path, folder: Path) -> list[Path]:
    """Replace the result in ``folder`` by the complete result staged in ``staged``.

    Parameters
    ----------
    staged : Path
        A staging folder from :func:`staging_dir`, holding every file of the new result.
    folder : Path
        The output folder (locked by the caller).

    Returns
    -------
    list of Path
        The published files, ``summary.json`` last.
    """
    new = _relative_files(staged)
    atomic_write_json(folder / JOURNAL, {"staging": staged.name, "files": new})
    return _complete(staged, folder, new)


def _complete(staged: Path, folder: Path, new: list[str]) -> list[Path]:
    """Remove the previous run's files, move the staged ones in (summary last), record them.

    Safe to repeat after an interruption: a file of the new result no longer in ``staged`` has
    already been moved and is kept.
    """
    keep = set(new)
    for name in {_LAST, *_previous_files(folder)}:
        if name in keep and not (staged / name).is_file():
            continue
        path = _inside(folder, name)
        if path is not None and path.is_file() and not path.is_symlink():
            path.unlink()
    for name in new:
        if (staged / name).is_file():
            target = folder / name
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(staged / name, target)
    atomic_write_json(folder / MANIFEST, {"files": new})
    (folder / JOURNAL).unlink()
    shutil.rmtree(staged, ignore_errors=True)
    return [folder / name for name in new]


def recover(folder: Path) -> list[str]:
    """Finish an interrupted publication and remove what a killed run left in ``folder``.

    Parameters
    ----------
    folder : Path
        The output folder (locked by the caller).

    Returns
    -------
    list of str
        What was done, one line each (for the run's log).
    """
    done: list[str] = []
    journal = folder / JOURNAL
    if journal.is_file():
        try:
            record = json.loads(journal.read_text(encoding="utf-8"))
            staged_name, names = record["staging"], record["files"]
        except (OSError, ValueError, KeyError, TypeError):
            staged_name, names = None, None
        staged = folder / staged_name if isinstance(staged_name, str) else None
        if (
            staged is not None
            and isinstance(names, list)
            and all(isinstance(n, str) and _inside(staged, n) is not None for n in names)
            and staged.name.startswith(STAGING_PREFIX)
            and staged.parent == folder
            and staged.is_dir()
        ):
            _complete(staged, folder, names)
            done.append(f"completed the interrupted publication of a run into {folder}")
        else:
            journal.unlink()
    for staged in folder.glob(f"{STAGING_PREFIX}*"):
        if staged.is_dir() and not staged.is_symlink():
            shutil.rmtree(staged, ignore_errors=True)
            done.append(f"removed {staged.name}, left by an interrupted run")
    for sub in (folder, folder / ".cache"):
        if sub.is_dir():
            for tmp in sub.glob(f".*{TMP_SUFFIX}"):
                if tmp.is_file():
                    tmp.unlink()
                    done.append(f"removed the temporary file {tmp}, left by an interrupted run")
    return done
