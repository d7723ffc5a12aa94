"""``mjnav demo``: the newcomer's main job, growing with the optional parts that are installed.

Always: contact sheets of one scene per kind, and the oracle and random agents on the first val
episodes (the reference rows of the paper's Table 1). With the ``viz`` extra: those episodes
recorded to ``episodes.rrd``. With the ``agent`` extra: a short training run of the quick preset,
its evaluation, and its episodes recorded too; then the agent shipped in
``models/checkpoints/`` (a source checkout), the one from pixels: its stored test-list row and
two recorded episodes on unseen val scenes.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

from mjnav import ENV_ID
from mjnav.episodes import RandomAgent, ShortestPathAgent, load, run_episodes, spread
from mjnav.fileio import read_json
from mjnav.metrics import format_table, summarize_by_kind

DEMO_SCENES = ("kitchen_02", "living_room_01", "bedroom_03", "bathroom_02")
#: Recorded episodes start at least this many actions (DONE included) from success: the paper's
#: L >= 5 episodes, which show a search rather than a turn and a DONE.
MIN_OPTIMAL = 5


def run_demo(out: Path, *, episodes: int = 20, train_minutes: float = 5.0) -> int:
    """Write pictures, the reference table and (if installed) recordings and a trained agent."""
    from mjnav.commands.gallery import contact_sheet

    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    report: list[str] = ["# mjnav demo", ""]
    print("[1/5] contact sheets of one scene per kind")
    for name in DEMO_SCENES:
        path = contact_sheet(name, out / "scenes" / f"{name}.png")
        report.append(f"- scene {name}: {path}")
        print(f"      {path}")
    rows, lines = _reference_agents(episodes)
    report += lines
    has_viz = importlib.util.find_spec("rerun") is not None and importlib.util.find_spec("viz")
    report += _recordings(out) if has_viz else []
    if not has_viz:
        print("[3/5] skipped Rerun recordings (pip install 'mjnav[viz]')")
    has_agent = importlib.util.find_spec("torch") is not None and importlib.util.find_spec("agents")
    if train_minutes > 0 and has_agent:
        report += _quick_training(out, train_minutes, bool(has_viz))
    elif train_minutes <= 0:
        print("[4/5] skipped training (--train-minutes 0)")
    else:
        print("[4/5] skipped training (pip install 'mjnav[agent]')")
    if has_agent:
        report += _shipped_agent(out, bool(has_viz))
    else:
        print("[5/5] skipped the shipped agent (pip install 'mjnav[agent]')")
    report += ["", f"Took {time.perf_counter() - t0:.0f} s."]
    (out / "summary.md").write_text("\n".join(report) + "\n")
    (out / "reference.json").write_text(json.dumps(rows, indent=1))
    print(f"summary: {out / 'summary.md'}")
    return 0


def _reference_agents(episodes: int) -> tuple[dict[str, Any], list[str]]:
    """Step 2: the oracle and random rows on the first val episodes, and their table."""
    print(f"[2/5] oracle and random agents on {episodes} val episodes")
    eps = spread(load("val"), episodes)
    env = gym.make(ENV_ID, scenes="val", observations=("rgb", "target"), render_size=96)
    rows = {}
    for name, agent in (
        ("Random", RandomAgent(seed=0)),
        ("Oracle (shortest path)", ShortestPathAgent(env)),
    ):
        rows[name] = summarize_by_kind(run_episodes(env, agent, eps))
    env.close()
    table = format_table(rows, title=f"val, {len(eps)} episodes")
    print(table)
    return rows, ["", "```", table, "```"]


def _recordings(out: Path) -> list[str]:
    """Step 3: two oracle and two random episodes recorded to Rerun."""
    from mjnav.commands.record import record

    print(
        f"[3/5] recording 2 oracle and 2 random episodes (optimal length >= {MIN_OPTIMAL}) to Rerun"
    )
    rrd = out / "random.rrd"
    common: dict[str, Any] = {
        "scenes": "val",
        "episodes": 2,
        "size": 128,
        "quiet": True,
        "min_optimal": MIN_OPTIMAL,
    }
    print(record(out / "episodes.rrd", agent="oracle", **common), file=sys.stderr)
    print(record(rrd, agent="random", seed=1, **common), file=sys.stderr)
    print(f"      open with: rerun {out / 'episodes.rrd'}   (random agent: rerun {rrd})")
    return ["", f"Recordings: `rerun {out / 'episodes.rrd'}` (oracle), `rerun {rrd}` (random)"]


def _quick_training(out: Path, minutes: float, has_viz: bool) -> list[str]:
    """Step 4: CResT's quick preset trained for ``minutes``, evaluated, and recorded."""
    from agents.crest.train import quick_demo

    print(f"[4/5] training CResT's quick preset for {minutes:g} min, then evaluating it")
    ckpt = quick_demo(out / "crest_quick", minutes=minutes, quiet=True)
    result = out / "crest_quick_eval.json"
    _evaluate(ckpt, result)
    lines = [
        "",
        f"CResT quick preset: checkpoint {ckpt}, greedy eval on its training scenes {result}",
        f"learning curve: python -m agents.crest.tools.curves {out / 'crest_quick'}",
    ]
    if has_viz:
        from mjnav.commands.record import record

        rrd = out / "crest_quick.rrd"
        done = record(rrd, scenes="bathroom_07", agent=f"checkpoint:{ckpt}", episodes=2,
                      size=64, max_steps=50, min_optimal=MIN_OPTIMAL, quiet=True)  # fmt: skip
        print(done, file=sys.stderr)
        lines.append(f"its episodes: rerun {rrd}")
        print(f"      its episodes: rerun {rrd}")
    return lines


_ROOT = Path(__file__).resolve().parents[2]
#: The headline agent shipped in the repository, from pixels: its inputs are ``rgb`` and
#: ``target`` only, its detections made by the shipped detector it is bound to (how it was made:
#: its ``meta`` and docs/results.md). Its test-list row is stored (``mjnav eval ... --split test``).
SHIPPED = _ROOT / "models" / "checkpoints" / "crest_rgb.pt"
SHIPPED_TEST = _ROOT / "docs" / "results" / "test_crest_rgb.json"
#: The upper bound: the same network reading the env's ground-truth detections (an oracle).
UPPER_BOUND_TEST = _ROOT / "models" / "checkpoints" / "crest_test.json"


def _shipped_agent(out: Path, has_viz: bool) -> list[str]:
    """Record the shipped pixel agent's episodes (optimal length >= 5) and print its test row."""
    if not SHIPPED.is_file():
        print(f"[5/5] no shipped agent at {SHIPPED} (a source checkout has it)")
        return []
    lines = ["", f"Shipped agent, from pixels (rgb + target): {SHIPPED}"]
    print(f"[5/5] the shipped agent {SHIPPED.name} (from pixels): its test-list row, 2 episodes")
    if SHIPPED_TEST.is_file():
        from mjnav.episodes.scoring import format_result

        table = format_result(read_json(SHIPPED_TEST, "an eval result (mjnav eval --json)"))
        print(table)
        lines += ["", "```", table, "```"]
    if UPPER_BOUND_TEST.is_file():
        bound = read_json(UPPER_BOUND_TEST, "an eval result (mjnav eval --json)")
        sr = bound["success"]
        note = f"upper bound, perfect perception (crest.pt on ground-truth detections): SR {sr:.3f}"
        print(f"      {note}")
        lines.append(f"The {note}.")
    if has_viz:
        from agents.crest.rl.checkpoint import load as load_checkpoint
        from mjnav.commands.record import record

        # The agent sees frames at its own render size (its detector was trained on them).
        size = int(load_checkpoint(SHIPPED)["env"]["render_size"])
        rrd = out / "crest_shipped.rrd"
        done = record(rrd, scenes="val", agent=f"checkpoint:{SHIPPED}", episodes=2, size=size,
                      min_optimal=MIN_OPTIMAL, quiet=True)  # fmt: skip
        print(done, file=sys.stderr)
        lines.append(f"its episodes on unseen val scenes: rerun {rrd}")
        print(f"      its episodes: rerun {rrd}")
    return lines


#: The quick run's evaluation: greedy, 40 episodes of its training scenes, 50 steps each.
EVAL_EPISODES, EVAL_MAX_STEPS = 40, 50


def _evaluate(checkpoint: Path, out: Path) -> None:
    """Evaluate `checkpoint` greedily on its training scenes (``mjnav eval``'s JSON to `out`)."""
    import torch

    from agents.crest.evaluate import evaluate, format_result, write_json

    torch.set_num_threads(1)  # batch-1 inference
    result = evaluate(
        "checkpoint",
        split="train",
        checkpoint=str(checkpoint),
        episodes=EVAL_EPISODES,
        max_steps=EVAL_MAX_STEPS,
    )
    print(format_result(result))
    write_json(result, out)
