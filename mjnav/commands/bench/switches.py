"""Scene switches for ``mjnav bench``: a reset into another scene the env keeps, into one its
cache has evicted, and a scene's first build in the process."""

from __future__ import annotations

import time
from typing import Any

from mjnav import ENV_ID
from mjnav.commands.bench.spec import BenchSpec, loop_scenes, median

#: The scene cache of the evicted-switch measurement (the env's default count before it was
#: sized by memory), so that ``switch_ms`` stays comparable across versions.
SWITCH_CACHE = 4


def switch_times(spec: BenchSpec) -> dict[str, Any]:
    """Resets into another scene: one the env keeps (``switch_kept_ms``, default settings), one
    its cache no longer holds (``switch_ms``, a cache of ``SWITCH_CACHE``), and a first build.

    Round robin over one scene more than the cache holds, spread over the split (and so over the
    kinds of room): after each scene's first visit (timed as ``switch_cold_ms``: the first build
    in this process), every reset finds its scene evicted.
    """
    import gymnasium as gym

    out: dict[str, Any] = {"switch_ms": None, "switch_max_ms": None, "switch_cold_ms": None}
    if not spec.switches:
        return out
    env = gym.make(
        ENV_ID, scenes=loop_scenes(spec), render_size=spec.size, scene_cache_size=SWITCH_CACHE
    )
    cache = SWITCH_CACHE
    names = list(env.unwrapped.config.scene_names)
    if len(names) <= cache:
        env.close()
        out["switch_note"] = f"{spec.loop_scenes!r} has {len(names)} scenes, the cache {cache}"
        return out
    ring = [names[i * len(names) // (cache + 1)] for i in range(cache + 1)]  # spread over kinds

    def timed_reset(i: int) -> float:
        t0 = time.perf_counter()
        env.reset(seed=spec.seed + i, options={"scene": ring[i % len(ring)]})
        return 1e3 * (time.perf_counter() - t0)

    cold = [timed_reset(i) for i in range(len(ring))]
    warm = [timed_reset(len(ring) + i) for i in range(spec.switches)]
    env.close()
    out["switch_kept_ms"] = _kept_switch(spec)  # after: the first builds above are timed cold
    out.update(
        switch_ms=median(warm),
        switch_max_ms=max(warm),
        switch_cold_ms=median(cold),
        switch_scene_cache_size=cache,
        switch_scenes=ring,
        samples={"switch_ms": warm, "switch_cold_ms": cold},
    )
    return out


def _kept_switch(spec: BenchSpec) -> float | None:
    """Median ms of a reset into another scene that the env (default cache) keeps compiled;
    each scene's targets are met once first, so their distance fields are built already."""
    import gymnasium as gym

    env = gym.make(ENV_ID, scenes=loop_scenes(spec), render_size=spec.size)
    names = list(env.unwrapped.config.scene_names)[: min(8, env.unwrapped.config.scenes_kept)]
    if len(names) < 2:
        env.close()
        return None
    options = []
    for i, name in enumerate(names):  # first visits: compile, and every target's fields
        env.reset(seed=spec.seed + i, options={"scene": name})
        for target in env.unwrapped.world.scene.targets:
            env.reset(seed=spec.seed + i, options={"scene": name, "target": target})
        options.append({"scene": name})
    times = []
    for r in range(max(spec.switches, 2)):
        for i, opt in enumerate(options):
            t0 = time.perf_counter()
            env.reset(seed=spec.seed + 100 * r + i, options=opt)
            times.append(1e3 * (time.perf_counter() - t0))
    env.close()
    return median(times)
