"""Shared fixtures of the test suite."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rewardlfd.util.paths import hoap3_dir


def pytest_configure(config: pytest.Config) -> None:
    """Choose MuJoCo's offscreen OpenGL backend before any test module imports it."""
    from rewardlfd.fullbody._gl import choose_gl_backend

    choose_gl_backend()


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, so that every random test is repeatable."""
    return np.random.default_rng(20140101)


@pytest.fixture
def hoap3_data() -> Path:
    """The folder with the real HOAP-3 recordings; the test is skipped without it."""
    folder = hoap3_dir()
    if folder is None:
        pytest.skip(
            "HOAP-3 recordings not found: set REWARDLFD_HOAP3_DIR or place them in "
            "../shared/data/hoap3 beside the repository"
        )
    return folder
