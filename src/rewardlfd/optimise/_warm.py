"""The compiled kernel made ready before the searches: compiled once, then loaded from its cache.

The first evaluation of a population compiles :func:`rewardlfd.optimise._fast.evaluate_population`
(27-30 s on a 2-core Zen 3 at load 1.5, minutes on a loaded machine); numba stores the machine
code beside the module, so later runs load it in well under a second. :func:`prepare_kernel`
does that first evaluation on a one-candidate problem and says which of the two happened and how
long it took, so a run can announce it instead of sitting silent in its first search.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np

from rewardlfd.model import hoap3_limits, hoap3_table1
from rewardlfd.optimise._bench import synthetic_template
from rewardlfd.optimise._fast import evaluate_population
from rewardlfd.optimise._fitness import make_problem
from rewardlfd.optimise._optimise import default_postures
from rewardlfd.optimise._settings import EngineSettings

__all__ = ["KernelStatus", "prepare_kernel", "prepare_kernel_elsewhere"]


@dataclass(frozen=True)
class KernelStatus:
    """How the kernel was made ready.

    Attributes
    ----------
    seconds : float
        Wall-clock time of the first evaluation (compilation or loading included), s.
    compiled : bool
        numba compiled it (no usable machine code in its cache); False: loaded from the cache.
    cache : str
        The folder of numba's cache of the kernel.
    """

    seconds: float
    compiled: bool
    cache: str

    def line(self) -> str:
        """One line for the log, e.g. ``"kernel compiled in 71.2 s (cached in …)"``."""
        how = "compiled" if self.compiled else "loaded from numba's cache"
        return f"kernel {how} in {self.seconds:.1f} s ({self.cache})"


def prepare_kernel(settings: EngineSettings | None = None) -> KernelStatus:
    """Evaluate one candidate, so that the kernel is compiled or loaded before the searches.

    Parameters
    ----------
    settings : EngineSettings, optional
        The run's (the kernel is the same for all settings; they only size the test problem).

    Returns
    -------
    KernelStatus
        The time it took and whether numba compiled it.
    """
    s = EngineSettings() if settings is None else settings
    q0, q1 = default_postures()
    problem = make_problem(
        "imitation", synthetic_template(), s, hoap3_table1(), hoap3_limits(), q0, q1
    )
    misses = sum(evaluate_population.stats.cache_misses.values())
    start = time.perf_counter()
    problem.evaluate(np.asarray([0.5 * (lo + hi) for lo, hi in problem.bounds])[None])
    seconds = time.perf_counter() - start
    compiled = sum(evaluate_population.stats.cache_misses.values()) > misses
    return KernelStatus(seconds, compiled, str(evaluate_population.stats.cache_path))


def prepare_kernel_elsewhere(
    settings: EngineSettings | None = None, timeout_s: float = 1800.0
) -> tuple[KernelStatus, float]:
    """Make the kernel ready in a new Python process, so that numba's cache holds it.

    The process compiles the kernel into numba's cache (or finds it there) and exits; every
    process that then calls the kernel loads the same machine code from that cache, so a
    first run computes exactly what a warm run does (a kernel compiled in the process that
    runs it can differ from the cached one in the last bit). Nothing of the machine code
    compiled here stays in this process.

    Parameters
    ----------
    settings : EngineSettings, optional
        The run's (they only size the test problem).
    timeout_s : float, optional
        How long to wait for the process.

    Returns
    -------
    tuple
        The process's :class:`KernelStatus` and its CPU time (s).

    Raises
    ------
    RuntimeError
        The process could not start, failed (its last line of output said why) or did not
        end in time.
    """
    s = EngineSettings() if settings is None else settings
    code = (
        "import json, sys, time\n"
        "from rewardlfd.optimise import EngineSettings, prepare_kernel\n"
        "status = prepare_kernel(EngineSettings.model_validate_json(sys.argv[1]))\n"
        "print(json.dumps([status.seconds, status.compiled, status.cache, time.process_time()]))\n"
    )
    try:
        done = subprocess.run(
            [sys.executable, "-c", code, s.model_dump_json()],
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
        )
    except subprocess.TimeoutExpired as exc:
        raise RuntimeError(
            f"the kernel's compilation did not end within {timeout_s:.0f} s"
        ) from exc
    except OSError as exc:  # no Python to start (an embedded interpreter, say)
        raise RuntimeError(
            f"the kernel's compilation could not start {sys.executable!r}: {exc}"
        ) from exc
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        said = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the kernel's compilation failed (exit {done.returncode}): {said}")
    seconds, compiled, cache, cpu = json.loads(lines[-1])
    return KernelStatus(float(seconds), bool(compiled), str(cache)), float(cpu)
