"""A long soak of the env (issue 32): many episodes over all 120 scenes in mjnav's vector env of
4 worker processes, with depth and detections on, and what the processes hold at the start and
the end: RSS, open file descriptors, GL contexts (the process's shared EGL context and one
``MjrContext`` per compiled scene kept), kept scenes, and steps/s in the first and last tenth.

    python tests/proofs/soak.py --episodes 10000 --json runs/soak/soak.json    # make soak

Random actions with DONE drawn 1 time in ``--done-every`` (episodes of a few steps: every reset
draws a new scene, the path that stresses memory). The compiled models of all 120 scenes are put
in the disk cache first (in a process of their own): the soak measures a steady state, the one a
machine reaches after its first run. A scene compiled in the measuring process itself holds
about 16 MB while kept, not ``scene_memory_mb``'s 5-6 MB (docs/performance.md, "Soak").

It fails (exit 1) when a worker's RSS grows by more than what its caches may hold at the end
(its kept scenes at ``mjnav.config.scene_memory_mb`` each, plus ``--slack-mb``), when file
descriptors or GL contexts grow beyond the kept scenes, or when the last tenth is more than 1.5x
slower than the first.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def _probe(envs: list[Any]) -> dict[str, Any]:
    """In a worker: its RSS (MB), open fds, GL contexts and kept scenes (all its envs)."""
    import gc

    from mjnav import _gl
    from mjnav.sim import Simulator

    rss_kb = 0
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            rss_kb = int(line.split()[1])
    kept = sum(len(e.unwrapped._worlds) for e in envs)
    return {
        "pid": os.getpid(),
        "rss_mb": rss_kb / 1024,
        "fds": len(os.listdir("/proc/self/fd")),
        "egl_contexts": int(_gl._SHARED_GL is not None),
        # Live simulators, each with its MjrContext: as many as the kept scenes, or a leak.
        "mjr_contexts": sum(
            1 for o in gc.get_objects() if isinstance(o, Simulator) and o.physics is not None
        ),
        "kept_scenes": kept,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=4)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--done-every", type=int, default=6, help="DONE drawn 1 time in N")
    ap.add_argument("--slack-mb", type=float, default=64.0, help="RSS growth allowed beyond caches")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)

    import subprocess

    from mjnav.config import scene_memory_mb
    from mjnav.vector import ObjectNavVectorEnv

    warm = (
        "from mjnav import _gl, scenes\n"
        "from mjnav.catalog import resolve_scenes\n"
        "for n in resolve_scenes('all'): _gl._load_or_compile(scenes.build(n))\n"
    )
    t_warm = time.perf_counter()
    subprocess.run([sys.executable, "-c", warm], check=True)
    print(f"disk cache warm in {time.perf_counter() - t_warm:.0f} s", file=sys.stderr)

    obs = ("rgb", "target", "depth", "detections")
    envs = ObjectNavVectorEnv(
        args.workers,
        num_workers=args.workers,
        share_main=False,
        copy=False,
        info_keys=("scene",),
        scenes="all",
        observations=obs,
        render_size=args.size,
    )
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    envs.reset(seed=args.seed)
    start = envs.run_in_workers(_probe)
    episodes, steps, scenes = 0, 0, set()
    marks: list[tuple[int, int, float]] = []  # (episodes, steps, time) after each step
    while episodes < args.episodes:
        actions = rng.integers(0, 5, args.workers)
        actions[rng.random(args.workers) < 1.0 / args.done_every] = 5
        _, _, term, trunc, infos = envs.step(actions)
        steps += args.workers
        ended = term | trunc
        episodes += int(ended.sum())
        scenes.update(str(s) for s in infos.get("scene", ()) if s)
        marks.append((episodes, steps, time.perf_counter()))
    end = envs.run_in_workers(_probe)
    envs.close()
    wall = time.perf_counter() - t0

    def rate(lo: float, hi: float) -> float:
        sel = [m for m in marks if lo * episodes <= m[0] <= hi * episodes]
        (_, s0, t_0), (_, s1, t_1) = sel[0], sel[-1]
        return (s1 - s0) / (t_1 - t_0)

    first, last = rate(0.0, 0.1), rate(0.9, 1.0)
    per_scene = scene_memory_mb(args.size)
    report: dict[str, Any] = {
        "episodes": episodes,
        "steps": steps,
        "wall_s": wall,
        "scenes_seen": len(scenes),
        "size": args.size,
        "observations": list(obs),
        "workers": args.workers,
        "first_tenth_sps": first,
        "last_tenth_sps": last,
        "start": start,
        "end": end,
        "scene_memory_mb": per_scene,
    }
    failures = []
    for s, e in zip(start, end, strict=True):
        allowed = (e["kept_scenes"] - s["kept_scenes"]) * per_scene + args.slack_mb
        grew = e["rss_mb"] - s["rss_mb"]
        if grew > allowed:
            failures.append(f"worker {e['pid']}: RSS +{grew:.0f} MB > {allowed:.0f} MB allowed")
        if e["fds"] - s["fds"] > e["kept_scenes"] - s["kept_scenes"] + 4:
            failures.append(f"worker {e['pid']}: fds {s['fds']} -> {e['fds']}")
        if e["egl_contexts"] > 1 or e["mjr_contexts"] != e["kept_scenes"]:
            failures.append(f"worker {e['pid']}: GL contexts {e}")
    if last < first / 1.5:
        failures.append(f"slower at the end: {first:.0f} -> {last:.0f} steps/s")
    report["failures"] = failures
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n")
    for f in failures:
        print(f"FAIL: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
