"""The measurements of ``mjnav bench``, each group run in a fresh process of its own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from mjnav import ENV_ID
from mjnav.commands.bench.miniworld import worker_miniworld
from mjnav.commands.bench.probes import (
    RawRenderer,
    count_hits,
    env_kwargs,
    profile_env,
    run_env,
    run_loop,
)
from mjnav.commands.bench.spec import (
    CACHE_WARM_PASSES,
    WARMUP_SEED_OFFSET,
    WARMUP_STEPS,
    BenchSpec,
    action_sequence,
    loop_scenes,
    max_rss_mb,
    median,
)
from mjnav.commands.bench.switches import switch_times


def _worker_main(spec: BenchSpec) -> dict[str, Any]:
    """Raw renderer, env rgb, env rgb+detections and the cached env, repeats interleaved."""
    import gymnasium as gym
    import mujoco

    from mjnav.rules import Pose
    from mjnav.scenes import EGO_CAMERA

    actions = action_sequence(spec.steps, spec.seed)
    rgb, dets = ("rgb", "target"), ("rgb", "target", "detections")
    cache_size = max(10_000, 4 * spec.steps)
    envs = {
        "rgb": gym.make(ENV_ID, **env_kwargs(spec, rgb)),
        "detections": gym.make(ENV_ID, **env_kwargs(spec, dets)),
        "cached": gym.make(ENV_ID, **env_kwargs(spec, rgb, cache=cache_size)),
    }
    for env in envs.values():  # compiles the scene and makes the GL context: not timed
        env.reset(seed=spec.seed + WARMUP_SEED_OFFSET)
    sim = envs["rgb"].unwrapped.world.sim
    ego = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_CAMERA, EGO_CAMERA)
    raw = RawRenderer(sim.model, ego, spec.size)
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
    _warm_up(envs, raw, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET, seen)
    cache_passes: list[dict[str, Any]] = []
    raw_matches_env = None
    for r in range(spec.repeats):
        seed = spec.seed + r
        run = run_env(envs["rgb"], actions, seed, cpu=True)
        samples["env_rgb_sps"].append(len(actions) / run.seconds)
        samples["env_rgb_cpu_ms"].append(1e3 * run.cpu_seconds / len(actions))
        samples["raw_fps"].append(raw.fps(run.poses))
        samples["raw_seg_fps"].append(raw.fps(run.poses, segmentation=True))
        if raw_matches_env is None:  # same scene, same pose: the very same pixels?
            sim.set_pose(Pose(*run.poses[-1]))
            raw_matches_env = bool(np.array_equal(sim.render()["rgb"], raw.render(run.poses[-1])))
        run = run_env(envs["detections"], actions, seed)
        samples["env_detections_sps"].append(len(actions) / run.seconds)
        cold_sps, warm_sps, passes = _cache_passes(envs["cached"], actions, seed, seen)
        samples["cached_cold_sps"].append(cold_sps)
        samples["cached_sps"].append(warm_sps)
        cache_passes.append(passes)
    out: dict[str, Any] = {k: median(v) for k, v in samples.items()}
    out["samples"] = {k: [round(x, 2) for x in v] for k, v in samples.items()}
    out["raw_matches_env"] = raw_matches_env
    out["gl_renderer"] = raw.gl_renderer()
    out["cache"] = {
        "obs_cache_size": cache_size,
        "warm_passes": CACHE_WARM_PASSES,
        "unique_poses": len(seen),
        "passes": cache_passes,
    }
    if spec.profile:  # from a start no timed repeat used, so the visibility memo is cold too
        out["profile"] = {
            name: profile_env(envs[name], actions, spec.seed + spec.repeats)
            for name in ("rgb", "detections")
        }
    raw.close()
    for env in envs.values():
        env.close()
    out.update(_reset_times(spec))
    return out


def _warm_up(envs: dict[str, Any], raw: Any, warmup: Sequence[int], seed: int, seen: set) -> None:
    """Untimed runs from another start: first frames of each GL context, lazy imports."""
    for name, env in envs.items():
        run = run_env(env, warmup, seed)
        if name == "rgb":
            raw.fps(run.poses)
            raw.fps(run.poses, segmentation=True)
        elif name == "cached":
            count_hits(run.visits, seen)


def _cache_passes(
    env: Any, actions: Sequence[int], seed: int, seen: set
) -> tuple[float, float, dict[str, Any]]:
    """The cached env's first pass and ``CACHE_WARM_PASSES`` warm ones over ``actions``: their
    steps/s and the hits and misses of each (``seen`` simulates the cache's contents)."""
    cold = run_env(env, actions, seed)
    hits, misses = count_hits(cold.visits, seen)
    warm_seconds, warm_hits, warm_misses = 0.0, 0, 0
    for _ in range(CACHE_WARM_PASSES):
        warm = run_env(env, actions, seed)
        h, m = count_hits(warm.visits, seen)
        warm_seconds += warm.seconds
        warm_hits, warm_misses = warm_hits + h, warm_misses + m
    passes = {
        "seed": seed,
        "first_pass_hits": hits,
        "first_pass_misses": misses,
        "warm_pass_hits": warm_hits,
        "warm_pass_misses": warm_misses,
    }
    return (
        len(actions) / cold.seconds,
        CACHE_WARM_PASSES * len(actions) / warm_seconds,
        passes,
    )


def _reset_times(spec: BenchSpec) -> dict[str, float | None]:
    """Reset times of fresh envs, without and with ``compute_optimal_length``."""
    import gymnasium as gym

    out: dict[str, float | None] = {}
    n = max(3, 2 * spec.repeats)
    for optimal, suffix in ((False, ""), (True, "_optimal")):
        env = gym.make(ENV_ID, **env_kwargs(spec, ("rgb", "target"), optimal=optimal))
        t0 = time.perf_counter()
        env.reset(seed=spec.seed)
        out[f"first_reset{suffix}_ms"] = 1e3 * (time.perf_counter() - t0)
        times = []
        for i in range(n):
            t0 = time.perf_counter()
            env.reset(seed=spec.seed + 1000 + i)
            times.append(1e3 * (time.perf_counter() - t0))
        out[f"reset{suffix}_ms"] = median(times)
        out[f"reset{suffix}_max_ms"] = max(times)
        env.close()
    return out


def _worker_loop(spec: BenchSpec) -> dict[str, Any]:
    """Scene switches, the training observations at ``train_size`` and the user loop."""
    out: dict[str, Any] = {"samples": {}}
    parts = [
        switch_times(spec),  # first: its first visits are this process's first builds
        _train_obs(spec),
        _user_loop(spec, "loop", spec.size),
        _user_loop(spec, "loop64", spec.train_size),
        # The loop of a trainer (SB3, CleanRL...) on the 80 training rooms.
        _user_loop(spec, "loop_train", spec.size, scenes="train"),
    ]
    for part in parts:
        out["samples"].update(part.pop("samples", {}))
        out.update(part)
    return out


def _train_obs(spec: BenchSpec) -> dict[str, Any]:
    """Steps/s of one env at ``train_size``: rgb+target, and with detections (training's)."""
    import gymnasium as gym

    actions = action_sequence(spec.steps, spec.seed)
    obs = {"env_rgb64_sps": ("rgb", "target"), "train_obs64_sps": ("rgb", "target", "detections")}
    envs = {
        k: gym.make(ENV_ID, **env_kwargs(spec, o, size=spec.train_size)) for k, o in obs.items()
    }
    samples: dict[str, list[float]] = {k: [] for k in envs}
    for env in envs.values():  # compile, GL context, first frames: not timed
        run_env(env, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
    for r in range(spec.repeats):
        for key, env in envs.items():
            samples[key].append(len(actions) / run_env(env, actions, spec.seed + r).seconds)
    for env in envs.values():
        env.close()
    return {**{k: median(v) for k, v in samples.items()}, "samples": samples}


def _user_loop(spec: BenchSpec, key: str, size: int, scenes: str | None = None) -> dict[str, Any]:
    """The user loop (``run_loop``) at `size`, in a default env over ``loop_scenes`` (or
    `scenes`).

    Every scene is visited once first, untimed: a long training run has compiled each of them
    before, so only what a run pays again and again (resets, scene switches) is in the figure.
    """
    import gymnasium as gym

    if not spec.loop_steps:
        return {f"{key}_sps": None}
    env = gym.make(ENV_ID, scenes=scenes or loop_scenes(spec), render_size=size)
    names = env.unwrapped.config.scene_names
    t0 = time.perf_counter()
    for i, name in enumerate(names):
        env.reset(seed=spec.seed + WARMUP_SEED_OFFSET + i, options={"scene": name})
    first_visits_s = time.perf_counter() - t0
    loop = run_loop(env, spec.loop_steps, spec.seed)
    env.close()
    loop.update(size=size, scenes=len(names), first_visits_s=first_visits_s)
    return {f"{key}_sps": loop.pop("sps"), key: loop}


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

    actions = action_sequence(spec.steps, spec.seed)
    kwargs = env_kwargs(spec, ("rgb", "target"))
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
    pids = [p.pid for vec in vecs.values() for p in vec.processes]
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
        "vec2_sps": median(samples[2]),
        "vec1_sps": median(samples[1]),
        "samples": {"vec2_sps": samples[2], "vec1_sps": samples[1]},
    }


#: mjnav's vector env as measured: key -> number of envs (in as many processes as cores, this
#: one included: ``ObjectNavVectorEnv``'s default).
NATIVE_VECS = {"nvec2": 2, "nvec8": 8}


def _worker_native_vec(spec: BenchSpec) -> dict[str, Any]:
    """mjnav's own vector env (``mjnav.vector``) of 2 and of 8 envs against one env stepped in
    this process, at ``--size`` and at ``--train-size``, repeats interleaved."""
    import gymnasium as gym

    from mjnav.vector import ObjectNavVectorEnv

    actions = action_sequence(spec.steps, spec.seed)
    out: dict[str, Any] = {"samples": {}}
    for size in dict.fromkeys((spec.size, spec.train_size)):
        tag = "" if size == spec.size else "_64"  # the train size, named as loop64
        kwargs = env_kwargs(spec, ("rgb", "target"), size=size)
        one = gym.make(ENV_ID, **kwargs)
        vecs = {k: ObjectNavVectorEnv(n, **kwargs) for k, n in NATIVE_VECS.items()}
        samples: dict[str, list[float]] = {f"nvec_one{tag}_sps": []}
        samples |= {f"{k}{tag}_sps": [] for k in vecs}
        try:
            run_env(one, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
            for vec in vecs.values():  # the workers compile their scenes: not timed
                _run_vec(vec, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
            for r in range(spec.repeats):
                run = run_env(one, actions, spec.seed + r)
                samples[f"nvec_one{tag}_sps"].append(len(actions) / run.seconds)
                for k, vec in vecs.items():
                    samples[f"{k}{tag}_sps"].append(_run_vec(vec, actions, spec.seed + r))
            out["nvec_workers"] = next(iter(vecs.values())).num_workers
        finally:
            one.close()
            for vec in vecs.values():
                vec.close()
        out |= {k: median(v) for k, v in samples.items()}
        out["samples"] |= samples
    return out


def _worker_rss(spec: BenchSpec) -> dict[str, Any]:
    """Peak RSS of a fresh process that builds one env and steps it, and of its imports alone."""
    import dm_control.mujoco  # noqa: F401
    import gymnasium as gym
    import mujoco  # noqa: F401

    import mjnav.env
    import mjnav.sim  # noqa: F401

    base = max_rss_mb()
    env = gym.make(ENV_ID, **env_kwargs(spec, ("rgb", "target")))
    run_env(env, action_sequence(spec.steps, spec.seed), spec.seed)
    peak = max_rss_mb()
    env.close()
    return {"rss_mb": peak, "rss_import_mb": base, "rss_env_mb": peak - base}


def _rss_now_mb() -> float:
    """This process's resident memory now, in MB (Linux ``/proc``; its peak elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return max_rss_mb()
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


#: Houses built after the measured one, kept by the env, for the memory per kept house.
HOUSES_KEPT = 2


def _worker_house(spec: BenchSpec) -> dict[str, Any]:
    """A house against the bench's room: rgb steps/s at ``size`` and ``train_size`` (repeats
    interleaved, the same actions), the first reset (plan, compose, compile or load, navmesh,
    fields, optimal length), resets with the optimal length, a switch between two kept houses,
    and the memory each kept house costs."""
    import gymnasium as gym

    if not spec.house:
        return {}
    from mjnav.catalog import HOUSE, parse_procedural, procedural_name

    actions = action_sequence(spec.steps, spec.seed)
    out: dict[str, Any] = {"house": spec.house}
    t0 = time.perf_counter()
    main = gym.make(ENV_ID, scenes=spec.house, render_size=spec.size, observations=("target",))
    main.reset(seed=spec.seed)
    out["house_first_reset_ms"] = 1e3 * (time.perf_counter() - t0)
    times = []
    for i in range(max(3, 2 * spec.repeats)):
        t0 = time.perf_counter()
        main.reset(seed=spec.seed + 1000 + i)
        times.append(1e3 * (time.perf_counter() - t0))
    out["house_reset_optimal_ms"] = median(times)
    out["house_reset_optimal_max_ms"] = max(times)
    # Memory per kept house, and a switch between two of them.
    seed = parse_procedural(spec.house)[1]
    others = [procedural_name(HOUSE, seed + 1 + k) for k in range(HOUSES_KEPT)]
    rss0 = _rss_now_mb()
    for k, name in enumerate(others):
        main.reset(seed=spec.seed + 2000 + k, options={"scene": name})
    out["house_kept_mb"] = (_rss_now_mb() - rss0) / HOUSES_KEPT
    switches = []
    for i in range(max(4, 2 * spec.repeats)):
        t0 = time.perf_counter()
        main.reset(seed=spec.seed + 3000 + i, options={"scene": others[i % 2]})
        switches.append(1e3 * (time.perf_counter() - t0))
    out["house_switch_kept_ms"] = median(switches)
    main.close()
    samples: dict[str, list[float]] = {}
    for tag, size in (("", spec.size), ("64", spec.train_size)):
        envs = {
            f"house_rgb{tag}_sps": gym.make(
                ENV_ID, **{**env_kwargs(spec, ("rgb", "target"), size=size), "scenes": spec.house}
            ),
            f"room_rgb{tag}_sps": gym.make(
                ENV_ID, **env_kwargs(spec, ("rgb", "target"), size=size)
            ),
        }
        for env in envs.values():  # compile or load, GL context, first frames: not timed
            run_env(env, actions[:WARMUP_STEPS], spec.seed + WARMUP_SEED_OFFSET)
        for key in envs:
            samples[key] = []
        for r in range(spec.repeats):
            for key, env in envs.items():
                samples[key].append(len(actions) / run_env(env, actions, spec.seed + r).seconds)
        for env in envs.values():
            env.close()
    out |= {k: median(v) for k, v in samples.items()}
    out["samples"] = samples
    return out


WORKERS: dict[str, Callable[[BenchSpec], dict[str, Any]]] = {
    "house": _worker_house,
    "main": _worker_main,
    "loop": _worker_loop,
    "vec": _worker_vec,
    "nativevec": _worker_native_vec,
    "rss": _worker_rss,
    "miniworld": worker_miniworld,
}


def run_worker(name: str, spec: BenchSpec, timeout: float) -> dict[str, Any]:
    """Run one worker in a fresh Python process (its own GL contexts and its own peak RSS)."""
    import mjnav

    root = str(Path(mjnav.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryDirectory(prefix="mjnav-bench-") as tmp:
        spec_path, out_path = Path(tmp, "spec.json"), Path(tmp, "out.json")
        spec_path.write_text(json.dumps(asdict(spec)))
        cmd = [sys.executable, "-m", "mjnav.commands.bench", "--worker", name]
        proc = subprocess.run(
            [*cmd, "--spec", str(spec_path), "--worker-out", str(out_path)],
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
