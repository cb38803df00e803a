"""The executor of a run: independent jobs in worker processes forked when the run starts.

:class:`Jobs` holds one fork :class:`~concurrent.futures.ProcessPoolExecutor`, started before any
other thread of the process exists (the compiled engine's threads), one worker per core up to
four. Every parallel part of a run goes through it: :meth:`Jobs.submit` for single jobs and
:meth:`Jobs.map_tasks` for many searches of one kind (the shape of ``map_tasks`` that
:func:`rewardlfd.optimise.posture_study` takes). Where ``fork`` is not available or there is one
core, a job is a :class:`Later`: it runs in this process when its result is asked for. When the
process already runs numba's parallel threads (a second run in one process, a test session),
forking it is unsafe (GNU OpenMP refuses it), so the workers are started by a ``forkserver``
instead: fresh processes, the same results.

A job's arguments, result and exception are pickled; :class:`rewardlfd.errors.InputError`
pickles as itself.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor, as_completed, wait
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any, Protocol

__all__ = ["Jobs", "Joined", "Later", "Pending"]


class Pending(Protocol):
    """A job started elsewhere (e.g. a :class:`concurrent.futures.Future`)."""

    def result(self) -> Any:
        """Wait for the job and return what it returned (or raise what it raised)."""


class Later:
    """A job run in this process when its result is asked for.

    Parameters
    ----------
    fn : callable
        The job.
    args : tuple
        Its arguments.
    """

    def __init__(self, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
        self.fn, self.args = fn, args

    def result(self) -> Any:
        """Run the job and return what it returned (or raise what it raised).

        Returns
        -------
        object
            ``fn(*args)``.
        """
        return self.fn(*self.args)


class Joined:
    """Jobs side by side waited for as one: the parts of one piece of work.

    Parameters
    ----------
    parts : sequence of Pending
        The jobs, from :meth:`Jobs.submit`.
    """

    def __init__(self, parts: Sequence[Pending]) -> None:
        self.parts = list(parts)

    def result(self, timeout: float | None = None) -> list[Any]:
        """Wait for every part and return what each returned, in order.

        Parameters
        ----------
        timeout : float, optional
            Seconds to wait for the parts running in workers (parts that run in this process,
            :class:`Later`, run when all the others are done).

        Returns
        -------
        list
            Each part's result; the first part that raised raises here.

        Raises
        ------
        concurrent.futures.TimeoutError
            A part in a worker was not done within ``timeout``.
        """
        running = [part for part in self.parts if isinstance(part, Future)]
        if timeout is not None and running:
            _, pending = wait(running, timeout)
            if pending:
                raise FutureTimeout
        return [part.result() for part in self.parts]


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1


def _threads_started() -> bool:
    """Whether numba's threading layer already runs in this process (then fork is unsafe)."""
    numba = sys.modules.get("numba")
    if numba is None:
        return False
    try:
        numba.threading_layer()
    except ValueError:  # not initialised yet
        return False
    return True


class Jobs:
    """Independent jobs of a run in worker processes forked when the run starts.

    Parameters
    ----------
    workers : int, optional
        Worker processes; default one per core up to four. Fewer than two (or no ``fork``):
        every job runs in this process when its result is asked for. Forked, unless numba's
        threads already run in this process (then started by a ``forkserver``).

    Attributes
    ----------
    workers : int
        Worker processes (1: none, the jobs run in this process).
    """

    def __init__(self, workers: int | None = None) -> None:
        wanted = min(_cores(), 4) if workers is None else workers
        self.workers = wanted if "fork" in mp.get_all_start_methods() else 1
        self._pool: ProcessPoolExecutor | None = None
        self._threads: ThreadPoolExecutor | None = None
        if self.workers >= 2:
            method = "forkserver" if _threads_started() else "fork"
            self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context(method))
            self._pool.submit(int)  # forks every worker now (a fork pool starts them all at once)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Pending:
        """Start ``fn(*args)``; the returned job's ``result()`` waits for it.

        Parameters
        ----------
        fn : callable
            The job (picklable, with its arguments, when there are workers).
        *args
            Its arguments.

        Returns
        -------
        Pending
            A :class:`~concurrent.futures.Future`, or a :class:`Later` without workers.
        """
        if self._pool is None:
            return Later(fn, args)
        return self._pool.submit(fn, *args)

    def submit_thread(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        """Start ``fn(*args)`` on a thread of this process.

        For a job that waits on another process (a subprocess), which would only hold a worker
        idle.

        Parameters
        ----------
        fn : callable
            The job.
        *args
            Its arguments.

        Returns
        -------
        concurrent.futures.Future
            Its result.
        """
        if self._threads is None:
            self._threads = ThreadPoolExecutor(1, thread_name_prefix="rewardlfd-job")
        return self._threads.submit(fn, *args)

    def map_tasks(
        self,
        fn: Callable[..., Any],
        items: Sequence[Any],
        *args: Any,
        progress: Callable[[int, int], None] | None = None,
    ) -> list[Any]:
        """Return ``fn(item, *args)`` for every item (an exception where one failed).

        A failing task does not stop the others.

        Parameters
        ----------
        fn : callable
            The task.
        items : sequence
            One task per item.
        *args
            Shared arguments (sent with every task).
        progress : callable, optional
            ``progress(done, total)`` after every finished task.

        Returns
        -------
        list
            The results in the order of ``items``.
        """
        out: list[Any] = [None] * len(items)
        if self._pool is None:
            for i, item in enumerate(items):
                try:
                    out[i] = fn(item, *args)
                except Exception as exc:  # handed back as the item's result
                    out[i] = exc
                if progress is not None:
                    progress(i + 1, len(items))
            return out
        futures: dict[Future[Any], int] = {
            self._pool.submit(fn, item, *args): i for i, item in enumerate(items)
        }
        for done, future in enumerate(as_completed(futures), start=1):
            error = future.exception()
            out[futures[future]] = future.result() if error is None else error
            if progress is not None:
                progress(done, len(items))
        return out

    def close(self) -> None:
        """Wait for the jobs that are running; drop those that have not started."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._threads is not None:
            self._threads.shutdown(wait=True, cancel_futures=True)
            self._threads = None

    def __enter__(self) -> Jobs:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
