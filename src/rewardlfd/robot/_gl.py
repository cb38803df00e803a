"""Importing MuJoCo with an offscreen OpenGL backend chosen from what the machine offers."""

from __future__ import annotations

import ctypes.util
import os
from typing import Any

__all__ = ["import_mujoco"]


def import_mujoco() -> Any:
    """Import ``mujoco``, first choosing ``MUJOCO_GL`` when the user has not.

    MuJoCo reads ``MUJOCO_GL`` once, at its first import: EGL (headless GPU or Mesa) is
    preferred, then OSMesa (software); with neither, rendering is left unavailable and the
    figures draw the robot from its geometry instead.

    Returns
    -------
    module
        ``mujoco``.
    """
    if "MUJOCO_GL" not in os.environ:
        for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
            if ctypes.util.find_library(library):
                os.environ["MUJOCO_GL"] = backend
                break
    import mujoco

    return mujoco
