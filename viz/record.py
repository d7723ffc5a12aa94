"""``mjnav record``: run an agent in mjnav scenes and save the episodes as a Rerun ``.rrd`` file."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

import mjnav

#: Every observation the recorder can show; agents read the keys they need.
RECORD_OBSERVATIONS = ("rgb", "target", "depth", "segmentation", "detections")


def make_agent(spec: str, env: gym.Env, seed: int | None = None) -> Any:
    """An agent from its command-line spec: ``random``, ``oracle`` or ``checkpoint:PATH``.

    Raises:
        ValueError: for an unknown spec or a missing checkpoint file.
        ImportError: when ``checkpoint:`` is used but the CResT agent code is unavailable.
    """
    if spec == "random":
        return mjnav.RandomAgent(env.action_space.n, seed=seed)
    if spec == "oracle":
        return mjnav.ShortestPathAgent(env)
    if spec.startswith("checkpoint:"):
        path = spec.split(":", 1)[1]
        if not path or not Path(path).exists():
            raise ValueError(f"checkpoint file not found: {path!r} (give --agent checkpoint:PATH)")
        try:
            from agents.crest.agent import load_agent
        except ImportError as err:
            raise ImportError(
                "--agent checkpoint:PATH needs the CResT agent (agents.crest.agent.load_agent) "
                "and torch: "
                f"install the agent extra (`pip install 'mjnav[agent]'`) in a full checkout ({err})"
            ) from err
        return load_agent(path, env)
    raise ValueError(f"unknown agent {spec!r}; valid: random, oracle, checkpoint:PATH")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mjnav record",
        description="Run an agent in mjnav scenes and save every completed episode to a "
        "Rerun .rrd file "
        "(open it with `rerun FILE.rrd`).",
    )
    p.add_argument(
        "--scenes",
        default="kitchen_01",
        help="scene name (kitchen_01) or split (train, val, test, all)",
    )
    p.add_argument(
        "--agent", default="oracle", help="random | oracle | checkpoint:PATH (default: oracle)"
    )
    p.add_argument("--episodes", type=int, default=1, help="number of episodes (default: 1)")
    p.add_argument("--out", required=True, help="output file, must end in .rrd")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the first reset and the random agent (default: 0)",
    )
    p.add_argument(
        "--size", type=int, default=224, help="egocentric image side in pixels (default: 224)"
    )
    p.add_argument(
        "--jpeg-quality",
        type=int,
        default=90,
        help="JPEG quality 1-100 of the ego RGB; 0 = raw pixels (default: 90)",
    )
    p.add_argument(
        "--max-steps", type=int, default=None, help="step limit per episode (default: the env's)"
    )
    p.add_argument(
        "--map-size", type=int, default=512, help="top-down map side in pixels (default: 512)"
    )
    p.add_argument("--no-depth", action="store_true", help="do not record depth")
    p.add_argument(
        "--no-segmentation", action="store_true", help="do not record segmentation and detections"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _progress(total: int, quiet: bool) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm comes with dm_control
        return None
    return tqdm(
        total=total, unit="ep", desc="recording", disable=quiet or None, file=sys.stderr, leave=True
    )


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``mjnav record`` / ``python -m viz.record``; returns the exit status."""
    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2
    if not 0 <= args.jpeg_quality <= 100:
        print("error: --jpeg-quality must be in 0..100 (0 = raw)", file=sys.stderr)
        return 2

    from viz.rrd import RecordingPathError, check_output_path

    try:  # before building any scene: a bad path must fail in milliseconds
        check_output_path(args.out)
    except RecordingPathError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    import mjnav  # noqa: F401 - registers the env
    from viz.wrapper import RerunRecorder

    kwargs: dict[str, Any] = {}
    if args.max_steps is not None:
        kwargs["max_episode_steps"] = args.max_steps
    try:
        base = gym.make(
            "mjnav/ObjectNav-v0",
            scenes=args.scenes,
            observations=RECORD_OBSERVATIONS,
            render_size=args.size,
            render_mode="rgb_array",
            **kwargs,
        )
        agent = make_agent(args.agent, base, args.seed)
    except (ValueError, ImportError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    env = RerunRecorder(
        base,
        args.out,
        jpeg_quality=args.jpeg_quality or None,
        depth=not args.no_depth,
        segmentation=not args.no_segmentation,
        map_size=args.map_size,
    )
    # SIGTERM (e.g. a job scheduler) gets the same clean shutdown as Ctrl-C.
    old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
    bar = _progress(args.episodes, args.quiet)
    successes, status, t0 = 0, 0, time.perf_counter()
    try:
        for ep in range(args.episodes):
            obs, info = env.reset(seed=args.seed if ep == 0 else None)
            agent.reset()
            while True:
                obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
                if bar is not None:
                    bar.set_postfix(
                        steps=env.steps_recorded, episode_step=info["episode_length"], refresh=False
                    )
                if terminated or truncated:
                    break
            successes += bool(info["success"])
            if bar is not None:
                bar.set_postfix(steps=env.steps_recorded, success=f"{successes}/{ep + 1}")
                bar.update(1)
    except KeyboardInterrupt:
        status = 130
        print("\ninterrupted: keeping the completed episodes", file=sys.stderr)
    finally:
        if bar is not None:
            bar.close()
        env.close()
        signal.signal(signal.SIGTERM, old_term)
    n = env.episodes_recorded
    size_mb = os.path.getsize(env.path) / 1e6
    print(
        f"wrote {n} episode(s), {env.steps_recorded} frames, success {successes}/{n}, "
        f"{size_mb:.2f} MB, {time.perf_counter() - t0:.1f} s -> {env.path}  "
        f"(view: rerun {env.path})",
        file=sys.stderr,
    )
    return status


if __name__ == "__main__":
    sys.exit(main())
