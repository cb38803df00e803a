"""``rewardlfd rtpm``: reward profiles and the RTPM (human behaviour model) of demonstrations."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rewardlfd.app.config import load_config
from rewardlfd.cli import settings_from_options
from rewardlfd.cli.demos import add_config_option, add_data_option, data_folder
from rewardlfd.human import RtpmSettings, behaviour_summary, human_behaviour_from_folder
from rewardlfd.report.fig_human import save_human_figures
from rewardlfd.util.io import atomic_write_json, write_table
from rewardlfd.util.outdir import check_output_dir

if TYPE_CHECKING:
    from rewardlfd.human import HumanSettings, RtpmSettings
    from rewardlfd.mocap import DemoSettings

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register the ``rtpm`` subcommand on subparsers."""
    parser = subparsers.add_parser(
        "rtpm",
        help="reward profiles and the reward transition probability matrix of demonstrations",
        description=(
            "Map every demonstration of --data DIR into the reward space (ZMP stability and joint "
            "effort), summarise them in one reward transition probability matrix (RTPM) and "
            "compare the two participant groups of the paper's Appendix A with a permutation test."
        ),
    )

    add_data_option(parser)
    add_config_option(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        help="write figures, rtpm_summary.json, rtpm.csv and rtpm_states.csv (with JSON sidecars)",
    )
    parser.add_argument(
        "--n-states", metavar="N", type=int, default=None, help="RTPM states (default 35)"
    )
    parser.add_argument(
        "--n-steps",
        metavar="N",
        type=int,
        default=None,
        help="resampled steps per profile (default 100)",
    )
    parser.add_argument(
        "--permutations",
        metavar="N",
        type=int,
        default=None,
        help="relabellings of the test (default 1000)",
    )
    parser.add_argument(
        "--seed", metavar="N", type=int, default=None, help="seed of the permutation test"
    )
    parser.set_defaults(handler=run)


def _settings(args: argparse.Namespace) -> tuple[RtpmSettings, DemoSettings, HumanSettings]:
    """Return the behaviour settings (``--config``, then the options), demo and human settings."""
    config = load_config(args.config)
    options = {
        "n_states": args.n_states,
        "n_steps": args.n_steps,
        "n_permutations": args.permutations,
        "seed": args.seed,
    }
    given = {**config.rtpm.model_dump(), **{k: v for k, v in options.items() if v is not None}}
    return settings_from_options(RtpmSettings, given), config.demos, config.human


def _text(data: dict[str, Any]) -> str:
    d = data["data"]
    r = data["rtpm"]
    lines = [
        f"Demonstrations: {d['demonstrations'].upper()} ({d['source']})",
        f"  {d['n_trials']} trials of participants {d['participants']}, {d['rate_hz']:g} Hz, "
        f"time-normalised to {d['normalised_duration_s']:.2f} s; {len(d['excluded'])} excluded",
    ]
    for x in d["excluded"]:
        lines.append(f"    excluded {x['file']} (participant {x['participant']}): {x['reason']}")
    for key in ("rtpm", "rtpm_gaussian_constant"):
        b = data[key]
        lines.append(
            f"RTPM [{b['reward']}]: {b['n_states']} states over reward "
            f"[{b['edges'][0]:.3f}, {b['edges'][-1]:.3f}], {b['n_steps']} steps per trial, "
            f"{b['visited_states']} states visited, "
            f"self-loops {100 * b['self_loop_fraction']:.1f} %"
        )
    occ = " ".join(f"{100 * v:.1f}" for v in r["occupancy"])
    lines.append(f"  occupancy (% of samples per state, low → high reward): {occ}")
    g = data.get("groups")
    lines.extend(data["notes"])
    if g is not None:
        paper = g["paper_reports"]
        lines += [
            f"Group split (App. A) {', '.join(map(str, g['groups'][0]))} vs "
            f"{', '.join(map(str, g['groups'][1]))} "
            f"({g['n_trials'][0]} vs {g['n_trials'][1]} trials):",
            f"  e = {g['e']:.4f}  Pe = {g['pe_percent']:.4f} %",
            f"  permutation p = {g['p_value']:.4f} relabelling trials ({g['n_permutations']} "
            f"relabellings; e of random trial splits: mean {g['null_mean_e']:.4f}, "
            f"95 % {g['null_q95_e']:.4f})",
            f"  permutation p = {g['p_value_participants']:.4f} relabelling participants "
            f"(exact, {g['n_participant_splits']} splits; the smallest p they allow is "
            f"{g['p_value_participants_min']:.4f})",
            f"  paper reports e = {paper['e']}, Pe = {paper['pe_percent']} % (recorded data)",
            "  sensitivity:  n_states  n_steps       e    Pe (%)  p trials  p particip.  "
            "e of random trial splits",
        ]
        for row in data["sensitivity"]:
            lines.append(
                f"                {row['n_states']:8d} {row['n_steps']:8d}  {row['e']:.4f}  "
                f"{row['pe_percent']:.4f}     {row['p_value']:.3f}        "
                f"{row['p_value_participants']:.3f}  {row['null_mean_e']:.4f}"
            )
    for model, c in data.get("cop_comparison", {}).get("pooled", {}).items():
        lines.append(
            f"ZMP [{model}] against the measured COP after seat-off ({c['n_trials']} trials): "
            f"RMSE {100 * c['rmse_m']:.2f} cm, max {100 * c['max_m']:.2f} cm, outside the "
            f"support while the COP is inside {100 * c['outside_share']:.1f} %"
        )
    lines.append(f"Stage time: {data['elapsed_s']:.2f} s")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the stage on ``args.folder``; print a summary; write results under ``args.out``."""
    folder = data_folder(args)
    if args.out is not None:
        check_output_dir(args.out, "--out")  # before any work
    settings, demo_settings, human = _settings(args)
    result = human_behaviour_from_folder(folder, settings, demo_settings, human)
    data = behaviour_summary(result, include_matrices=True)
    if args.out is not None:
        out = Path(args.out)
        save_human_figures(result, out)
        atomic_write_json(out / "rtpm_summary.json", data)
        _write_rtpm_tables(result, out, str(folder))
    if args.json:
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(_text(data))
    if args.out is not None:
        print(f"Written to {args.out}", file=sys.stderr)
    return 0


def _write_rtpm_tables(result: Any, out: Path, source: str) -> None:
    """``rtpm.csv`` (row: state at k, column: state at k + 1) and ``rtpm_states.csv`` (bins)."""
    import numpy as np

    model = result.rtpm
    edges = np.asarray(model.edges, dtype=float)
    n = edges.size - 1
    provenance = {
        "source": source,
        "data": "generated" if result.generated else "recorded",
        "reward": f"{model.spec.kind} reward, {model.spec.weights} weights",
        "n_states": n,
        "n_steps": int(model.n_steps),
        "rows": "reward state at step k (state_i, low to high reward)",
        "columns": "probability of each state at step k + 1",
        "bin_edges_reward": edges.tolist(),
        "states_table": "rtpm_states.csv",
    }
    write_table(
        out / "rtpm.csv",
        [f"p_to_state_{j + 1:02d}" for j in range(n)],
        np.asarray(result.T, dtype=float),
        provenance=provenance,
    )
    write_table(
        out / "rtpm_states.csv",
        ("state", "reward_low", "reward_high", "reward_centre"),
        np.column_stack(
            [np.arange(1, n + 1), edges[:-1], edges[1:], 0.5 * (edges[:-1] + edges[1:])]
        ),
        provenance={**provenance, "what": "the RTPM's reward bins (Algorithm 1)"},
    )
