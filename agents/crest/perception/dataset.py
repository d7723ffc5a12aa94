"""Labelled frames for the learned detector: mjnav renders with every label for free.

A split's frames come from random reachable lattice poses (every heading and every horizon) of
that split's scenes: ``train`` frames from the 80 train scenes (or from as many procedural rooms
as asked for, ``--procedural``), ``val`` and ``test`` frames from the val and test scenes, so the
detector is scored on rooms it never saw. Each frame keeps

- ``rgb`` uint8 [N, S, S, 3], the env's egocentric image;
- ``instance`` int16 [N, S, S], the target-instance id per pixel (per scene), -1 elsewhere;
- ``segmentation`` int8 [N, S, S], the category index per pixel, -1 elsewhere (the env's key);
- ``depth`` float16 [N, S, S], metres;
- ``detections`` float32 [N, 22, 6], the env's ground-truth rows (largest instance per category);
- ``visible`` bool [N, 22], the 1.5 m success rule per category at that pose (docs/spec.md §4);
- ``scene`` int16 [N] (index into ``scenes``) and ``pose`` float32 [N, 4] (x, y, yaw, pitch).

One ``.npz`` per split (``np.savez_compressed``, written atomically) with ``scenes``, ``size``
and ``seed`` beside the arrays. Frame i of a split depends only on the seed, the split and i's
scene, so a file is reproducible bit for bit::

    python -m agents.crest.perception.dataset --out runs/perception/data --size 64
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjnav.fileio import BadFileError

#: Frames per scene of each split by default: 80 x 300 train, 20 x 100 val and test frames.
DEFAULT_FRAMES: dict[str, int] = {"train": 300, "val": 100, "test": 100}

#: How much more often ``--favour``'s categories are drawn by the near-target frames.
FAVOUR_WEIGHT: float = 3.0

#: The arrays of a dataset file, in order.
ARRAYS: tuple[str, ...] = (
    "rgb",
    "instance",
    "segmentation",
    "depth",
    "detections",
    "visible",
    "scene",
    "pose",
)


def scene_frames(
    name: str,
    count: int,
    size: int,
    seed: int,
    near: float = 0.0,
    favour: Sequence[str] = (),
) -> dict[str, np.ndarray]:
    """Render ``count`` labelled frames of one scene from random reachable lattice poses.

    Args:
        name: Scene name (e.g. ``kitchen_01``).
        count: Frames to render.
        size: Image side in pixels.
        seed: Base seed; the scene's own stream is ``(seed, scene index)``.
        near: Fraction of the frames taken near a target (``near_pose``): a category present
            drawn uniformly (so a rare category is as frequent as a common one), then a
            reachable point within the success distance of one of its instances, facing it.
        favour: Categories drawn ``FAVOUR_WEIGHT`` times as often as the others by the near
            frames (the detector's weakest ones; unknown names are refused by ``generate``).

    Returns:
        The per-frame arrays of the module docstring (without ``scene``).
    """
    from mjnav.catalog import CATEGORIES, is_procedural, parse_name, parse_procedural
    from mjnav.env import World
    from mjnav.observations import detections
    from mjnav.rules import PITCH_LEVELS, PITCH_STEP, YAW_STEP, LatticePose

    if is_procedural(name):  # a stream of its own, apart from every catalogue room's
        kind, room = parse_procedural(name)
        rng = np.random.default_rng([seed, sum(map(ord, kind)), 0, room])
    else:
        kind, index = parse_name(name)
        rng = np.random.default_rng([seed, sum(map(ord, kind)), index])
    world = World(name, size)
    try:
        sim, nav, table = world.sim, world.nav, world.sensors.category_table
        present = sorted({int(c) for c in sim.instance_category})
        weights = (
            np.array([FAVOUR_WEIGHT if CATEGORIES[c] in favour else 1.0 for c in present])
            if favour
            else None  # the uniform draw, as files made before ``favour`` were
        )
        pts = nav.reachable_points()
        pitches = list(PITCH_LEVELS)
        n_cat = len(CATEGORIES)
        out: dict[str, np.ndarray] = {
            "rgb": np.zeros((count, size, size, 3), np.uint8),
            "instance": np.zeros((count, size, size), np.int16),
            "segmentation": np.zeros((count, size, size), np.int8),
            "depth": np.zeros((count, size, size), np.float16),
            "detections": np.zeros((count, n_cat, 6), np.float32),
            "visible": np.zeros((count, n_cat), bool),
            "pose": np.zeros((count, 4), np.float32),
        }
        for i in range(count):
            x, y = pts[int(rng.integers(len(pts)))]
            yaw = int(rng.integers(8)) * YAW_STEP
            pitch = pitches[int(rng.integers(len(pitches)))] * PITCH_STEP
            if near and rng.random() < near:
                x, y, yaw = near_pose(sim, pts, present, rng, (x, y, yaw), weights)
            lp = LatticePose.at(float(x), float(y), yaw, pitch)
            sim.set_pose(lp.pose())
            frames = sim.render(rgb=True, depth=True, segmentation=True)
            inst = frames["instance"]
            out["rgb"][i] = frames["rgb"]
            out["instance"][i] = inst
            out["segmentation"][i] = table[inst]
            out["depth"][i] = frames["depth"]
            out["detections"][i] = detections(inst, table[:-1])
            for cat in present:
                out["visible"][i, cat] = nav.visible(lp, cat)
            out["pose"][i] = (x, y, yaw, pitch)
        return out
    finally:
        world.close()


def near_pose(
    sim: Any,
    pts: np.ndarray,
    present: Sequence[int],
    rng: np.random.Generator,
    fallback: tuple[float, float, float],
    weights: np.ndarray | None = None,
) -> tuple[float, float, float]:
    """A reachable (x, y, yaw) within the success distance of a random target instance.

    The category is drawn from ``present`` (uniformly, or in proportion to ``weights``), then
    one of its instances, then a reachable lattice point within 1.5 m (horizontal) of one of the
    instance's probe points;
    the heading faces the instance's centre, or one 45-degree step off it (a third of the time
    each way) so that the object also lands near the image's edges.

    Returns:
        ``fallback`` when no reachable point is that close to the chosen instance.
    """
    from mjnav.rules import VISIBILITY_DISTANCE, YAW_STEP

    if weights is None:
        cat = present[int(rng.integers(len(present)))]
    else:
        cat = present[int(rng.choice(len(present), p=weights / weights.sum()))]
    insts = [i for i, c in enumerate(sim.instance_category) if c == cat]
    probe = sim.instance_points[insts[int(rng.integers(len(insts)))]]
    d = np.min(
        np.hypot(pts[:, None, 0] - probe[None, :, 0], pts[:, None, 1] - probe[None, :, 1]), 1
    )
    close = np.flatnonzero(d <= VISIBILITY_DISTANCE)
    if not len(close):
        return fallback
    x, y = pts[close[int(rng.integers(len(close)))]]
    centre = probe.mean(axis=0)
    facing = round(np.degrees(np.arctan2(centre[1] - y, centre[0] - x)) / YAW_STEP)
    facing += int(rng.integers(3)) - 1
    return float(x), float(y), (facing % 8) * YAW_STEP


def generate(
    split: str,
    *,
    size: int = 64,
    frames_per_scene: int | None = None,
    seed: int = 0,
    scenes: Sequence[str] | None = None,
    progress: bool = True,
    near: float = 0.0,
    favour: Sequence[str] = (),
    procedural: int | None = None,
) -> dict[str, Any]:
    """All frames of one split, scene after scene.

    Args:
        split: ``train``, ``val`` or ``test``.
        size: Image side in pixels (the agent's render size).
        frames_per_scene: Frames per scene (None: ``DEFAULT_FRAMES[split]``).
        seed: Base seed (frames depend only on it, the split and the scene).
        scenes: A subset of the split's scenes (tests); None: all of them.
        progress: Show a tqdm bar on stderr.
        near: Fraction of frames taken near a target (``scene_frames``).
        favour: Categories the near frames draw more often (``scene_frames``).
        procedural: ``train`` only: the frames come from this many procedural rooms of each
            kind (``kitchen_p0`` .. ``kitchen_p{N-1}``, and so on; never a catalogue room, so
            never a val or test one) instead of the 80 catalogue train rooms.

    Returns:
        The arrays of the module docstring plus ``scenes``, ``size`` and ``seed``.

    Raises:
        ValueError: unknown split, a scene outside the split, a non-positive count or size, an
            unknown category in ``favour``, or ``procedural`` outside ``train``, below 1 or
            with ``scenes``.
    """
    from mjnav.catalog import CATEGORIES, KINDS, procedural_name, scene_names

    if split not in DEFAULT_FRAMES:
        raise ValueError(f"split must be one of {list(DEFAULT_FRAMES)}, got {split!r}")
    names = scene_names(split)
    if procedural is not None:
        if split != "train" or scenes is not None or procedural < 1:
            raise ValueError(
                "procedural rooms (a count of rooms per kind, >= 1) make the train split only, "
                f"without scenes; got split {split!r}, procedural {procedural}, scenes {scenes}"
            )
        names = [procedural_name(kind, i) for kind in KINDS for i in range(procedural)]
    if scenes is not None:
        bad = [s for s in scenes if s not in names]
        if bad:
            raise ValueError(f"scenes {bad} are not in the {split} split")
        names = list(scenes)
    count = DEFAULT_FRAMES[split] if frames_per_scene is None else frames_per_scene
    if count < 1 or size < 8:
        raise ValueError(f"frames_per_scene must be >= 1 and size >= 8, got {count}, {size}")
    if not 0.0 <= near <= 1.0:
        raise ValueError(f"near must be a fraction in [0, 1], got {near}")
    unknown = [c for c in favour if c not in CATEGORIES]
    if unknown:
        raise ValueError(f"favour: unknown categories {unknown}; known: {list(CATEGORIES)}")
    parts: list[dict[str, np.ndarray]] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(names) * count, desc=f"frames {split}", unit="frame")
    for k, name in enumerate(names):
        part = scene_frames(name, count, size, seed, near, favour)
        part["scene"] = np.full(count, k, np.int16)
        parts.append(part)
        if bar is not None:
            bar.update(count)
    if bar is not None:
        bar.close()
    data: dict[str, Any] = {key: np.concatenate([p[key] for p in parts]) for key in ARRAYS}
    data.update(
        scenes=np.array(names),
        size=np.int32(size),
        seed=np.int64(seed),
        near=np.float64(near),
        favour=np.array(list(favour), dtype=str),
    )
    return data


def save(path: str | os.PathLike[str], data: dict[str, Any]) -> None:
    """Write a split atomically (``np.savez_compressed``), first removing what a writer killed
    mid-write left (its temporary file)."""
    from mjnav.fileio import atomic_write, remove_stale_temporaries

    remove_stale_temporaries(path)
    with atomic_write(path, "wb") as f:
        np.savez_compressed(f, **data)


def load(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a split written by ``save`` into memory.

    Raises:
        FileNotFoundError: no such file (with the command that makes it).
        BadFileError: unreadable (empty, truncated, not an .npz, pickled objects), or it lacks
            one of the arrays.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"no dataset at {path}; make it with python -m agents.crest.perception.dataset "
            f"--out {path.parent}"
        )
    expected = "a perception dataset .npz (python -m agents.crest.perception.dataset)"
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in (*ARRAYS, "scenes", "size") if k not in z.files]
            if missing:
                raise BadFileError(path, f"it lacks the arrays {missing}", expected)
            return {k: z[k] for k in z.files}
    except BadFileError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        # Empty, truncated, not a zip, pickled objects (refused), or a damaged member.
        raise BadFileError(path, f"unreadable ({type(err).__name__}: {err})", expected) from None


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: write ``train.npz``, ``val.npz`` and ``test.npz`` (or the chosen splits)."""
    p = argparse.ArgumentParser(
        prog="python -m agents.crest.perception.dataset", description=__doc__.split("\n")[0]
    )
    p.add_argument("--out", default="runs/perception/data", help="output folder")
    p.add_argument("--size", type=int, default=64, help="image side in pixels (default 64)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--splits", default="train,val,test", help="comma-separated splits (default all three)"
    )
    p.add_argument(
        "--frames-per-scene",
        type=int,
        default=None,
        help=f"frames per scene (default {DEFAULT_FRAMES})",
    )
    p.add_argument(
        "--near",
        type=float,
        default=0.0,
        help="fraction of frames taken within the success distance of a target, facing it, "
        "the category drawn uniformly (default 0: uniform poses only)",
    )
    p.add_argument(
        "--procedural",
        type=int,
        default=None,
        metavar="N",
        help="train frames from N procedural rooms of each kind (kitchen_p0 .. kitchen_p{N-1}, "
        "...) instead of the 80 catalogue train rooms (default: the catalogue's)",
    )
    p.add_argument(
        "--favour",
        default="",
        help=f"comma-separated categories that the near frames draw {FAVOUR_WEIGHT:g}x as often "
        "(e.g. Pot,RemoteControl: the detector's weakest)",
    )
    args = p.parse_args(argv)
    favour = [c.strip() for c in args.favour.split(",") if c.strip()]
    os.environ.setdefault("MUJOCO_GL", "egl")
    for split in [s.strip() for s in args.splits.split(",") if s.strip()]:
        t0 = time.perf_counter()
        try:
            data = generate(
                split,
                size=args.size,
                frames_per_scene=args.frames_per_scene,
                seed=args.seed,
                near=args.near,
                favour=favour,
                procedural=args.procedural,
            )
        except ValueError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        path = Path(args.out) / f"{split}.npz"
        save(path, data)
        mb = path.stat().st_size / 2**20
        print(
            f"{split}: {len(data['rgb'])} frames of {len(data['scenes'])} scenes -> {path} "
            f"({mb:.1f} MiB, {time.perf_counter() - t0:.0f} s)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
