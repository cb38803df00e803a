"""``rewardlfd execute``: one log file executed on the full-body robot, replay or plan.

A recording with its foot sensors is replayed against them; a plan the tool wrote is executed
with its 3-link ZMP read beside it (:func:`rewardlfd.trajectory.plan_zmp`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rewardlfd.errors import InputError
from rewardlfd.fullbody import Execution, execute_log, replay_recording, table1_zmp, verify_logs
from rewardlfd.hoap3 import check_support, identify_hoap3, read_log, read_zmp
from rewardlfd.model import hoap3_table1
from rewardlfd.report.fig_fullbody import save_frames, save_replay_figure
from rewardlfd.trajectory import plan_zmp

__all__ = ["execution_record"]


def _generated_note(log_path: Path) -> str:
    summary = log_path.resolve().parent.parent / "summary.json"
    try:
        data = json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, ValueError):  # unreadable, not UTF-8, not JSON: no provenance to add
        return ""
    demonstrations = data.get("demonstrations") if isinstance(data, dict) else None
    if isinstance(demonstrations, dict) and demonstrations.get("generated") is True:
        return "a plan learnt from GENERATED human demonstrations (not recorded)"
    return ""


def execution_record(
    log: str | Path,
    zmp_left: str | Path | None = None,
    zmp_right: str | Path | None = None,
    mass_properties: str | Path | None = None,
    *,
    identify: bool = False,
    figures_dir: str | Path | None = None,
    variants: int = 0,
    seed: int = 0,
) -> tuple[dict[str, Any], list[Path]]:
    """Execute one log file: replay it against the sensors if it has them, else as a plan.

    Parameters
    ----------
    log : str or Path
        A HOAP-3 joint log.
    zmp_left, zmp_right : str or Path, optional
        Its measured foot ZMP files; looked up beside the log (``ZMP_left_leg``,
        ``ZMP_right_leg``) when omitted.
    mass_properties : str or Path, optional
        Defaults to the recordings' ``mass_properties.json``.
    identify : bool, optional
        Replay: identify the 3-link chain too (its RMSE on the same samples).
    figures_dir : str or Path, optional
        Write the figures of :mod:`rewardlfd.report.fig_fullbody` there.
    variants : int, optional
        Also play the log in this many variants of the robot
        (:func:`rewardlfd.fullbody.verify_logs`): ``robustness`` in the record.
    seed : int, optional
        Seed of the variants.

    Returns
    -------
    record : dict
        ``outcome`` (and ``replay`` for a recording, ``note`` on the data's provenance,
        ``robustness`` with variants).
    figures : list of Path
        Files written.
    """
    path = Path(log)
    left = Path(zmp_left) if zmp_left is not None else path.with_name("ZMP_left_leg")
    right = Path(zmp_right) if zmp_right is not None else path.with_name("ZMP_right_leg")
    figures: list[Path] = []
    execution: Execution
    record: dict[str, Any]
    replay_zmp = None
    model_settings = None
    for given, found, other in ((zmp_left, left, right), (zmp_right, right, left)):
        # half a pair of foot sensors is neither a recording nor a plan: say which is missing
        if (given is not None and not found.is_file()) or (found.is_file() and not other.is_file()):
            missing = found if not found.is_file() else other
            raise InputError(
                missing,
                "file",
                f"both foot ZMP files of {path.name} (ZMP_left_leg and ZMP_right_leg) to replay "
                "it, or neither to execute it as a plan",
                "no such file",
            )
    if left.is_file() and right.is_file():
        samples = len(read_log(path).t)
        measured = read_zmp(left, right)
        if len(measured) != samples:
            raise InputError(right, "rows", f"{samples} samples as in {path}", str(len(measured)))
        check_support(measured, left, right)
        chain_zmp = chains = None
        if identify:
            ident = identify_hoap3(path, left, right, mass_properties=mass_properties)
            chain_zmp = {"identified": ident.zmp_identified, "table1": ident.zmp_table1}
            chains = {"identified": ident.chain, "table1": hoap3_table1()}
        replay = replay_recording(
            path, left, right, mass_properties, chain_zmp=chain_zmp, chains=chains
        )
        execution = replay.execution
        model_settings = execution.model.settings
        record = {
            "outcome": replay.execution.outcome.to_dict(),
            "replay": replay.to_dict(),
            "note": "the real HOAP-3 recording",
        }
        if figures_dir is not None:
            figures += save_replay_figure(replay, Path(figures_dir))
    else:
        record_log = read_log(path)
        zmp, source = plan_zmp(path, len(record_log.t))
        if zmp is None:
            zmp, source = table1_zmp(record_log), "3-link ZMP of the Table 1 chain from the log"
        execution = execute_log(record_log, mass_properties, zmp=zmp, name=path.stem)
        replay_zmp = zmp
        note = "; ".join(s for s in (_generated_note(path), source) if s)
        record = {"outcome": execution.outcome.to_dict(), "replay": None, "note": note}
    if variants > 0:
        (robust,) = verify_logs(
            [(execution.log, execution.outcome.name, replay_zmp)],
            mass_properties,
            model_settings,
            variants=variants,
            seed=seed,
        )
        record["robustness"] = robust.to_dict()
    if figures_dir is not None:
        figures.append(save_frames(execution, Path(figures_dir), execution.outcome.name))
    return record, figures
