"""What ``mjnav bench`` measures: the spec shared by the parent and its workers, and the targets."""

from __future__ import annotations

import resource
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Every env measurement replays seeded actions drawn uniformly from the five that do not end the
#: episode (MOVE_AHEAD, ROTATE_LEFT/RIGHT, LOOK_UP/DOWN), so episodes run to their step limit.
N_ACTIONS = 5
#: Times the cached env replays the action sequence after its first (cold) pass.
CACHE_WARM_PASSES = 10
#: Untimed warm-up steps before each group of measurements, from a start no timed repeat uses.
WARMUP_STEPS, WARMUP_SEED_OFFSET = 30, 10_000
#: Miniworld peers: JSON key -> Gymnasium id.
MINIWORLD_ENVS = {
    "miniworld_oneroom_sps": "MiniWorld-OneRoom-v0",
    "miniworld_maze_sps": "MiniWorld-Maze-v0",
}
#: The speed targets (docs/performance.md), each checked on figures from one run: (key,
#: description, comparison, threshold). Ratios rather than absolute figures where the
#: machine's load moves both sides.
TARGETS: tuple[tuple[str, str, str, float], ...] = (
    ("loop_over_miniworld_oneroom", "user loop / Miniworld-OneRoom steps/s", ">=", 1.2),
    ("loop_over_miniworld_maze", "user loop / Miniworld-Maze steps/s", ">=", 2.0),
    ("step_time_over_raw", "env rgb step time / raw render time", "<=", 1.1),
    ("detections_time_over_rgb", "env rgb+detections step time / rgb step time", "<=", 1.3),
    ("cached_sps", "cached steps/s", ">=", 30_000.0),
    ("train_obs64_sps", "rgb+target+detections steps/s at the train size", ">=", 1_000.0),
    ("reset_ms", "reset in a compiled scene, median ms", "<=", 5.0),
    ("switch_ms", "reset that builds a scene not in the cache, median ms", "<=", 50.0),
    ("switch_kept_ms", "reset into another scene the env keeps, median ms", "<=", 10.0),
    ("switch_cold_ms", "reset into a scene built for the first time, median ms", "<=", 100.0),
    ("nvec8_over_one", "mjnav vector env of 8 envs / one env, steps/s, --size", ">=", 1.7),
    ("nvec8_64_over_one", "mjnav vector env of 8 envs / one env, steps/s, 64 px", ">=", 1.7),
    ("house64_step_over_room", "house step time / room step time, 64 px", "<=", 1.5),
)


@dataclass(frozen=True, kw_only=True)
class BenchSpec:
    """What to measure; one spec is shared by the parent and all its worker processes."""

    size: int = 224
    """Side of the square image, for mjnav and Miniworld alike."""
    steps: int = 300
    """Steps per measurement and repeat."""
    repeats: int = 5
    """Repeats per measurement; every figure is the median over them."""
    scene: str = "kitchen_01"
    """The mjnav scene to measure."""
    seed: int = 0
    """Seed of the action sequence; repeat r resets with ``seed + r``."""
    miniworld: bool = True
    """Measure Miniworld when it is installed."""
    profile: bool = True
    """Profile the env step (cProfile) and report the breakdown."""
    loop_steps: int = 2000
    """Steps of the user loop (random actions, resets timed), at ``size`` and at ``train_size``;
    0 skips it."""
    loop_scenes: str = "val"
    """What the user loop and the scene switches draw from: a split, a scene name, or scene names
    separated by commas."""
    train_size: int = 64
    """Image side of the training figures (``loop64_sps``, ``train_obs64_sps``)."""
    switches: int = 5
    """Scene switches timed for ``switch_ms`` (the median); 0 skips them."""
    house: str = "house_p4"
    """The house of the house figures (steps against ``scene``, resets, memory); "" skips them."""

    def __post_init__(self) -> None:
        if self.size < 16 or self.steps < 1 or self.repeats < 1:
            raise ValueError(
                f"need size >= 16, steps >= 1 and repeats >= 1, got size={self.size}, "
                f"steps={self.steps}, repeats={self.repeats}"
            )
        if self.train_size < 16 or self.loop_steps < 0 or self.switches < 0:
            raise ValueError(
                f"need train_size >= 16, loop_steps >= 0 and switches >= 0, got "
                f"train_size={self.train_size}, loop_steps={self.loop_steps}, "
                f"switches={self.switches}"
            )


def loop_scenes(spec: BenchSpec) -> str | tuple[str, ...]:
    """``spec.loop_scenes`` as the ``scenes`` keyword of ``gymnasium.make``."""
    names = tuple(n.strip() for n in spec.loop_scenes.split(",") if n.strip())
    return names if len(names) > 1 else spec.loop_scenes.strip()


def action_sequence(steps: int, seed: int, n_actions: int = N_ACTIONS) -> list[int]:
    """The fixed, seeded action sequence replayed by every measurement."""
    rng = np.random.default_rng(seed)
    return [int(a) for a in rng.integers(0, n_actions, steps)]


def median(values: Sequence[float]) -> float | None:
    """The median of `values`, None when there are none."""
    return float(statistics.median(values)) if values else None


def ratio(a: float | None, b: float | None) -> float | None:
    """``a / b``, None when either is missing or `b` is zero."""
    return a / b if a is not None and b else None


def max_rss_mb() -> float:
    """This process's peak resident memory in MB (ru_maxrss is in kB on Linux, bytes on macOS)."""
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / (1024 * 1024) if sys.platform == "darwin" else kb / 1024
