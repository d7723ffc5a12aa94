"""What every simulator of a process shares: the one OpenGL context, the compiled models, and
the dm_control cameras made on that context (with a clear error where GL cannot work)."""

from __future__ import annotations

import copy
import os
from typing import Any

import mujoco
import numpy as np

from mjnav import _model_cache
from mjnav._cache import LRU
from mjnav._dm import GL_HELP, _render, engine, mjcf, wrapper
from mjnav.scenes import Scene


class RenderingUnavailableError(RuntimeError):
    """No OpenGL context could be made for offscreen rendering."""


_FORK_HELP = (
    "this process was forked from a parent that had already rendered with OpenGL; EGL contexts "
    "do not survive fork() (the child would hang). Start workers with 'spawn' or 'forkserver', "
    "e.g. gymnasium.make_vec(..., vectorization_mode='async', "
    "vector_kwargs={'context': 'forkserver'}), or create the vector env before rendering."
)
#: Process that made this module's first GL context (inherited by fork(), so a child can tell).
_GL_PID: int | None = None
#: The process's one OpenGL context, shared by every simulator. A new EGL context costs about
#: 200 ms on llvmpipe at its first frame (its shaders are compiled again); with one context a
#: scene's first frame costs only its ``MjrContext`` (about 20 ms).
_SHARED_GL: _render.Renderer | None = None
#: Compiled models per scene recipe (``Scene.key``), so that a scene met again in this process
#: skips composing and compiling its MJCF (about 200 ms); about 0.1 MB each.
_MODELS: LRU[tuple, mujoco.MjModel] = LRU(256)


def _compile(scene: Scene) -> mujoco.MjModel:
    """The scene's compiled model. Its dm_control MJCF tree (about 8 MB) is let go afterwards:
    a kept scene needs only the model, and ``Scene.mjcf`` composes it again if asked."""
    physics = mjcf.Physics.from_mjcf_model(scene.mjcf)
    model = copy.copy(physics.model.ptr)
    physics.free()
    scene.__dict__.pop("mjcf", None)
    return model


def _load_or_compile(scene: Scene) -> mujoco.MjModel:
    """The model from the disk cache (``mjnav._model_cache``), else compiled and stored."""
    model = _model_cache.load(scene.key)
    if model is None:
        model = _compile(scene)
        _model_cache.store(scene.key, model)
    return model


def compiled_physics(scene: Scene) -> engine.Physics:
    """A fresh Physics of `scene`, compiled once per recipe (and machine), then copied."""
    model = _MODELS.get_or_make(scene.key, lambda: _load_or_compile(scene))
    return engine.Physics.from_model(wrapper.MjModel(copy.copy(model)))


def _contexts_for(physics: engine.Physics) -> engine.Contexts:
    """dm_control's rendering contexts for `physics`, on the process's shared GL context.

    dm_control would make a new GL context per Physics. If the shared one has become unusable
    (e.g. a ``mujoco.Renderer`` elsewhere in the process terminated the EGL display when it
    closed), a new shared context is made once and the scene tried again.
    """
    global _SHARED_GL

    def make() -> engine.Contexts:
        gl = _shared_gl()
        really_current(gl)  # the scene's buffers and textures must be made on the shared one
        return engine.Contexts(gl=gl, mujoco=wrapper.MjrContext(physics.model, gl))

    try:
        return make()
    except Exception:
        _SHARED_GL = None  # left to dm_control's own clean-up at exit
        return make()


def really_current(gl: _render.Renderer) -> None:
    """Make `gl` current on its thread for real, from outside a draw (see ``_make_current``)."""
    with gl.make_current() as ctx:
        ctx.call(make_current, gl)


def make_current(gl: _render.Renderer) -> None:
    """Make `gl` current on this thread for real. dm_control skips ``eglMakeCurrent`` when it
    believes its context is already current, but another GL user in the process (a
    ``mujoco.Renderer``, a viewer) may have made its own current since; drawing would then go to
    that context's framebuffers. Re-making the current context current is cheap."""
    gl._platform_make_current()


def _shared_gl() -> _render.Renderer:
    """The process's shared GL context (made on first use; dm_control frees it at exit)."""
    global _SHARED_GL
    if _SHARED_GL is None or _SHARED_GL.terminated:
        _SHARED_GL = _render.Renderer(max_width=64, max_height=64)  # renders go to FBOs
        _SHARED_GL.increment_refcount()  # held by this module: closing a scene never frees it
    return _SHARED_GL


def new_camera(physics: engine.Physics, size: int, camera_id: int) -> engine.Camera:
    """A dm_control camera of ``physics`` on the shared GL context (made on first use).

    Raises:
        RenderingUnavailableError: no GL context (with how to get one), or a process forked
            from one that had rendered already.
    """
    global _GL_PID
    if _GL_PID is not None and os.getpid() != _GL_PID:
        raise RenderingUnavailableError(_FORK_HELP)
    try:
        if physics._contexts is None:
            physics._contexts = _contexts_for(physics)
        cam = engine.Camera(physics, size, size, camera_id=camera_id)
    except Exception as err:  # dm_control raises several types when EGL is missing
        raise RenderingUnavailableError(f"{GL_HELP} (cause: {err!r})") from err
    _GL_PID = os.getpid()
    return cam


def segid_table(scn: Any, drawn: np.ndarray, geom_instance: np.ndarray) -> np.ndarray:
    """Table from a segmentation colour (segid + 1; 0 is background) to a target-instance id.

    ``mjv_updateScene`` lists the drawn model geoms first, in model order (segid = index),
    then any decoration; ``drawn`` holds those geom ids. The first and last entries are checked
    against the scene ``scn`` (an ``mjvScene``), and the scene read geom by geom if they ever
    disagree. ``geom_instance`` maps a geom id to its instance (-1: none).
    """
    n = len(drawn)
    table = np.full(scn.ngeom + 1, -1, dtype=np.int32)
    geoms = scn.geoms
    if n == 0:
        return table
    if n <= scn.ngeom and geoms[0].objid == drawn[0] and geoms[n - 1].objid == drawn[-1]:
        table[1 : n + 1] = geom_instance[drawn]
        return table
    geom = int(mujoco.mjtObj.mjOBJ_GEOM)  # pragma: no cover - the order above always holds
    for g in geoms[: scn.ngeom]:
        if g.segid != -1 and g.objtype == geom:
            table[g.segid + 1] = geom_instance[g.objid]
    return table
