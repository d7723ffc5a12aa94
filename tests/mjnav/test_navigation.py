"""Shortest paths on the exact action graph, distance to success, and the oracle."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import mjnav
from mjnav.rules import Action, LatticePose


def brute_force_length(nav, start: LatticePose, category: int, limit: int) -> int | None:
    """Breadth-first search over full poses (position, yaw, pitch): no heuristic, no shortcuts."""
    frontier = [start]
    seen = {start}
    for depth in range(limit + 1):
        nxt = []
        for lp in frontier:
            if nav.visible(lp, category):
                return depth
            for cand in (lp.after(a) for a in Action if a != Action.DONE):
                if cand in seen:  # a look past the limits gives lp itself, seen already
                    continue
                moved = (cand.x, cand.y) != (lp.x, lp.y)
                if moved and not nav.sim.path_free(lp.x, lp.y, cand.x, cand.y):
                    continue
                seen.add(cand)
                nxt.append(cand)
        frontier = nxt
    return None


def replay(nav, start: LatticePose, actions: list[int]) -> LatticePose:
    lp = start
    for a in actions:
        n = lp.after(a)
        if a == Action.MOVE_AHEAD:
            assert nav.sim.path_free(lp.x, lp.y, n.x, n.y)
        lp = n
    return lp


@pytest.mark.parametrize("scene", ["kitchen_03", "living_room_05", "bedroom_04", "bathroom_06"])
def test_astar_is_optimal_against_brute_force(scene, world_cache):
    world = world_cache(scene)
    nav, sim = world.nav, world.sim
    rng = np.random.default_rng(1)
    pts = nav.reachable_points()
    checked = 0
    for _ in range(40):
        x, y = pts[rng.integers(len(pts))]
        cat = sim.instance_category[int(rng.integers(len(sim.instance_names)))]
        start = LatticePose(float(x), float(y), yaw=int(rng.integers(8)))
        path = nav.shortest_path(start, cat)
        assert path is not None
        end = replay(nav, start, path)
        assert nav.visible(end, cat)  # the path ends in a success state
        if len(path) <= 7:  # brute force grows fast; short paths cover the exactness
            assert brute_force_length(nav, start, cat, len(path)) == len(path), (scene, start, cat)
            checked += 1
    assert checked >= 3


def test_distance_to_success_is_zero_when_visible_and_shrinks_along_the_oracle_path(world_cache):
    world = world_cache("living_room_04")
    nav, sim = world.nav, world.sim
    cat = sim.instance_category[0]
    pts = nav.reachable_points()
    start = LatticePose(float(pts[0][0]), float(pts[0][1]), yaw=0)
    path = nav.shortest_path(start, cat)
    dists = []
    lp = start
    for a in path:
        dists.append(nav.distance_to_success(lp, cat))
        lp = replay(nav, lp, [a])
    assert nav.distance_to_success(lp, cat) == 0.0
    assert all(np.isfinite(dists))
    # Along a shortest path the distance never grows, and it falls over the walk.
    assert all(a >= b - 1e-9 for a, b in itertools.pairwise(dists)), dists
    assert dists[0] > 0.0


@pytest.mark.parametrize("split", ["val", "test"])
def test_oracle_reaches_sr_and_spl_one_on_episode_list(split):
    episodes = mjnav.episodes.load(split)
    env = gym.make(mjnav.ENV_ID, scenes=split, observations=("target",), render_size=32)
    agent = mjnav.ShortestPathAgent(env)
    records = []
    for ep in episodes[::40]:  # 25 episodes spread over the split's scenes and kinds
        obs, info = env.reset(options=ep.reset_options())
        assert info["optimal_length"] == ep.optimal_length
        agent.reset()
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            done = term or trunc
        records.append({**info})
    summary = mjnav.metrics.summarize(records)
    assert summary["success"] == 1.0 and summary["spl"] == 1.0
    env.close()


def test_oracle_replans_from_mid_episode():
    env = gym.make(mjnav.ENV_ID, scenes="kitchen_05", observations=("target",), render_size=32)
    obs, info = env.reset(seed=3)
    for a in (Action.ROTATE_LEFT, Action.MOVE_AHEAD, Action.ROTATE_LEFT):
        obs, _, _, _, info = env.step(a)
    agent = mjnav.ShortestPathAgent(env)
    done = False
    while not done:
        action = agent.act(obs, info)
        obs, _, term, trunc, info = env.step(action)
        done = term or trunc
    assert action == Action.DONE and info["success"]
    env.close()


def test_distance_to_success_is_finite_at_every_shipped_start():
    env = gym.make(mjnav.ENV_ID, scenes="val", observations=("target",), render_size=32,
                   compute_optimal_length=False)  # fmt: skip
    for ep in mjnav.episodes.load("val")[::4]:
        _, info = env.reset(options=ep.reset_options())
        assert np.isfinite(info["distance_to_success"]) and info["distance_to_success"] >= 0, ep
    env.close()


def test_a_navmesh_loaded_from_the_disk_cache_is_the_one_computed(tmp_path, monkeypatch):
    """A process that meets a scene some process met before loads its navmesh arrays (lattice,
    free masks, the fields of the targets met) from the disk cache: the same arrays, the same
    paths and distances; arrays whose bytes changed are computed again."""
    from mjnav import _model_cache, navigation
    from mjnav.env import World

    monkeypatch.setenv("MJNAV_CACHE_DIR", str(tmp_path))

    def fresh_world() -> World:
        monkeypatch.setattr(navigation, "_GRIDS", navigation.LRU(8))  # a new process's memo
        return World("bedroom_03", 32)

    first = fresh_world()
    start = LatticePose(*first.nav.reachable_points()[0], yaw=2, pitch=0)
    cats = sorted({int(c) for c in first.sim.instance_category})[:3]
    want = {c: (first.nav.shortest_path(start, c), first.nav.distance_to_success(start, c))
            for c in cats}  # fmt: skip
    computed = first.nav._grid.to_arrays()
    first.close()
    (stored,) = tmp_path.rglob("*.npz")
    calls = []
    real = navigation._SceneGrid.of
    monkeypatch.setattr(navigation._SceneGrid, "of", lambda *a: calls.append(1) or real(*a))
    again = fresh_world()
    try:
        assert not calls, "the grid was computed although it was stored"
        loaded = again.nav._grid.to_arrays()
        assert sorted(loaded) == sorted(computed)
        for name, value in computed.items():
            np.testing.assert_array_equal(loaded[name], value, err_msg=name)
        for c in cats:
            assert again.nav.shortest_path(start, c) == want[c][0]
            assert again.nav.distance_to_success(start, c) == want[c][1]
    finally:
        again.close()
    data = bytearray(stored.read_bytes())
    data[len(data) // 2] ^= 0x01
    stored.write_bytes(bytes(data))
    assert _model_cache.load_arrays(("bedroom_03", None), navigation.CELL) is None
    fresh_world().close()
    assert calls, "a changed file was used"


@pytest.mark.parametrize("scene", ["kitchen_03", "bedroom_04", "house_p3"])
def test_the_search_goal_holds_every_pose_that_sees_the_target(scene, world_cache):
    """A*'s goal cells (``NavMesh._might_see``, the heuristic field's zeros) are a relaxation of
    the visibility rule: every sampled pose that sees a category stands in one of them, and the
    turn bound there is 0. house_p3 holds the case that the box test was made for (a FloorLamp
    behind a wall)."""
    world = world_cache(scene)
    nav, sim = world.nav, world.sim
    rng = np.random.default_rng(4)
    pts = nav.reachable_points()
    cats = sorted(set(sim.instance_category))
    seen = 0
    for _ in range(400):
        x, y = (float(v) + rng.uniform(-0.1, 0.1) for v in pts[rng.integers(len(pts))])
        lp = LatticePose(x, y, yaw=int(rng.integers(8)), pitch=int(rng.integers(-1, 3)))
        for cat in cats:
            if sim.visible_instances(lp.pose(), category=cat):
                seen += 1
                heur, _ = nav.fields(cat)
                cell = nav._cell(x, y)
                assert heur[cell] == 0.0, (scene, lp, cat)
                assert nav.turn_bounds(cat)[lp.yaw][cell] == 0
    assert seen >= 30
    if scene == "house_p3":  # the box test takes cells out of the 1.5 m discs: the wall's far side
        from mjnav.catalog import CATEGORY_INDEX
        from mjnav.rules import SQRT_HALF, VISIBILITY_DISTANCE

        cat = CATEGORY_INDEX["FloorLamp"]
        p = nav.target_points(cat)
        d = np.hypot(nav.cells[:, None, 0] - p[None, :, 0], nav.cells[:, None, 1] - p[None, :, 1])
        disc = (d.min(axis=1) <= VISIBILITY_DISTANCE + nav.res * SQRT_HALF).reshape(nav.nx, nav.ny)
        disc &= nav.free_relaxed
        goal = nav._might_see(cat)
        assert (goal <= disc).all() and goal.sum() < 0.9 * disc.sum()


@pytest.mark.parametrize("scene", ["living_room_05", "house_p3"])
def test_the_turn_bound_changes_the_search_not_its_answer(scene, world_cache):
    """With and without the turns in the heuristic, A* finds paths of the same length, and the
    turns each optimal path makes are at least the bound at its start."""
    world = world_cache(scene)
    nav, sim = world.nav, world.sim
    rng = np.random.default_rng(5)
    pts = nav.reachable_points()
    turns = {int(Action.ROTATE_LEFT), int(Action.ROTATE_RIGHT)}
    for _ in range(12):
        x, y = pts[rng.integers(len(pts))]
        cat = sim.instance_category[int(rng.integers(len(sim.instance_names)))]
        start = LatticePose(float(x), float(y), yaw=int(rng.integers(8)))
        fast = nav.shortest_path(start, cat)
        slow = nav.shortest_path(start, cat, count_turns=False)
        assert fast is not None and slow is not None
        assert len(fast) == len(slow), (scene, start, cat)
        bound = nav.turn_bounds(cat)[start.yaw][nav._cell(start.x, start.y)]
        assert sum(a in turns for a in fast) >= bound
