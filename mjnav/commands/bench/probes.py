"""The instruments of ``mjnav bench``: timed env passes, the raw renderer and the step profile."""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjnav.commands.bench.spec import N_ACTIONS, BenchSpec


def env_kwargs(
    spec: BenchSpec,
    observations: tuple[str, ...],
    *,
    cache: int = 0,
    optimal: bool = False,
    size: int | None = None,
) -> dict[str, Any]:
    """The ``gymnasium.make`` keywords of an env measured under `spec` (`size` overrides its)."""
    return {
        "scenes": spec.scene,
        "observations": observations,
        "render_size": spec.size if size is None else size,
        "compute_optimal_length": optimal,
        "obs_cache_size": cache,
    }


def _pose_key(env: Any, info: dict[str, Any]) -> tuple:
    """The observation cache's key for the current pose (the env's own: scene and lattice key)."""
    return (info["scene"], env.unwrapped.lattice_pose.key())


@dataclass
class Run:
    """One pass of the action sequence: time spent in ``step`` and what it visited."""

    seconds: float
    cpu_seconds: float | None  # process CPU (all threads, llvmpipe's too) in step, when asked
    poses: list[tuple[float, float, float, float]]
    visits: list[tuple[bool, tuple]]  # (is a step, cache key) for every observation, in order


def _no_clock() -> float:
    return 0.0


def run_env(env: Any, actions: Sequence[int], seed: int, *, cpu: bool = False) -> Run:
    """Reset with `seed`, replay `actions` (resetting at episode ends), time the steps only.

    With `cpu`, also sums the process CPU time spent in the steps (costs ~1 us per step).
    """
    _, info = env.reset(seed=seed)
    visits = [(False, _pose_key(env, info))]
    poses = []
    seconds = cpu_seconds = 0.0
    clock = time.perf_counter
    cpu_clock = time.process_time if cpu else _no_clock
    for a in actions:
        c0 = cpu_clock()
        t0 = clock()
        _, _, terminated, truncated, info = env.step(a)
        seconds += clock() - t0
        cpu_seconds += cpu_clock() - c0
        poses.append(tuple(info["pose"]))
        visits.append((True, _pose_key(env, info)))
        if terminated or truncated:
            _, info = env.reset()
            visits.append((False, _pose_key(env, info)))
    return Run(seconds, cpu_seconds if cpu else None, poses, visits)


def run_loop(env: Any, steps: int, seed: int) -> dict[str, Any]:
    """The loop a user writes, all of it timed: seeded random actions, reset at episode ends.

    Actions come from ``numpy.random.default_rng(seed)`` over the five that do not end the
    episode (as everywhere in the bench), so episodes run to their step limit and then
    ``env.reset()`` draws the next scene and start. Returns the steps/s over the whole loop
    (steps, resets and the action draws) and where its time went.
    """
    clock = time.perf_counter
    rng = np.random.default_rng(seed)
    step_s = 0.0
    same: list[float] = []  # reset times, next episode in the same scene
    other: list[float] = []  # reset times, next episode in another scene
    t_start = clock()
    _, info = env.reset(seed=seed)
    first_reset_s = clock() - t_start
    scene, visited = info["scene"], {info["scene"]}
    for _ in range(steps):
        a = int(rng.integers(N_ACTIONS))
        t0 = clock()
        _, _, terminated, truncated, info = env.step(a)
        step_s += clock() - t0
        if terminated or truncated:
            t0 = clock()
            _, info = env.reset()
            (same if info["scene"] == scene else other).append(clock() - t0)
            scene = info["scene"]
            visited.add(scene)
    seconds = clock() - t_start
    resets = len(same) + len(other)
    reset_s = first_reset_s + sum(same) + sum(other)
    return {
        "sps": steps / seconds,
        "seconds": seconds,
        "steps": steps,
        "episodes": resets + 1,
        "mean_episode_steps": steps / (resets + 1),
        "resets_to_another_scene": len(other),
        "scenes_visited": len(visited),
        "step_s": step_s,
        "reset_s": reset_s,
        "other_s": seconds - step_s - reset_s,  # action draws, the loop itself
        "step_ms": 1e3 * step_s / steps,
        "reset_ms_per_step": 1e3 * reset_s / steps,
        "reset_same_scene_ms": 1e3 * statistics.median(same) if same else None,
        "reset_another_scene_ms": 1e3 * statistics.median(other) if other else None,
    }


def count_hits(visits: Sequence[tuple[bool, tuple]], seen: set) -> tuple[int, int]:
    """(hits, misses) among the steps of `visits` for an LRU that never evicts, updating `seen`."""
    hits = misses = 0
    for is_step, key in visits:
        if is_step:
            if key in seen:
                hits += 1
            else:
                misses += 1
        seen.add(key)
    return hits, misses


class RawRenderer:
    """``mujoco.Renderer`` on the env's compiled MjModel, posing the ego camera like the sim.

    The camera is the model's fixed ``ego`` camera; its world pose is written into a private
    ``MjData``'s ``cam_xpos``/``cam_xmat`` (what ``Simulator.set_pose`` does), which is all
    ``mjv_updateScene`` reads for a fixed camera. The geom groups are the ego camera's.
    """

    def __init__(self, model: Any, camera_id: int, size: int):
        import mujoco

        from mjnav.scenes import GROUP_CEILING, GROUP_OBJECTS, GROUP_STRUCTURE

        self._mujoco = mujoco
        self.data = mujoco.MjData(model)
        mujoco.mj_forward(model, self.data)  # lights and static geoms in world coordinates
        self.camera_id = camera_id
        self.renderer = mujoco.Renderer(model, size, size)
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 0
        for g in (GROUP_OBJECTS, GROUP_STRUCTURE, GROUP_CEILING):
            self.option.geomgroup[g] = 1

    def set_pose(self, pose: Sequence[float]) -> None:
        """Pose the ego camera at floor pose (x, y, yaw, pitch), as ``Simulator.set_pose`` does."""
        from mjnav.geometry import camera_xmat
        from mjnav.rules import EYE_HEIGHT

        x, y, yaw, pitch = pose
        self.data.cam_xpos[self.camera_id] = (x, y, EYE_HEIGHT)
        self.data.cam_xmat[self.camera_id] = camera_xmat(yaw, pitch)

    def render(self, pose: Sequence[float]) -> np.ndarray:
        self.set_pose(pose)
        self.renderer.update_scene(self.data, camera=self.camera_id, scene_option=self.option)
        return self.renderer.render()

    def fps(self, poses: Sequence[Sequence[float]], *, segmentation: bool = False) -> float:
        """Frames per second over `poses` (pose writes, scene update, render and read-back)."""
        if segmentation:
            self.renderer.enable_segmentation_rendering()
        try:
            t0 = time.perf_counter()
            for pose in poses:
                self.render(pose)
            return len(poses) / (time.perf_counter() - t0)
        finally:
            self.renderer.disable_segmentation_rendering()

    def gl_renderer(self) -> str | None:
        """The OpenGL renderer string (e.g. llvmpipe), read in this renderer's context."""
        try:
            from OpenGL import GL

            self.renderer.render()  # makes the context current
            return GL.glGetString(GL.GL_RENDERER).decode()
        except Exception:
            return None

    def close(self) -> None:
        self.renderer.close()


# ----------------------------------------------------------------------------- profile


def _profile_rows(stats: Any, seconds: float, steps: int) -> list[dict[str, Any]]:
    """Group cProfile's cumulative times into the parts of an env step, in ms per step."""

    def cum(func: str, path_end: str | None = None) -> float:
        total = 0.0
        for (path, _, name), (_, _, _, ct, _) in stats.stats.items():
            if name == func and (path_end is None or path.replace("\\", "/").endswith(path_end)):
                total += ct
        return total

    def builtin(fragment: str) -> float:
        return sum(
            ct
            for (path, _, name), (*_, ct, _) in stats.stats.items()
            if path == "~" and fragment in name
        )

    step = cum("step", "mjnav/env.py")
    observe = cum("_observe", "mjnav/env.py")
    info = cum("_info", "mjnav/env.py")
    camera = cum("render", "dm_control/mujoco/engine.py")
    sim_render = cum("render", "mjnav/sim.py")
    update, draw, read = (builtin(f) for f in ("mjv_updateScene", "mjr_render", "mjr_readPixels"))
    gl = update + draw + read
    around_gl = sim_render - max(camera, gl)
    dets = cum("detections", "mjnav/observations.py")
    dts = cum("distance_to_success", "mjnav/navigation.py")
    rays = cum("visible_instances", "mjnav/sim.py")
    multiray = builtin("mj_multiRay")
    copies = builtin("'copy' of 'numpy.ndarray'")
    rows = [
        ("env step, all of it (profiled)", seconds),
        ("  gymnasium wrappers around step", seconds - step),
        ("  action, collision check, reward", step - observe - info),
        ("  observation (_observe)", observe),
        ("    render: mjv_updateScene", update),
        ("    render: mjr_render", draw),
        ("    render: mjr_readPixels (waits for the rasteriser)", read),
        # Zero where sim.render draws without dm_control's Camera.render.
        ("    render: dm_control Camera.render around GL (flip, seg decode)", max(camera - gl, 0)),
        ("    render: mjnav sim.render around GL (copy, decode, instance map)", around_gl),
        ("    detections from segmentation", dets),
        ("  info (_info)", info),
        ("    distance_to_success (incl. visibility)", dts),
        ("visibility ray casts (visible_instances, all callers)", rays),
        ("  of which mj_multiRay", multiray),
        ("ndarray.copy (all callers)", copies),
    ]
    return [
        {
            "part": name,
            "ms_per_step": round(1e3 * t / steps, 4),
            "percent": round(100 * t / seconds, 1) if seconds else None,
        }
        for name, t in rows
    ]


def profile_env(env: Any, actions: Sequence[int], seed: int) -> dict[str, Any]:
    """cProfile the steps (not the resets) of `env` replaying `actions`."""
    import cProfile
    import pstats

    env.reset(seed=seed)
    profiler = cProfile.Profile()
    seconds = 0.0
    for a in actions:
        t0 = time.perf_counter()
        profiler.enable()
        _, _, terminated, truncated, _ = env.step(a)
        profiler.disable()
        seconds += time.perf_counter() - t0
        if terminated or truncated:
            env.reset()
    stats = pstats.Stats(profiler)
    passes = sum(v[1] for k, v in stats.stats.items() if k[0] == "~" and "mjr_render" in k[2])
    return {
        "steps": len(actions),
        "render_passes_per_step": passes / len(actions),
        "observations": list(env.unwrapped.config.observations),
        "rows": _profile_rows(stats, seconds, len(actions)),
    }
