"""Progress on stderr: plain lines in a log, nothing when quiet, relayed from worker processes."""

from __future__ import annotations

import io
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor

from rich.console import Console

from rewardlfd.fullbody._run import _Runs
from rewardlfd.mocap import generate_dataset, load_demonstrations
from rewardlfd.optimise import EngineSettings, imitate, synthetic_template
from rewardlfd.util.progress import Display, Relay, timed_call


def _display(quiet: bool = False) -> tuple[Display, io.StringIO]:
    text = io.StringIO()
    console = Console(file=text, force_terminal=False, width=200, quiet=quiet)
    return Display(quiet=quiet, console=console), text


def test_a_log_gets_a_line_per_quarter_and_where_the_work_stopped():
    display, text = _display()
    assert display.live is False  # not a terminal: plain lines
    with display.counter("imitation: DE generation") as progress:
        for done in range(1, 41):  # stopped early, as DE does when it converges
            progress(done, 100)
    lines = text.getvalue().splitlines()
    assert lines == [
        "    imitation: DE generation: 25 of 100",
        "    imitation: DE generation: 40 of 100",
    ]


def test_a_finished_counter_says_its_end_once():
    display, text = _display()
    with display.counter("pairs") as progress:
        for done in range(1, 9):
            progress(done, 8)
    lines = text.getvalue().splitlines()
    assert lines[-1] == "    pairs: 8 of 8" and lines.count("    pairs: 8 of 8") == 1
    assert len(lines) == 4


def test_quiet_prints_nothing():
    display, text = _display(quiet=True)
    with display.counter("pairs") as progress:
        for done in range(1, 5):
            progress(done, 4)
    display.print("a message")
    assert text.getvalue() == ""


def _report(callback) -> int:
    for done in range(1, 5):
        callback(done, 4)
    return 7


def test_work_in_another_process_reports_through_the_relay():
    display, text = _display()
    with Relay(display, active=True) as relay:
        relay.show("job", "background work")
        callback = relay.callback("job")
        with ProcessPoolExecutor(1, mp_context=mp.get_context("fork")) as pool:
            assert pool.submit(_report, callback).result() == 7
    lines = text.getvalue().splitlines()
    assert lines[-1] == "    background work: 4 of 4"


def _report_part(callback, total: int) -> int:
    for done in range(1, total + 1):
        callback(done, total)
    return total


def test_parts_side_by_side_report_their_sums_on_one_counter():
    display, text = _display()
    with Relay(display, active=True) as relay:
        relay.show("job", "background work")
        first, second = relay.callbacks("job", [3, 5])
        with ProcessPoolExecutor(2, mp_context=mp.get_context("fork")) as pool:
            jobs = [pool.submit(_report_part, first, 3), pool.submit(_report_part, second, 5)]
            assert [job.result() for job in jobs] == [3, 5]
    lines = text.getvalue().splitlines()
    assert lines[-1] == "    background work: 8 of 8"
    assert all(line.endswith("of 8") for line in lines if "background work" in line)


def test_a_relay_without_workers_starts_nothing():
    display, _ = _display()
    with Relay(display, active=False) as relay:
        assert relay.callback("job") is None
        assert relay.callbacks("job", [3, 5]) == [None, None]


def test_timed_call_returns_the_result_and_a_time():
    result, took = timed_call(sum, [1, 2, 3])
    assert result == 6 and took.wall_s >= 0.0 and took.cpu_s >= 0.0


def test_de_reports_every_generation():
    calls: list[tuple[int, int]] = []
    result = imitate(
        synthetic_template(),
        EngineSettings(popsize=4, maxiter=3, seed=0),
        progress=lambda done, total: calls.append((done, total)),
    )
    assert calls == [(g, 3) for g in range(1, result.generations + 1)]


def test_a_counter_that_starts_again_is_a_second_pass():
    display, text = _display()
    with display.counter("pairs") as progress:
        for total in (4, 2):
            for done in range(1, total + 1):
                progress(done, total)
    lines = text.getvalue().splitlines()
    assert lines[3] == "    pairs: 4 of 4" and lines[-1] == "    pairs, pass 2: 2 of 2"


def test_the_full_body_stage_counts_its_runs_over_its_batches() -> None:
    seen: list[tuple[int, int]] = []
    count = _Runs(lambda done, total: seen.append((done, total)), 10)
    first = count.part()
    assert first is not None
    first(2, 4)
    first(4, 4)
    second = count.part()
    assert second is not None
    second(6, 6)
    assert seen == [(2, 10), (4, 10), (10, 10)]
    assert _Runs(None, 10).part() is None


def test_ingest_counts_the_recordings_it_processes(tmp_path) -> None:
    folder = generate_dataset(tmp_path / "demos", seed=0, n_trials=2)
    seen: list[tuple[int, int]] = []
    demos = load_demonstrations(folder, progress=lambda done, total: seen.append((done, total)))
    files = {t.file for t in demos.trials} | {e.file for e in demos.excluded}
    assert seen[-1] == (len(files), len(files)) and seen == sorted(seen)
