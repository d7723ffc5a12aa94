"""The ``mjnav`` command line: scenes, and hand-offs to recording, training and evaluation."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

#: Subcommands with their own command line, handed their arguments: (module whose
#: ``main(argv, prog)`` runs it, the extra it needs or None, help).
_HANDOFFS = {
    "record": ("mjnav.commands.record", "viz", "record episodes to a Rerun .rrd file"),
    "train": ("agents.crest.train", "agent", "train CResT (or a baseline) with RL"),
    "eval": ("mjnav.commands.evaluate", None, "score any agent on a fixed episode list (Table 1)"),
    "bench": (
        "mjnav.commands.bench",
        None,
        "measure env speed against the raw renderer and Miniworld",
    ),
}
#: What each extra provides, imported before the command so that a missing one is named.
_EXTRAS = {"viz": ("rerun", "viz"), "agent": ("torch", "agents.crest")}


def _scenes(args: argparse.Namespace) -> int:
    from mjnav import scenes
    from mjnav.catalog import scene_names, split_of
    from mjnav.layout import plan, targets_present

    if args.action == "list":
        for name in scene_names(args.split, args.kind):
            layout = plan(name)
            w, d = layout.size
            targets = targets_present(layout)
            print(
                f"{name:<16} {split_of(name):<5} {w:4.2f}x{d:4.2f} m  "
                f"{len(targets):2d} targets: {' '.join(targets)}"
            )
        return 0
    if args.action == "show":
        from mjnav.commands.gallery import contact_sheet

        print(contact_sheet(args.name, Path(args.out), size=args.size))
        return 0
    if args.action == "check":
        return _check(scene_names(args.split, args.kind), args.size)
    if args.action == "procedural":
        from mjnav.commands.procedural import main as procedural

        return procedural(args.seeds, args.worlds, args.kind, args.json)
    if args.action == "export":
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        path = out / f"{args.name}.xml"
        path.write_text(scenes.build(args.name).to_xml())
        print(path)
        return 0
    raise AssertionError(args.action)


def _check(names: list[str], size: int) -> int:
    """Build, compile and render every scene, and check that every target instance is findable."""
    import time

    from mjnav.navigation import NavMesh
    from mjnav.rules import Pose
    from mjnav.scenes import build
    from mjnav.sim import Simulator

    t_build = t_compile = t_render = t_find = 0.0
    bad: list[str] = []
    frames = 0
    for name in names:
        t0 = time.perf_counter()
        scene = build(name)
        t1 = time.perf_counter()
        sim = Simulator(scene, size=size)
        t2 = time.perf_counter()
        w, d = scene.layout.size
        for k in range(8):  # the first frame also creates the GL context
            sim.set_pose(Pose(w / 2, d / 2, 45.0 * k, 0.0))
            sim.render()
        frames += 8
        t3 = time.perf_counter()
        nav = NavMesh(sim)
        bad += [f"{name}/{n}" for i, n in enumerate(sim.instance_names) if nav.view_spot(i) is None]
        t4 = time.perf_counter()
        sim.close()
        t_build, t_compile, t_render, t_find = (
            t_build + t1 - t0, t_compile + t2 - t1, t_render + t3 - t2, t_find + t4 - t3
        )  # fmt: skip
    n = len(names)
    print(
        f"{n} scenes: build {t_build:.1f} s ({1e3 * t_build / n:.0f} ms each), compile "
        f"{t_compile:.1f} s ({1e3 * t_compile / n:.0f} ms each), first {frames} frames at "
        f"{size}x{size} incl. GL setup {t_render:.1f} s, navmesh + findability {t_find:.1f} s"
    )
    if bad:
        print(f"NOT FINDABLE ({len(bad)}): {' '.join(bad)}")
        return 1
    print("every target instance is visible from a reachable pose")
    return 0


def _demo(args: argparse.Namespace) -> int:
    """The main job for newcomers: pictures of a few scenes and reference agents' scores."""
    from mjnav.commands.demo import run_demo

    return run_demo(Path(args.out), episodes=args.episodes, train_minutes=args.train_minutes)


def _handoff(command: str, argv: list[str]) -> int:
    module, extra, _ = _HANDOFFS[command]
    try:
        for name in _EXTRAS.get(extra, ()):
            importlib.import_module(name)
    except ImportError as err:
        missing = getattr(err, "name", None) or str(err)
        print(
            f"mjnav {command} needs the '{extra}' extra ({missing} could not be imported): "
            f"pip install 'mjnav[{extra}]'",
            file=sys.stderr,
        )
        return 2
    main = importlib.import_module(module).main
    return int(main(argv, prog=f"mjnav {command}") or 0)  # usage and help say "mjnav train"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="mjnav", description="ObjectNav on MuJoCo.")
    sub = ap.add_subparsers(dest="command", required=True)
    sc = sub.add_parser(
        "scenes", help="list, show or export the 120 scenes (and procedural rooms: kitchen_p42)"
    )
    scs = sc.add_subparsers(dest="action", required=True)
    ls = scs.add_parser("list", help="list scene names")
    ls.add_argument("--split", choices=["train", "val", "test"])
    ls.add_argument("--kind", choices=["kitchen", "living_room", "bedroom", "bathroom"])
    show = scs.add_parser("show", help="write a contact sheet (top-down view + egocentric views)")
    show.add_argument("name")
    show.add_argument("--out", required=True, help="PNG file to write")
    show.add_argument("--size", type=int, default=256, help="egocentric view size in pixels")
    ck = scs.add_parser(
        "check", help="build, compile and render scenes; check findability; time it"
    )
    ck.add_argument("--split", choices=["train", "val", "test"])
    ck.add_argument("--kind", choices=["kitchen", "living_room", "bedroom", "bathroom"])
    ck.add_argument("--size", type=int, default=224)
    pr = scs.add_parser(
        "procedural",
        help="plan procedural rooms (kitchen_p0, living_room_p1, ...): validity and time per room",
    )
    pr.add_argument("--seeds", type=int, default=10000, help="rooms to plan (default 10000)")
    pr.add_argument(
        "--worlds", type=int, default=200, help="of them, rooms to compile and check in full"
    )
    pr.add_argument("--kind", choices=["kitchen", "living_room", "bedroom", "bathroom"])
    pr.add_argument("--json", default=None, help="also write the figures here")
    ex = scs.add_parser("export", help="write the scene's MJCF (opens in MuJoCo's viewer)")
    ex.add_argument("name")
    ex.add_argument("--out", required=True, help="folder to write NAME.xml into")
    demo = sub.add_parser("demo", help="the newcomer's main job (see README)")
    demo.add_argument("--out", default="runs/demo")
    demo.add_argument(
        "--episodes", type=int, default=20, help="evaluation episodes per reference agent"
    )
    demo.add_argument(
        "--train-minutes", type=float, default=5.0, help="CResT training time (0 skips it)"
    )
    for name, (_, extra, help_) in _HANDOFFS.items():
        needs = f"needs mjnav[{extra}]; " if extra else ""
        sub.add_parser(name, help=f"{help_} ({needs}see `mjnav {name} --help`)", add_help=False)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``mjnav`` and ``python -m mjnav``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in _HANDOFFS:
        return _handoff(argv[0], argv[1:])
    args = build_parser().parse_args(argv)
    try:
        if args.command == "scenes":
            return _scenes(args)
        if args.command == "demo":
            return _demo(args)
    except ValueError as err:
        print(f"mjnav: error: {err}", file=sys.stderr)
        return 2
    raise AssertionError(args.command)


if __name__ == "__main__":
    raise SystemExit(main())
