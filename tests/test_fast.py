"""The compiled kernel's blocks, lanes and segment switch; its loops compile to vector code."""

from __future__ import annotations

import numpy as np
import pytest

from rewardlfd.model import hoap3_limits, hoap3_table1
from rewardlfd.optimise import (
    EngineSettings,
    _fast,
    default_postures,
    make_problem,
    synthetic_template,
)


def _block_sizes(n_cand: int, n_blocks: int) -> np.ndarray:
    return np.diff([(b * n_cand) // n_blocks for b in range(n_blocks + 1)])


def _lanes_per_thread(n_cand: int, n_blocks: int, n_threads: int) -> int:
    # each thread runs n_blocks / n_threads blocks, each at most as long as the largest
    largest = int(_block_sizes(n_cand, n_blocks).max())
    return n_blocks // n_threads * _fast._active_lanes.py_func(largest)


@pytest.mark.parametrize("n_threads", [1, 2, 3, 4])
def test_blocks_use_the_fewest_lanes_per_thread(n_threads) -> None:
    for n_cand in range(1, 150):
        n_blocks = _fast._block_count.py_func(n_cand, n_threads)
        sizes = _block_sizes(n_cand, n_blocks)
        assert sizes.min() >= 1 and sizes.max() <= _fast.LANES
        assert sizes.max() - sizes.min() <= 1
        if n_cand >= n_threads:
            assert n_blocks % n_threads == 0
            # no other multiple of the threads runs fewer lanes per thread, nor as few with
            # fewer blocks
            others = [
                m for m in range(n_threads, n_cand + 1, n_threads) if -(-n_cand // m) <= _fast.LANES
            ]
            best = min(_lanes_per_thread(n_cand, m, n_threads) for m in others)
            assert _lanes_per_thread(n_cand, n_blocks, n_threads) == best
            assert n_blocks == min(
                m for m in others if _lanes_per_thread(n_cand, m, n_threads) == best
            )


def test_the_pipelines_population_runs_on_whole_vectors() -> None:
    # 45 candidates on 2 threads: 2 blocks of 22-23 on 24 lanes, one per thread, no thread idle
    # and no block under 16 lanes; 64 stay in 4 full blocks of 16
    assert _fast._block_count.py_func(45, 2) == 2
    assert _lanes_per_thread(45, 2, 2) == 24
    assert _fast._block_count.py_func(64, 2) == 4
    for n_cand in (20, 45, 64, 90, 150):
        blocks = _fast._block_count.py_func(n_cand, 2)
        assert blocks % 2 == 0 and _fast._active_lanes.py_func(-(-n_cand // blocks)) >= 16
    for count in range(1, _fast.LANES + 1):
        active = _fast._active_lanes.py_func(count)
        assert count <= active <= _fast.LANES and active % _fast.VECTOR_LANES == 0


@pytest.mark.parametrize("dt", [1e-3, 2e-3, 1 / 3000])
def test_segment_switch_sample_is_the_time_loops_comparison(dt) -> None:
    # the first sample whose time k * dt reaches t_via, as the time loop compares it
    n = round(3.0 / dt) + 1
    t = np.arange(n) * dt
    on_samples = [k * dt for k in (1, 7, 1000, 1486, n - 1)]
    near = [np.nextafter(v, d) for v in on_samples for d in (-np.inf, np.inf)]
    for t_via in [*on_samples, *near, 1.486, 0.3333, 2.9999, 3.5, 1e-9]:
        expected = int(np.argmax(t >= t_via)) if (t >= t_via).any() else n
        assert _fast._first_late_sample.py_func(t_via, dt, n) == expected, t_via


@pytest.mark.slow
def test_via_time_on_a_sample_and_between_samples_agree_with_the_reference() -> None:
    # the segment switch at, just before and just after a sample reproduces the reference spline
    from rewardlfd.optimise import evaluate_reference

    q0, q1 = default_postures()
    chain, limits = hoap3_table1(), hoap3_limits()
    settings = EngineSettings(optimise_via_time=True)
    problem = make_problem("imitation", synthetic_template(), settings, chain, limits, q0, q1)
    assert problem.n_params == 4
    via = (0.4855, -1.2706, 1.1797)
    t_on = 1486 * settings.dt_s
    params = np.array([[*via, t] for t in (t_on, np.nextafter(t_on, 0.0), t_on + 0.4e-3)])
    out = problem.evaluate(params)
    for row, p in zip(out, params, strict=True):
        ref = evaluate_reference(problem, p)
        np.testing.assert_allclose(row[0], ref.fitness, rtol=1e-8)
        assert row[_fast.OUT_COLUMNS.index("liftoff_index")] == ref.liftoff_index


@pytest.mark.slow
def test_lane_loops_compile_to_vector_code_without_gathers() -> None:
    # compiled afresh (the cached kernel cannot be inspected): the loops over lanes are vector
    # loops, and no lane reads a row of its own choosing (which compiles to gathers)
    from numba import njit

    kernel = njit(parallel=True, fastmath=_fast._FASTMATH)(_fast.evaluate_population.py_func)
    q0, q1 = default_postures()
    problem = make_problem(
        "imitation",
        synthetic_template(),
        EngineSettings(duration_s=0.2),
        hoap3_table1(),
        hoap3_limits(),
        q0,
        q1,
    )
    x = problem.candidates(np.array([[0.4855, -1.2706, 1.1797]] * 3))
    out = np.empty((3, len(_fast.OUT_COLUMNS)))
    kernel(x, 2, *problem.inputs, out)
    # a fresh compile and numba's cached machine code may round a reassociated sum differently
    # under fastmath: equal to 1e-12 relative, not bit for bit
    np.testing.assert_allclose(out, problem.evaluate(x[:, :3]), rtol=1e-12, atol=0.0)
    ir = kernel.inspect_llvm(kernel.signatures[0])
    assert "llvm.masked.gather" not in ir
    vector_ops = [line for line in ir.splitlines() if "x double>" in line and "fmul" in line]
    assert len(vector_ops) > 100  # the dynamics and the Euler step of a group of lanes


_SHOW_POLICY = """
import os
import numba
import numpy as np
import rewardlfd.optimise._fast

@numba.njit(parallel=True)
def touch(a):
    for i in numba.prange(a.shape[0]):
        a[i] += 1.0

touch(np.zeros(4))
print(os.environ["OMP_WAIT_POLICY"], numba.threading_layer())
"""


@pytest.mark.slow
@pytest.mark.parametrize(("given", "expected"), [(None, "PASSIVE"), ("ACTIVE", "ACTIVE")])
def test_threads_wait_asleep_unless_the_environment_says_otherwise(given, expected) -> None:
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if given is not None:
        env["OMP_WAIT_POLICY"] = given
    env["OMP_DISPLAY_ENV"] = "TRUE"  # the OpenMP runtime prints what it read when it starts
    run = subprocess.run(
        [sys.executable, "-c", _SHOW_POLICY], env=env, capture_output=True, text=True, check=True
    )
    policy, layer = run.stdout.split()
    assert policy == expected
    if layer == "omp":
        assert f"OMP_WAIT_POLICY = '{expected}'" in run.stderr


@pytest.mark.parametrize(
    ("kind", "weights", "fitness"),
    [("gaussian", "constant", "paper"), ("polynomial", "cubic", "paper+time")],
)
def test_other_rewards_and_the_timed_imitation_agree_with_the_reference(
    kind, weights, fitness
) -> None:
    import dataclasses

    from rewardlfd.optimise import evaluate_reference

    template = dataclasses.replace(synthetic_template(), kind=kind, weights=weights)
    q0, q1 = default_postures()
    settings = EngineSettings(imitation_fitness=fitness)
    problem = make_problem("imitation", template, settings, hoap3_table1(), hoap3_limits(), q0, q1)
    vias = np.array([(0.4855, -1.2706, 1.1797), (0.55, -1.3, 1.1), (0.30, -1.75, 1.40)])
    out = problem.evaluate(vias)
    # the last one saturates the knee exactly at its limit, the end of the reward's interval,
    # where the reference's torque (inverse dynamics of the motion) falls either side by rounding
    for row, via in zip(out[:2], vias[:2], strict=True):
        ref = evaluate_reference(problem, via)
        np.testing.assert_allclose(row[0], ref.fitness, rtol=1e-8)
        np.testing.assert_allclose(
            row[_fast.OUT_COLUMNS.index("mean_reward")], ref.mean_reward, rtol=1e-8
        )
