"""dm_control, imported in one place so that missing headless OpenGL gives one clear message."""

from __future__ import annotations

GL_HELP = (
    "mjnav renders headless through EGL (MUJOCO_GL=egl) and could not create an OpenGL context. "
    "On Debian/Ubuntu install the Mesa EGL driver: `apt-get install libegl1 libgl1-mesa-dri` "
    "(plus libglvnd0); on other systems install an EGL-capable OpenGL driver, or set MUJOCO_GL "
    "to another backend (glfw with a display, osmesa)."
)

try:
    from dm_control import _render, mjcf
    from dm_control.mujoco import engine, wrapper
except ImportError as err:  # dm_control picks its GL backend at import time
    if "EGL" in str(err) or "GL" in str(err):
        raise ImportError(f"{GL_HELP} (cause: {err})") from err
    raise

__all__ = ["GL_HELP", "_render", "engine", "mjcf", "wrapper"]
