"""``mjnav demo``: the newcomer's main job, growing with the optional parts that are installed.

Always: contact sheets of one scene per kind, and the oracle and random agents on the first val
episodes (the reference rows of the paper's Table 1). With the ``viz`` extra: those episodes
recorded to ``episodes.rrd``. With the ``agent`` extra: a short training run of the quick preset,
its evaluation, and its episodes recorded too.
"""

from __future__ import annotations

import importlib.util
import json
import time
from pathlib import Path

import gymnasium as gym

from mjnav.episodes import load, run_episodes, spread
from mjnav.metrics import format_table, summarize_by_kind

DEMO_SCENES = ("kitchen_02", "living_room_01", "bedroom_03", "bathroom_02")


def run_demo(out: Path, *, episodes: int = 20, train_minutes: float = 5.0) -> int:
    """Write pictures, the reference table and (if installed) recordings and a trained agent."""
    from mjnav.gallery import contact_sheet
    from mjnav.oracle import RandomAgent, ShortestPathAgent

    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    report: list[str] = ["# mjnav demo", ""]
    print("[1/4] contact sheets of one scene per kind")
    for name in DEMO_SCENES:
        path = contact_sheet(name, out / "scenes" / f"{name}.png")
        report.append(f"- scene {name}: {path}")
        print(f"      {path}")

    print(f"[2/4] oracle and random agents on {episodes} val episodes")
    eps = spread(load("val"), episodes)
    env = gym.make(
        "mjnav/ObjectNav-v0", scenes="val", observations=("rgb", "target"), render_size=96
    )
    rows = {}
    for name, agent in (
        ("Random", RandomAgent(seed=0)),
        ("Oracle (shortest path)", ShortestPathAgent(env)),
    ):
        rows[name] = summarize_by_kind(run_episodes(env, agent, eps))
    env.close()
    table = format_table(rows, title=f"val, {len(eps)} episodes")
    print(table)
    report += ["", "```", table, "```"]

    if (
        importlib.util.find_spec("rerun") is not None
        and importlib.util.find_spec("viz") is not None
    ):
        print("[3/4] recording 2 oracle and 2 random episodes to Rerun")
        from viz.record import main as record

        rrd = out / "random.rrd"
        record(
            [
                "--scenes",
                "val",
                "--agent",
                "oracle",
                "--episodes",
                "2",
                "--out",
                str(out / "episodes.rrd"),
                "--size",
                "128",
                "--quiet",
            ]
        )
        record(
            [
                "--scenes",
                "val",
                "--agent",
                "random",
                "--episodes",
                "2",
                "--out",
                str(rrd),
                "--size",
                "128",
                "--quiet",
                "--seed",
                "1",
            ]
        )
        report += [
            "",
            f"Recordings: `rerun {out / 'episodes.rrd'}` (oracle), `rerun {rrd}` (random)",
        ]
        print(f"      open with: rerun {out / 'episodes.rrd'}   (random agent: rerun {rrd})")
    else:
        print("[3/4] skipped Rerun recordings (pip install 'mjnav[viz]')")

    has_agent = importlib.util.find_spec("torch") is not None and importlib.util.find_spec("agents")
    if train_minutes > 0 and has_agent:
        print(f"[4/4] training CResT's quick preset for {train_minutes:g} min, then evaluating it")
        from agents.crest.evaluate import main as evaluate
        from agents.crest.train import quick_demo

        ckpt = quick_demo(out / "crest_quick", minutes=train_minutes, quiet=True)
        result = out / "crest_quick_eval.json"
        evaluate(["--checkpoint", str(ckpt), "--split", "train", "--episodes", "40",
                  "--max-steps", "50", "--json", str(result), "--quiet"])  # fmt: skip
        report += [
            "",
            f"CResT quick preset: checkpoint {ckpt}, greedy eval on its training scenes {result}",
            f"learning curve: python -m agents.crest.curves {out / 'crest_quick'}",
        ]
        if importlib.util.find_spec("rerun") is not None:
            from viz.record import main as record

            rrd = out / "crest_quick.rrd"
            record(["--scenes", "bathroom_07", "--agent", f"checkpoint:{ckpt}", "--episodes", "2",
                    "--size", "64", "--max-steps", "50", "--out", str(rrd), "--quiet"])  # fmt: skip
            report.append(f"its episodes: rerun {rrd}")
            print(f"      its episodes: rerun {rrd}")
    elif train_minutes <= 0:
        print("[4/4] skipped training (--train-minutes 0)")
    else:
        print("[4/4] skipped training (pip install 'mjnav[agent]')")

    report += ["", f"Took {time.perf_counter() - t0:.0f} s."]
    (out / "summary.md").write_text("\n".join(report) + "\n")
    (out / "reference.json").write_text(json.dumps(rows, indent=1))
    print(f"summary: {out / 'summary.md'}")
    return 0
