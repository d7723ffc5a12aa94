"""``mjnav bench``: env speed against raw MuJoCo rendering, its cache, vector envs and Miniworld.

``spec`` holds what is measured and the targets, ``probes`` the timed env passes, the raw renderer
and the step profile, ``workers`` the measurements (each group in a fresh process, started as
``python -m mjnav.commands.bench --worker NAME``) and ``report`` the run, its ratios and its table.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mjnav.commands.bench.report import format_table, run_bench
from mjnav.commands.bench.spec import TARGETS, BenchSpec, action_sequence, loop_scenes
from mjnav.commands.bench.workers import WORKERS

__all__ = [
    "TARGETS",
    "BenchSpec",
    "action_sequence",
    "build_parser",
    "format_table",
    "main",
    "run_bench",
]


def build_parser(prog: str = "mjnav bench") -> argparse.ArgumentParser:
    """The ``mjnav bench`` command line (fields of ``BenchSpec``)."""
    d = BenchSpec()
    ap = argparse.ArgumentParser(
        prog=prog,
        description="Measure env steps/s against raw MuJoCo rendering, the observation cache, "
        "vector envs and Miniworld, the loop a user writes (random actions, resets and scene "
        "switches over a split), reset and scene-switch times and the training observations at "
        "--train-size, on this machine, in one run; check the speed targets.",
    )
    ap.add_argument("--size", type=int, default=d.size, help="image side in pixels")
    ap.add_argument("--steps", type=int, default=d.steps, help="steps per measurement and repeat")
    ap.add_argument("--repeats", type=int, default=d.repeats, help="repeats (figures are medians)")
    ap.add_argument("--scene", default=d.scene, help="mjnav scene to measure")
    ap.add_argument("--seed", type=int, default=d.seed, help="seed of the action sequence")
    ap.add_argument(
        "--loop-steps",
        type=int,
        default=d.loop_steps,
        help="steps of the user loop (seeded random actions that do not end an episode, resets "
        "and scene switches timed) at --size and at --train-size; 0 skips it",
    )
    ap.add_argument(
        "--loop-scenes",
        default=d.loop_scenes,
        help="what the user loop and the scene switches draw from: a split, a scene, or scene "
        "names separated by commas",
    )
    ap.add_argument(
        "--train-size",
        type=int,
        default=d.train_size,
        help="image side of the training figures (loop64_sps, train_obs64_sps)",
    )
    ap.add_argument(
        "--switches",
        type=int,
        default=d.switches,
        help="scene switches timed (switch_ms is their median); 0 skips them",
    )
    ap.add_argument(
        "--house",
        default=d.house,
        help="the house of the house figures (steps against --scene, resets, memory per kept "
        "house); '' skips them",
    )
    ap.add_argument("--json", metavar="OUT", help="also write the report as JSON to OUT")
    ap.add_argument("--no-miniworld", action="store_true", help="skip the Miniworld peer")
    ap.add_argument("--no-profile", action="store_true", help="skip the step profile")
    ap.add_argument("--worker", choices=sorted(WORKERS), help=argparse.SUPPRESS)
    ap.add_argument("--spec", help=argparse.SUPPRESS)
    ap.add_argument("--worker-out", help=argparse.SUPPRESS)
    return ap


def main(argv: list[str] | None = None, prog: str = "mjnav bench") -> int:
    """Entry point of ``mjnav bench``: print the table, optionally write the JSON report."""
    args = build_parser(prog).parse_args(argv)
    if args.worker:
        spec = BenchSpec(**json.loads(Path(args.spec).read_text()))
        result = WORKERS[args.worker](spec)
        Path(args.worker_out).write_text(json.dumps(result))
        return 0
    try:
        spec = BenchSpec(
            size=args.size,
            steps=args.steps,
            repeats=args.repeats,
            scene=args.scene,
            seed=args.seed,
            miniworld=not args.no_miniworld,
            profile=not args.no_profile,
            loop_steps=args.loop_steps,
            loop_scenes=args.loop_scenes,
            train_size=args.train_size,
            switches=args.switches,
            house=args.house,
        )
        from mjnav.catalog import HOUSE, kind_of, resolve_scenes

        resolve_scenes(spec.scene)
        if spec.house and kind_of(spec.house) != HOUSE:
            raise ValueError(f"--house takes a house such as house_p4, got {spec.house!r}")
        resolve_scenes(loop_scenes(spec))
    except ValueError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    report = run_bench(spec, log=lambda msg: print(msg, file=sys.stderr, flush=True))
    report["command"] = " ".join(["mjnav", "bench", *(sys.argv[1:] if argv is None else argv)])
    print(format_table(report))
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report, indent=2) + "\n")
    return 0
