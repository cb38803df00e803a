"""Every ``Examples`` section of the package's docstrings runs (doctest), like pyomeca's."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import pkgutil
from pathlib import Path

import pytest

import rewardlfd


def _has_examples(name: str) -> bool:
    """Whether the module's source holds a doctest prompt (read, not imported)."""
    spec = importlib.util.find_spec(name)
    return bool(spec and spec.origin and ">>> " in Path(spec.origin).read_text(encoding="utf-8"))


ALL_MODULES = sorted(
    [rewardlfd.__name__]
    + [m.name for m in pkgutil.walk_packages(rewardlfd.__path__, f"{rewardlfd.__name__}.")]
)
MODULES = [name for name in ALL_MODULES if _has_examples(name)]
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name: str) -> None:
    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    failures: list[str] = []
    for test in doctest.DocTestFinder(exclude_empty=True).find(module, name):
        if test.filename and not test.filename.endswith(".py"):
            continue
        result = runner.run(test, out=failures.append)
        assert result.failed == 0, "".join(failures)


def test_the_modules_with_examples_are_found() -> None:
    # the runner covers every module whose source has an example, and only those
    assert "rewardlfd.optimise._optimise" in MODULES and "rewardlfd.model._chain" in MODULES
    assert "rewardlfd.errors" in ALL_MODULES and "rewardlfd.errors" not in MODULES


@pytest.mark.parametrize(
    "name",
    [
        "rewardlfd.model.Chain.zmp",
        "rewardlfd.markov.transition_matrix",
        "rewardlfd.optimise.imitate",
        "rewardlfd.app.config.load_config",
    ],
)
def test_main_entry_points_have_examples(name: str) -> None:
    module_name, _, attr = name.rpartition(".")
    try:
        obj = getattr(importlib.import_module(module_name), attr)
    except ModuleNotFoundError:
        owner_module, _, owner = module_name.rpartition(".")
        obj = getattr(getattr(importlib.import_module(owner_module), owner), attr)
    examples = doctest.DocTestParser().get_examples(obj.__doc__ or "")
    assert len(examples) >= 2, f"{name} has no runnable Examples section"
