"""The run's executor: jobs and mapped tasks in forked workers or in this process."""

from __future__ import annotations

import operator
import time
from concurrent.futures import TimeoutError as FutureTimeout

import pytest
from numba import njit, prange

from rewardlfd.errors import InputError
from rewardlfd.util.jobs import Jobs, Joined, Later


def _bad(item: int, field: str) -> int:
    if item == 2:
        raise InputError("f.csv", field, "an odd number", str(item))
    return item


@pytest.mark.parametrize("workers", [1, 2])
def test_jobs_and_tasks_give_results_in_order_and_errors_as_themselves(workers: int) -> None:
    with Jobs(workers) as jobs:
        assert jobs.submit(operator.mul, 6, 7).result() == 42
        done: list[tuple[int, int]] = []
        got = jobs.map_tasks(operator.mul, [1, 2, 3], 10, progress=lambda k, n: done.append((k, n)))
        assert got == [10, 20, 30]
        assert done[-1] == (3, 3)
        mixed = jobs.map_tasks(_bad, [1, 2, 3], "column x")
        assert mixed[0] == 1 and mixed[2] == 3
        assert isinstance(mixed[1], InputError) and mixed[1].field == "column x"
        with pytest.raises(InputError, match="column y: expected an odd number, found 2"):
            jobs.submit(_bad, 2, "column y").result()


def test_one_worker_runs_each_job_here_when_its_result_is_asked_for() -> None:
    calls: list[int] = []
    with Jobs(1) as jobs:
        job = jobs.submit(calls.append, 1)
        assert isinstance(job, Later)
        assert calls == []
        job.result()
    assert calls == [1]


def _slow(value: int) -> int:
    time.sleep(0.5)
    return value


@pytest.mark.parametrize("workers", [1, 2])
def test_joined_parts_give_their_results_in_order_and_raise_what_a_part_raised(
    workers: int,
) -> None:
    with Jobs(workers) as jobs:
        parts = Joined([jobs.submit(operator.mul, 2, 3), jobs.submit(operator.add, 2, 3)])
        assert parts.result() == [6, 5]
        failing = Joined([jobs.submit(operator.mul, 2, 3), jobs.submit(_bad, 2, "column z")])
        with pytest.raises(InputError, match="column z"):
            failing.result()


def test_joined_parts_in_workers_time_out_while_one_still_runs() -> None:
    with Jobs(2) as jobs:
        parts = Joined([jobs.submit(operator.mul, 2, 3), jobs.submit(_slow, 4)])
        with pytest.raises(FutureTimeout):
            parts.result(timeout=0.01)
        assert parts.result(timeout=30.0) == [6, 4]


@njit(parallel=True, cache=False)
def _parallel_sum(n: int) -> float:
    total = 0.0
    for i in prange(n):
        total += i
    return total


@pytest.mark.slow
def test_workers_run_parallel_code_after_this_process_ran_it() -> None:
    # forking a process whose GNU OpenMP threads run would kill the workers
    assert _parallel_sum(100) == 4950.0
    with Jobs(2) as jobs:
        assert jobs.map_tasks(_parallel_sum, [10, 100]) == [45.0, 4950.0]
