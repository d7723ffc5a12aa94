"""``python -m agents.crest.tools.diagnose_policy``: what a trained policy sees, and PPO's noise.

It collects rollouts with a checkpoint's policy the way the trainer does (its config and
collection code, ``sync`` envs on its training scenes) and measures three things on them.

**The visual pathway.** The state embedding (VTNet's per-token MLP, Linear-ReLU-Linear-ReLU,
after the transformer) is where everything the agent sees enters the LSTM; the target
shortcut and the previous action go round it. ``live units`` is the share of its outputs that
are > 0 on at least one collected observation: at 0 the agent is blind (the LSTM gets zeros
whatever the image and detections are, and no gradient reaches the transformer any more).
``token spread`` is the transformer output's std across observations over its mean |value|:
near 0, the tokens no longer depend on the input.

**The train/eval mode gap of PPO's ratio.** The trainer collects rollouts in ``eval()`` mode
(no Random Mask, no dropout) and runs the update in ``train()`` mode (both on), so the first
minibatch's ratio ``pi_train(a|s) / pi_eval(a|s)`` is not 1 although no weight has changed.
The same actions are re-scored with the same weights in four modes, and each gets the share of
samples whose ratio is already outside PPO's clip range (the update's ``clip_frac`` at zero
step: those samples pass no gradient that would move them further), the mean approximate KL
and the mean |log ratio|:

- ``eval``: as collected (the check: ~0, up to the float noise of batched vs stepwise forward);
- ``train``: mask and dropout on, what the update sees;
- ``mask only`` and ``dropout only``: one of the two on, to say which one makes the gap.

**Each target.** The training episodes that end in the rollouts, per target category:
``lost targets`` names those the policy does not find (``agents.crest.rl.monitors.lost_targets``,
the trainer's own check: 30 or more episodes and none a success while the policy succeeds in
0.3 of all), and ``worst`` gives the lowest SR of a category with 10 or more episodes. Give it
enough rollouts for that: crest seed 1 at 2 M steps, whose lost GarbageCan this found, needed
20 rollouts of 8 envs (416 episodes, 50 with a GarbageCan).

**A blinded copy.** ``--write-blind OUT.pt`` writes the first checkpoint with its state
embedding cut (last Linear's weight 0, bias -1: the ReLU gives 0 on every input, the state a
dead pathway is in), weights and configs only like ``tools.export``. ``mjnav eval`` on it says
how much of a live agent's score comes through its visual pathway, against the shortcut and the
LSTM alone.

    python -m agents.crest.tools.diagnose_policy models/checkpoints/crest_1m.pt \\
        runs/cpu-nomask-seed0/last.pt --rollouts 8
    python -m agents.crest.tools.diagnose_policy models/checkpoints/crest_1m.pt \\
        --rollouts 0 --write-blind runs/crest_1m_blind.pt
    python -m agents.crest.tools.diagnose_policy runs/cpu-crest-seed1/step_2000384.pt \\
        --rollouts 20 --envs 8
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
from collections import defaultdict, deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch import Tensor, nn

from agents.crest.model.policy import pathway_stats
from agents.crest.model.random_mask import RandomMask
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl.presets import TrainConfig
from mjnav.catalog import CATEGORIES

if TYPE_CHECKING:  # the trainer is imported lazily: --help stays light
    from agents.crest.rl.trainer import Trainer

#: The modes re-scored, in print order: (name, Random Mask on, dropout on).
MODES: tuple[tuple[str, bool, bool], ...] = (
    ("eval", False, False),
    ("train", True, True),
    ("mask only", True, False),
    ("dropout only", False, True),
)


@contextmanager
def scoring_mode(policy: nn.Module, mask: bool, dropout: bool) -> Iterator[None]:
    """``policy.train(dropout)`` (the policy's own switch, which keeps a frozen backbone in
    eval mode), then every ``RandomMask`` in training mode iff ``mask``; eval mode after.

    ``dropout`` is thus everything ``train()`` turns on but the mask: dropout, and batch norm's
    batch statistics in an unfrozen CNN that has batch norm (the CPU presets freeze theirs)."""
    policy.train(dropout)
    for m in policy.modules():
        if isinstance(m, RandomMask):
            m.train(mask)
    try:
        yield
    finally:
        policy.eval()


def gap_stats(log_ratio: Tensor, clip: float) -> dict[str, float]:
    """PPO's diagnostics of a log ratio: ``clip_frac`` (|ratio - 1| > clip), ``approx_kl``
    ((r - 1) - log r, the trainer's estimator) and the mean |log ratio|."""
    ratio = log_ratio.exp()
    return {
        "clip_frac": float(((ratio - 1).abs() > clip).float().mean()),
        "approx_kl": float(((ratio - 1) - log_ratio).mean()),
        "abs_log_ratio": float(log_ratio.abs().mean()),
    }


def blind_copy(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> Path:
    """Write ``src`` with its state embedding cut (its last ReLU outputs 0 on every input).

    What ``rl.checkpoint.export`` keeps (it can be evaluated and recorded, not resumed),
    written atomically; the ``meta`` says where it came from.

    Raises:
        CheckpointError: ``src`` is not a readable checkpoint.
    """
    doc = ckpt.load(src)
    prefix = "head.state_embedding."
    linears = sorted(
        {int(k[len(prefix) :].split(".")[0]) for k in doc["model"] if k.startswith(prefix)}
    )
    if not linears:
        raise ckpt.CheckpointError(f"{src}: no {prefix}* weights to cut")
    model = dict(doc["model"])
    last = f"{prefix}{linears[-1]}"
    model[f"{last}.weight"] = torch.zeros_like(model[f"{last}.weight"])
    model[f"{last}.bias"] = torch.full_like(model[f"{last}.bias"], -1.0)
    meta = {
        **dict(doc.get("meta") or {}),
        "blinded_from": str(src),
        "note": "state embedding cut by agents.crest.tools.diagnose_policy --write-blind",
    }
    return ckpt.save(dst, ckpt.exported(dict(doc, model=model), meta))


def measure(
    path: str | os.PathLike[str],
    *,
    rollouts: int = 4,
    num_envs: int = 4,
    draws: int = 4,
    seed: int = 0,
) -> dict[str, Any]:
    """Collect ``rollouts`` rollouts with a checkpoint's policy and measure them.

    Args:
        path: A checkpoint with its ``train_config`` (a run's ``last.pt``/``step_*.pt`` or an
            exported file).
        rollouts: Rollouts of the run's ``rollout_steps`` to collect.
        num_envs: Envs (``sync``, in this process) instead of the run's; a multiple of the
            run's ``minibatches``.
        draws: Mask/dropout draws per rollout and mode (the train-mode scores are random).
        seed: Seeds the env resets and the draws.

    Returns:
        ``{"checkpoint", "variant", "step", "samples", "clip", "pathway": stats,
        "modes": {name: stats}}``, the stats averaged over rollouts (and draws).
    """
    # Imported here: the trainer pulls in the env stack, which ``--help`` does not need.
    from agents.crest.rl.trainer import Trainer

    if rollouts < 1 or num_envs < 1 or draws < 1:
        raise ValueError(
            f"rollouts, num_envs and draws must be >= 1, got {rollouts}, {num_envs}, {draws}"
        )
    doc = ckpt.load(path)  # refuses files without a train_config
    cfg = dataclasses.replace(
        TrainConfig.from_dict(dict(doc["train_config"])),
        num_envs=num_envs,
        vectorization="sync",
        pin_scenes=False,
        torch_threads=1,
        rollout_threads=None,
        seed=seed,
        device="cpu",  # a GPU run's checkpoint is measured here too
    )
    os.environ.setdefault("MUJOCO_GL", "egl")
    with tempfile.TemporaryDirectory() as tmp:  # the trainer writes there only in run()
        trainer = Trainer(cfg, Path(tmp), None, quiet=True)
        try:
            trainer.policy.load_state_dict(doc["model"])
            out = _measure(trainer, rollouts, draws, seed)
        finally:
            trainer.envs.close()
            trainer.dist.close()
    return {
        "checkpoint": str(path),
        "variant": doc["variant"],
        "step": int(doc.get("step", 0)),
        "samples": rollouts * cfg.rollout_steps * num_envs,
        "clip": cfg.clip,
        **out,
    }


def _measure(trainer: Trainer, rollouts: int, draws: int, seed: int) -> dict[str, Any]:
    """``measure``'s collection and scoring with a built trainer (closed by the caller)."""
    from agents.crest.rl.monitors import lost_targets
    from agents.crest.rl.rollout import Rollouts, first_carry

    policy, storage, n_env, cfg = trainer.policy, trainer.storage, trainer.cfg.num_envs, trainer.cfg
    seeds = [seed * 100_003 + 1 + i for i in range(n_env)]
    carry = first_carry(trainer.envs, policy, seeds, torch.device("cpu"))
    collector = Rollouts(
        policy,
        trainer.envs,
        storage,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        timer=trainer.timer,
        threads=cfg.rollout_threads or 0,
    )
    torch.manual_seed(seed)
    modes: dict[str, dict[str, float]] = {name: {} for name, _, _ in MODES}
    tokens, embeddings = [], []
    by_target: dict[int, deque[float]] = defaultdict(deque)
    for _ in range(rollouts):
        carry, finished = collector.collect(carry)  # leaves the policy in eval mode
        for f in finished:
            by_target[f.target].append(f.success)
        assert storage.state0 is not None
        with torch.no_grad():
            tok, emb = policy.visual_pathway(storage.obs)
        tokens.append(tok)
        embeddings.append(emb)
        for name, mask, dropout in MODES:
            n = draws if (mask or dropout) else 1
            with torch.no_grad(), scoring_mode(policy, mask, dropout):
                for _ in range(n):
                    log_prob, _, _ = policy.evaluate_actions(
                        storage.obs,
                        storage.state0,
                        storage.starts,
                        storage.actions,
                        storage.prev_actions,
                    )
                    stats = gap_stats(log_prob - storage.log_probs, trainer.cfg.clip)
                    for k, v in stats.items():
                        modes[name][k] = modes[name].get(k, 0.0) + v / (n * rollouts)
    n_episodes = sum(len(w) for w in by_target.values())
    overall = sum(sum(w) for w in by_target.values()) / max(n_episodes, 1)
    judged = {CATEGORIES[t]: sum(w) / len(w) for t, w in by_target.items() if len(w) >= 10}
    worst = min(judged.items(), key=lambda kv: kv[1]) if judged else None
    return {
        "pathway": pathway_stats(torch.cat(tokens), torch.cat(embeddings)),
        "modes": modes,
        "targets": {
            "episodes": n_episodes,
            "success": overall,
            "worst": worst,
            "lost": lost_targets(by_target, overall),
        },
    }


def format_table(results: Sequence[dict[str, Any]]) -> str:
    """The measurements as two text tables, one row per checkpoint (and mode)."""
    name_w = 44

    def label(r: dict[str, Any]) -> str:
        return f"{Path(r['checkpoint']).as_posix()[-name_w:]:<{name_w}}{r['variant']:>14}"

    lines = [
        "Visual pathway on the collected observations (live units: share of the state",
        "embedding's ReLU outputs > 0 on at least one; 0 = blind).",
        "",
        f"{'checkpoint':<{name_w}}{'variant':>14}{'step':>10}"
        f"{'live units':>12}{'token spread':>14}{'mean |emb|':>12}",
    ]
    for r in results:
        p = r["pathway"]
        lines.append(
            f"{label(r)}{r['step']:>10}{p['live_units']:>12.3f}{p['token_spread']:>14.4f}"
            f"{p['embedding_mean']:>12.4f}"
        )
    lines += [
        "",
        "Zero-step PPO ratio pi_mode(a|s) / pi_eval(a|s) on rollouts collected in eval mode",
        "(same weights; clip_frac = share of samples with |ratio - 1| > clip).",
        "",
        f"{'checkpoint':<{name_w}}{'variant':>14}  {'mode':<13}"
        f"{'clip_frac':>10}{'approx_kl':>11}{'|log r|':>9}",
    ]
    for r in results:
        for name, _, _ in MODES:
            s = r["modes"][name]
            lines.append(
                f"{label(r)}  {name:<13}{s['clip_frac']:>10.3f}{s['approx_kl']:>11.4f}"
                f"{s['abs_log_ratio']:>9.3f}"
            )
    lines.append(f"clip = {results[0]['clip']}; {results[0]['samples']} samples per checkpoint.")
    lines += [
        "",
        "The training episodes that ended in the rollouts, per target category (worst: lowest",
        "SR of a category with >= 10 episodes; lost: none of >= 30 succeeded).",
        "",
        f"{'checkpoint':<{name_w}}{'variant':>14}{'episodes':>10}{'SR':>7}  "
        f"{'worst':<22}lost targets",
    ]
    for r in results:
        t = r["targets"]
        worst = f"{t['worst'][0]} {t['worst'][1]:.2f}" if t["worst"] else "-"
        lost = ", ".join(t["lost"]) or "none"
        lines.append(f"{label(r)}{t['episodes']:>10}{t['success']:>7.2f}  {worst:<22}{lost}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Measure each checkpoint given and print the tables."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.crest.tools.diagnose_policy",
        description=__doc__.splitlines()[0].split(": ", 1)[1],
    )
    parser.add_argument("checkpoints", nargs="+", help="checkpoints with a train_config")
    parser.add_argument(
        "--rollouts",
        type=int,
        default=4,
        help="rollouts per checkpoint (0: none, with --write-blind)",
    )
    parser.add_argument("--envs", type=int, default=4, help="sync envs in this process")
    parser.add_argument("--draws", type=int, default=4, help="mask/dropout draws per rollout")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--write-blind",
        metavar="OUT.pt",
        help="also write the first checkpoint with its state embedding cut (for mjnav eval)",
    )
    args = parser.parse_args(argv)
    if args.rollouts == 0 and not args.write_blind:
        parser.error("--rollouts 0 measures nothing: give --write-blind, or rollouts >= 1")
    try:
        if args.write_blind:
            print(f"wrote {blind_copy(args.checkpoints[0], args.write_blind)}")
        if args.rollouts == 0:
            return
        results = [
            measure(p, rollouts=args.rollouts, num_envs=args.envs, draws=args.draws, seed=args.seed)
            for p in args.checkpoints
        ]
    except (ckpt.CheckpointError, ValueError) as err:
        parser.error(str(err))
    print(format_table(results))


if __name__ == "__main__":
    main()
