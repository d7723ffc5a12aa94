"""The env's id and its frozen configuration."""

from __future__ import annotations

from dataclasses import dataclass, field

from mjnav.catalog import resolve_scenes, stream_kinds
from mjnav.observations import OBSERVATION_KEYS

#: The Gymnasium id of the env (registered by ``import mjnav``).
ENV_ID = "mjnav/ObjectNav-v0"


def scene_memory_mb(render_size: int) -> float:
    """What a kept scene costs in resident memory, in MB: its compiled model, data and dm_control
    wrapper (~3 MB), its rendering context and scene buffers (~2.3 MB) and its readback and
    offscreen buffers at the render size (16 bytes a pixel). Fitted to what was measured: 5.3 MB
    at 64 px and 6.0 MB at 224 px per scene kept (docs/performance.md, "Scene switches"). Not
    in it: a top-down map render (its buffer grows to the map's size) and the navmesh's pose
    memos, which fill with long use (up to ~24 MB, ``navigation.MEMO_ENTRIES``)."""
    return 5.25 + 16 * render_size**2 / 2**20


@dataclass(frozen=True, kw_only=True)
class ObjectNavConfig:
    """Settings of an ``ENV_ID`` env; every field is a keyword of ``gymnasium.make``."""

    scenes: tuple[str, ...] | str = "train"
    """A split ("train", "val", "test", "all"), one scene name, a list of scene names (catalogue
    rooms ``kitchen_07`` or procedural ones ``kitchen_p42``), or a stream of procedural rooms:
    ``"procedural"`` (every kind) or ``"procedural:KIND"``, where resets draw new rooms."""
    procedural_episodes: int = 1
    """With a procedural stream: episodes in each room before a reset draws the next room (a
    reset with a ``seed`` always draws one). 1 gives a new room every episode; more reuse the
    compiled room, which a new one costs (docs/performance.md, "Procedural rooms")."""
    observations: tuple[str, ...] = ("rgb", "target")
    """Which observation keys to provide, from ``OBSERVATION_KEYS``."""
    render_size: int = 224
    """Side of the square egocentric image in pixels."""
    step_limit: int | None = None
    """The env's own step limit; None means 200 in living rooms and 100 elsewhere (docs/spec.md §3).
    (``gym.make(step_limit=N)`` is consumed by Gymnasium, which wraps a ``TimeLimit`` on
    top: that can shorten episodes, never lengthen them; use ``step_limit`` for longer ones.)"""
    step_penalty: float = -0.001
    """Reward of every step that is not a successful DONE."""
    success_reward: float = 5.0
    """Reward of a successful DONE (instead of the step penalty)."""
    compute_optimal_length: bool = True
    """Solve the shortest path at reset for ``info["optimal_length"]`` (needed for SPL); when
    False the key holds -1 and resets are cheaper."""
    distance_every_step: bool = True
    """Put ``info["distance_to_success"]`` in the info of every reset and step (True), or only in
    that of the step that ends the episode (False), which is all that the DTS metric reads. It
    costs a ray cast and a geodesic look-up per step (and the scene's distance field once per
    target category), which a training loop that never reads it can skip. With False, end
    episodes with ``step_limit``: a ``TimeLimit`` wrapper ends them where the env cannot see."""
    scene_cache_size: int | None = None
    """How many compiled scenes an env keeps ready (a reset into a kept one costs what a reset
    in the same scene costs); None sizes it by memory: as many as ``scene_cache_mb`` holds at
    ``scene_memory_mb(render_size)`` each (170 at 224 px: every catalogue room). The budget is
    per env: a vector env of N envs keeps N times as much."""
    scene_cache_mb: float = 1024.0
    """The memory budget of the kept scenes when ``scene_cache_size`` is None."""
    obs_cache_size: int = 0
    """Rendered observations kept per env in an LRU keyed by the exact (scene, pose); 0 turns it
    off. Observations are a pure function of scene and pose, so outputs are identical with and
    without it; each entry costs about 3*H*W bytes per RGB image (150 kB at 224 px)."""
    _names: tuple[str, ...] = field(default=(), repr=False, compare=False)
    _stream: tuple[str, ...] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        obs = tuple(self.observations)
        bad = [k for k in obs if k not in OBSERVATION_KEYS]
        if bad or not obs:
            raise ValueError(f"unknown observations {bad or obs!r}; valid keys: {OBSERVATION_KEYS}")
        if len(set(obs)) != len(obs):
            raise ValueError(f"observations has duplicates: {obs!r}")
        object.__setattr__(self, "observations", obs)
        if not isinstance(self.render_size, int) or not 16 <= self.render_size <= 2048:
            raise ValueError(f"render_size must be an int in [16, 2048], got {self.render_size!r}")
        if self.step_limit is not None and (
            not isinstance(self.step_limit, int) or self.step_limit < 1
        ):
            raise ValueError(f"step_limit must be a positive int or None, got {self.step_limit!r}")
        if not isinstance(self.distance_every_step, bool):
            raise ValueError(
                f"distance_every_step must be True or False, got {self.distance_every_step!r}"
            )
        size = self.scene_cache_size
        if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 1):
            raise ValueError(f"scene_cache_size must be a positive int or None, got {size!r}")
        mb = self.scene_cache_mb
        if isinstance(mb, bool) or not isinstance(mb, int | float) or not mb > 0:
            raise ValueError(f"scene_cache_mb must be a positive number of MB, got {mb!r}")
        if not isinstance(self.obs_cache_size, int) or self.obs_cache_size < 0:
            raise ValueError(f"obs_cache_size must be an int >= 0, got {self.obs_cache_size!r}")
        n = self.procedural_episodes
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"procedural_episodes must be a positive int, got {n!r}")
        scenes = self.scenes if isinstance(self.scenes, str) else tuple(self.scenes)
        object.__setattr__(self, "scenes", scenes)
        kinds = stream_kinds(scenes)
        object.__setattr__(self, "_stream", kinds)
        object.__setattr__(self, "_names", () if kinds else resolve_scenes(scenes))

    @property
    def scenes_kept(self) -> int:
        """How many compiled scenes the env keeps (``scene_cache_size`` or by memory)."""
        if self.scene_cache_size is not None:
            return self.scene_cache_size
        return max(1, int(self.scene_cache_mb // scene_memory_mb(self.render_size)))

    @property
    def scene_names(self) -> tuple[str, ...]:
        """The scenes this env samples from, resolved to names (empty for a procedural stream)."""
        return self._names

    @property
    def stream_kinds(self) -> tuple[str, ...] | None:
        """The kinds a procedural stream draws rooms of (None: the env samples ``scene_names``)."""
        return self._stream
