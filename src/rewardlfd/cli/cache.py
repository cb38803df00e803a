"""``rewardlfd cache info|clear``: where the caches are, their sizes, and removing them.

Two caches: the generated default dataset (``[data] cache_dir`` of the configuration, else
``$REWARDLFD_CACHE_DIR``, ``$XDG_CACHE_HOME/rewardlfd`` or ``~/.cache/rewardlfd``; its
``demos-generated-*`` folders) and the stage results of a run (``<out>/.cache``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rewardlfd.app.config import load_config
from rewardlfd.cli.demos import add_config_option
from rewardlfd.mocap import default_cache_dir
from rewardlfd.util.cache import clear_folder, folder_size
from rewardlfd.util.outdir import output_lock

__all__ = ["register"]

_GENERATED = "demos-generated-*"
_GENERATED_TMP = ".demos-generated-*"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``rewardlfd cache info|clear``."""
    cache = subparsers.add_parser(
        "cache", help="the caches: where they are and their sizes (info), removing them (clear)"
    )
    sub = cache.add_subparsers(dest="cache_command", metavar="SUBCOMMAND")
    sub.required = True
    for name, text, handler in (
        ("info", "where the caches are and their sizes", _info),
        ("clear", "remove the caches (the generated dataset, <out>/.cache)", _clear),
    ):
        parser = sub.add_parser(name, help=text)
        parser.add_argument(
            "--out",
            metavar="DIR",
            type=Path,
            default=Path("rewardlfd-out"),
            help="the run's output folder, whose .cache holds its stage results "
            "(default: %(default)s)",
        )
        add_config_option(parser)
        parser.add_argument("--json", action="store_true", help="print JSON to stdout")
        parser.set_defaults(handler=handler)


def _folders(args: argparse.Namespace) -> list[tuple[str, Path, str]]:
    """Return ``(what, folder, pattern of our entries)`` of both caches."""
    config = load_config(args.config)
    generated = Path(config.data.cache_dir) if config.data.cache_dir else default_cache_dir()
    return [
        ("generated demonstrations", generated, _GENERATED),
        ("stage results of the run", Path(args.out) / ".cache", "*"),
    ]


def _size(folder: Path, pattern: str) -> tuple[int, int]:
    total, files = 0, 0
    for entry in folder.glob(pattern) if folder.is_dir() else []:
        size, count = folder_size(entry) if entry.is_dir() else (entry.lstat().st_size, 1)
        total, files = total + size, files + count
    return total, files


def _mb(size: int) -> str:
    return f"{size / 1e6:.1f} MB"


def _info(args: argparse.Namespace) -> int:
    rows: list[dict[str, Any]] = []
    for what, folder, pattern in _folders(args):
        size, files = _size(folder, pattern)
        rows.append({"cache": what, "folder": str(folder), "bytes": size, "files": files})
    if args.json:
        print(json.dumps({"caches": rows}, indent=2))
    else:
        for row in rows:
            print(f"{row['cache']}: {row['folder']}: {_mb(row['bytes'])} in {row['files']} files")
    return 0


def _clear(args: argparse.Namespace) -> int:
    rows: list[dict[str, Any]] = []
    for what, folder, pattern in _folders(args):
        size, files = _size(folder, pattern)
        if pattern == "*" and folder.parent.is_dir():
            with output_lock(folder.parent):  # not while a run writes into that folder
                clear_folder(folder)
        else:
            for own in (pattern, _GENERATED_TMP):
                clear_folder(folder, own)
        rows.append({"cache": what, "folder": str(folder), "bytes": size, "files": files})
    if args.json:
        print(json.dumps({"removed": rows}, indent=2))
    else:
        for row in rows:
            print(
                f"{row['cache']}: removed {_mb(row['bytes'])} in {row['files']} files from "
                f"{row['folder']}"
            )
    return 0
