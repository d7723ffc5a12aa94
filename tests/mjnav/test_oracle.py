"""docs/spec.md §6: optimal lengths on the env's own action graph.

For short episodes of every scene kind, a brute-force breadth-first search that drives the env
itself (``reset(options={"start_pose": ...})`` then one ``step``, for every action from every
pose) finds the fewest actions to a pose where DONE succeeds; ``info["optimal_length"]`` must be
that number plus 1 (the code's convention: the count includes the final DONE), and the
``ShortestPathAgent`` must succeed in exactly ``optimal_length`` actions.
"""

from __future__ import annotations

import gymnasium
import pytest

import mjnav
from mjnav import Action

SCENES = ("kitchen_01", "living_room_01", "bedroom_01", "bathroom_01")
MAX_OPTIMAL = 6  # short episodes only: the BFS is exhaustive
EPISODES_PER_SCENE = 2


def _shortest_path_agent(env):
    cls = getattr(mjnav, "ShortestPathAgent", None) or mjnav.episodes.ShortestPathAgent
    return cls(env)


@pytest.fixture(scope="module")
def envs():
    kw = dict(scenes=list(SCENES), observations=("target",), render_size=32)
    episodes = gymnasium.make(mjnav.ENV_ID, **kw)
    probe = gymnasium.make(mjnav.ENV_ID, compute_optimal_length=False, **kw)
    yield episodes, probe
    episodes.close()
    probe.close()


def _key(pose):
    x, y, yaw, pitch = pose
    return (round(x, 6), round(y, 6), round(yaw % 360, 6), round(pitch, 6))


def bfs_optimal(probe, scene, target, start, limit):
    """Fewest actions from `start` to a pose where DONE succeeds, by driving the env."""

    def reset_at(pose):
        return probe.reset(seed=0, options={"scene": scene, "target": target, "start_pose": pose})

    def done_succeeds(pose):
        reset_at(pose)
        return probe.step(Action.DONE)[4]["success"]

    frontier, seen = [tuple(start)], {_key(start)}
    for depth in range(limit + 1):
        nxt = []
        for pose in frontier:
            if done_succeeds(pose):
                return depth
            for a in (Action.MOVE_AHEAD, Action.ROTATE_LEFT, Action.ROTATE_RIGHT,
                      Action.LOOK_UP, Action.LOOK_DOWN):  # fmt: skip
                reset_at(pose)
                new = probe.step(a)[4]["pose"]
                if _key(new) not in seen:
                    seen.add(_key(new))
                    nxt.append(new)
        frontier = nxt
    return None


def short_episodes(env, scene):
    """The first few seeded episodes in `scene` with optimal_length <= MAX_OPTIMAL."""
    out = []
    for seed in range(200):
        _, info = env.reset(seed=seed, options={"scene": scene})
        if 2 <= info["optimal_length"] <= MAX_OPTIMAL:
            out.append((seed, info))
            if len(out) == EPISODES_PER_SCENE:
                break
    assert len(out) == EPISODES_PER_SCENE, f"too few short episodes in {scene}"
    return out


@pytest.mark.parametrize("scene", SCENES)
def test_optimal_length_is_bfs_plus_done_and_the_oracle_achieves_it(envs, scene):
    env, probe = envs
    for seed, info in short_episodes(env, scene):
        start, target = info["pose"], info["target_name"]
        depth = bfs_optimal(probe, scene, target, start, MAX_OPTIMAL)
        assert depth is not None, (scene, seed)
        assert info["optimal_length"] == depth + 1, (scene, seed, start, target)
        # The oracle, from the same episode: success in exactly optimal_length actions.
        env.reset(seed=seed, options={"scene": scene})
        agent = _shortest_path_agent(env)
        agent.reset()
        for _ in range(info["optimal_length"] + 1):
            _, _, term, trunc, step_info = env.step(agent.act())
            if term or trunc:
                break
        assert term and step_info["success"], (scene, seed)
        assert step_info["episode_length"] == info["optimal_length"]


@pytest.mark.parametrize("scene", SCENES)
def test_optimal_length_from_a_tilted_start(envs, scene):
    """The same starts looking up (-30) or down (60): the optimum may need LOOK actions."""
    env, probe = envs
    for seed, info in short_episodes(env, scene)[:1]:
        x, y, yaw, _ = info["pose"]
        for pitch in (-30.0, 60.0):
            opts = {"scene": scene, "target": info["target_name"], "start_pose": (x, y, yaw, pitch)}
            _, tilted = env.reset(seed=seed, options=opts)
            depth = bfs_optimal(probe, scene, info["target_name"], tilted["pose"], MAX_OPTIMAL + 2)
            assert depth is not None and tilted["optimal_length"] == depth + 1, (scene, pitch)
