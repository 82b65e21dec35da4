"""The MuJoCo physics backend: the model's servos driven by the controller (:mod:`.backend`), the
compiled control period (:mod:`.kernel`) and the offscreen video (:mod:`.video`).

This package is the only one that imports ``mujoco``. Before any of its modules loads it, it picks
a headless OpenGL back end if ``MUJOCO_GL`` is unset (Linux): ``egl`` when ``libEGL`` is found,
else ``osmesa`` when ``libOSMesa`` is, else rendering is disabled (physics still runs; a video then
fails with a message saying what to install).
"""

import ctypes.util
import os
import platform

if platform.system() == "Linux" and "MUJOCO_GL" not in os.environ:
    if ctypes.util.find_library("EGL"):
        os.environ["MUJOCO_GL"] = "egl"
    elif ctypes.util.find_library("OSMesa"):
        os.environ["MUJOCO_GL"] = "osmesa"
    else:
        os.environ["MUJOCO_GL"] = "disable"
