"""``rewardlfd imitate``, ``innovate``, ``study`` and ``bench``: the trajectory optimisation."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rewardlfd.app.config import load_config
from rewardlfd.app.motions import human_template, run_imitation, run_innovation, write_study
from rewardlfd.app.sweep import study_tasks
from rewardlfd.app.verify import fullbody_verifier
from rewardlfd.cli import settings_from_options
from rewardlfd.cli.demos import add_config_option
from rewardlfd.fullbody import Plan, execute_plans
from rewardlfd.hoap3 import find_recordings
from rewardlfd.mocap import default_dataset
from rewardlfd.optimise import (
    EngineSettings,
    bench,
    bench_checks,
    bench_problem,
    evaluate_reference,
    motion_summary,
    posture_study,
)
from rewardlfd.report.fig_robot import save_robot_figures, save_study_figure
from rewardlfd.util.jobs import Jobs
from rewardlfd.util.outdir import check_output_dir
from rewardlfd.util.paths import hoap3_searched
from rewardlfd.util.progress import Display

if TYPE_CHECKING:
    from rewardlfd.app.motions import HumanSource
    from rewardlfd.optimise import EngineSettings

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register the engine's subcommands on subparsers."""
    for name, help_text, handler in (
        ("imitate", "imitation (Alg. 2): a HOAP-3 stand-up that behaves like the humans", _imitate),
        ("innovate", "innovation (Alg. 3): a better stand-up near the imitation", _innovate),
        ("study", "Sec. 6.4: imitation from many posture pairs, robot vs human RTPM", _study),
    ):
        parser = subparsers.add_parser(name, help=help_text, description=help_text)
        parser.add_argument("--out", metavar="DIR", type=Path, required=True, help="output folder")
        parser.add_argument(
            "--data",
            metavar="DIR",
            type=Path,
            default=None,
            help="demonstrations folder (default: --config's [data] folder, else the generated "
            "default dataset)",
        )
        add_config_option(parser)
        parser.add_argument(
            "--seed", metavar="N", type=int, default=None, help="seed of differential evolution"
        )
        parser.add_argument("--maxiter", metavar="N", type=int, default=None, help="DE generations")
        parser.add_argument("--json", action="store_true", help="print the summary as JSON")
        parser.set_defaults(handler=handler)
    bench = subparsers.add_parser(
        "bench",
        help="fitness evaluations per second: compiled engine vs a solve_ivp reference",
        description=(
            "Measure, in one run, the fitness evaluations per second of the compiled engine (on "
            "one thread and on all threads), of the comparator kernels of benchmarks/ (in a "
            "checkout) and of a straightforward per-candidate scipy.integrate.solve_ivp "
            "reference (3 s motion, 1 kHz output); say what it ran on (CPU, the instruction set "
            "the kernel was compiled for, the load before and after), the kernel's flops per "
            "step counted from its machine code, the flops per cycle it reaches against a "
            "micro-benchmark's peak, and full-body executions per second per core."
        ),
    )
    bench.add_argument("--json", action="store_true", help="print the numbers as JSON")
    bench.add_argument("--seconds", type=float, default=2.0, help="engine timing (s)")
    bench.add_argument(
        "--rounds",
        metavar="N",
        type=int,
        default=5,
        help="alternating timing rounds the seconds are split into (the rates are medians)",
    )
    bench.add_argument(
        "--reference", type=int, default=3, help="candidates evaluated by the reference"
    )
    bench.add_argument(
        "--checks",
        metavar="N",
        type=int,
        default=0,
        help="also time the posture study's reference checks of N imitations one by one and "
        "batched (the default study has 35)",
    )
    bench.set_defaults(handler=_bench)


def _settings(args: argparse.Namespace) -> EngineSettings:

    options = {"seed": args.seed, "maxiter": args.maxiter}
    given = {
        **load_config(args.config).engine.model_dump(),
        **{k: v for k, v in options.items() if v is not None},
    }
    settings: EngineSettings = settings_from_options(EngineSettings, given)
    return settings


def _line(name: str, data: dict[str, Any]) -> str:
    m = data["margins"]
    return (
        f"{name}: fitness {data['fitness']:.6g}, mean reward {data['mean_reward']:.4f}, "
        f"{'FEASIBLE' if data['feasible'] else 'INFEASIBLE'} "
        f"(margins: ZMP {1000 * m['zmp_m']:.2f} mm, "
        f"torque {m['torque_Nm']:.3f} N·m, joints {m['joint_rad']:.3f} rad), lift-off "
        f"{data['liftoff_s']:.3f} s, {data['evaluations']} evaluations in {data['seconds']:.2f} s"
    )


def _print(args: argparse.Namespace, payload: dict[str, Any], lines: list[str]) -> None:
    if args.json:
        print(json.dumps(payload, indent=2))
    else:
        print("\n".join(lines))


def _human(args: argparse.Namespace) -> HumanSource:

    check_output_dir(args.out, "--out")  # before any work
    config = load_config(args.config)
    folder = args.data or config.data.folder or None
    if folder is None:
        folder = default_dataset(config.data.cache_dir or None, seed=config.data.generator_seed)
    return human_template(folder, config.rtpm, config.demos, config.human)


def _imitate(args: argparse.Namespace) -> int:

    human = _human(args)
    display = Display(quiet=args.json)
    with display.session(), display.counter("imitation: DE generation") as progress:
        result = run_imitation(args.out, human, _settings(args), progress)
    data = motion_summary(result)
    lines = [
        f"Human RTPM from {human.n_trials} {human.label.upper()} demonstrations ({human.source})",
        _line("imitation", data),
        f"written to {args.out}",
    ]
    _print(args, {"demonstrations": human.label, "imitation": data}, lines)
    return 0


def _innovate(args: argparse.Namespace) -> int:

    human = _human(args)
    display = Display(quiet=args.json)
    with display.session(), display.counter("DE generation") as progress:
        imitation, innovation, reused = run_innovation(args.out, human, _settings(args), progress)
    save_robot_figures(imitation, innovation, None, human.generated, args.out)
    a, b = motion_summary(imitation), motion_summary(innovation)
    lines = [
        f"Human RTPM from {human.n_trials} {human.label.upper()} demonstrations ({human.source})",
        _line("imitation" + (" (from DIR)" if reused else ""), a),
        _line("innovation", b),
        f"mean reward: innovation {b['mean_reward']:.4f} vs imitation {a['mean_reward']:.4f} "
        f"({b['mean_reward'] - a['mean_reward']:+.4f})",
        f"written to {args.out}",
    ]
    payload = {"demonstrations": human.label, "imitation": a, "innovation": b, "reused": reused}
    _print(args, payload, lines)
    return 0


def _study(args: argparse.Namespace) -> int:
    human = _human(args)
    settings = _settings(args)
    display = Display(quiet=args.json)
    with (
        Jobs(settings.study_workers or None) as jobs,  # dask only with a scheduler
        display.session(),
        display.counter("posture pairs imitated") as progress,
    ):
        result = posture_study(
            human.template,
            settings,
            progress=progress,
            map_tasks=study_tasks(settings) if settings.study_scheduler else jobs.map_tasks,
            verify=fullbody_verifier(settings),
        )
    data = write_study(result, args.out, human)
    save_study_figure(result, args.out, human.generated)
    common = data["e_common_states"]
    lines = [
        f"Human RTPM from {human.n_trials} {human.label.upper()} demonstrations ({human.source})",
        f"{data['n_pairs']} posture pairs ({data['attempts']} drawn), {data['n_feasible']} "
        f"feasible imitations, {data['evaluations']} evaluations in {data['seconds']:.1f} s",
        f"human vs robot RTPM: e = {data['e']:.4f}, Pe = {data['pe_percent']:.4f} %, "
        + ("" if data["p_value"] is None else f"permutation p = {data['p_value']:.4g}")
        + ("" if common is None else f"; e over the states both visit = {common:.4f}"),
        f"paper reports e = {data['paper_e']}, Pe = {data['paper_pe_percent']} % (recorded data)",
        f"written to {args.out}",
    ]
    _print(args, data, lines)
    return 0


def _fullbody_rate(seconds: float) -> tuple[float, str]:
    """Full-body executions per CPU second of one plan (the bench problem's middle candidate)."""
    folder, rec = find_recordings(None)
    if rec is None or rec.mass_properties is None:
        where = hoap3_searched() if folder is None else str(folder)
        return float("nan"), f"no HOAP-3 recordings with mass_properties.json ({where})"
    problem, _ = bench_problem()
    x = np.asarray([0.5 * (lo + hi) for lo, hi in problem.bounds])
    sim = evaluate_reference(problem, x).simulation
    plan = Plan("bench", sim.t, sim.q)
    execute_plans([plan], rec.mass_properties)  # the model built and loaded once
    calls = 0
    cpu = time.process_time()
    wall = time.perf_counter()
    while calls == 0 or time.perf_counter() - wall < seconds:
        execute_plans([plan], rec.mass_properties)
        calls += 1
    return calls / (time.process_time() - cpu), f"{plan.t[-1]:.1f} s plan, {calls} executions"


def _bench(args: argparse.Namespace) -> int:

    display = Display(quiet=args.json)
    with display.session(), display.counter("bench: timing rounds") as progress:
        result = bench(
            engine_seconds=args.seconds,
            reference_candidates=args.reference,
            rounds=args.rounds,
            progress=progress,
        )
    d = result.as_dict()
    m = d["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['logical_cpus']} logical CPUs; kernel compiled for "
        f"{m['target']} ({m['isa']}); load {m['load']:.2f} before, {d['load_after']:.2f} after",
        f"3 s motion at 1 kHz ({d['duration_s']:.3f} s, dt {1000 * d['dt_s']:.1f} ms), "
        f"{d['population']} candidates per call, same fitness, same run, "
        f"medians of {d['rounds']} alternating rounds:",
        f"  {'kernel':<10} {'threads':>7} {'evals/s':>10} {'per core':>10} {'ns/step':>8}"
        f" {'flops/cycle':>11}   (evals/s: wall clock; per core: per CPU second)",
        f"  {'engine':<10} {1:>7} {d['engine_evals_per_s_one_thread']:>10.0f} "
        f"{d['engine_evals_per_s_per_core_one_thread']:>10.0f} {d['engine_ns_per_step']:>8.1f}"
        f" {d['flops_per_cycle']:>11.2f}",
        f"  {'engine':<10} {d['threads']:>7} {d['engine_evals_per_s']:>10.0f} "
        f"{d['engine_evals_per_s_per_core']:>10.0f}",
    ]
    for name, c in d["comparators"].items():
        lines += [
            f"  {name:<10} {1:>7} {c['evals_per_s_one_thread']:>10.0f} "
            f"{c['evals_per_s_per_core_one_thread']:>10.0f} {c['ns_per_step']:>8.1f}"
            f" {c.get('flops_per_cycle', float('nan')):>11.2f}",
            f"  {name:<10} {d['threads']:>7} {c['evals_per_s']:>10.0f} "
            f"{c['evals_per_s_per_core']:>10.0f}",
        ]
    for name, c in d["comparators"].items():
        lines.append(
            f"  engine / {name} kernel per core: {c['speedup_one_thread']:.2f}x on one thread, "
            f"{c['speedup_all_threads']:.2f}x on {d['threads']} threads (largest relative "
            f"fitness difference {c['max_difference']:.2g}"
            + ("; no seated phase)" if name == "previous" else ")")
        )
    if not d["comparators"]:
        lines.append("  (the comparator kernels of benchmarks/ are timed in a checkout only)")
    lines += [
        f"  reference: {d['reference_evals_per_s']:.4f} evaluations/s "
        f"(solve_ivp per candidate, {d['reference_evaluations']} candidates)",
        f"  ratio engine / reference: {d['ratio']:.0f}x",
        f"  largest fitness difference engine vs reference: {d['max_fitness_difference']:.3g}",
    ]
    if d["instructions"]:
        lines.append(f"  engine: {d['instructions']['line']}")
        for name, c in d["comparators"].items():
            if "instructions" in c:
                lines.append(f"  {name}: {c['instructions']}")
    else:
        lines.append("  engine: instructions not counted (no cached machine code or no objdump)")
    lines.append(
        f"  peak: {d['peak_flops_per_s'] / 1e9:.1f} GFlop/s per core (FMA micro-benchmark, "
        f"this run) = {d['peak_flops_per_cycle']:.0f} flops/cycle (2 FMA units x "
        f"{m['vector_doubles']} doubles x 2) at {d['clock_ghz']:.2f} GHz; engine "
        f"{d['flops_per_cycle']:.2f} flops/cycle, "
        f"{100 * d['flops_per_cycle'] / d['peak_flops_per_cycle']:.0f} % of peak"
    )
    rate, what = _fullbody_rate(min(args.seconds, 2.0))
    d["fullbody_executions_per_s_per_core"] = rate
    lines.append(f"full-body: {rate:.2f} executions per second per core ({what})")
    if args.checks > 0:
        checks = bench_checks(args.checks).as_dict()
        d["checks"] = checks
        lines.append(
            f"  study checks of {checks['candidates']} imitations: one by one "
            f"{checks['one_by_one_seconds']:.2f} s, batched {checks['batched_seconds']:.2f} s "
            f"({checks['speedup']:.1f}x, results "
            f"{'identical' if checks['identical'] else 'DIFFER'})"
        )
    _print(args, d, lines)
    return 0
