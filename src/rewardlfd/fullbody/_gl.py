"""Importing MuJoCo with an offscreen OpenGL backend chosen from what the machine offers."""

from __future__ import annotations

import ctypes.util
import os
from typing import Any

from rewardlfd.util.extras import require

__all__ = ["choose_gl_backend", "import_mujoco"]


def choose_gl_backend() -> str | None:
    """Set ``MUJOCO_GL`` for offscreen rendering unless the user has set it.

    MuJoCo reads ``MUJOCO_GL`` once, at its first import, so this must run before it: EGL
    (headless GPU or Mesa) is preferred, then OSMesa (software); with neither, rendering is left
    unavailable and the figures draw the robot from its geometry instead.

    Returns
    -------
    str or None
        The backend in force.
    """
    if "MUJOCO_GL" not in os.environ:
        for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
            if ctypes.util.find_library(library):
                os.environ["MUJOCO_GL"] = backend
                break
    return os.environ.get("MUJOCO_GL")


def import_mujoco() -> Any:
    """Import ``mujoco`` after :func:`choose_gl_backend`.

    Returns
    -------
    module
        ``mujoco``.

    Raises
    ------
    rewardlfd.util.extras.MissingExtra
        MuJoCo is not installed (the ``fullbody`` extra).
    """
    choose_gl_backend()
    return require("mujoco", "fullbody", "the full-body simulation (MuJoCo)")
