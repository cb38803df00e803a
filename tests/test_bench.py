"""The benchmark's rounds: alternating, every call on every thread count, medians reported."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from rewardlfd.cli.engine import _fullbody_rate
from rewardlfd.optimise import EngineSettings, _bench

pytestmark = pytest.mark.slow  # timed benchmark rounds


def test_rounds_alternate_the_kernels_and_the_thread_counts(monkeypatch) -> None:
    import numba

    order = []

    def fake(call, seconds):
        order.append((call(), numba.get_num_threads(), seconds))
        return 1, 1.0, 1.0

    monkeypatch.setattr(_bench, "_time_calls", fake)
    threads = numba.get_num_threads()
    done = _bench._timings({"a": lambda: "a", "b": lambda: "b"}, 3.0, threads, rounds=3)
    assert set(done) == {("a", threads), ("b", threads), ("a", 1), ("b", 1)}
    assert all(len(rounds) == 3 for rounds in done.values())
    # each round runs both kernels on all threads, then both on one, seconds / rounds each
    one_round = [("a", threads, 1.0), ("b", threads, 1.0), ("a", 1, 1.0), ("b", 1, 1.0)]
    assert order == one_round * 3
    assert numba.get_num_threads() == threads


def test_rates_are_medians_over_the_rounds(monkeypatch) -> None:
    # a round slowed by other work (the 10 s one) moves a mean but not the median
    seconds = itertools.cycle([1.0, 10.0, 1.0, 2.0, 1.0])
    per_round = {}

    def fake_timings(calls, total, threads, rounds, progress=None):
        per_round["rounds"] = rounds
        return {
            (name, n): [(100, (s := next(seconds)), 2 * s) for _ in range(rounds)]
            for name in calls
            for n in (threads, 1)
        }

    monkeypatch.setattr(_bench, "_timings", fake_timings)
    result = _bench.bench(
        EngineSettings(duration_s=0.5), population=8, reference_candidates=1, rounds=5
    )
    d = result.as_dict()
    assert per_round["rounds"] == d["rounds"] == 5
    # per round: 100 calls of 8 candidates in s seconds of wall clock and 2 s of CPU time
    assert d["engine_evals_per_s"] == pytest.approx(800.0)
    assert d["engine_evals_per_s_per_core"] == pytest.approx(400.0)
    assert d["engine_evaluations"] == 5 * 100 * 8
    assert d["engine_evals_per_s_per_core_one_thread"] == pytest.approx(400.0)
    n_samples = EngineSettings(duration_s=0.5).n_samples
    assert d["engine_ns_per_step"] == pytest.approx(1e9 / (400.0 * n_samples))
    assert np.isfinite(d["max_fitness_difference"])


def test_cli_bench_reports_its_rounds(capsys) -> None:
    from rewardlfd.cli import main

    assert main(["bench", "--seconds", "0.04", "--rounds", "2", "--reference", "1"]) == 0
    text = capsys.readouterr().out
    assert "medians of 2 alternating rounds" in text
    assert main(["bench", "--json", "--seconds", "0.04", "--rounds", "2", "--reference", "1"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["rounds"] == 2
    assert data["engine_evals_per_s_per_core"] > 0
    assert data["engine_evals_per_s_per_core_one_thread"] > 0
    # in a checkout, today's and the previous kernel of benchmarks/ are timed beside it, and
    # the output says what it ran on
    assert set(data["comparators"]) == {"today", "previous"}
    assert data["comparators"]["today"]["max_difference"] <= 1e-12
    assert data["machine"]["isa"] in text and data["machine"]["target"] in text
    assert "load" in text and "flops per candidate-step" in text and "full-body:" in text


def test_without_the_hoap3_recordings_the_full_body_line_says_where_it_looked(
    tmp_path, monkeypatch
) -> None:
    monkeypatch.delenv("REWARDLFD_HOAP3_DIR", raising=False)
    monkeypatch.chdir(tmp_path)
    rate, what = _fullbody_rate(0.1)
    assert np.isnan(rate)
    assert str(tmp_path.parent / "shared" / "data" / "hoap3") in what
    assert "REWARDLFD_HOAP3_DIR is not set" in what
    monkeypatch.setenv("REWARDLFD_HOAP3_DIR", str(tmp_path / "empty"))
    _, what = _fullbody_rate(0.1)
    assert str(tmp_path / "empty") in what and "is not set" not in what
