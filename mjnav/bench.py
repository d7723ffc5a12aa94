"""``mjnav bench``: env speed against raw MuJoCo rendering, its cache, vector envs and Miniworld."""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

ENV_ID = "mjnav/ObjectNav-v0"
#: Every env measurement replays seeded actions drawn uniformly from the five that do not end the
#: episode (MOVE_AHEAD, ROTATE_LEFT/RIGHT, LOOK_UP/DOWN), so episodes run to their step limit.
N_ACTIONS = 5
#: Times the cached env replays the action sequence after its first (cold) pass.
CACHE_WARM_PASSES = 10
#: Untimed warm-up steps before each group of measurements, from a start no timed repeat uses.
WARMUP_STEPS, WARMUP_SEED_OFFSET = 30, 10_000
#: Miniworld peers: JSON key -> Gymnasium id.
MINIWORLD_ENVS = {
    "miniworld_oneroom_sps": "MiniWorld-OneRoom-v0",
    "miniworld_maze_sps": "MiniWorld-Maze-v0",
}
#: The targets of issue 7: (key, description, comparison, threshold).
TARGETS: tuple[tuple[str, str, str, float], ...] = (
    ("env_over_miniworld_oneroom", "env rgb / Miniworld-OneRoom steps/s", ">=", 1.0),
    ("env_over_miniworld_maze", "env rgb / Miniworld-Maze steps/s", ">=", 1.5),
    ("step_time_over_raw", "env rgb step time / raw render time", "<=", 1.25),
    ("vec2_over_env", "vector env x2 / one env steps/s", ">=", 1.7),
    ("cached_sps", "cached steps/s", ">=", 10_000.0),
    ("rss_mb", "peak RSS per env (MB)", "<", 400.0),
)


@dataclass(frozen=True, kw_only=True)
class BenchSpec:
    """What to measure; one spec is shared by the parent and all its worker processes."""

    size: int = 224
    """Side of the square image, for mjnav and Miniworld alike."""
    steps: int = 300
    """Steps per measurement and repeat."""
    repeats: int = 5
    """Repeats per measurement; every figure is the median over them."""
    scene: str = "kitchen_01"
    """The mjnav scene to measure."""
    seed: int = 0
    """Seed of the action sequence; repeat r resets with ``seed + r``."""
    miniworld: bool = True
    """Measure Miniworld when it is installed."""
    profile: bool = True
    """Profile the env step (cProfile) and report the breakdown."""

    def __post_init__(self) -> None:
        if self.size < 16 or self.steps < 1 or self.repeats < 1:
            raise ValueError(
                f"need size >= 16, steps >= 1 and repeats >= 1, got size={self.size}, "
                f"steps={self.steps}, repeats={self.repeats}"
            )


def action_sequence(steps: int, seed: int, n_actions: int = N_ACTIONS) -> list[int]:
    """The fixed, seeded action sequence replayed by every measurement."""
    rng = np.random.default_rng(seed)
    return [int(a) for a in rng.integers(0, n_actions, steps)]


def _median(values: Sequence[float]) -> float | None:
    return float(statistics.median(values)) if values else None


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


# ----------------------------------------------------------------------------- machine load


class _LoadMeter:
    """Busy CPU cores (from /proc/stat) and this process tree's own CPU time over a phase."""

    def __init__(self) -> None:
        self._t0 = time.perf_counter()
        self._busy0 = self._busy_seconds()
        self._own0 = self._own_seconds()

    @staticmethod
    def _busy_seconds() -> float | None:
        try:
            fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
        except OSError:
            return None
        ticks = [int(v) for v in fields[:8]]
        idle = ticks[3] + ticks[4]  # idle + iowait
        return (sum(ticks) - idle) / os.sysconf("SC_CLK_TCK")

    @staticmethod
    def _own_seconds() -> float:
        me = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime

    def result(self, extra_cpu_s: float = 0.0) -> dict[str, float | None]:
        """Averages over the phase, in cores; `extra_cpu_s` is CPU of ours not in our rusage."""
        wall = time.perf_counter() - self._t0
        own = (self._own_seconds() - self._own0 + extra_cpu_s) / wall
        busy1 = self._busy_seconds()
        busy = None if busy1 is None or self._busy0 is None else (busy1 - self._busy0) / wall
        return {
            "wall_s": round(wall, 2),
            "busy_cores": None if busy is None else round(busy, 2),
            "bench_cores": round(own, 2),
            "other_cores": None if busy is None else round(max(busy - own, 0.0), 2),
        }


# ----------------------------------------------------------------------------- env helpers


def _env_kwargs(
    spec: BenchSpec, observations: tuple[str, ...], *, cache: int = 0, optimal: bool = False
) -> dict[str, Any]:
    from mjnav.config import ObjectNavConfig

    kwargs: dict[str, Any] = {
        "scenes": spec.scene,
        "observations": observations,
        "render_size": spec.size,
        "compute_optimal_length": optimal,
    }
    if "obs_cache_size" in ObjectNavConfig.__dataclass_fields__:
        kwargs["obs_cache_size"] = cache
    return kwargs


def _pose_key(env: Any, info: dict[str, Any]) -> tuple:
    """The observation cache's key for the current pose (the exact lattice key when available)."""
    lp = getattr(env.unwrapped, "lattice_pose", None)
    key = lp.key() if lp is not None and hasattr(lp, "key") else tuple(info["pose"])
    return (info["scene"], key)


@dataclass
class _Run:
    """One pass of the action sequence: time spent in ``step`` and what it visited."""

    seconds: float
    cpu_seconds: float | None  # process CPU (all threads, llvmpipe's too) in step, when asked
    poses: list[tuple[float, float, float, float]]
    visits: list[tuple[bool, tuple]]  # (is a step, cache key) for every observation, in order


def _no_clock() -> float:
    return 0.0


def _run_env(env: Any, actions: Sequence[int], seed: int, *, cpu: bool = False) -> _Run:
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
    return _Run(seconds, cpu_seconds if cpu else None, poses, visits)


def _count_hits(visits: Sequence[tuple[bool, tuple]], seen: set) -> tuple[int, int]:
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


class _RawRenderer:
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
        from mjnav.layout import EYE_HEIGHT
        from mjnav.sim import camera_frame

        x, y, yaw, pitch = pose
        fwd, right, up = camera_frame(yaw, pitch)
        self.data.cam_xpos[self.camera_id] = (x, y, EYE_HEIGHT)
        self.data.cam_xmat[self.camera_id] = np.stack([right, up, -fwd], axis=1).ravel()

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
    dets = cum("detections", "mjnav/env.py")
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
        ("    render: dm_control Camera.render around GL (flip, seg decode)", camera - gl),
        ("    render: mjnav sim.render around Camera (copy, instance map)", sim_render - camera),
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


def _profile_env(env: Any, actions: Sequence[int], seed: int) -> dict[str, Any]:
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


# ----------------------------------------------------------------------------- workers


def _worker_main(spec: BenchSpec) -> dict[str, Any]:
    """Raw renderer, env rgb, env rgb+detections and the cached env, repeats interleaved."""
    import gymnasium as gym
    import mujoco

    import mjnav  # noqa: F401  (registers the env id)
    from mjnav.scenes import EGO_CAMERA
    from mjnav.sim import Pose

    actions = action_sequence(spec.steps, spec.seed)
    rgb, dets = ("rgb", "target"), ("rgb", "target", "detections")
    cache_size = max(10_000, 4 * spec.steps)
    envs = {
        "rgb": gym.make(ENV_ID, **_env_kwargs(spec, rgb)),
        "detections": gym.make(ENV_ID, **_env_kwargs(spec, dets)),
        "cached": gym.make(ENV_ID, **_env_kwargs(spec, rgb, cache=cache_size)),
    }
    cache_supported = "obs_cache_size" in envs["cached"].unwrapped.config.__dataclass_fields__
    for env in envs.values():  # compiles the scene and makes the GL context: not timed
        env.reset(seed=spec.seed + WARMUP_SEED_OFFSET)
    sim = envs["rgb"].unwrapped.world.sim
    ego = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_CAMERA, EGO_CAMERA)
    raw = _RawRenderer(sim.model, ego, spec.size)
    samples: dict[str, list[float]] = {
        k: []
        for k in (
            "raw_fps",
            "raw_seg_fps",
            "env_rgb_sps",
            "env_rgb_cpu_ms",
            "env_detections_sps",
            "cached_cold_sps",
            "cached_sps",
        )
    }
    # The cache's contents are simulated alongside (an LRU this large never evicts); the
    # warm-up below starts from the pose the reset above put in the cache.
    seen: set = set()
    # Warm-up (untimed, from another start): first frames of each GL context, lazy imports.
    warmup = actions[:WARMUP_STEPS]
    for name, env in envs.items():
        run = _run_env(env, warmup, spec.seed + WARMUP_SEED_OFFSET)
        if name == "rgb":
            raw.fps(run.poses)
            raw.fps(run.poses, segmentation=True)
        elif name == "cached":
            _count_hits(run.visits, seen)
    cache_passes: list[dict[str, Any]] = []
    raw_matches_env = None
    for r in range(spec.repeats):
        seed = spec.seed + r
        run = _run_env(envs["rgb"], actions, seed, cpu=True)
        samples["env_rgb_sps"].append(len(actions) / run.seconds)
        samples["env_rgb_cpu_ms"].append(1e3 * run.cpu_seconds / len(actions))
        samples["raw_fps"].append(raw.fps(run.poses))
        samples["raw_seg_fps"].append(raw.fps(run.poses, segmentation=True))
        if raw_matches_env is None:  # same scene, same pose: the very same pixels?
            sim.set_pose(Pose(*run.poses[-1]))
            raw_matches_env = bool(np.array_equal(sim.render()["rgb"], raw.render(run.poses[-1])))
        run = _run_env(envs["detections"], actions, seed)
        samples["env_detections_sps"].append(len(actions) / run.seconds)
        if cache_supported:
            cold = _run_env(envs["cached"], actions, seed)
            hits, misses = _count_hits(cold.visits, seen)
            samples["cached_cold_sps"].append(len(actions) / cold.seconds)
            warm_seconds, warm_hits, warm_misses = 0.0, 0, 0
            for _ in range(CACHE_WARM_PASSES):
                warm = _run_env(envs["cached"], actions, seed)
                h, m = _count_hits(warm.visits, seen)
                warm_seconds += warm.seconds
                warm_hits, warm_misses = warm_hits + h, warm_misses + m
            samples["cached_sps"].append(CACHE_WARM_PASSES * len(actions) / warm_seconds)
            cache_passes.append(
                {
                    "seed": seed,
                    "first_pass_hits": hits,
                    "first_pass_misses": misses,
                    "warm_pass_hits": warm_hits,
                    "warm_pass_misses": warm_misses,
                }
            )
    out: dict[str, Any] = {k: _median(v) for k, v in samples.items()}
    out["samples"] = {k: [round(x, 2) for x in v] for k, v in samples.items()}
    out["raw_matches_env"] = raw_matches_env
    out["gl_renderer"] = raw.gl_renderer()
    out["obs_cache_supported"] = cache_supported
    out["cache"] = (
        {
            "obs_cache_size": cache_size,
            "warm_passes": CACHE_WARM_PASSES,
            "unique_poses": len(seen),
            "passes": cache_passes,
        }
        if cache_supported
        else None
    )
    if spec.profile:  # from a start no timed repeat used, so the visibility memo is cold too
        out["profile"] = {
            name: _profile_env(envs[name], actions, spec.seed + spec.repeats)
            for name in ("rgb", "detections")
        }
    raw.close()
    for env in envs.values():
        env.close()
    out.update(_reset_times(spec))
    return out


def _reset_times(spec: BenchSpec) -> dict[str, float | None]:
    """Reset times of fresh envs, without and with ``compute_optimal_length``."""
    import gymnasium as gym

    out: dict[str, float | None] = {}
    n = max(3, 2 * spec.repeats)
    for optimal, suffix in ((False, ""), (True, "_optimal")):
        env = gym.make(ENV_ID, **_env_kwargs(spec, ("rgb", "target"), optimal=optimal))
        t0 = time.perf_counter()
        env.reset(seed=spec.seed)
        out[f"first_reset{suffix}_ms"] = 1e3 * (time.perf_counter() - t0)
        times = []
        for i in range(n):
            t0 = time.perf_counter()
            env.reset(seed=spec.seed + 1000 + i)
            times.append(1e3 * (time.perf_counter() - t0))
        out[f"reset{suffix}_ms"] = _median(times)
        out[f"reset{suffix}_max_ms"] = max(times)
        env.close()
    return out


def _run_vec(vec: Any, actions: Sequence[int], seed: int) -> float:
    """Total steps/s of a vector env, leaving out the calls in which a sub-env auto-resets."""
    n = vec.num_envs
    vec.reset(seed=seed)
    ended = np.zeros(n, dtype=bool)
    seconds, steps = 0.0, 0
    for a in actions:
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = vec.step(np.full(n, a))
        dt = time.perf_counter() - t0
        if not ended.any():  # next-step autoreset: this call reset a sub-env instead of stepping
            seconds += dt
            steps += n
        ended = np.asarray(terminated) | np.asarray(truncated)
    return steps / seconds


def _cpu_seconds(pids: Sequence[int]) -> float:
    """User + system CPU seconds used so far by processes `pids` (Linux; 0 elsewhere)."""
    total = 0.0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return total


def _worker_vec(spec: BenchSpec) -> dict[str, Any]:
    """``make_vec`` async with 2 workers and with 1, repeats interleaved."""
    import gymnasium as gym

    import mjnav  # noqa: F401

    actions = action_sequence(spec.steps, spec.seed)
    kwargs = _env_kwargs(spec, ("rgb", "target"))
    vecs = {
        n: gym.make_vec(
            ENV_ID,
            num_envs=n,
            vectorization_mode="async",
            # forkserver: safe whatever the parent rendered (EGL contexts do not survive fork).
            vector_kwargs={"context": "forkserver"},
            **kwargs,
        )
        for n in (2, 1)
    }
    samples: dict[int, list[float]] = {2: [], 1: []}
    # The workers are children of the forkserver, not of this process: count their CPU here.
    pids = [p.pid for vec in vecs.values() for p in getattr(vec, "processes", [])]
    try:
        for vec in vecs.values():  # workers compile their scenes and warm up: not timed
            _run_vec(vec, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
        for r in range(spec.repeats):
            for n, vec in vecs.items():
                samples[n].append(_run_vec(vec, actions, spec.seed + r))
        worker_cpu = _cpu_seconds(pids)  # over their whole lives, start-up included
    finally:
        for vec in vecs.values():
            vec.close()
    return {
        "worker_cpu_s": worker_cpu,
        "vec2_sps": _median(samples[2]),
        "vec1_sps": _median(samples[1]),
        "samples": {"vec2_sps": samples[2], "vec1_sps": samples[1]},
    }


def _max_rss_mb() -> float:
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / (1024 * 1024) if sys.platform == "darwin" else kb / 1024


def _worker_rss(spec: BenchSpec) -> dict[str, Any]:
    """Peak RSS of a fresh process that builds one env and steps it, and of its imports alone."""
    import dm_control.mujoco  # noqa: F401
    import gymnasium as gym
    import mujoco  # noqa: F401

    import mjnav.env
    import mjnav.sim  # noqa: F401

    base = _max_rss_mb()
    env = gym.make(ENV_ID, **_env_kwargs(spec, ("rgb", "target")))
    _run_env(env, action_sequence(spec.steps, spec.seed), spec.seed)
    peak = _max_rss_mb()
    env.close()
    return {"rss_mb": peak, "rss_import_mb": base, "rss_env_mb": peak - base}


def _worker_miniworld(spec: BenchSpec) -> dict[str, Any]:
    """Miniworld's OneRoom and Maze at the same resolution, headless through pyglet's EGL."""
    import pyglet

    # Headless EGL (pyglet >= 1.4); must be set before miniworld imports pyglet.gl.
    pyglet.options["headless"] = True
    import gymnasium as gym
    import miniworld

    out: dict[str, Any] = {
        "miniworld_version": getattr(miniworld, "__version__", None),
        "pyglet_version": pyglet.version,
        "miniworld_headless": 'pyglet.options["headless"] = True',
        "samples": {},
    }
    for key, env_id in MINIWORLD_ENVS.items():
        env = gym.make(env_id, obs_width=spec.size, obs_height=spec.size)
        actions = action_sequence(spec.steps, spec.seed, int(env.action_space.n))
        _run_miniworld(env, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
        rates = []
        for r in range(spec.repeats):
            rates.append(len(actions) / _run_miniworld(env, actions, spec.seed + r))
        if key == "miniworld_oneroom_sps":
            out["miniworld_oneroom_rss_mb"] = _max_rss_mb()
        env.close()
        out[key] = _median(rates)
        out["samples"][key] = rates
    return out


def _run_miniworld(env: Any, actions: Sequence[int], seed: int) -> float:
    env.reset(seed=seed)
    seconds = 0.0
    for a in actions:
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(a)
        seconds += time.perf_counter() - t0
        if terminated or truncated:
            env.reset()
    return seconds


_WORKERS: dict[str, Callable[[BenchSpec], dict[str, Any]]] = {
    "main": _worker_main,
    "vec": _worker_vec,
    "rss": _worker_rss,
    "miniworld": _worker_miniworld,
}


def _run_worker(name: str, spec: BenchSpec, timeout: float) -> dict[str, Any]:
    """Run one worker in a fresh Python process (its own GL contexts and its own peak RSS)."""
    root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryDirectory(prefix="mjnav-bench-") as tmp:
        spec_path, out_path = Path(tmp, "spec.json"), Path(tmp, "out.json")
        spec_path.write_text(json.dumps(asdict(spec)))
        cmd = [sys.executable, "-m", "mjnav.bench", "--worker", name, "--spec", str(spec_path)]
        proc = subprocess.run(
            [*cmd, "--worker-out", str(out_path)],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
        if proc.returncode != 0 or not out_path.exists():
            tail = (proc.stderr or proc.stdout).strip()[-3000:]
            raise RuntimeError(f"bench worker {name!r} failed (exit {proc.returncode}):\n{tail}")
        return json.loads(out_path.read_text())


# ----------------------------------------------------------------------------- the report


def run_bench(spec: BenchSpec, *, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run every measurement (each group in its own process) and return the JSON report."""
    import mujoco

    import mjnav

    timeout = 300 + 0.5 * spec.steps * spec.repeats
    report: dict[str, Any] = {
        **asdict(spec),
        "cpu_count": os.cpu_count(),
        "load_avg_start": [round(x, 2) for x in os.getloadavg()],
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "versions": {"mjnav": mjnav.__version__, "mujoco": mujoco.__version__},
        "phases": {},
        "samples": {},
    }
    groups = ["main", "vec", "rss"]
    mw_installed = importlib.util.find_spec("miniworld") is not None
    if spec.miniworld and mw_installed:
        groups.append("miniworld")
    for name in groups:
        log(f"  measuring: {name} ...")
        meter = _LoadMeter()
        try:
            part = _run_worker(name, spec, timeout)
        except (RuntimeError, subprocess.TimeoutExpired) as err:
            if name != "miniworld":
                raise
            part = {"miniworld_error": str(err)[-1000:]}
        report["phases"][name] = meter.result(extra_cpu_s=part.pop("worker_cpu_s", 0.0))
        samples = part.pop("samples", {})
        report["samples"].update({k: [round(x, 2) for x in v] for k, v in samples.items()})
        report.update(part)
    for key in MINIWORLD_ENVS:
        report.setdefault(key, None)
    if not mw_installed:
        report["miniworld_error"] = "not installed (pip install 'mjnav[bench]')"
    elif not spec.miniworld:
        report["miniworld_error"] = "skipped (--no-miniworld)"
    report["load_avg_end"] = [round(x, 2) for x in os.getloadavg()]
    env_sps = report["env_rgb_sps"]
    report["env_over_raw"] = _ratio(env_sps, report["raw_fps"])
    report["step_time_over_raw"] = _ratio(report["raw_fps"], env_sps)
    report["detections_over_rgb"] = _ratio(report["env_detections_sps"], env_sps)
    report["vec2_over_env"] = _ratio(report["vec2_sps"], env_sps)
    report["vec2_over_vec1"] = _ratio(report["vec2_sps"], report["vec1_sps"])
    report["env_over_miniworld_oneroom"] = _ratio(env_sps, report["miniworld_oneroom_sps"])
    report["env_over_miniworld_maze"] = _ratio(env_sps, report["miniworld_maze_sps"])
    # What the CPU left free allows a vector env, ignoring its IPC: one env keeps `busy` cores
    # busy (llvmpipe threads included); n workers cannot use more than the free cores.
    cpu_ms, vec_phase = report.get("env_rgb_cpu_ms"), report["phases"].get("vec", {})
    if cpu_ms and env_sps and vec_phase.get("other_cores") is not None:
        busy = cpu_ms * env_sps / 1e3
        free = max((report["cpu_count"] or 1) - vec_phase["other_cores"], 0.0)
        report["env_rgb_cores_busy"] = busy
        report["free_cores_during_vec"] = free
        report["vec2_ceiling_over_env"] = min(2 * busy, free) / busy
    report["targets"] = {}
    for key, what, op, threshold in TARGETS:
        value = report.get(key)
        met = None
        if value is not None:
            met = {">=": value >= threshold, "<=": value <= threshold, "<": value < threshold}[op]
        report["targets"][key] = {"what": what, "value": value, "target": f"{op} {threshold:g}"}
        report["targets"][key]["met"] = met
    return report


def _fmt(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:,.{digits}f}"


def format_table(report: dict[str, Any]) -> str:
    """The report as a plain-text table (what ``mjnav bench`` prints)."""
    env = report["env_rgb_sps"]
    t = report["targets"]

    def mark(key: str) -> str:
        met = t[key]["met"]
        return "" if met is None else ("ok" if met else "MISS")

    def row(name: str, sps: float | None, ratio: str = "", target: str = "", flag: str = ""):
        ms = None if not sps else 1e3 / sps
        return f"{name:<34} {_fmt(sps):>10} {_fmt(ms, 3):>9}  {ratio:<22} {target:<14} {flag}"

    def x(a: float | None, what: str) -> str:
        return "" if a is None else f"{a:.2f} x {what}"

    phases = report["phases"]
    other = [p["other_cores"] for p in phases.values() if p.get("other_cores") is not None]
    lines = [
        f"mjnav bench: {report['scene']}, {report['size']}x{report['size']}, "
        f"{report['steps']} steps x {report['repeats']} repeats (median), "
        f"{report['cpu_count']} CPUs, GL: {report.get('gl_renderer') or '?'}",
        f"load average {report['load_avg_start']} -> {report['load_avg_end']}; other processes "
        f"busy on {_fmt(min(other), 2) if other else '?'}-{_fmt(max(other), 2) if other else '?'}"
        " cores while measuring",
        "",
        f"{'measurement':<34} {'per s':>10} {'ms':>9}  {'ratio':<22} {'target':<14}",
        row("raw mujoco.Renderer, rgb", report["raw_fps"]),
        row("raw mujoco.Renderer, segmentation", report["raw_seg_fps"]),
        row(
            "env rgb",
            env,
            x(report["step_time_over_raw"], "raw time"),
            "<= 1.25 x raw",
            mark("step_time_over_raw"),
        ),
        row(
            "env rgb + detections",
            report["env_detections_sps"],
            x(report["detections_over_rgb"], "rgb"),
        ),
        row(
            "env rgb, obs cache warm (hits)",
            report["cached_sps"],
            "",
            ">= 10,000/s",
            mark("cached_sps"),
        ),
        row("env rgb, obs cache first pass", report["cached_cold_sps"]),
        row(
            "make_vec async x2 (total)",
            report["vec2_sps"],
            x(report["vec2_over_env"], "env"),
            ">= 1.7 x env",
            mark("vec2_over_env"),
        ),
        row("make_vec async x1", report["vec1_sps"], x(_ratio(report["vec1_sps"], env), "env")),
        row(
            "  (x2 ceiling from free CPU)",
            None,
            x(report.get("vec2_ceiling_over_env"), "env"),
            f"{_fmt(report.get('free_cores_during_vec'), 2)} cores free",
        ),
        row(
            "Miniworld OneRoom",
            report["miniworld_oneroom_sps"],
            x(report["env_over_miniworld_oneroom"], "(env/mw)"),
            ">= 1.0 env/mw",
            mark("env_over_miniworld_oneroom"),
        ),
        row(
            "Miniworld Maze",
            report["miniworld_maze_sps"],
            x(report["env_over_miniworld_maze"], "(env/mw)"),
            ">= 1.5 env/mw",
            mark("env_over_miniworld_maze"),
        ),
        "",
        f"env rgb step: {_fmt(report.get('env_rgb_cpu_ms'), 3)} ms of CPU (all threads) per "
        f"step, i.e. {_fmt(report.get('env_rgb_cores_busy'), 2)} cores busy while stepping",
        f"peak RSS per env: {_fmt(report['rss_mb'])} MB (imports alone "
        f"{_fmt(report['rss_import_mb'])} MB, env {_fmt(report['rss_env_mb'])} MB)   "
        f"target < 400 MB  {mark('rss_mb')}",
        f"reset: first {_fmt(report['first_reset_ms'])} ms (scene compile + GL), then median "
        f"{_fmt(report['reset_ms'])} ms (max {_fmt(report['reset_max_ms'])}); with "
        f"compute_optimal_length median {_fmt(report['reset_optimal_ms'])} ms "
        f"(max {_fmt(report['reset_optimal_max_ms'])})",
    ]
    prof = report.get("profile")
    if prof:
        names = list(prof)
        lines += [
            "",
            f"profile of the env step (cProfile, {prof[names[0]]['steps']} steps; its overhead "
            "inflates the Python parts), ms per step:",
            f"  {'part':<66}" + "".join(f"{n:>12}" for n in names),
        ]
        for i, r in enumerate(prof[names[0]]["rows"]):
            cells = "".join(f"{prof[n]['rows'][i]['ms_per_step']:>12.3f}" for n in names)
            lines.append(f"  {r['part']:<66}{cells}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """The ``mjnav bench`` command line (fields of ``BenchSpec``)."""
    d = BenchSpec()
    ap = argparse.ArgumentParser(
        prog="mjnav bench",
        description="Measure env steps/s against raw MuJoCo rendering, the observation cache, "
        "vector envs and Miniworld, on this machine, in one run.",
    )
    ap.add_argument("--size", type=int, default=d.size, help="image side in pixels")
    ap.add_argument("--steps", type=int, default=d.steps, help="steps per measurement and repeat")
    ap.add_argument("--repeats", type=int, default=d.repeats, help="repeats (figures are medians)")
    ap.add_argument("--scene", default=d.scene, help="mjnav scene to measure")
    ap.add_argument("--seed", type=int, default=d.seed, help="seed of the action sequence")
    ap.add_argument("--json", metavar="OUT", help="also write the report as JSON to OUT")
    ap.add_argument("--no-miniworld", action="store_true", help="skip the Miniworld peer")
    ap.add_argument("--no-profile", action="store_true", help="skip the step profile")
    ap.add_argument("--worker", choices=sorted(_WORKERS), help=argparse.SUPPRESS)
    ap.add_argument("--spec", help=argparse.SUPPRESS)
    ap.add_argument("--worker-out", help=argparse.SUPPRESS)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``mjnav bench``: print the table, optionally write the JSON report."""
    args = build_parser().parse_args(argv)
    if args.worker:
        spec = BenchSpec(**json.loads(Path(args.spec).read_text()))
        result = _WORKERS[args.worker](spec)
        Path(args.worker_out).write_text(json.dumps(result))
        return 0
    try:
        spec = BenchSpec(
            size=args.size,
            steps=args.steps,
            repeats=args.repeats,
            scene=args.scene,
            seed=args.seed,
            miniworld=not args.no_miniworld,
            profile=not args.no_profile,
        )
        from mjnav.config import resolve_scenes

        resolve_scenes(spec.scene)
    except ValueError as err:
        print(f"mjnav bench: error: {err}", file=sys.stderr)
        return 2
    report = run_bench(spec, log=lambda msg: print(msg, file=sys.stderr, flush=True))
    report["command"] = " ".join(["mjnav", "bench", *(sys.argv[1:] if argv is None else argv)])
    print(format_table(report))
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
