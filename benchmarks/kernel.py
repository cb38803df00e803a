"""The compiled kernel against the previous kernel and the ``solve_ivp`` reference, in one run.

Run from the repository (with the package installed or ``src`` on the path)::

    python benchmarks/kernel.py [--seconds S] [--rounds N] [--population P] [--reference N]
                                [--json]

All three compute the paper's imitation fitness (10) with the limit penalty for the same
candidates, on a 3 s motion at 1 kHz:

* **engine** — :mod:`rewardlfd.optimise._fast` on a whole population per call, as
  ``rewardlfd bench`` times it;
* **previous** — the kernel before the branch-free blocks of lanes (:mod:`previous_kernel`),
  timed in alternating rounds with the engine, on all threads and on one thread, so that both see
  the same load of a shared machine; each rate is the median over the rounds;
* **reference** — per-candidate :func:`scipy.integrate.solve_ivp`
  (:func:`rewardlfd.optimise._bench.reference_ivp_fitness`).

The speed-ups are engine / previous per core (CPU time); the previous kernel's fitness values
agree with the engine's to rounding (the kernels may reassociate sums differently).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.optimise import EngineSettings, FitnessProblem
from rewardlfd.optimise._bench import (
    _bench_problem,
    _rates,
    _timings,
    reference_ivp_fitness,
)

Array = NDArray[np.float64]


def previous_call(problem: FitnessProblem, x: Array) -> Callable[[], Array]:
    """Wrap the previous kernel on the candidates ``x`` (P, 4) as a call like the engine's.

    Parameters
    ----------
    problem : rewardlfd.optimise.FitnessProblem
        The prepared problem (one-step or open-loop horizon, no typicality term).
    x : ndarray, shape (P, 4)
        Via points and via times.

    Returns
    -------
    callable
        Evaluates the population and returns the filled ``out`` (P, 8).
    """
    import numba
    from previous_kernel import evaluate_population, previous_arguments

    args = previous_arguments(problem.inputs)
    out = np.empty((x.shape[0], 8))

    def call() -> Array:
        old = numba.set_parallel_chunksize(1)
        try:
            evaluate_population(x, *args, out)
        finally:
            numba.set_parallel_chunksize(old)
        return out

    return call


def compare(
    settings: EngineSettings | None = None,
    population: int = 64,
    seconds: float = 2.0,
    rounds: int = 5,
    reference_candidates: int = 3,
    seed: int = 0,
) -> dict[str, Any]:
    """Time the engine, the previous kernel and the reference in the same run.

    Parameters
    ----------
    settings : EngineSettings, optional
        Default: the engine defaults with a 3 s motion at 1 kHz.
    population : int
        Candidates per kernel call.
    seconds : float
        Minimum time each kernel is measured on all threads, and again on one thread, s.
    rounds : int
        Alternating rounds the timings are split into (medians over them).
    reference_candidates : int
        Candidates evaluated by the reference.
    seed : int
        Seed of the random candidates.

    Returns
    -------
    dict
        Per kernel ``engine``/``previous``: ``evals_per_s`` and ``evals_per_s_per_core`` on all
        threads and ``_one_thread``, ``ns_per_step``; ``speedup_one_thread``,
        ``speedup_all_threads``, ``max_previous_difference``, ``reference_evals_per_s``,
        ``ratio`` (engine / reference), ``max_reference_difference``, ``threads``,
        ``population``, ``rounds``, ``n_samples``.
    """
    import numba

    problem, pop = _bench_problem(settings, None, population, seed)
    n_samples = problem.settings.n_samples
    first = problem.fitness(pop)  # compiles or loads the cached kernel
    previous = previous_call(problem, problem.candidates(pop))
    previous_first = previous()[:, 0].copy()
    threads = int(numba.get_num_threads())
    done = _timings(
        {"engine": lambda: problem.fitness(pop), "previous": previous}, seconds, threads, rounds
    )
    wall, cpu = _rates(done, population)
    result: dict[str, Any] = {
        "threads": threads,
        "population": population,
        "rounds": rounds,
        "n_samples": n_samples,
    }
    for name in ("engine", "previous"):
        result[name] = {
            "evals_per_s": wall[name, threads],
            "evals_per_s_per_core": cpu[name, threads],
            "evals_per_s_one_thread": wall[name, 1],
            "evals_per_s_per_core_one_thread": cpu[name, 1],
            "ns_per_step": 1e9 / (cpu[name, 1] * n_samples),
        }
    result["speedup_one_thread"] = cpu["engine", 1] / cpu["previous", 1]
    result["speedup_all_threads"] = cpu["engine", threads] / cpu["previous", threads]
    result["max_previous_difference"] = float(np.max(np.abs(previous_first - first)))
    diffs = []
    start = time.perf_counter()
    for i in range(reference_candidates):
        diffs.append(abs(reference_ivp_fitness(problem, pop[i]) - first[i]))
    elapsed = time.perf_counter() - start
    result["reference_evals_per_s"] = reference_candidates / elapsed if diffs else float("nan")
    result["ratio"] = wall["engine", threads] / result["reference_evals_per_s"]
    result["max_reference_difference"] = float(max(diffs)) if diffs else float("nan")
    return result


def report(result: dict[str, Any]) -> list[str]:
    """Lines of the side-by-side table of :func:`compare`.

    Parameters
    ----------
    result : dict
        What :func:`compare` returns.

    Returns
    -------
    list of str
        The table and the ratios.
    """
    threads = result["threads"]
    lines = [
        f"{result['n_samples']} samples per motion, {result['population']} candidates per call, "
        f"same fitness, same run, medians of {result['rounds']} alternating rounds:",
        f"  {'kernel':<10} {'threads':>7} {'evals/s':>10} {'per core':>10} {'ns/step':>8}"
        "   (evals/s: wall clock; per core: per CPU second)",
    ]
    for name in ("engine", "previous"):
        d = result[name]
        lines.append(
            f"  {name:<10} {1:>7} {d['evals_per_s_one_thread']:>10.0f} "
            f"{d['evals_per_s_per_core_one_thread']:>10.0f} {d['ns_per_step']:>8.1f}"
        )
        lines.append(
            f"  {name:<10} {threads:>7} {d['evals_per_s']:>10.0f} "
            f"{d['evals_per_s_per_core']:>10.0f}"
        )
    lines += [
        f"  {'reference':<10} {1:>7} {result['reference_evals_per_s']:>10.4f}"
        "   (solve_ivp per candidate)",
        f"  engine / previous kernel per core: {result['speedup_one_thread']:.2f}x on one "
        f"thread, {result['speedup_all_threads']:.2f}x on {threads} threads "
        f"(largest fitness difference {result['max_previous_difference']:.3g}; the previous "
        "kernel has no seated phase)",
        f"  engine / reference: {result['ratio']:.0f}x "
        f"(largest fitness difference {result['max_reference_difference']:.3g})",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    """Run the comparison and print it.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status (0).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="timing per kernel (s)")
    parser.add_argument("--rounds", metavar="N", type=int, default=5, help="alternating rounds")
    parser.add_argument("--population", metavar="P", type=int, default=64, help="candidates")
    parser.add_argument(
        "--reference", metavar="N", type=int, default=3, help="candidates of the reference"
    )
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args(argv)
    result = compare(
        population=args.population,
        seconds=args.seconds,
        rounds=args.rounds,
        reference_candidates=args.reference,
    )
    print(json.dumps(result, indent=2) if args.json else "\n".join(report(result)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
