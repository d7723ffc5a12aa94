"""``mjnav eval``: score an agent on a fixed episode list and print the paper's Table 1 layout.

Any agent: ``--agent random``, ``--agent oracle``, ``--checkpoint PATH`` (a CResT checkpoint: the
``agent`` extra) or ``--agent PKG.MODULE:NAME`` (a user's callable ``NAME(env, **kwargs)`` that
returns an object with ``act(obs, info)``; ``mjnav.episodes.registry``). The lists and the
protocol are ``mjnav.episodes.scoring``'s.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from mjnav.episodes.registry import AGENT_SPECS, is_entry_point, parse_agent_kwargs

#: Program name in usage and help.
PROG = "mjnav eval"


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    """The argument parser; ``prog`` is the name shown in usage and help."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Score an agent (a CResT checkpoint, a reference agent or your own) on a "
        "fixed episode list; prints the paper's Table 1 layout overall and per scene kind.",
    )
    p.add_argument("--checkpoint", help="a CResT last.pt / best.pt (agents.crest.train)")
    p.add_argument(
        "--agent",
        default=None,
        help=f"{AGENT_SPECS}, or checkpoint with --checkpoint (the default when it is given)",
    )
    p.add_argument(
        "--agent-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="keyword arguments for a PKG.MODULE:NAME agent (values are Python literals or "
        "strings)",
    )
    p.add_argument(
        "--split",
        choices=["train", "val", "test", "houses:val", "houses:test"],
        default="val",
        help="episode list (default val; houses:val / houses:test: the fixed house sets)",
    )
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
        "--size",
        type=int,
        default=None,
        help="render size (default: 64 for random/oracle, 224 for PKG.MODULE:NAME; a "
        "checkpoint brings its own)",
    )
    p.add_argument(
        "--observations",
        default="rgb,target",
        help="observation keys for a PKG.MODULE:NAME agent (default rgb,target)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the random agent and --sample")
    p.add_argument(
        "--sample",
        action="store_true",
        help="sample a checkpoint's actions instead of greedy (not the protocol; a diagnostic)",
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
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes that replay the list, split by scene, each with its own env and agent "
        "(default 1; up to the cores: the same row for a greedy checkpoint or the oracle, "
        "while the random agent and --sample draw per process)",
    )
    p.add_argument("--name", default=None, help="row name in the table")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _run(args: argparse.Namespace, agent: str) -> dict[str, Any]:
    from mjnav.episodes.scoring import evaluate_agent, evaluate_reference

    kwargs = parse_agent_kwargs(args.agent_kwargs)
    user = is_entry_point(agent)
    if kwargs and not user:
        raise ValueError(f"--agent-kwargs is for PKG.MODULE:NAME agents, not {agent!r}")
    if agent == "checkpoint" or agent.startswith("checkpoint:"):
        path = args.checkpoint if agent == "checkpoint" else agent.split(":", 1)[1]
        try:
            import torch

            from agents.crest.evaluate import evaluate
        except ImportError as err:
            raise ImportError(
                f"a CResT checkpoint needs the agent extra (pip install 'mjnav[agent]') and "
                f"this repository's agents package: {err}"
            ) from err
        torch.set_num_threads(max(1, args.threads))
        return evaluate(
            "checkpoint",
            split=args.split,
            checkpoint=path,
            episodes=args.episodes,
            scenes=args.scenes,
            max_steps=args.max_steps,
            seed=args.seed,
            sample=args.sample,
            name=args.name,
            progress_bar=not args.quiet,
            workers=args.workers,
        )
    if args.sample:
        raise ValueError("--sample is for a checkpoint")
    if not user and agent not in ("random", "oracle"):
        raise ValueError(f"unknown agent {agent!r}; valid: {AGENT_SPECS}")
    if not user:
        return evaluate_reference(
            agent,
            split=args.split,
            episodes=args.episodes,
            scenes=args.scenes,
            max_steps=args.max_steps,
            size=args.size,
            seed=args.seed,
            name=args.name,
            progress_bar=not args.quiet,
            workers=args.workers,
        )
    result = evaluate_agent(
        agent,
        split=args.split,
        episodes=args.episodes,
        scenes=args.scenes,
        observations=tuple(k.strip() for k in args.observations.split(",") if k.strip()),
        render_size=args.size or 224,
        max_steps=args.max_steps,
        name=args.name,
        seed=args.seed,
        agent_kwargs=kwargs,
        progress_bar=not args.quiet,
        workers=args.workers,
    )
    result["agent"] = agent
    return result


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point of ``mjnav eval``; returns the exit status."""
    from mjnav.episodes.scoring import format_result, write_json

    args = build_parser(prog).parse_args(argv)
    agent = args.agent or ("checkpoint" if args.checkpoint else None)
    if agent is None:
        print(f"error: give --checkpoint PATH or --agent {AGENT_SPECS}", file=sys.stderr)
        return 2
    if agent == "checkpoint" and not args.checkpoint:
        print("error: --agent checkpoint needs --checkpoint PATH", file=sys.stderr)
        return 2
    if args.episodes is not None and args.episodes < 1:
        print("error: --episodes must be >= 1", file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"error: --workers must be >= 1, got {args.workers}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        result = _run(args, agent)
    except (ValueError, ImportError) as err:  # CheckpointError is a ValueError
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
