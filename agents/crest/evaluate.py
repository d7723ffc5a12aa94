"""``python -m agents.crest.evaluate``: greedy evaluation on fixed episodes, paper Table 1 layout.

Episode lists: ``val`` and ``test`` are mjnav's shipped lists (``mjnav.episodes.load``, 250 per
scene kind); ``train`` is a fixed, seeded sample from the scenes the checkpoint was trained on
(250 per kind spread over those scenes, the rule of ``mjnav.episodes.generate``). ``--episodes N``
takes the first N of the list *spread across kinds*: the kinds' sub-lists (in list order) are
interleaved round-robin, so N = 40 gives 10 per kind.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

from mjnav.episodes import generate, run_episodes, spread
from mjnav.layout import parse_name
from mjnav.oracle import RandomAgent

#: Seed of the train-split sample (the shipped val/test lists use mjnav.episodes.SEED).
TRAIN_SAMPLE_SEED = 7


def episode_list(
    split: str, n: int | None = None, *, train_scenes: Sequence[str] | None = None
) -> list[Any]:
    """The fixed episodes of ``split`` (first ``n`` spread across kinds).

    Raises:
        ValueError: unknown split, or ``train`` without ``train_scenes``.
    """
    import mjnav

    if split == "train":
        if not train_scenes:
            raise ValueError(
                "split 'train' needs the training scenes (from the checkpoint or --scenes)"
            )
        from mjnav.config import resolve_scenes

        names = resolve_scenes(
            list(train_scenes) if not isinstance(train_scenes, str) else train_scenes
        )
        kinds = {parse_name(s)[0] for s in names}
        per_kind = 250 if n is None else max(1, math.ceil(n / len(kinds)))
        sample = generate(
            "train", per_kind=min(per_kind, 250), seed=TRAIN_SAMPLE_SEED, scenes=names
        )
        return spread(sample, n)
    if split not in ("val", "test"):
        raise ValueError(f"unknown split {split!r}; valid: train, val, test")
    try:
        eps = mjnav.episodes.load(split)
    except FileNotFoundError:
        per_kind = 250 if n is None else math.ceil(n / 4)
        print(
            f"warning: no shipped {split} episode list; generating {per_kind} per kind",
            file=sys.stderr,
        )
        eps = mjnav.episodes.generate(split, per_kind=per_kind)
    return spread(eps, n)


def make_eval_env(
    observations: Sequence[str], render_size: int, max_steps: int | None, scenes: Any = "all"
) -> gym.Env:
    """A single env for replaying fixed episodes (optimal lengths come from the list)."""
    import mjnav  # noqa: F401 - registers the env

    return gym.make(
        "mjnav/ObjectNav-v0",
        scenes=scenes,
        observations=tuple(observations),
        render_size=render_size,
        max_episode_steps=max_steps,
        compute_optimal_length=False,
        disable_env_checker=True,
    )


#: Program name in usage and help when run as a module (``mjnav eval`` passes its own).
PROG = "python -m agents.crest.evaluate"


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    """The argument parser; ``prog`` is the name shown in usage and help."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Evaluate a CResT checkpoint (greedy) or a reference agent on a fixed "
        "episode list; prints the paper's Table 1 layout overall and per scene kind.",
    )
    p.add_argument("--checkpoint", help="a last.pt / best.pt from agents.crest.train")
    p.add_argument(
        "--agent",
        choices=["checkpoint", "random", "oracle"],
        default=None,
        help="checkpoint (default when --checkpoint is given), random or oracle",
    )
    p.add_argument("--split", choices=["train", "val", "test"], default="val")
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="first N episodes of the list, spread across kinds (default: all)",
    )
    p.add_argument(
        "--scenes",
        default=None,
        help="training scenes for --split train without a checkpoint (a split or names, a,b)",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help="step limit per episode (default: the env's, 100 / 200 in living rooms)",
    )
    p.add_argument(
        "--size", type=int, default=None, help="render size for random/oracle (default 64)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the random agent and --sample")
    p.add_argument(
        "--sample",
        action="store_true",
        help="sample actions from the policy instead of greedy (not the protocol; a diagnostic)",
    )
    p.add_argument(
        "--threads", type=int, default=1, help="torch threads (default 1: batch-1 inference)"
    )
    p.add_argument(
        "--json", dest="json_out", default=None, help="write the summary (and records) here"
    )
    p.add_argument("--name", default=None, help="row name in the table")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point of ``python -m agents.crest.evaluate`` / ``mjnav eval``; returns the status."""
    args = build_parser(prog).parse_args(argv)
    agent_kind = args.agent or ("checkpoint" if args.checkpoint else None)
    if agent_kind is None:
        print("error: give --checkpoint PATH or --agent random|oracle", file=sys.stderr)
        return 2
    if agent_kind == "checkpoint" and not args.checkpoint:
        print("error: --agent checkpoint needs --checkpoint PATH", file=sys.stderr)
        return 2
    if args.episodes is not None and args.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2

    import torch

    from agents.crest import checkpoint as ckpt
    from mjnav.metrics import format_table, summarize_by_kind

    torch.set_num_threads(max(1, args.threads))

    doc = None
    if agent_kind == "checkpoint":
        try:
            doc = ckpt.load(args.checkpoint)
        except ckpt.CheckpointError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        train_scenes = args.scenes or doc["env"]["scenes"]
        size = int(doc["env"]["render_size"])
        observations = ("rgb", "target", "detections")
    else:
        train_scenes = args.scenes
        size = args.size or 64
        observations = ("target",)  # random and oracle need no image: nothing is rendered
    if isinstance(train_scenes, str) and "," in train_scenes:
        train_scenes = [s.strip() for s in train_scenes.split(",") if s.strip()]
    try:
        episodes = episode_list(args.split, args.episodes, train_scenes=train_scenes)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    env = make_eval_env(observations, size, args.max_steps)
    if agent_kind == "checkpoint":
        from agents.crest.agent import load_agent

        torch.manual_seed(args.seed)
        agent: Any = load_agent(args.checkpoint, env, deterministic=not args.sample)
        name = args.name or f"{doc['variant']}{' sampled' if args.sample else ''}"
    elif agent_kind == "random":
        agent, name = RandomAgent(seed=args.seed), args.name or "random"
    else:
        import mjnav

        agent, name = mjnav.ShortestPathAgent(env), args.name or "oracle"

    bar = None
    if not args.quiet:
        try:
            from tqdm import tqdm

            bar = tqdm(total=len(episodes), unit="ep", desc=f"eval {args.split}", file=sys.stderr)
        except ImportError:  # pragma: no cover
            bar = None
    succ = [0]

    def progress(rec: dict[str, Any]) -> None:
        succ[0] += rec["success"]
        if bar is not None:
            bar.update(1)
            bar.set_postfix(success=f"{succ[0]}/{bar.n}", refresh=False)

    t0 = time.perf_counter()
    try:
        records = run_episodes(env, agent, episodes, progress=progress)
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return 130
    finally:
        if bar is not None:
            bar.close()
        env.close()
    summary = summarize_by_kind(records)
    rows = {name: summary}
    rows.update({f"  {k}": v for k, v in summary["per_kind"].items()})
    print(format_table(rows, title=f"split {args.split}, {len(records)} episodes"))
    print(f"({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    if args.json_out:
        out = {
            **summary,
            "split": args.split,
            "agent": agent_kind,
            "name": name,
            "greedy": not args.sample,
            "checkpoint": args.checkpoint,
            "max_steps": args.max_steps,
            "records": records,
        }
        path = Path(args.json_out)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(_finite(out), indent=1, default=str) + "\n")
        os.replace(tmp, path)
    return 0


def _finite(v: Any) -> Any:
    """NaN (e.g. SPL of an empty L>=5 subset) as null: strict JSON has no NaN."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_finite(x) for x in v]
    return v


if __name__ == "__main__":
    sys.exit(main())
