"""The kernel is made ready before the searches and the run says how (compiled or loaded)."""

from __future__ import annotations

from rewardlfd.optimise import EngineSettings, prepare_kernel
from rewardlfd.optimise._fast import evaluate_population


def test_a_second_preparation_neither_compiles_nor_loads() -> None:
    first = prepare_kernel(EngineSettings(duration_s=0.5))
    again = prepare_kernel(EngineSettings(duration_s=0.5))
    # the machine code is in memory after the first call: numba misses its cache no more
    assert again.compiled is False
    assert first.cache == str(evaluate_population.stats.cache_path)
    for status in (first, again):
        word = "compiled" if status.compiled else "loaded from numba's cache"
        assert status.line().startswith(f"kernel {word} in ") and status.seconds >= 0.0
