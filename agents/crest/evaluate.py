"""``python -m agents.crest.evaluate`` (``mjnav eval``): greedy evaluation of a CResT checkpoint on
fixed episodes, in the paper's Table 1 layout.

The checkpoint brings its env: render size, scenes and perception (a learned detector runs in the
agent on ``rgb``, and the env then renders no ground-truth labels). The episode lists, the loop and
the report are ``mjnav.episodes.scoring``'s, shared with every other agent (``mjnav eval --agent
random | oracle | PKG.MODULE:NAME``).
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Sequence
from typing import Any

from agents.crest.rl.envs import OBSERVATIONS
from mjnav.commands.evaluate import build_parser
from mjnav.episodes.scoring import (
    TRAIN_SAMPLE_SEED,
    check_picklable,
    episode_list,
    evaluate_reference,
    format_result,
    make_scoring_env,
    score_in_workers,
    write_json,
)

__all__ = [
    "TRAIN_SAMPLE_SEED",
    "build_parser",
    "episode_list",
    "evaluate",
    "format_result",
    "main",
    "write_json",
]

#: Program name in usage and help when run as a module (``mjnav eval`` passes its own).
PROG = "python -m agents.crest.evaluate"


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
    workers: int = 1,
) -> dict[str, Any]:
    """Run one agent over a fixed episode list; the summary (``mjnav eval --json``'s document).

    Args:
        agent_kind: ``checkpoint``, ``random`` or ``oracle``.
        split: ``train``, ``val`` or ``test`` (``mjnav.episodes.scoring`` describes the lists).
        checkpoint: Path of a ``last.pt`` / ``best.pt`` (for ``checkpoint``).
        episodes: First N episodes of the list, spread across kinds (None: all).
        scenes: Training scenes for ``split="train"`` (default: the checkpoint's).
        max_steps: Step limit per episode (None: the env's own limits).
        size: Render size for random/oracle (default 64; a checkpoint brings its own).
        seed: Seed of the random agent and of ``sample``.
        sample: Sample actions instead of greedy (a diagnostic, not the protocol).
        name: Row name (default: the variant, or the agent kind).
        progress_bar: Show a tqdm bar (episodes done, successes) on stderr.
        workers: Processes that replay the list, split by scene, each loading the checkpoint
            with this process's torch thread count (``mjnav.episodes.scoring.score_in_workers``):
            a greedy checkpoint's row is the same for any number.

    Raises:
        ValueError: bad split or scenes, or an unreadable checkpoint (``CheckpointError``).
    """
    if agent_kind in ("random", "oracle"):
        return evaluate_reference(
            agent_kind,
            split=split,
            episodes=episodes,
            scenes=scenes,
            max_steps=max_steps,
            size=size,
            seed=seed,
            name=name,
            progress_bar=progress_bar,
            workers=workers,
        )
    if agent_kind != "checkpoint":
        raise ValueError(f"unknown agent {agent_kind!r}; valid: checkpoint, random, oracle")
    if not checkpoint:
        raise ValueError("agent 'checkpoint' needs a checkpoint path")
    import torch

    from agents.crest.repo import file_sha256
    from agents.crest.rl import checkpoint as ckpt

    doc = ckpt.load(checkpoint)
    # A learned detector runs in the agent on rgb: the env renders no ground-truth labels.
    learned = doc["env"].get("perception", "gt") != "gt"
    observations = ("rgb", "target") if learned else OBSERVATIONS
    eps = episode_list(split, episodes, train_scenes=scenes or doc["env"]["scenes"])
    name = name or f"{doc['variant']}{' sampled' if sample else ''}"
    build = functools.partial(
        _build_checkpoint_agent,
        checkpoint,
        observations,
        int(doc["env"]["render_size"]),
        max_steps,
        seed,
        sample,
        torch.get_num_threads(),
    )
    if workers > 1:
        check_picklable(build, checkpoint)
    # One worker builds and scores in this process (``run_episodes_parallel``).
    result = score_in_workers(
        build,
        eps,
        workers=workers,
        name=name,
        split=split,
        max_steps=max_steps,
        progress_bar=progress_bar,
    )
    return {
        **result,
        "agent": agent_kind,
        "greedy": not sample,
        "checkpoint": checkpoint,
        # Ties a stored result (e.g. models/checkpoints/crest_test.json) to the exact weights.
        "checkpoint_sha256": file_sha256(checkpoint),
        "step": int(doc.get("step", 0)),
        "observations": list(observations),
    }


def _build_checkpoint_agent(
    checkpoint: str,
    observations: tuple[str, ...],
    render_size: int,
    max_steps: int | None,
    seed: int,
    sample: bool,
    threads: int,
) -> tuple[Any, Any]:
    """The scoring env and the checkpoint's agent in it (``evaluate``'s builder: in this
    process, or in each worker with the caller's torch thread count)."""
    import torch

    from agents.crest.agent import load_agent

    torch.set_num_threads(threads)
    env = make_scoring_env(observations, render_size, max_steps)
    try:
        torch.manual_seed(seed)
        return env, load_agent(checkpoint, env, deterministic=not sample)
    except BaseException:
        env.close()
        raise


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point of ``python -m agents.crest.evaluate``: ``mjnav eval``'s command line."""
    from mjnav.commands.evaluate import main as eval_main

    return eval_main(argv, prog)


if __name__ == "__main__":
    sys.exit(main())
