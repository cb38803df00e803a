"""The kernel is made ready before the searches and the run says how (compiled or loaded)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

from rewardlfd.optimise import EngineSettings, prepare_kernel, prepare_kernel_elsewhere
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


@pytest.mark.slow  # compiles the kernel once from nothing
def test_a_process_of_its_own_leaves_the_kernel_in_numbas_cache_for_the_next(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a cache of its own: the first process must compile, the second finds what it left
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    first, cpu = prepare_kernel_elsewhere(EngineSettings(duration_s=0.5))
    second, _ = prepare_kernel_elsewhere(EngineSettings(duration_s=0.5))
    assert first.compiled is True and second.compiled is False
    assert first.cache == second.cache and first.cache.startswith(str(tmp_path / "numba"))
    assert cpu > 0.0


def test_a_process_that_fails_is_one_error_saying_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "executable", shutil.which("false") or "/bin/false")
    with pytest.raises(RuntimeError, match=r"the kernel's compilation failed \(exit 1\)"):
        prepare_kernel_elsewhere(EngineSettings(duration_s=0.5))


def test_a_process_that_cannot_start_is_one_error_saying_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))
    with pytest.raises(RuntimeError, match="could not start"):
        prepare_kernel_elsewhere(EngineSettings(duration_s=0.5))
