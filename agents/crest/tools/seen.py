"""``python -m agents.crest.tools.seen``: where a pixel agent loses, detector or policy?

Issue 28 asks, for an agent from pixels that falls short, for the evidence per stage: did the
detector see the target when the agent stood where DONE would have succeeded, and how often
did the policy succeed when it did? This replays fixed episodes greedily (as ``mjnav eval``)
with a checkpoint that reads a learned detector, and at every step asks the env's ground truth,
beside the agent and never to it, whether the agent stands in the success zone (the 1.5 m
visibility rule, ``NavMesh.visible``), and the detector whether it reports the target there
(its row's score at or above the detector's operating point). Each episode falls in one of:

- ``never in the zone``: the agent never stood where DONE would have succeeded (a search loss);
- ``in the zone, unseen``: it did, but the detector never reported the target there;
- ``in the zone, seen``: the detector reported it there at least once (a policy loss if failed).

It prints SR per group and per target category, with the detector's on-policy recall (the
share of in-zone steps where it reported the target)::

    python -m agents.crest.tools.seen --checkpoint models/checkpoints/crest_rgb.pt --split val
    python -m agents.crest.tools.seen --checkpoint models/checkpoints/crest_rgb.pt \\
        --perception models/perception/other.pt --episodes 200   # the same policy, another detector

``--perception`` swaps the detector under the same weights (a zero-shot check of a new detector;
the weights were trained on the checkpoint's own).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections import defaultdict
from typing import Any

import numpy as np

#: The groups of an episode, in the order they are printed.
GROUPS: tuple[str, ...] = ("never in the zone", "in the zone, unseen", "in the zone, seen")


class Watch:
    """Wraps a ``CrestAgent`` with a learned detector: runs the detector itself (so that its rows
    can be read), hands the agent the same observation, and records per step whether the agent
    stands in the success zone and whether the detector reports the target."""

    def __init__(self, agent: Any, env: Any) -> None:
        """Args: agent: a ``CrestAgent`` with ``perception`` set; env: the env it acts in."""
        if agent.perception is None:
            raise ValueError("the checkpoint reads ground-truth detections: nothing to watch")
        self.agent, self.env = agent, env
        self.threshold = agent.perception.score_threshold
        self.reset()

    def reset(self) -> None:
        """Start an episode's record (``run_episode`` calls it after ``env.reset``)."""
        self.agent.reset()
        self.in_zone, self.seen_in_zone, self.seen = 0, 0, 0

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> int:
        """Record this state, then the agent's action for it."""
        from agents.crest.perception.wrapper import apply_detector

        obs = apply_detector(self.agent.perception, obs)
        env = self.env.unwrapped
        target = int(env.target_index)
        reported = float(obs["detections"][target, 0]) >= self.threshold
        zone = bool(env.navmesh.visible(env.lattice_pose, target))
        self.in_zone += zone
        self.seen_in_zone += zone and reported
        self.seen += reported
        return self.agent.act(obs, info)

    def group(self) -> str:
        """The finished episode's group (``GROUPS``)."""
        if not self.in_zone:
            return GROUPS[0]
        return GROUPS[2] if self.seen_in_zone else GROUPS[1]


def analyse(
    checkpoint: str,
    *,
    split: str = "val",
    episodes: int | None = None,
    perception: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Replay the episodes and return the per-episode records and the grouped summary.

    Raises:
        ValueError: the checkpoint reads ground truth, or a bad split.
    """
    from agents.crest.agent import load_agent
    from agents.crest.perception import Detector
    from agents.crest.rl import checkpoint as ckpt
    from mjnav.episodes import run_episodes
    from mjnav.episodes.scoring import ProgressBar, episode_list, make_scoring_env

    doc = ckpt.load(checkpoint)
    if doc["env"].get("perception", "gt") == "gt":
        raise ValueError(
            f"checkpoint {checkpoint} reads ground-truth detections: nothing to watch "
            "(give a checkpoint trained on a learned detector)"
        )
    eps = episode_list(split, episodes, train_scenes=doc["env"]["scenes"])
    # rgb and target only reach the agent; the zone is asked of the env beside it.
    env = make_scoring_env(("rgb", "target"), int(doc["env"]["render_size"]), None)
    records: list[dict[str, Any]] = []
    bar = ProgressBar(len(eps), f"seen {split}") if progress else None

    def finished(rec: dict[str, Any]) -> None:
        """After each episode (the watch still holds its counts): its record, and the bar."""
        records.append(
            {
                "episode_id": rec["episode_id"],
                "target": rec["target"],
                "success": rec["success"],
                "group": watch.group(),
                "steps_in_zone": watch.in_zone,
                "steps_seen_in_zone": watch.seen_in_zone,
                "steps_seen": watch.seen,
            }
        )
        if bar is not None:
            bar(rec)

    try:
        agent = load_agent(checkpoint, env)
        if perception is not None:
            agent.perception = Detector.load(perception)
        watch = Watch(agent, env)
        run_episodes(env, watch, eps, progress=finished)
    finally:
        if bar is not None:
            bar.close()
        env.close()
    return {
        "checkpoint": checkpoint,
        "perception": perception or doc["env"].get("perception"),
        "split": split,
        "summary": summarise(records),
        "records": records,
    }


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """SR and episode counts per group, overall and per target; on-policy recall per target."""

    def rows(recs: list[dict[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {"episodes": len(recs), "success": _mean(recs)}
        for g in GROUPS:
            sub = [r for r in recs if r["group"] == g]
            out[g] = {"episodes": len(sub), "success": _mean(sub)}
        zone = sum(r["steps_in_zone"] for r in recs)
        seen = sum(r["steps_seen_in_zone"] for r in recs)
        out["on_policy_recall"] = seen / zone if zone else None
        return out

    per_target: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        per_target[r["target"]].append(r)
    return {
        "overall": rows(records),
        "per_target": {t: rows(v) for t, v in sorted(per_target.items())},
    }


def _mean(recs: list[dict[str, Any]]) -> float | None:
    return float(np.mean([r["success"] for r in recs])) if recs else None


def format_summary(summary: dict[str, Any]) -> str:
    """A Markdown table: one row overall, then one per target."""

    def cell(part: dict[str, Any]) -> str:
        sr = "-" if part["success"] is None else f"{part['success']:.2f}"
        return f"{sr} ({part['episodes']})"

    head = "| target | SR (episodes) | " + " | ".join(f"{g}: SR (episodes)" for g in GROUPS)
    lines = [head + " | on-policy recall |", "| --- " + "| ---: " * (len(GROUPS) + 2) + "|"]
    items = [("all", summary["overall"]), *summary["per_target"].items()]
    for name, part in items:
        recall = "-" if part["on_policy_recall"] is None else f"{part['on_policy_recall']:.2f}"
        cells = " | ".join(cell(part[g]) for g in GROUPS)
        lines.append(f"| {name} | {cell(part)} | {cells} | {recall} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m agents.crest.tools.seen", description=__doc__.split("\n")[0]
    )
    p.add_argument("--checkpoint", required=True, help="a checkpoint that reads a learned detector")
    p.add_argument("--split", default="val", choices=("val", "test"))
    p.add_argument("--episodes", type=int, default=None, help="first N, spread (default all)")
    p.add_argument("--perception", default=None, help="another detector file for the same weights")
    p.add_argument("--json", default=None, help="also write the records and summary here")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = p.parse_args(argv)
    if args.episodes is not None and args.episodes < 1:
        p.error("--episodes must be >= 1")
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch

    torch.set_num_threads(args.threads)
    try:
        result = analyse(
            args.checkpoint, split=args.split, episodes=args.episodes, perception=args.perception
        )
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(format_summary(result["summary"]))
    if args.json:
        from mjnav.fileio import atomic_write

        with atomic_write(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
