"""Optional dependencies: the extras of the package, imported where they are needed.

The core install reads the recordings, builds the human and robot models and runs the planar
engine; heavier libraries come with extras (``pip install 'rewardlfd[fullbody]'``):

============  ==========================================  ======================================
extra         modules                                     needed by
============  ==========================================  ======================================
``fullbody``  ``mujoco``                                  the full-body HOAP-3 simulation
``sweep``     ``distributed`` (dask), ``pandas``,         ``rewardlfd sweep``, the posture
              ``pyarrow``                                 study's tasks
``baselines`` ``movement_primitives``                     the DMP baseline
============  ==========================================  ======================================

:func:`require` imports such a module or raises :class:`MissingExtra`, whose message is one
line naming what needs it and the command that installs it.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MissingExtra", "require"]


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message is one line saying how to add it.

    The exception's arguments are its three fields, so that it pickles (it crosses process
    boundaries as is).

    Parameters
    ----------
    module : str
        The module that could not be imported (e.g. ``"mujoco"``).
    extra : str
        The extra that installs it (e.g. ``"fullbody"``).
    what : str
        What needs it (e.g. ``"the full-body simulation"``).

    Examples
    --------
    >>> str(MissingExtra("mujoco", "fullbody", "the full-body check"))
    "the full-body check needs the 'fullbody' extra: pip install 'rewardlfd[fullbody]'"
    """

    def __init__(self, module: str, extra: str, what: str) -> None:
        super().__init__(module, extra, what)
        self.module = module
        self.extra = extra
        self.what = what

    def __str__(self) -> str:
        return f"{self.what} needs the '{self.extra}' extra: pip install 'rewardlfd[{self.extra}]'"

    def __reduce__(self) -> tuple[type[MissingExtra], tuple[str, str, str]]:
        return (type(self), (self.module, self.extra, self.what))


def require(module_name: str, extra: str, what: str) -> ModuleType:
    """Import an optional module, or say in one line which extra installs it.

    Parameters
    ----------
    module_name : str
        The module (dotted names allowed, e.g. ``"mujoco.rollout"``).
    extra : str
        The extra of ``rewardlfd`` that installs it.
    what : str
        What needs it, for the message (``"<what> needs the '<extra>' extra: ..."``).

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    MissingExtra
        The module (or the package it belongs to) is not installed. An installed module that
        fails to import for another reason (a missing system library, a dependency of its own)
        raises its own error.

    Examples
    --------
    >>> require("json", "sweep", "a table").__name__
    'json'
    """
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        wanted = module_name.split(".")
        if missing and wanted[: len(missing.split("."))] != missing.split("."):
            raise  # the module is installed; something it imports is not
        raise MissingExtra(module_name, extra, what) from exc
