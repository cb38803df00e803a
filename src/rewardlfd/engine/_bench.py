"""Benchmark (SPEC §8): fitness evaluations per second of the engine and of a plain reference.

Both compute the same imitation fitness (10) with the limit penalty, for the same candidates, on
a motion of ``duration_s`` (default 3 s) with output at ``dt_s`` (1 kHz):

* **engine** — the compiled kernel on a whole population per call (:mod:`._fast`), timed after
  a warm-up call (so compilation is excluded; with ``cache=True`` it is a one-off per machine);
* **reference** — the straightforward implementation: per candidate,
  :func:`scipy.integrate.solve_ivp` (RK45, ``rtol=1e-6``, ``atol=1e-8``) of the same PD closed
  loop on :class:`rewardlfd.model.Chain`, sampled at 1 kHz, then ZMP, inverse dynamics, reward,
  resampling, prediction and fitness with the numpy reference (:func:`._simulate.score_simulation`).

Both are measured in the same run; the ratio is engine / reference. The fitness values differ
slightly (a different integrator), and the report states by how much.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rewardlfd.constants import DIVERGED_VIOLATION, SMALL_ANGLE_RAD
from rewardlfd.engine._fitness import (
    FitnessProblem,
    HumanTemplate,
    make_problem,
    penalised_fitness,
)
from rewardlfd.engine._settings import EngineSettings
from rewardlfd.engine._simulate import Simulation, score_simulation
from rewardlfd.engine._spline import spline_reference

__all__ = ["BenchResult", "bench", "reference_ivp_fitness", "synthetic_template"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BenchResult:
    """Outcome of :func:`bench`.

    Attributes
    ----------
    engine_evals_per_s : float
        Fitness evaluations per second of the compiled engine (all threads).
    engine_evals_per_s_per_core : float
        The same divided by the number of threads.
    engine_evals_per_s_one_thread : float
        The engine restricted to one thread (per-core speed without competing for the other
        core; on a shared machine the all-thread figure depends on the other load).
    threads : int
        Threads of the engine (numba).
    reference_evals_per_s : float
        Fitness evaluations per second of the ``solve_ivp`` reference.
    ratio : float
        ``engine_evals_per_s / reference_evals_per_s``.
    engine_evaluations, reference_evaluations : int
        Evaluations timed.
    engine_seconds, reference_seconds : float
        Time measured, s.
    compile_seconds : float
        First call of the kernel (compilation or loading from the cache), s.
    duration_s, dt_s : float
        The motion and its output step.
    max_fitness_difference : float
        Largest ``|engine - reference|`` fitness over the reference candidates (different
        integrators: semi-implicit Euler vs RK45).
    """

    engine_evals_per_s: float
    engine_evals_per_s_per_core: float
    engine_evals_per_s_one_thread: float
    threads: int
    reference_evals_per_s: float
    ratio: float
    engine_evaluations: int
    reference_evaluations: int
    engine_seconds: float
    reference_seconds: float
    compile_seconds: float
    duration_s: float
    dt_s: float
    max_fitness_difference: float

    def as_dict(self) -> dict[str, Any]:
        """Return the numbers as a JSON-ready dict (keys as the attributes)."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def synthetic_template(n_steps: int = 100, n_states: int = 35, seed: int = 0) -> HumanTemplate:
    """Build a human-like RTPM from generated rising reward profiles (generated; for tests).

    Parameters
    ----------
    n_steps : int
        Steps of the profiles.
    n_states : int
        RTPM states.
    seed : int
        Seed of the profiles' noise.

    Returns
    -------
    HumanTemplate
        RTPM, edges and the generated profiles (60 of them).
    """
    from rewardlfd import markov

    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n_steps)
    walk = rng.normal(0.0, 0.003, (60, n_steps)).cumsum(axis=1)
    profiles = np.clip(0.35 + 0.55 * s**1.5 + walk, 0.0, 1.0)
    T, edges = markov.transition_matrix(profiles, n_states)
    return HumanTemplate(T, edges, n_steps, profiles=profiles)


def reference_ivp_fitness(problem: FitnessProblem, params: Array) -> float:
    """Fitness of one candidate by per-candidate ``solve_ivp`` of the PD closed loop.

    Parameters
    ----------
    problem : FitnessProblem
        The prepared problem.
    params : ndarray, shape (n_params,)
        DE parameters.

    Returns
    -------
    float
        Penalised fitness.
    """
    from scipy.integrate import solve_ivp

    s = problem.settings
    chain = problem.chain
    x = problem.candidates(params)[0]
    n = s.n_samples
    t = np.arange(n, dtype=np.float64) * float(s.dt_s)
    duration = float(t[-1])
    kp = np.asarray(s.kp, dtype=float)
    kd = np.asarray(s.kd, dtype=float)
    lim = np.asarray(problem.limits.torque_nm, dtype=float)
    knots = (problem.q0, x[:3], problem.q_end, float(x[3]), duration)

    def command(time_s: Any, q: Array, v: Array) -> Array:
        qd, vd, _ = spline_reference(*knots, np.atleast_1d(time_s))
        u: Array = kp * (qd - q) + kd * (vd - v)
        if s.gravity_compensation:
            u = u + chain.gravity_torques(q)
        return u

    def rhs(time_s: float, y: Array) -> Array:
        q, v = y[:3], y[3:]
        tau = np.clip(command(time_s, q, v)[0], -lim, lim)
        return np.concatenate([v, chain.forward_dynamics(q, v, tau)])

    y0 = np.concatenate([problem.q0, np.zeros(3)])
    sol = solve_ivp(rhs, (0.0, duration), y0, t_eval=t, rtol=1e-6, atol=1e-8)
    if sol.status != 0 or sol.y.shape[1] != n:
        return float(penalised_fitness(np.nan, DIVERGED_VIOLATION, problem.bound))
    q = sol.y[:3].T
    v = sol.y[3:].T
    # the engine's divergence rule: a link turning more than 0.05 rad in one output step
    diverged = not bool(np.all(np.abs(np.cumsum(v, axis=1)) * s.dt_s < SMALL_ANGLE_RAD))
    u = command(t, q, v)
    a = chain.forward_dynamics(q, v, np.clip(u, -lim, lim))
    qdes, vdes, _ = spline_reference(*knots, t)
    sim = Simulation(t, qdes, vdes, q, v, a, u, diverged)
    return float(score_simulation(problem, sim).fitness)


def _time_calls(problem: FitnessProblem, pop: Array, seconds: float) -> tuple[int, float]:
    """Call the kernel on ``pop`` repeatedly for at least ``seconds``; return (calls, elapsed)."""
    calls = 0
    start = time.perf_counter()
    while True:
        problem.fitness(pop)
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return calls, elapsed


def bench(
    settings: EngineSettings | None = None,
    template: HumanTemplate | None = None,
    population: int = 64,
    engine_seconds: float = 2.0,
    reference_candidates: int = 3,
    seed: int = 0,
) -> BenchResult:
    """Measure the engine and the reference in the same run.

    Parameters
    ----------
    settings : EngineSettings, optional
        Default: the engine defaults with a 3 s motion at 1 kHz.
    template : HumanTemplate, optional
        Human RTPM; default :func:`synthetic_template` (generated; speed does not depend on it).
    population : int
        Candidates per kernel call.
    engine_seconds : float
        Minimum time the engine is measured, s.
    reference_candidates : int
        Candidates evaluated by the reference.
    seed : int
        Seed of the random candidates (uniform in the DE box).

    Returns
    -------
    BenchResult
        Evaluations per second, ratio and the details.
    """
    import numba

    from rewardlfd.engine._optimise import _defaults

    base = EngineSettings(duration_s=3.0) if settings is None else settings
    s, chain, limits, q0, q_end = _defaults(base, None, None, None, None)
    tpl = synthetic_template() if template is None else template
    problem = make_problem("imitation", tpl, s, chain, limits, q0, q_end)
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in problem.bounds])
    hi = np.array([b[1] for b in problem.bounds])
    pop = lo + (hi - lo) * rng.random((population, lo.size))
    start = time.perf_counter()
    first = problem.fitness(pop)
    compile_s = time.perf_counter() - start
    threads = int(numba.get_num_threads())
    calls, elapsed = _time_calls(problem, pop, engine_seconds)
    engine_rate = calls * population / elapsed
    numba.set_num_threads(1)
    try:
        calls_1, elapsed_1 = _time_calls(problem, pop, engine_seconds / 2.0)
    finally:
        numba.set_num_threads(threads)
    single_rate = calls_1 * population / elapsed_1
    diffs = []
    start = time.perf_counter()
    for i in range(reference_candidates):
        diffs.append(abs(reference_ivp_fitness(problem, pop[i]) - first[i]))
    ref_elapsed = time.perf_counter() - start
    ref_rate = reference_candidates / ref_elapsed
    return BenchResult(
        engine_evals_per_s=engine_rate,
        engine_evals_per_s_per_core=engine_rate / threads,
        engine_evals_per_s_one_thread=single_rate,
        threads=threads,
        reference_evals_per_s=ref_rate,
        ratio=engine_rate / ref_rate,
        engine_evaluations=calls * population,
        reference_evaluations=reference_candidates,
        engine_seconds=elapsed,
        reference_seconds=ref_elapsed,
        compile_seconds=compile_s,
        duration_s=float(s.n_samples - 1) * s.dt_s,
        dt_s=s.dt_s,
        max_fitness_difference=float(max(diffs)) if diffs else 0.0,
    )
