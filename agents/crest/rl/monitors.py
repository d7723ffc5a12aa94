"""What the trainer watches beside the losses: lost targets, a blind visual pathway, the pose
cache. Each monitor returns the scalars it adds to a val eval's row (``metrics.jsonl`` and
``train.rrd``) and warns once on stderr when something goes wrong that no loss shows."""

from __future__ import annotations

import sys
from collections import Counter, defaultdict, deque
from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import torch

from agents.crest.model.policy import pathway_stats
from mjnav.catalog import CATEGORIES

#: Training episodes kept per target category for ``lost_targets`` (the last ones).
TARGET_WINDOW = 100
#: A target is judged only once this many of its episodes are in its window.
TARGET_MIN_EPISODES = 30
#: ... and only while the policy succeeds in at least this share of all its recent episodes.
TARGET_MIN_OVERALL = 0.3
#: Greedy val episodes kept per category, over the periodic evals (40 episodes each, 5 of them
#: with a GarbageCan): short, so that a category lost for three evals has a window of zeros.
VAL_TARGET_WINDOW = 15
#: A category's greedy val window is judged from this many episodes on.
VAL_TARGET_MIN_EPISODES = 10
#: ... and kept only for categories with this many distinct episodes in the eval's list (the
#: evals replay the same episodes: one hard episode failed ten times is not a lost target).
#: On the house val list (``--eval-split houses:val``, targets drawn from whole houses) the
#: first 40 episodes spread over 20 categories, and only 4 reach it: there the training
#: episodes' watch (``TARGET_WINDOW``) is the one that covers the categories.
VAL_TARGET_MIN_DISTINCT = 3


class Finished(NamedTuple):
    """One finished training episode."""

    success: float
    ret: float
    length: float
    target: int
    """Index into ``CATEGORIES``."""


def lost_targets(
    by_target: dict[int, deque[float]],
    overall: float,
    min_episodes: int = TARGET_MIN_EPISODES,
    min_overall: float = TARGET_MIN_OVERALL,
) -> list[str]:
    """Names of the target categories the policy has stopped finding.

    A policy can lose one target while it solves the others, and its overall SR hides it
    (docs/results.md, "Two seeds of crest at 2 M steps"). A category counts as
    lost when none of its last ``min_episodes`` or more episodes succeeded while the policy
    succeeds in at least ``min_overall`` of all its recent episodes (below that it has not
    learnt yet, and zeros say nothing). The trainer asks this of its training episodes
    (sampled actions, training scenes) and of the periodic greedy val episodes (unseen scenes).

    Args:
        by_target: success (1.0 or 0.0) of each recent episode, per category index.
        overall: the success rate over all recent episodes.
    """
    if overall < min_overall:
        return []
    return [
        CATEGORIES[t]
        for t, window in sorted(by_target.items())
        if len(window) >= min_episodes and not any(window)
    ]


class TargetWatch:
    """Per-category success windows of the training episodes and of the greedy val episodes;
    warns when a category is lost (``lost_targets``), which the overall SR hides.

    Attributes:
        training: success of the last ``TARGET_WINDOW`` training episodes, per category.
        val: success of the last ``VAL_TARGET_WINDOW`` val episodes, per category watched.
    """

    def __init__(self) -> None:
        self.training: defaultdict[int, deque[float]] = defaultdict(
            lambda: deque(maxlen=TARGET_WINDOW)
        )
        self.val: defaultdict[int, deque[float]] = defaultdict(
            lambda: deque(maxlen=VAL_TARGET_WINDOW)
        )
        self._watched: set[str] = set()
        self._warned: set[tuple[str, str]] = set()

    def watch_val_list(self, episodes: Sequence[Any]) -> None:
        """Watch the categories with ``VAL_TARGET_MIN_DISTINCT`` episodes in the eval's list."""
        distinct = Counter(e.target for e in episodes)
        self._watched = {c for c, n in distinct.items() if n >= VAL_TARGET_MIN_DISTINCT}

    def add_training(self, finished: Iterable[Finished]) -> None:
        for f in finished:
            self.training[f.target].append(f.success)

    def add_val(self, records: Iterable[dict[str, Any]]) -> None:
        for rec in records:
            if rec["target"] in self._watched:
                self.val[CATEGORIES.index(rec["target"])].append(float(rec["success"]))

    def health(self, step: int, overall: float, val_success: float) -> dict[str, float]:
        """``target_success_min``, the lowest training SR of any category with at least
        ``TARGET_MIN_EPISODES`` episodes in its window, and ``val_target_success_min``, the same
        over the greedy val windows (judged from ``VAL_TARGET_MIN_EPISODES``). Warns once per
        category and kind of episode that the policy does not find it, and again after a
        success in its window (lost, found, lost again). The windows start empty in a resumed
        run.

        Args:
            step: the run's step, for the warning.
            overall: the training SR over the recent episodes.
            val_success: this eval's val SR.
        """
        checks = (
            ("target_success_min", "training", self.training, overall, TARGET_MIN_EPISODES),
            (
                "val_target_success_min",
                "greedy val",
                self.val,
                val_success,
                VAL_TARGET_MIN_EPISODES,
            ),
        )
        out: dict[str, float] = {}
        for key, kind, windows, rate, min_episodes in checks:
            judged = [w for w in windows.values() if len(w) >= min_episodes]
            if not judged:
                continue
            out[key] = min(sum(w) / len(w) for w in judged)
            self._warned -= {(kind, CATEGORIES[t]) for t, w in windows.items() if any(w)}
            for name in lost_targets(windows, rate, min_episodes=min_episodes):
                if (kind, name) in self._warned:
                    continue
                self._warned.add((kind, name))
                n = len(windows[CATEGORIES.index(name)])
                print(
                    f"\nwarning: at step {step} none of the last {n} {kind} episodes with "
                    f"target {name} succeeded, while {rate:.2f} of all recent ones did: the "
                    "policy does not find this target (lost, or never learnt); docs/results.md, "
                    "'Two seeds of crest at 2 M steps'",
                    file=sys.stderr,
                )
        return out


class PathwayWatch:
    """``live_units`` and ``token_spread`` of the visual pathway (``pathway_stats``), not in
    ``log.csv``, whose columns a resumed run keeps. The first time no unit is live it warns: the
    policy has gone blind, which no loss shows."""

    def __init__(self) -> None:
        self._warned = False

    def health(self, policy: torch.nn.Module, obs: dict[str, Any], step: int) -> dict[str, float]:
        """The stats on ``obs`` (the last rollout's observations), the policy in eval mode."""
        training = policy.training
        policy.eval()
        try:
            with torch.no_grad():
                stats = pathway_stats(*policy.visual_pathway(obs))
        finally:
            policy.train(training)
        if stats["live_units"] == 0.0 and not self._warned:
            self._warned = True
            print(
                f"\nwarning: at step {step} no unit of the state embedding is active on "
                "the last rollout's observations: the policy is blind (it acts on the target "
                "shortcut and its memory alone, and no gradient reaches its encoder); "
                "docs/results.md, 'What the agents see, and what PPO sees'",
                file=sys.stderr,
            )
        return {"live_units": stats["live_units"], "token_spread": stats["token_spread"]}


def cache_health(envs: Any) -> dict[str, float]:
    """The env workers' pose caches (learned perception): hit rate over the run and MB held."""
    st = envs.perception_cache_stats()
    return {"perception_cache_hit_rate": st["hit_rate"], "perception_cache_mb": st["mb"]}
