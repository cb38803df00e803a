"""Progress of long work on stderr: a live display on a terminal, plain lines in a log.

Long work takes a :data:`Callback` (``progress(done, total)``, called after each step: a DE
generation, a posture pair, a plan, a value of ``ρ``) and knows nothing of how it is shown.
:class:`Display` shows it with rich: on a terminal a live line per stage with a bar per counter;
when stderr is not a terminal a plain line at every quarter of a counter (so a log stays
readable); nothing at all when quiet. Work in another process reports through a :class:`Relay`,
whose callbacks pickle.
"""

from __future__ import annotations

import multiprocessing as mp
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Callback", "Counter", "Display", "Relay", "StageTime", "stage_time", "timed_call"]

Callback = Callable[[int, int], None]
"""``progress(done, total)``: called by long work after each of its ``total`` steps."""

_QUARTERS = 4
"""Plain lines per counter when stderr is not a terminal (and at its end)."""


class Counter:
    """One counter of a :class:`Display`: a bar on a terminal, a line per quarter in a log.

    Calling it as ``counter(done, total)`` is a :data:`Callback`.
    """

    def __init__(self, display: Display, what: str) -> None:
        self._display, self.what = display, what
        self._task: Any = None
        self._shown = -1
        self._last: tuple[int, int] | None = None
        self._said: tuple[int, int] | None = None
        self._passes = 1

    def __call__(self, done: int, total: int) -> None:
        """Record that ``done`` of ``total`` steps are done."""
        display = self._display
        if display.quiet:
            return
        if self._last is not None and done < self._last[0]:
            # counting again from the start (e.g. the study's second pass on the failed pairs)
            self.close()
            self._passes += 1
            self._shown = -1
            self._said = None
        self._last = (done, total)
        if display.progress is not None:
            if self._task is None:
                self._task = display.progress.add_task(self._label(), total=total)
            display.progress.update(self._task, completed=done, total=total)
            return
        quarter = _QUARTERS * done // max(total, 1)
        if quarter > self._shown and (quarter > 0 or done == total):
            self._shown = quarter
            self._say(done, total)

    def _say(self, done: int, total: int) -> None:
        self._said = (done, total)
        self._display.print(f"    {self._label()}: {done} of {total}")

    def _label(self) -> str:
        return self.what if self._passes == 1 else f"{self.what}, pass {self._passes}"

    def close(self) -> None:
        """Remove the counter's bar; in a log, say where it stopped if that was not said."""
        display = self._display
        if display.progress is None and self._last is not None and self._last != self._said:
            self._say(*self._last)  # e.g. DE stopped early: it converged
        if self._task is not None and display.progress is not None:
            display.progress.remove_task(self._task)
            self._task = None


@dataclass
class Display:
    """Messages and progress of a command on stderr.

    Parameters
    ----------
    quiet : bool, optional
        Print nothing.
    live : bool, optional
        Live bars; default: when stderr is a terminal (else plain lines).

    Attributes
    ----------
    console : rich.console.Console
        Where everything is printed.
    progress : rich.progress.Progress or None
        The live display while one is shown (:meth:`session`).
    """

    quiet: bool = False
    live: bool | None = None
    console: Any = None
    progress: Any = None
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def __post_init__(self) -> None:
        from rich.console import Console

        if self.console is None:
            # markup off: paths and labels from the user's files are printed as they are
            self.console = Console(
                stderr=True, quiet=self.quiet, highlight=False, markup=False, soft_wrap=True
            )
        if self.live is None:
            self.live = bool(self.console.is_terminal) and not self.quiet

    def print(self, message: str, style: str | None = None) -> None:
        """Print one line (above the live bars, when they are shown)."""
        if not self.quiet:
            with self._lock:
                self.console.print(message, style=style)

    @contextmanager
    def session(self) -> Iterator[Display]:
        """Show the live bars (on a terminal) while the block runs."""
        if not self.live or self.progress is not None:
            yield self
            return
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            SpinnerColumn,
            TextColumn,
            TimeElapsedColumn,
        )

        self.progress = Progress(
            SpinnerColumn(),
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=self.console,
            transient=True,
        )
        self.progress.start()
        try:
            yield self
        finally:
            self.progress.stop()
            self.progress = None

    @contextmanager
    def counter(self, what: str) -> Iterator[Counter]:
        """Show a :data:`Callback` as ``what: done of total`` while the block runs."""
        count = Counter(self, what)
        try:
            yield count
        finally:
            count.close()

    @contextmanager
    def status(self, what: str) -> Iterator[Callable[[str], None]]:
        """Show a live line ``what — detail`` (terminal only); the yielded function sets it."""
        if self.progress is None:
            yield lambda detail: None
            return
        task = self.progress.add_task(what, total=None)
        try:
            yield lambda detail: self.progress.update(task, description=f"{what} — {detail}")
        finally:
            self.progress.remove_task(task)


class _Forward:
    """A picklable :data:`Callback` that puts its calls on a relay's queue."""

    def __init__(self, channel: Any, key: str, part: int = 0) -> None:
        self.channel, self.key, self.part = channel, key, part

    def __call__(self, done: int, total: int) -> None:
        self.channel.put((self.key, self.part, done, total))


class Relay:
    """Progress of work in worker processes, shown by this process's :class:`Display`.

    :meth:`callback` returns a picklable :data:`Callback` to send with a job; a thread of this
    process hands what it reports to the counter :meth:`show` names. Work split into jobs side
    by side reports on one counter through :meth:`callbacks`, one per part: the counter shows
    their sums. Without a display to show it on (quiet, or no worker processes) it starts
    nothing and its callbacks do nothing.

    Parameters
    ----------
    display : Display
        Where the counters are shown.
    active : bool
        Whether jobs run in other processes (start the channel); without it, no-op callbacks.
    """

    def __init__(self, display: Display, active: bool) -> None:
        self.display = display
        self._counters: dict[str, Counter] = {}
        self._parts: dict[str, dict[int, tuple[int, int]]] = {}
        self._manager: Any = None
        self._channel: Any = None
        self._thread: threading.Thread | None = None
        if active and not display.quiet:
            self._manager = mp.Manager()
            self._channel = self._manager.Queue()
            self._thread = threading.Thread(target=self._drain, daemon=True)
            self._thread.start()

    def show(self, key: str, what: str) -> None:
        """Show what the callbacks of ``key`` report as the counter ``what``."""
        self._counters[key] = Counter(self.display, what)

    def callback(self, key: str) -> Callback | None:
        """Return the callback a job reports ``key``'s progress with (None: not shown)."""
        if self._channel is None:
            return None
        return _Forward(self._channel, key)

    def callbacks(self, key: str, totals: Sequence[int]) -> list[Callback | None]:
        """Return one callback per part of ``key``'s work, part ``i`` of ``totals[i]`` steps.

        The counter shows the sum of the parts' steps done of the sum of ``totals``.
        """
        if self._channel is None:
            return [None] * len(totals)
        self._parts[key] = {part: (0, int(total)) for part, total in enumerate(totals)}
        return [_Forward(self._channel, key, part) for part in range(len(totals))]

    def done(self, key: str) -> None:
        """Stop showing ``key``."""
        counter = self._counters.pop(key, None)
        self._parts.pop(key, None)
        if counter is not None:
            counter.close()

    def _drain(self) -> None:
        while True:
            try:
                item = self._channel.get()
            except (EOFError, OSError):  # the manager has shut down
                return
            if item is None:
                return
            key, part, done, total = item
            parts = self._parts.setdefault(key, {})
            parts[part] = (done, total)
            counter = self._counters.get(key)
            if counter is not None:
                counter(sum(d for d, _ in parts.values()), sum(n for _, n in parts.values()))

    def close(self) -> None:
        """Stop the thread and the channel's process."""
        if self._channel is not None:
            self._channel.put(None)
            if self._thread is not None:
                self._thread.join(timeout=5)
            self._manager.shutdown()
            self._channel = None
        for key in list(self._counters):
            self.done(key)

    def __enter__(self) -> Relay:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class StageTime:
    """Wall-clock and CPU time of one piece of work.

    Attributes
    ----------
    wall_s : float
        Wall-clock time (s).
    cpu_s : float
        CPU time of the process that did it, all its threads (s).
    """

    wall_s: float
    cpu_s: float


@contextmanager
def stage_time() -> Iterator[Callable[[], StageTime]]:
    """Time the block; the yielded function returns its :class:`StageTime` once it is over."""
    wall, cpu = time.perf_counter(), time.process_time()
    spent: list[StageTime] = []
    yield lambda: spent[0]
    spent.append(StageTime(time.perf_counter() - wall, time.process_time() - cpu))


def timed_call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, StageTime]:
    """Return ``fn(*args, **kwargs)`` and its :class:`StageTime` (a job timed where it ran).

    Parameters
    ----------
    fn : callable
        The work.
    *args, **kwargs
        Its arguments.

    Returns
    -------
    tuple
        What ``fn`` returned and the time it took in the process that ran it.
    """
    with stage_time() as spent:
        result = fn(*args, **kwargs)
    return result, spent()
