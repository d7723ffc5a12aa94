"""The ObjectNav Gymnasium env: composes scene, simulator and navmesh, and runs the episode."""

from __future__ import annotations

import operator
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mjnav._cache import LRU
from mjnav.catalog import (
    CATEGORIES,
    CATEGORY_INDEX,
    HOUSE,
    HOUSE_STREAM_SEEDS,
    PROCEDURAL_SEEDS,
    is_procedural,
    kind_of,
    procedural_name,
)
from mjnav.config import ObjectNavConfig
from mjnav.navigation import NavMesh
from mjnav.observations import Sensors, observation_space
from mjnav.rules import DEFAULT_MAX_STEPS, Action, LatticePose


class World:
    """One scene as the env uses it: ``scene`` (layout and MJCF), ``sim`` (compiled model,
    camera, rays), ``nav`` (lattice, geodesics, shortest paths) and ``sensors`` (observations).
    Envs build them lazily and keep as many as ``ObjectNavConfig.scenes_kept``."""

    def __init__(self, name: str, size: int):
        from mjnav.scenes import build
        from mjnav.sim import Simulator

        self.scene = build(name)
        self.sim = Simulator(self.scene, size=size)
        self.nav = NavMesh(self.sim)
        self.sensors = Sensors(self.sim)

    def problems(self) -> list[str]:
        """What keeps this room out of the catalogue's standard (empty: nothing): fewer than 20
        reachable lattice points, or a target instance visible (by the 1.5 m rule) from no
        reachable pose. Every catalogue room passes (``tests/mjnav/test_scenes.py``); the env
        checks each procedural room with it once, when it builds the room."""
        out = []
        reach = self.nav.reachable_points()
        if len(reach) < MIN_REACHABLE:
            out.append(f"{len(reach)} reachable lattice points, fewer than {MIN_REACHABLE}")
        for inst, name in enumerate(self.sim.instance_names):
            if self.nav.view_spot(inst) is None:
                out.append(f"{name} is visible from no reachable pose")
        return out

    def close(self) -> None:
        self.sim.close()


#: Reachable lattice points a room needs at least (the catalogue's check).
MIN_REACHABLE = 20
#: Rooms a procedural stream draws at most for one reset before it gives up (each failure is a
#: room the checks refused; docs/performance.md gives the measured rate).
MAX_ROOM_DRAWS = 100


#: Python ints that are actions, and the action each one is (``step``'s fast path).
_ACTIONS: dict[int, Action] = {a.value: a for a in Action}


def _parse_action(action: Any) -> Action:
    """The action that ``action`` names, or a ValueError that lists the valid ones.

    ``operator.index`` takes ints, numpy integers and 0-d integer arrays, not floats or str; a
    bool is an int to Python, but as an action it is a caller's bug.
    """
    try:
        dtype = getattr(action, "dtype", None)
        if isinstance(action, bool | np.bool_) or (dtype is not None and dtype.kind == "b"):
            raise TypeError(action)
        return Action(operator.index(action))
    except (ValueError, TypeError):
        valid = ", ".join(f"{x.value}={x.name}" for x in Action)
        raise ValueError(f"invalid action {action!r}; valid actions: {valid}") from None


class InvalidRoomError(ValueError):
    """A procedural room that fails the catalogue's checks (``World.problems``)."""


class ObjectNavEnv(gym.Env):
    """Find an instance of a target category in a furnished MuJoCo room and call DONE near it.

    ## Description
    Object-goal navigation with AI2-THOR's rules (the protocol of VTNet and CResT): the agent is a
    0.2 m disc with a camera at 1.5 m, dropped at a random reachable spot of one of 120 procedural
    rooms (kitchens, living rooms, bedrooms, bathrooms), and told a target category. It succeeds
    by calling DONE while an instance of that category is visible within 1.5 m.

    ## Action Space
    ``Discrete(6)``, see ``mjnav.Action``: 0 MOVE_AHEAD (0.25 m along the heading, diagonals too),
    1 ROTATE_LEFT (+45 deg), 2 ROTATE_RIGHT (-45 deg), 3 LOOK_UP (-30 deg), 4 LOOK_DOWN (+30 deg),
    5 DONE. A blocked move or a look past [-30, 60] leaves the pose unchanged and sets
    ``info["last_action_success"] = False``.

    ## Observation Space
    ``Dict`` with the keys chosen by ``observations`` (default ``("rgb", "target")``): ``rgb``
    (H, W, 3) uint8; ``target`` Discrete(22) index into ``mjnav.CATEGORIES``; ``depth`` (H, W)
    float32 metres; ``segmentation`` (H, W) int16 category id, -1 elsewhere; ``detections``
    (22, 6) float32 ground-truth detector rows: score, x1, y1, x2, y2 (normalised), area fraction.

    ## Rewards
    -0.001 every step; +5 instead for a successful DONE.

    ## Episode End
    Terminated by DONE (successful or not). Truncated after 200 steps in living rooms and 100
    elsewhere (``step_limit`` overrides; ``gym.make(max_episode_steps=N)`` adds Gymnasium's
    TimeLimit on top, which can only shorten episodes).

    ## Info
    ``scene``, ``target_name``, ``pose``, ``last_action_success``, ``success``, ``episode_length``,
    ``optimal_length`` and ``distance_to_success`` (docs/spec.md §5); the last only on the final
    step with ``distance_every_step=False``.

    ## Arguments
    ``gymnasium.make(mjnav.ENV_ID, scenes="train", observations=("rgb", "target"),
    render_size=224, step_limit=None, render_mode=None, ...)``; see ``ObjectNavConfig``.
    ``reset(options={"scene": name, "target": category, "start_pose": (x, y, yaw_deg, pitch_deg)})``
    pins any part of the episode.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, render_mode: str | None = None, **kwargs: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        config = kwargs.pop("config", None)
        if config is not None and (kwargs or not isinstance(config, ObjectNavConfig)):
            raise TypeError("pass either config=ObjectNavConfig(...) or keyword settings, not both")
        self.config = config if config is not None else ObjectNavConfig(**kwargs)
        self.observation_space = observation_space(
            self.config.observations, self.config.render_size
        )
        self.action_space = spaces.Discrete(len(Action))
        self._new_caches()
        self._world: World | None = None
        #: A procedural stream's current room and the episodes it has left (``_draw_room``).
        self._room: str | None = None
        self._room_left = 0
        self._lp: LatticePose | None = None
        self._target = 0
        self._steps = 0
        self._optimal = -1
        self._done = True
        self._last_success = True
        self._success = False

    # ------------------------------------------------------------------------- world cache

    def _new_caches(self) -> None:
        # A compiled scene pushed out frees its GL context now, not at GC.
        self._worlds: LRU[str, World] = LRU(self.config.scenes_kept, lambda w: w.close())
        self._obs_cache: LRU[tuple, dict[str, np.ndarray]] = LRU(max(1, self.config.obs_cache_size))

    def _get_world(self, name: str) -> World:
        return self._worlds.get_or_make(name, lambda: self._make_world(name))

    def _make_world(self, name: str) -> World:
        if not is_procedural(name):
            return World(name, self.config.render_size)
        try:
            world = World(name, self.config.render_size)
        except RuntimeError as err:  # no candidate layout of the name passed
            raise InvalidRoomError(f"procedural room {name}: {err}; give another seed") from err
        problems = world.problems()
        if problems:
            world.close()
            raise InvalidRoomError(
                f"procedural room {name} fails the catalogue's checks: "
                + "; ".join(problems[:3])
                + "; give another seed"
            )
        return world

    def _draw_room(self, rng: np.random.Generator) -> World:
        """The world of this reset in a procedural stream: the current room while it has
        episodes left (``procedural_episodes``; a seeded reset has cleared it), else a new room
        of a kind drawn from the stream, its seed drawn from ``rng``; a room the checks refuse
        is replaced by the next draw."""
        kinds = self.config.stream_kinds
        assert kinds is not None
        if self._room_left > 0 and self._room is not None:
            self._room_left -= 1
            return self._get_world(self._room)
        for _ in range(MAX_ROOM_DRAWS):
            kind = kinds[int(rng.integers(len(kinds)))]
            if kind == HOUSE:  # never one of the fixed house sets
                seed = rng.integers(HOUSE_STREAM_SEEDS.start, HOUSE_STREAM_SEEDS.stop)
            else:
                seed = rng.integers(PROCEDURAL_SEEDS)
            name = procedural_name(kind, int(seed))
            try:
                world = self._get_world(name)
            except InvalidRoomError:
                continue
            self._room, self._room_left = name, self.config.procedural_episodes - 1
            return world
        raise RuntimeError(  # pragma: no cover - measured rate makes this ~impossible
            f"{MAX_ROOM_DRAWS} procedural rooms in a row failed the catalogue's checks"
        )

    # ------------------------------------------------------------------------- gymnasium API

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"scene", "target", "start_pose"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; valid: ['scene', 'start_pose', 'target']"
            )
        rng = self.np_random
        if seed is not None:  # a seeded reset starts the stream afresh, whatever came before
            self._room, self._room_left = None, 0
        names = self.config.scene_names
        scene = options.get("scene")
        if scene is None and self.config.stream_kinds is not None:
            world = self._draw_room(rng)
            scene = world.scene.name
        else:
            if scene is None:
                scene = names[int(rng.integers(len(names)))]
            else:
                kind_of(scene)  # raises ValueError naming the valid forms
            world = self._get_world(scene)
        self._world = world
        present = world.scene.targets
        target = options.get("target")
        if target is None:
            target = present[int(rng.integers(len(present)))]
        elif target not in present:
            raise ValueError(
                f"target {target!r} is not in scene {scene}; categories present: {present}"
            )
        self._target = CATEGORY_INDEX[target]
        start = options.get("start_pose")
        if start is None:
            self._lp = self._sample_start(world)
        else:
            self._lp = self._check_start(world, start)
        self._steps = 0
        self._done = False
        self._last_success = True
        self._success = False
        self._optimal = -1
        if self.config.compute_optimal_length:
            path = world.nav.shortest_path(self._lp, self._target)
            self._optimal = -1 if path is None else len(path) + 1
        return self._observe(), self._info()

    def _sample_start(self, world: World) -> LatticePose:
        pts = world.nav.reachable_points()
        rng = self.np_random
        for _ in range(1000):
            x, y = pts[int(rng.integers(len(pts)))]
            lp = LatticePose(float(x), float(y), yaw=int(rng.integers(8)), pitch=0)
            if not world.nav.visible(lp, self._target):
                return lp
        raise RuntimeError(
            f"no start pose in {world.scene.name} that does not already see the target"
        )

    def _check_start(self, world: World, start: Any) -> LatticePose:
        try:
            x, y, yaw, pitch = (float(v) for v in start)
        except (TypeError, ValueError) as err:
            raise ValueError(
                f"start_pose must be (x, y, yaw_deg, pitch_deg), got {start!r}"
            ) from err
        lp = LatticePose.at(x, y, yaw, pitch)
        if not world.sim.is_free(x, y):
            raise ValueError(
                f"start_pose ({x}, {y}) in {world.scene.name} is blocked or outside the room: "
                "the agent's 0.2 m disc must fit there without touching furniture or walls"
            )
        return lp

    def step(self, action):
        if self._done or self._world is None:
            raise RuntimeError(
                "step() called before reset() or after the episode ended; call reset()"
            )
        a = _ACTIONS.get(action) if type(action) is int else None  # the common case, fast
        if a is None:
            a = _parse_action(action)
        world, lp = self._world, self._lp
        assert lp is not None
        self._steps += 1
        reward = self.config.step_penalty
        terminated = False
        ok = True
        if a == Action.DONE:
            terminated = True
            self._success = world.nav.visible(lp, self._target)
            if self._success:
                reward = self.config.success_reward
        else:
            nxt = lp.after(a)
            # A blocked move or a look past the limits leaves the pose unchanged (and fails).
            ok = world.nav.can_move(lp) if a == Action.MOVE_AHEAD else nxt != lp
            if ok:
                self._lp = nxt
        self._last_success = ok
        limit = self.config.step_limit or DEFAULT_MAX_STEPS[world.scene.kind]
        truncated = not terminated and self._steps >= limit
        self._done = terminated or truncated
        return self._observe(), float(reward), terminated, truncated, self._info(self._done)

    def render(self) -> np.ndarray | None:
        """Top-down view of the room with the agent (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        if self._world is None or self._lp is None:
            raise RuntimeError("render() needs a reset() first")
        return self._world.sim.render_map(self._lp.pose())

    def close(self) -> None:
        for world in self._worlds.values():
            world.close()
        self._worlds.clear()
        self._world = None

    # ------------------------------------------------------------------------- observation & info

    def _observe(self) -> dict[str, np.ndarray | int]:
        world, lp = self._world, self._lp
        assert world is not None and lp is not None
        if not self.config.obs_cache_size:
            return self._render_obs(world, lp)
        images = self._obs_cache.get_or_make(
            (world.scene.name, lp.key()),
            lambda: {k: v for k, v in self._render_obs(world, lp).items() if k != "target"},
        )
        # Fresh arrays every step: a caller may keep or modify what it was given.
        target = self._target
        return {k: target if k == "target" else images[k].copy() for k in self.config.observations}

    def _render_obs(self, world: World, lp: LatticePose) -> dict[str, Any]:
        return world.sensors.observe(lp.pose(), self.config.observations, self._target)

    def _info(self, final: bool = False) -> dict[str, Any]:
        """The step's info; ``final``: this step ends the episode."""
        world, lp = self._world, self._lp
        assert world is not None and lp is not None
        pose = lp.pose()
        info = {
            "scene": world.scene.name,
            "target_name": CATEGORIES[self._target],
            "pose": (pose.x, pose.y, pose.yaw_deg, pose.pitch_deg),
            "last_action_success": self._last_success,
            "success": self._success,
            "episode_length": self._steps,
            "optimal_length": self._optimal,
        }
        if final or self.config.distance_every_step:
            info["distance_to_success"] = world.nav.distance_to_success(lp, self._target)
        return info

    # ------------------------------------------------------------------------- pickling

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the settings and the episode, not the compiled scenes (rebuilt on load)."""
        skip = ("_worlds", "_world", "_obs_cache")
        state = {k: v for k, v in self.__dict__.items() if k not in skip}
        state["_world_name"] = self._world.scene.name if self._world is not None else None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        name = state.pop("_world_name")
        self.__dict__.update(state)
        self._new_caches()
        self._world = self._get_world(name) if name is not None else None

    @property
    def world(self) -> World | None:
        """The current scene, simulator and navmesh (None before the first reset)."""
        return self._world

    @property
    def lattice_pose(self) -> LatticePose | None:
        """The exact current pose (used by the oracle agent)."""
        return self._lp

    @property
    def navmesh(self) -> NavMesh | None:
        """The current scene's navmesh (used by the oracle agent)."""
        return self._world.nav if self._world is not None else None

    @property
    def target_index(self) -> int:
        """Index into ``CATEGORIES`` of the current target."""
        return self._target
