"""``mjnav record``: run an agent in mjnav scenes and save the episodes as a Rerun ``.rrd`` file."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from mjnav import ENV_ID, OBSERVATION_KEYS
from mjnav.episodes.registry import AGENT_SPECS, make_agent, parse_agent_kwargs

if TYPE_CHECKING:
    from viz.wrapper import RerunRecorder

#: Program name in usage and help (``python -m mjnav.commands.record`` says the same).
PROG = "mjnav record"

#: Starts drawn per recorded episode before ``--min-optimal`` gives up.
MAX_DRAWS = 200


@dataclass(frozen=True)
class Recorded:
    """What ``record`` wrote: completed episodes, their successes and ticks, and where."""

    path: str
    episodes: int
    successes: int
    steps: int
    seconds: float
    interrupted: bool

    def __str__(self) -> str:
        size_mb = os.path.getsize(self.path) / 1e6
        return (
            f"wrote {self.episodes} episode(s), {self.steps} frames, "
            f"success {self.successes}/{self.episodes}, {size_mb:.2f} MB, {self.seconds:.1f} s "
            f"-> {self.path}  (view: rerun {self.path})"
        )


def open_recording(
    out: str | os.PathLike[str],
    *,
    scenes: str = "kitchen_01",
    agent: str = "oracle",
    seed: int = 0,
    size: int = 224,
    jpeg_quality: int = 90,
    max_steps: int | None = None,
    map_size: int = 512,
    depth: bool = True,
    segmentation: bool = True,
    agent_kwargs: dict[str, Any] | None = None,
) -> tuple[RerunRecorder, Any]:
    """The recording env (a ``RerunRecorder`` writing `out`) and the agent from spec `agent`.

    Raises:
        RecordingPathError: `out` cannot be written (checked before any scene is built).
        ValueError: bad arguments, scene names or agent spec.
        ImportError: ``checkpoint:`` without the agent extra.

    The agent spec is ``mjnav.episodes.registry``'s (``random``, ``oracle``,
    ``checkpoint:PATH`` or ``PKG.MODULE:NAME`` with ``agent_kwargs``).
    """
    if not 0 <= jpeg_quality <= 100:
        raise ValueError("--jpeg-quality must be in 0..100 (0 = raw)")
    from viz.rrd import check_output_path
    from viz.wrapper import RerunRecorder

    check_output_path(out)  # before building any scene: a bad path must fail in milliseconds
    kwargs: dict[str, Any] = {}
    if max_steps is not None:
        kwargs["max_episode_steps"] = max_steps
    base = gym.make(
        ENV_ID,
        scenes=scenes,
        observations=OBSERVATION_KEYS,
        render_size=size,
        render_mode="rgb_array",
        **kwargs,
    )
    try:
        actor = make_agent(agent, base, seed=seed, kwargs=agent_kwargs)
    except BaseException:
        base.close()
        raise
    env = RerunRecorder(
        base,
        out,
        jpeg_quality=jpeg_quality or None,
        depth=depth,
        segmentation=segmentation,
        map_size=map_size,
    )
    return env, actor


def draw_start(
    env: RerunRecorder, min_optimal: int, *, seed: int | None = None, tries: int | None = None
) -> dict[str, Any]:
    """Reset options of a start whose optimal length is at least `min_optimal`.

    Starts are drawn by resetting the env under the recorder (nothing is recorded) until one
    qualifies; its scene, target and pose are returned for the recorder's own reset. The
    optimal length counts the final DONE, as SPL's l_i and the paper's L >= 5 subset do.

    Raises:
        ValueError: no qualifying start in `tries` (default ``MAX_DRAWS``) draws.
    """
    base = env.env  # the env the recorder wraps: its resets are not recorded
    tries = MAX_DRAWS if tries is None else tries
    longest = 0
    for i in range(tries):
        _, info = base.reset(seed=seed if i == 0 else None)
        longest = max(longest, int(info["optimal_length"]))
        if info["optimal_length"] >= min_optimal:
            x, y, yaw, pitch = (float(v) for v in info["pose"])
            return {
                "scene": info["scene"],
                "target": info["target_name"],
                "start_pose": (x, y, yaw, pitch),
            }
    raise ValueError(
        f"no start with optimal length >= {min_optimal} in {tries} draws (longest {longest}); "
        "lower --min-optimal or record larger scenes"
    )


def record_episodes(
    env: RerunRecorder,
    agent: Any,
    episodes: int,
    *,
    seed: int | None = 0,
    quiet: bool = False,
    min_optimal: int = 0,
) -> Recorded:
    """Run `episodes` episodes of `agent` in the recording `env`, then finalize the file.

    The first reset uses `seed`. With `min_optimal`, only starts whose optimal length
    (``info["optimal_length"]``, DONE included) is at least that are recorded (``draw_start``).
    Ctrl-C or SIGTERM stops the run and keeps the completed episodes (``interrupted`` is set).

    Raises:
        ValueError: `min_optimal` finds no qualifying start (the file keeps the episodes before).
    """
    from mjnav.episodes import run_episode

    # SIGTERM (e.g. a job scheduler) gets the same clean shutdown as Ctrl-C.
    old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
    bar = _progress(episodes, quiet)

    def on_step(obs: Any, action: Any, reward: float, te: bool, tr: bool, info: dict) -> None:
        if bar is not None:
            bar.set_postfix(
                steps=env.steps_recorded, episode_step=info["episode_length"], refresh=False
            )

    successes, interrupted, t0 = 0, False, time.perf_counter()
    try:
        for ep in range(episodes):
            first_seed = seed if ep == 0 else None
            if min_optimal > 0:
                options = draw_start(env, min_optimal, seed=first_seed)
                result = run_episode(env, agent, options=options, on_step=on_step)
            else:
                result = run_episode(env, agent, seed=first_seed, on_step=on_step)
            successes += result["success"]
            if bar is not None:
                bar.set_postfix(steps=env.steps_recorded, success=f"{successes}/{ep + 1}")
                bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
        print("\ninterrupted: keeping the completed episodes", file=sys.stderr)
    finally:
        if bar is not None:
            bar.close()
        env.close()
        signal.signal(signal.SIGTERM, old_term)
    return Recorded(
        path=env.path,
        episodes=env.episodes_recorded,
        successes=successes,
        steps=env.steps_recorded,
        seconds=time.perf_counter() - t0,
        interrupted=interrupted,
    )


def record(
    out: str | os.PathLike[str],
    *,
    episodes: int = 1,
    seed: int = 0,
    quiet: bool = False,
    min_optimal: int = 0,
    **kw: Any,
) -> Recorded:
    """Record `episodes` episodes to `out`; `kw` are the keywords of ``open_recording``.

    Args:
        min_optimal: Record only episodes whose optimal length (DONE included) is at least this.

    Raises:
        RecordingPathError, ValueError, ImportError: as ``open_recording``; ValueError also when
            `min_optimal` finds no start.
    """
    _check_counts(episodes, min_optimal)
    env, agent = open_recording(out, seed=seed, **kw)
    return record_episodes(env, agent, episodes, seed=seed, quiet=quiet, min_optimal=min_optimal)


def _check_counts(episodes: int, min_optimal: int) -> None:
    if episodes < 1:
        raise ValueError("--episodes must be >= 1")
    if min_optimal < 0:
        raise ValueError("--min-optimal must be >= 0")


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    """The ``mjnav record`` command line (the keywords of ``record``)."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Run an agent in mjnav scenes and save every completed episode to a "
        "Rerun .rrd file "
        "(open it with `rerun FILE.rrd`).",
    )
    p.add_argument(
        "--scenes",
        default="kitchen_01",
        help="scene name (kitchen_01) or split (train, val, test, all)",
    )
    p.add_argument("--agent", default="oracle", help=f"{AGENT_SPECS} (default: oracle)")
    p.add_argument(
        "--agent-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="keyword arguments for a PKG.MODULE:NAME agent (Python literals or strings)",
    )
    p.add_argument("--episodes", type=int, default=1, help="number of episodes (default: 1)")
    p.add_argument(
        "--min-optimal",
        type=int,
        default=0,
        metavar="N",
        help="record only episodes whose optimal length (shortest path + DONE, SPL's l_i) is at "
        "least N; 5 gives the paper's L>=5 episodes (default: 0, any)",
    )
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


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point of ``mjnav record``; returns the exit status (130 when interrupted)."""
    args = build_parser(prog).parse_args(argv)
    from viz.rrd import RecordingPathError

    try:
        _check_counts(args.episodes, args.min_optimal)
        env, agent = open_recording(
            args.out,
            scenes=args.scenes,
            agent=args.agent,
            seed=args.seed,
            size=args.size,
            jpeg_quality=args.jpeg_quality,
            max_steps=args.max_steps,
            map_size=args.map_size,
            depth=not args.no_depth,
            segmentation=not args.no_segmentation,
            agent_kwargs=parse_agent_kwargs(args.agent_kwargs),
        )
    except (RecordingPathError, ValueError, ImportError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        done = record_episodes(
            env,
            agent,
            args.episodes,
            seed=args.seed,
            quiet=args.quiet,
            min_optimal=args.min_optimal,
        )
    except ValueError as err:  # --min-optimal found no start; the file keeps what came before
        print(f"error: {err}", file=sys.stderr)
        return 2
    except RecordingPathError as err:  # the disk filled: the committed episodes stay readable
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(done, file=sys.stderr)
    return 130 if done.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
