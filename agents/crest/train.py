"""``python -m agents.crest.train``: one-stage recurrent-PPO training, data-parallel under torchrun.

The command line of ``agents.crest.rl``: it resolves a preset with the flags (or a checkpoint's
config with ``--resume``) and runs ``rl.trainer.Trainer``. With ``torchrun --nproc-per-node N``
the ranks average gradients every minibatch (DD-PPO, Wijmans et al. 2020).

Outputs in ``--out``: ``last.pt`` (every ``checkpoint_every`` updates, at the end and on Ctrl-C),
``best.pt`` (best val success rate), ``config.json``, ``log.csv`` and ``metrics.jsonl``
(always), ``tb/`` (if TensorBoard is installed), ``train.rrd`` (if rerun-sdk is installed).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import Any

from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl import presets
from agents.crest.rl.presets import TrainConfig
from agents.crest.rl.trainer import Trainer

#: Program name in usage and help when run as a module (``mjnav train`` passes its own).
PROG = "python -m agents.crest.train"


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    """The argument parser; ``prog`` is the name shown in usage and help."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Train a CResT variant with recurrent PPO on mjnav (one stage, from "
        "scratch, or from another run's weights with --init-from). Run under "
        "`torchrun --nproc-per-node N` for data-parallel training.",
    )
    p.add_argument(
        "--preset",
        default="quick",
        choices=list(presets.PRESETS),
        help="quick (2-core CPU, ~20 min) or paper (Sec. 4.1, GPUs); default quick",
    )
    p.add_argument("--out", required=True, help="run folder (checkpoints, logs, train.rrd)")
    p.add_argument(
        "--resume",
        nargs="?",
        const="",
        default=None,
        metavar="CKPT",
        help="continue from CKPT (default OUT/last.pt); the config comes from it",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--profile",
        action="store_true",
        help="time every part of the run (env, act, storage, update forward/backward/optimiser, "
        "eval, logging, checkpoints) and, first, the vector env alone; writes OUT/profile.json",
    )
    p.add_argument(
        "--stop-at",
        type=int,
        default=None,
        metavar="STEP",
        help="stop (saving last.pt and step_N.pt) after the update that reaches STEP env "
        "steps, without touching the budget: the learning rate still decays over --total-steps, "
        "so a run stopped at 1 M of a 2 M schedule matches the 2 M run's checkpoint at 1 M; "
        "continue later with --resume",
    )
    p.add_argument(
        "--print-config", action="store_true", help="print the resolved config as JSON and exit"
    )
    presets.add_config_arguments(p)
    return p


def _resolve_config(args: argparse.Namespace) -> tuple[TrainConfig, dict[str, Any] | None]:
    """The run's config and, when resuming, the checkpoint document."""
    overrides = presets.overrides_from_args(args)
    if args.resume is None:
        return presets.resolve(args.preset, overrides), None
    path = Path(args.resume or Path(args.out) / "last.pt")
    doc = ckpt.load(path)
    try:
        saved = TrainConfig.from_dict(doc["train_config"])
    except (TypeError, ValueError) as err:
        raise ckpt.CheckpointError(
            f"checkpoint {path} has a train config this code cannot use: {err}"
        ) from err
    if "model" in overrides:
        overrides["model"] = {**saved.model, **overrides["model"]}
    cfg = dataclasses.replace(saved, **overrides)
    # (fields, what the saved values are, what to do instead): the checkpoint fixes them.
    fixed = (
        (presets.STRUCTURAL_FIELDS, "the checkpoint is", "; start a new --out instead"),
        (
            presets.EVAL_LIST_FIELDS,
            "its best.pt was chosen on",
            ", and a resume compares new scores with that one; keep them, or start a new "
            "--out (--init-from its last.pt) to choose on another list",
        ),
    )
    for fields, saved_as, instead in fixed:
        changed = [f for f in fields if getattr(cfg, f) != getattr(saved, f)]
        if changed:
            raise ckpt.CheckpointError(
                f"cannot resume {path} with a different {', '.join(changed)}: {saved_as} "
                + ", ".join(f"{f}={getattr(saved, f)!r}" for f in changed)
                + instead
            )
    return cfg, doc


def main(argv: list[str] | None = None, prog: str = PROG) -> int:
    """Entry point of ``python -m agents.crest.train`` / ``mjnav train``; returns the status."""
    args = build_parser(prog).parse_args(argv)
    try:
        cfg, doc = _resolve_config(args)
    except (ValueError, ckpt.CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.print_config:
        print(json.dumps(cfg.to_dict(), indent=2))
        return 0
    try:
        trainer = Trainer(
            cfg,
            Path(args.out),
            doc,
            quiet=args.quiet,
            profile=args.profile,
            stop_at=args.stop_at,
        )
    except (ValueError, FileNotFoundError, ckpt.CheckpointError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return trainer.run()


def quick_demo(
    out_dir: str | os.PathLike[str],
    minutes: float = 10.0,
    *,
    variant: str = "crest",
    seed: int = 0,
    quiet: bool = False,
) -> Path:
    """Train the quick preset for ``minutes`` of wall time; returns the best (else last) checkpoint.

    Raises:
        RuntimeError: if training fails.
    """
    out = Path(out_dir)
    argv = [
        "--preset",
        "quick",
        "--variant",
        variant,
        "--out",
        str(out),
        "--seed",
        str(seed),
        "--time-limit-min",
        str(minutes),
        "--total-steps",
        "none",
    ]
    if quiet:
        argv.append("--quiet")
    code = main(argv)
    if code != 0:
        raise RuntimeError(f"training failed with exit status {code}")
    best = out / "best.pt"
    return best if best.exists() else out / "last.pt"


if __name__ == "__main__":
    sys.exit(main())
