"""The ``rewardlfd`` command line: it parses arguments and calls the library, nothing more.

Each group of subcommands lives in its own module with a ``register(subparsers)`` function.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, TypeVar

from rewardlfd import __version__
from rewardlfd.errors import InputError
from rewardlfd.util.extras import MissingExtra

if TYPE_CHECKING:
    from pydantic import BaseModel

__all__ = ["main", "os_error_message", "settings_from_options"]

M = TypeVar("M", bound="BaseModel")

_MODULES = ("run", "demos", "rtpm", "identify", "engine", "execute", "objective", "sweep")


def settings_from_options(cls: type[M], given: dict[str, Any]) -> M:
    """Build a stage's settings from command-line options, the options not given left default.

    Parameters
    ----------
    cls : type
        A pydantic settings model (e.g. :class:`rewardlfd.optimise.EngineSettings`).
    given : dict
        ``{field: value}``; ``None`` means the option was not given.

    Returns
    -------
    pydantic.BaseModel
        The validated settings, of type ``cls``.

    Raises
    ------
    InputError
        Naming the option (``--field-name``) and what it allows.
    """
    from pydantic import ValidationError

    try:
        return cls(**{k: v for k, v in given.items() if v is not None})
    except ValidationError as exc:
        first = exc.errors()[0]
        field = "--" + str(first["loc"][0]).replace("_", "-") if first["loc"] else "options"
        raise InputError(None, field, first["msg"], str(first.get("input"))) from exc


def os_error_message(exc: OSError) -> str:
    """One line for an operating-system error: the path(s) and what went wrong.

    Parameters
    ----------
    exc : OSError
        E.g. ``PermissionError``, ``NotADirectoryError``, ``OSError(ENOSPC)``.

    Returns
    -------
    str
        ``"<path>: <reason>"`` (``"<path> -> <path2>: <reason>"`` for a move).
    """
    reason = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename is None:
        return reason
    where = str(exc.filename)
    if exc.filename2 is not None:
        where += f" -> {exc.filename2}"
    return f"{where}: {reason}"


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every subcommand registered.

    Returns
    -------
    argparse.ArgumentParser
        The parser of the ``rewardlfd`` command.
    """
    import importlib

    parser = argparse.ArgumentParser(
        prog="rewardlfd",
        description=(
            "Teach a humanoid robot to stand up from a chair from human demonstrations, "
            "compared in a common reward space (ZMP stability and joint effort)."
        ),
    )
    parser.add_argument("-V", "--version", action="version", version=f"rewardlfd {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in _MODULES:
        module = importlib.import_module(f"rewardlfd.cli.{name}")
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``rewardlfd`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when omitted.

    Returns
    -------
    int
        The exit status: 0 on success, 1 when the input could not be used or an output could not
        be written (one line on stderr naming the file), 2 on usage errors and when the command
        needs an extra that is not installed (one line on stderr saying how to install it).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args.handler(args)
    except MissingExtra as exc:
        print(f"rewardlfd: error: {exc}", file=sys.stderr)
        return 2
    except InputError as exc:
        print(f"rewardlfd: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"rewardlfd: error: {os_error_message(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("rewardlfd: interrupted", file=sys.stderr)
        return 130
    return status
