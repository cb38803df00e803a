"""Executing log files as the command line does: replay or plan, with the 3-link ZMP found."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.errors import InputError
from rewardlfd.fullbody._execute import Execution, _table1_zmp, execute_log, replay_recording
from rewardlfd.hoap3 import LOG_PERIOD_S, read_log

__all__ = ["execution_record", "plan_zmp"]

FloatArray = NDArray[np.float64]

_SUFFIX = "_hoap3"


def plan_zmp(log_path: str | Path, n: int) -> tuple[FloatArray | None, str]:
    """Read the 3-link ZMP of a plan written by the tool, at its log's samples.

    ``NAME_hoap3.csv`` comes with ``NAME.csv`` (:data:`rewardlfd.optimise.CSV_COLUMNS`:
    ``t_s, …, zmp_m, …`` at the simulation step); its ZMP is interpolated to the log's 2 ms
    samples.

    Parameters
    ----------
    log_path : str or Path
        The ``*_hoap3.csv`` file.
    n : int
        Samples of the log.

    Returns
    -------
    zmp : ndarray, shape (n,) or None
        The plan's ZMP (m), None when there is no companion CSV.
    source : str
        Where it came from.

    Raises
    ------
    InputError
        If the companion CSV exists but has no ``t_s`` or ``zmp_m`` column or non-numeric
        values.
    """
    from rewardlfd.optimise import CSV_COLUMNS

    path = Path(log_path)
    if not path.stem.endswith(_SUFFIX):
        return None, ""
    csv = path.with_name(path.stem[: -len(_SUFFIX)] + ".csv")
    if not csv.is_file():
        return None, ""
    header = csv.read_text(encoding="utf-8").splitlines()[0].split(",")
    time_column, zmp_column = CSV_COLUMNS[0], "zmp_m"
    for column in (time_column, zmp_column):
        if column not in header:
            raise InputError(
                csv,
                f"column {column!r}",
                f"a trajectory CSV of the tool (columns {', '.join(CSV_COLUMNS)})",
                ", ".join(header),
            )
    try:
        table = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise InputError(csv, "rows", "numbers in every column", str(exc)) from None
    t = table[:, header.index(time_column)]
    zmp = table[:, header.index(zmp_column)]
    return np.interp(np.arange(n) * LOG_PERIOD_S, t, zmp), f"3-link ZMP from {csv.name}"


def _generated_note(log_path: Path) -> str:
    summary = log_path.resolve().parent.parent / "summary.json"
    try:
        data = json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return ""
    if isinstance(data, dict) and data.get("demonstrations", {}).get("generated"):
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

    Returns
    -------
    record : dict
        ``outcome`` (and ``replay`` for a recording, ``note`` on the data's provenance).
    figures : list of Path
        Files written.
    """
    path = Path(log)
    left = Path(zmp_left) if zmp_left is not None else path.with_name("ZMP_left_leg")
    right = Path(zmp_right) if zmp_right is not None else path.with_name("ZMP_right_leg")
    figures: list[Path] = []
    execution: Execution
    record: dict[str, Any]
    if left.is_file() and right.is_file():
        chain_zmp = chains = None
        if identify:
            from rewardlfd.hoap3 import identify_hoap3
            from rewardlfd.model import hoap3_table1

            ident = identify_hoap3(path, left, right, mass_properties=mass_properties)
            chain_zmp = {"identified": ident.zmp_identified, "table1": ident.zmp_table1}
            chains = {"identified": ident.chain, "table1": hoap3_table1()}
        replay = replay_recording(
            path, left, right, mass_properties, chain_zmp=chain_zmp, chains=chains
        )
        execution = replay.execution
        record = {
            "outcome": replay.execution.outcome.to_dict(),
            "replay": replay.to_dict(),
            "note": "the real HOAP-3 recording",
        }
        if figures_dir is not None:
            from rewardlfd.report.fig_fullbody import save_replay_figure

            figures += save_replay_figure(replay, Path(figures_dir))
    else:
        record_log = read_log(path)
        zmp, source = plan_zmp(path, len(record_log.t))
        if zmp is None:
            zmp, source = _table1_zmp(record_log), "3-link ZMP of the Table 1 chain from the log"
        execution = execute_log(record_log, mass_properties, zmp=zmp, name=path.stem)
        note = "; ".join(s for s in (_generated_note(path), source) if s)
        record = {"outcome": execution.outcome.to_dict(), "replay": None, "note": note}
    if figures_dir is not None:
        from rewardlfd.report.fig_fullbody import save_frames

        figures.append(save_frames(execution, Path(figures_dir), execution.outcome.name))
    return record, figures
