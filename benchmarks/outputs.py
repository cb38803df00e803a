"""The kernel's outputs on seeded populations, saved before a change and compared after it.

A change of the kernel that should not change its results (a refactoring, new inputs) is checked
bit for bit::

    python benchmarks/outputs.py save before.npz      # on the code before the change
    python benchmarks/outputs.py compare before.npz   # after it: exit status 1 if any differs

Every case is a fitness problem of its own kind (one-step, open-loop and 3-step prediction, the
typicality and timed imitation fitness, the Gaussian reward, combined and innovation fitness) on
seeded random populations of 45 (the pipeline's), 64 and 7 candidates, evaluated by
:meth:`rewardlfd.optimise.FitnessProblem.evaluate` as the optimisation does.

Compare like with like: a kernel loaded from numba's cache and one compiled in the same process
may round differently (run both ``save`` and ``compare`` twice, the second run loading the cache),
and so may two machines.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rewardlfd.model import hoap3_limits, hoap3_table1
from rewardlfd.optimise import (
    EngineSettings,
    FitnessProblem,
    default_postures,
    make_problem,
    synthetic_template,
)

Array = NDArray[np.float64]
POPULATIONS = (45, 64, 7)
"""Candidates of each population (the pipeline's 45, full blocks, a partly idle block)."""
SEED = 12345
"""Seed of the candidates (uniform in each problem's DE box)."""
IMITATION_VIA = (0.4855, -1.2706, 1.1797)
"""Via point the innovation case perturbs (a feasible imitation, rad)."""


def problems(settings: EngineSettings | None = None) -> Iterator[tuple[str, FitnessProblem]]:
    """Yield the problems of every case by name.

    Parameters
    ----------
    settings : EngineSettings, optional
        Base settings of every case (default: the engine defaults).

    Yields
    ------
    name : str
        Case name.
    problem : rewardlfd.optimise.FitnessProblem
        Its prepared problem.
    """
    base = EngineSettings() if settings is None else settings
    q0, q1 = default_postures()
    chain, limits = hoap3_table1(), hoap3_limits()
    template = synthetic_template()
    gaussian = dataclasses.replace(template, kind="gaussian", weights="constant")
    cases = {
        "one_step": ("imitation", template, {"horizon": 1, "imitation_fitness": "paper"}),
        "open_loop": ("imitation", template, {"horizon": "open_loop"}),
        "typicality": (
            "imitation",
            template,
            {"horizon": 3, "imitation_fitness": "paper+typicality"},
        ),
        "timed": (
            "imitation",
            template,
            {"imitation_fitness": "paper+time", "optimise_via_time": True},
        ),
        "gaussian": ("imitation", gaussian, {"imitation_fitness": "paper"}),
        "combined": ("combined", template, {}),
    }
    for name, (mode, tpl, update) in cases.items():
        settings_i = base.model_copy(update=update)
        yield name, make_problem(mode, tpl, settings_i, chain, limits, q0, q1)
    r_ref = np.linspace(0.3, 0.9, template.n_steps)
    innovation = make_problem(
        "innovation", template, base, chain, limits, q0, q1, base_via=IMITATION_VIA, r_ref=r_ref
    )
    yield "innovation", innovation


def outputs(
    settings: EngineSettings | None = None, populations: tuple[int, ...] = POPULATIONS
) -> dict[str, Array]:
    """Evaluate every case on its seeded populations.

    Parameters
    ----------
    settings : EngineSettings, optional
        Base settings of every case.
    populations : tuple of int
        Candidates of each population.

    Returns
    -------
    dict
        ``"{case}_{candidates}"``: the kernel's ``out`` (candidates, 8).
    """
    result = {}
    for name, problem in problems(settings):
        rng = np.random.default_rng(SEED)
        lo, hi = np.array(problem.bounds).T
        for n in populations:
            params = lo + (hi - lo) * rng.random((n, lo.size))
            result[f"{name}_{n}"] = problem.evaluate(params)
    return result


def differences(saved: dict[str, Array], current: dict[str, Array]) -> list[str]:
    """Describe every case whose outputs are not bit-identical (NaN equals NaN).

    Parameters
    ----------
    saved, current : dict
        Outputs by case, as :func:`outputs` returns them.

    Returns
    -------
    list of str
        One line per differing or missing case; empty when all are identical.
    """
    lines = []
    for key in sorted(set(saved) | set(current)):
        if key not in saved or key not in current:
            lines.append(f"{key}: only in {'the saved' if key in saved else 'the current'} set")
        elif not np.array_equal(saved[key], current[key], equal_nan=True):
            columns = (saved[key] != current[key]).sum(axis=0)
            lines.append(f"{key}: differing entries per column {columns.tolist()}")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Save or compare the outputs.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0, or 1 when ``compare`` finds a difference.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("save", "compare"))
    parser.add_argument("file", type=Path, help="outputs file (.npz)")
    args = parser.parse_args(argv)
    current = outputs()
    if args.action == "save":
        np.savez(args.file, **current)
        print(f"{len(current)} cases saved to {args.file}")
        return 0
    with np.load(args.file) as data:
        saved = {key: data[key] for key in data.files}
    lines = differences(saved, current)
    print("\n".join(lines) if lines else f"all {len(current)} cases bit-identical")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
