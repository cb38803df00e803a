"""The installed command exists (ruff, mypy and import-linter are steps of ``.ci/run``)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path


def test_console_script_is_installed() -> None:
    assert shutil.which("rewardlfd") or (Path(sys.executable).parent / "rewardlfd").exists()
