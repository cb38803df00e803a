"""``rewardlfd demos``: generate, check and inspect human demonstrations (SPEC §3).

Handlers only parse arguments and call :mod:`rewardlfd.demos`.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

__all__ = ["register"]

_GENERATED_NOTE = "GENERATED data (synthesised by rewardlfd, not recorded from people)"


def register(subparsers: Any) -> None:
    """Register ``rewardlfd demos generate|check|angles``."""
    demos = subparsers.add_parser(
        "demos", help="human demonstrations: generate the default dataset, check, angles"
    )
    sub = demos.add_subparsers(dest="demos_command", metavar="SUBCOMMAND")
    sub.required = True

    gen = sub.add_parser(
        "generate",
        help="write the generated default dataset (C3D + participants.csv); it is not recorded",
    )
    gen.add_argument("--out", required=True, type=Path, help="folder to write into")
    gen.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    gen.add_argument(
        "--participants",
        type=int,
        nargs="+",
        default=None,
        metavar="ID",
        help="only these participants of Table 2 (default all 8)",
    )
    gen.add_argument("--trials", type=int, default=20, help="trials per participant (default 20)")
    gen.set_defaults(handler=_generate)

    check = sub.add_parser("check", help="process every trial of a folder and list its status")
    check.add_argument("folder", type=Path, help="folder with P<id>_T<n>.c3d and participants.csv")
    check.add_argument("--json", action="store_true", help="print JSON to stdout")
    check.set_defaults(handler=_check)

    angles = sub.add_parser("angles", help="chain angles (rad) of every frame of one C3D file")
    angles.add_argument("file", type=Path, help="the C3D file")
    angles.add_argument(
        "--out", required=True, type=Path, help="CSV to write (t, ankle, knee, hip)"
    )
    angles.set_defaults(handler=_angles)

    from rewardlfd.cli import cop

    cop.register(sub)


def _generate(args: argparse.Namespace) -> int:
    from rewardlfd.demos import generate_dataset

    start = time.perf_counter()
    out = generate_dataset(
        args.out, seed=args.seed, participants=args.participants, n_trials=args.trials
    )
    elapsed = time.perf_counter() - start
    n_files = len(list(out.glob("*.c3d")))
    print(
        f"{_GENERATED_NOTE}: wrote {n_files} C3D files, participants.csv and GENERATED.txt "
        f"to {out} (seed {args.seed}) in {elapsed:.1f} s"
    )
    return 0


def _check(args: argparse.Namespace) -> int:
    from rewardlfd.demos import scan_demonstrations

    demos = scan_demonstrations(args.folder)
    rows: list[dict[str, Any]] = []
    for trial in demos.trials:
        rows.append(
            {
                "file": Path(trial.file).name,
                "participant": trial.participant,
                "status": "ok",
                "reason": "",
            }
        )
    for bad in demos.excluded:
        rows.append(
            {
                "file": Path(bad.file).name,
                "participant": bad.participant,
                "status": "excluded",
                "reason": bad.reason,
            }
        )
    rows.sort(key=lambda row: row["file"])
    n_ok, n_excluded = len(demos.trials), len(demos.excluded)
    if args.json:
        payload: dict[str, Any] = {
            "trials": rows,
            "n_ok": n_ok,
            "n_excluded": n_excluded,
            "generated": demos.generated,
            "source": demos.source,
        }
        if demos.generated:
            payload["note"] = _GENERATED_NOTE
        print(json.dumps(payload, indent=2))
    else:
        if demos.generated:
            print(f"# {_GENERATED_NOTE}")
        for row in rows:
            participant = "-" if row["participant"] is None else row["participant"]
            print(f"{row['file']}\t{participant}\t{row['status']}\t{row['reason']}")
        print(f"# {demos.describe()}")
    if n_ok == 0:
        import sys

        print(
            f"rewardlfd: error: no usable trial in {args.folder} ({n_excluded} excluded)",
            file=sys.stderr,
        )
        return 1
    return 0


def _angles(args: argparse.Namespace) -> int:
    import numpy as np

    from rewardlfd.demos import GENERATED_MARKER_FILE, read_c3d, recording_angles
    from rewardlfd.io import atomic_write_text

    t, q = recording_angles(args.file)
    generated = (args.file.parent / GENERATED_MARKER_FILE).is_file() or any(
        d.lower().startswith("generated") for d in read_c3d(args.file).descriptions
    )
    lines = [f"# {_GENERATED_NOTE}"] if generated else []
    lines.append("t,ankle,knee,hip")
    body = np.column_stack([t, q])
    lines.extend(",".join(f"{v:.9g}" for v in row) for row in body)
    atomic_write_text(args.out, "\n".join(lines) + "\n")
    kind = f"{_GENERATED_NOTE}: " if generated else ""
    print(f"{kind}wrote the chain angles (rad) of {len(t)} frames of {args.file} to {args.out}")
    return 0
