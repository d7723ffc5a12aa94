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
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.crest.rl.envs import OBSERVATIONS, make_eval_env
from mjnav.catalog import parse_name, resolve_scenes
from mjnav.episodes import RandomAgent, ShortestPathAgent, generate, load, run_episodes, spread
from mjnav.fileio import atomic_write

#: Seed of the train-split sample (the shipped val/test lists use mjnav.episodes.SEED).
TRAIN_SAMPLE_SEED = 7


def episode_list(
    split: str, n: int | None = None, *, train_scenes: Sequence[str] | None = None
) -> list[Any]:
    """The fixed episodes of ``split`` (first ``n`` spread across kinds).

    Raises:
        ValueError: unknown split, or ``train`` without ``train_scenes``.
    """
    if split == "train":
        if not train_scenes:
            raise ValueError(
                "split 'train' needs the training scenes (from the checkpoint or --scenes)"
            )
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
        eps = load(split)
    except FileNotFoundError:
        per_kind = 250 if n is None else math.ceil(n / 4)
        print(
            f"warning: no shipped {split} episode list; generating {per_kind} per kind",
            file=sys.stderr,
        )
        eps = generate(split, per_kind=per_kind)
    return spread(eps, n)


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
    p.add_argument(
        "--compact",
        action="store_true",
        help="write --json on one line, no spaces (how the rows in docs/results/ are stored)",
    )
    p.add_argument("--name", default=None, help="row name in the table")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def evaluate(
    agent_kind: str,
    *,
    split: str,
    checkpoint: str | None = None,
    episodes: int | None = None,
    scenes: Sequence[str] | str | None = None,
    max_steps: int | None = None,
    size: int | None = None,
    seed: int = 0,
    sample: bool = False,
    name: str | None = None,
    progress_bar: bool = False,
) -> dict[str, Any]:
    """Run one agent over a fixed episode list; the summary (``mjnav eval --json``'s document).

    Args:
        agent_kind: ``checkpoint``, ``random`` or ``oracle``.
        split: ``train``, ``val`` or ``test`` (see the module docstring for the lists).
        checkpoint: Path of a ``last.pt`` / ``best.pt`` (for ``checkpoint``).
        episodes: First N episodes of the list, spread across kinds (None: all).
        scenes: Training scenes for ``split="train"`` (default: the checkpoint's).
        max_steps: Step limit per episode (None: the env's own limits).
        size: Render size for random/oracle (default 64; a checkpoint brings its own).
        seed: Seed of the random agent and of ``sample``.
        sample: Sample actions instead of greedy (a diagnostic, not the protocol).
        name: Row name (default: the variant, or the agent kind).
        progress_bar: Show a tqdm bar (episodes done, successes) on stderr.

    Raises:
        ValueError: bad split or scenes, or an unreadable checkpoint (``CheckpointError``).
    """
    import torch

    from agents.crest.repo import file_sha256
    from agents.crest.rl import checkpoint as ckpt
    from mjnav.metrics import summarize_by_kind

    if agent_kind == "checkpoint":
        if not checkpoint:
            raise ValueError("agent 'checkpoint' needs a checkpoint path")
        doc = ckpt.load(checkpoint)
        train_scenes = scenes or doc["env"]["scenes"]
        size = int(doc["env"]["render_size"])
        # A learned detector runs in the agent on rgb: the env renders no ground-truth labels.
        learned = doc["env"].get("perception", "gt") != "gt"
        observations = ("rgb", "target") if learned else OBSERVATIONS
    elif agent_kind in ("random", "oracle"):
        train_scenes = scenes
        size = size or 64
        observations = ("target",)  # random and oracle need no image: nothing is rendered
    else:
        raise ValueError(f"unknown agent {agent_kind!r}; valid: checkpoint, random, oracle")
    if isinstance(train_scenes, str) and "," in train_scenes:
        train_scenes = [s.strip() for s in train_scenes.split(",") if s.strip()]
    eps = episode_list(split, episodes, train_scenes=train_scenes)
    env = make_eval_env(observations, size, max_steps)
    try:
        if agent_kind == "checkpoint":
            from agents.crest.agent import load_agent

            torch.manual_seed(seed)
            agent: Any = load_agent(checkpoint, env, deterministic=not sample)
            name = name or f"{doc['variant']}{' sampled' if sample else ''}"
        elif agent_kind == "random":
            agent, name = RandomAgent(seed=seed), name or "random"
        else:
            agent, name = ShortestPathAgent(env), name or "oracle"
        bar = _ProgressBar(len(eps), f"eval {split}") if progress_bar else None
        try:
            records = run_episodes(env, agent, eps, progress=bar)
        finally:
            if bar is not None:
                bar.close()
    finally:
        env.close()
    return {
        **summarize_by_kind(records),
        "split": split,
        "agent": agent_kind,
        "name": name,
        "greedy": not sample,
        "checkpoint": checkpoint,
        # Ties a stored result (e.g. models/checkpoints/crest_test.json) to the exact weights.
        "checkpoint_sha256": file_sha256(checkpoint) if agent_kind == "checkpoint" else None,
        "step": int(doc.get("step", 0)) if agent_kind == "checkpoint" else None,
        "max_steps": max_steps,
        "records": records,
    }


class _ProgressBar:
    """tqdm over episodes with the running success count (a no-op without tqdm)."""

    def __init__(self, total: int, desc: str):
        try:
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - tqdm ships with the agent extra
            self._bar = None
        else:
            self._bar = tqdm(total=total, unit="ep", desc=desc, file=sys.stderr)
        self._successes = 0

    def __call__(self, record: dict[str, Any]) -> None:
        self._successes += bool(record["success"])
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix(success=f"{self._successes}/{self._bar.n}", refresh=False)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def format_result(result: dict[str, Any]) -> str:
    """The result as the paper's Table 1 layout, overall and per scene kind."""
    from mjnav.metrics import format_table

    rows = {result["name"]: result}
    rows.update({f"  {k}": v for k, v in result["per_kind"].items()})
    return format_table(rows, title=f"split {result['split']}, {len(result['records'])} episodes")


def write_json(result: dict[str, Any], path: str | Path, *, compact: bool = False) -> None:
    """Write `result` atomically as strict JSON (NaN, e.g. an empty L>=5 SPL, as null).

    `compact` writes one line without spaces (a 1000-episode result: 186 kB instead of 232 kB):
    the form in which the rows under docs/results/ are committed, so that they diff as one line.
    """
    layout: dict[str, Any] = {"separators": (",", ":")} if compact else {"indent": 1}
    with atomic_write(path) as f:
        f.write(json.dumps(_finite(result), default=str, **layout) + "\n")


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

    torch.set_num_threads(max(1, args.threads))
    t0 = time.perf_counter()
    try:
        result = evaluate(
            agent_kind,
            split=args.split,
            checkpoint=args.checkpoint,
            episodes=args.episodes,
            scenes=args.scenes,
            max_steps=args.max_steps,
            size=args.size,
            seed=args.seed,
            sample=args.sample,
            name=args.name,
            progress_bar=not args.quiet,
        )
    except ValueError as err:  # CheckpointError is a ValueError
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return 130
    print(format_result(result))
    print(f"({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    if args.json_out:
        write_json(result, args.json_out, compact=args.compact)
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
