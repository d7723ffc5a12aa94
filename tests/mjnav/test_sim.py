"""The simulator's fast ego render against dm_control's own ``Camera.render``, pixel for pixel."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from mjnav import ENV_ID
from mjnav.navigation import NavMesh
from mjnav.rules import Pose
from mjnav.scenes import build
from mjnav.sim import _EGO_GROUPS, Simulator, near_plane_limit


@pytest.mark.parametrize("name", ["kitchen_01", "bathroom_07"])
def test_one_pass_render_equals_dm_control_camera(name):
    """rgb and depth from one colour pass, and segmentation decoded through the cached segid
    table, are exactly what dm_control renders with one pass per image and its own decoding."""
    sim = Simulator(build(name), size=40)
    try:
        pts = NavMesh(sim).reachable_points()
        rng = np.random.default_rng(3)
        cam = sim._camera("ego", sim.size)
        seen = 0
        for _ in range(8):
            x, y = pts[rng.integers(len(pts))]
            yaw, pitch = 45.0 * int(rng.integers(8)), 30.0 * int(rng.integers(-1, 3))
            sim.set_pose(Pose(float(x), float(y), yaw, pitch))
            fast = sim.render(rgb=True, depth=True, segmentation=True)
            # dm_control returns views of its buffers: copy before the next pass overwrites them.
            sim.bind_framebuffer()
            rgb = cam.render(scene_option=sim._ego_option).copy()
            depth = cam.render(depth=True, scene_option=sim._ego_option).astype(np.float32)
            seg = cam.render(segmentation=True, scene_option=sim._ego_option)
            ids, types = seg[..., 0], seg[..., 1]
            inst = np.full(ids.shape, -1, np.int32)
            is_geom = types == int(mujoco.mjtObj.mjOBJ_GEOM)
            inst[is_geom] = sim.geom_instance[ids[is_geom]]
            np.testing.assert_array_equal(fast["rgb"], rgb)
            np.testing.assert_array_equal(fast["depth"], depth)
            np.testing.assert_array_equal(fast["instance"], inst)
            assert fast["depth"].dtype == np.float32 and fast["instance"].dtype == np.int32
            seen += int((inst >= 0).any())
        assert seen > 0, "no pose saw a target instance: the segmentation check compared -1s"
    finally:
        sim.close()


@pytest.mark.parametrize(
    ("name", "size"), [("kitchen_01", 64), ("living_room_03", 128), ("house_p4", 64)]
)
def test_target_only_segmentation_equals_a_full_segmentation_pass(name, size):
    """Beside a colour pass, the instance map comes from a pass of the target geoms alone, read
    over their screen rectangle, with occlusion from the colour pass's depth (full or read over
    the rectangle): pixel for pixel the map of a segmentation pass of the whole scene."""
    sim = Simulator(build(name), size=size)
    try:
        pts = NavMesh(sim).reachable_points()
        rng = np.random.default_rng(5)
        seen = partial = 0
        for _ in range(40):
            x, y = pts[rng.integers(len(pts))]
            yaw, pitch = 45.0 * int(rng.integers(8)), 30.0 * int(rng.integers(-1, 3))
            sim.set_pose(Pose(float(x), float(y), yaw, pitch))
            full = sim.render(rgb=False, segmentation=True)["instance"]
            with_rgb = sim.render(rgb=True, segmentation=True)["instance"]
            with_depth = sim.render(rgb=True, depth=True, segmentation=True)["instance"]
            np.testing.assert_array_equal(with_rgb, full)
            np.testing.assert_array_equal(with_depth, full)
            for got in (full, with_rgb, with_depth):
                assert got.dtype == np.int32 and got.flags.c_contiguous
            hit = full >= 0
            seen += int(hit.any())
            # A target the pass drew but something hides: the depth test removed it.
            scn = sim._targets
            drawn = {int(sim.geom_instance[g.objid]) for g in scn.geoms[: scn.ngeom]}
            partial += int(len(drawn) > len(np.unique(with_rgb[with_rgb >= 0])))
        assert seen > 5 and partial > 0, (seen, partial)
    finally:
        sim.close()


def test_house_doorway_culling_changes_no_pixel():
    """In a house, the geoms that no line of sight through the doorways reaches are left out of
    the draw: every frame (rgb, depth, instance map) equals the frame of frustum culling alone,
    at random poses and at poses by the doorways, while about half the geoms in view go. Among
    the poses is one that once saw the next rooms through a wall 0.45 m away, at the image's
    corner (MuJoCo's near plane lay at 0.30 m in this house: it is now capped)."""
    sim = Simulator(build("house_p4"), size=32)
    try:
        vmap = sim.model.vis.map
        assert vmap.znear * sim.model.stat.extent == pytest.approx(near_plane_limit(sim.fov_tan))
        layout = sim.scene.layout
        pts = NavMesh(sim).reachable_points()
        doors = np.array([((a + c) / 2, (b + d) / 2) for a, b, c, d in layout.doorways])
        by_door = pts[np.hypot(*(pts[:, None] - doors[None]).transpose(2, 0, 1)).min(1) < 1.5]
        rng = np.random.default_rng(11)
        spots = np.vstack(
            [pts[rng.integers(len(pts), size=30)], by_door[rng.integers(len(by_door), size=40)]]
        )
        poses = [Pose(14.25, 6.0, 135.0, -30.0)] + [
            Pose(float(x), float(y), 45.0 * int(rng.integers(8)), 30.0 * int(rng.integers(-1, 3)))
            for x, y in spots
        ]
        doorways, drawn, frustum = sim.doorways, [], []
        for pose in poses:
            sim.set_pose(pose)
            sim.doorways = doorways
            drawn.append(int((sim._in_view() & sim._ego_drawn).sum()))
            culled = sim.render(rgb=True, depth=True, segmentation=True)
            sim.doorways = None
            frustum.append(int((sim._in_view() & sim._ego_drawn).sum()))
            full = sim.render(rgb=True, depth=True, segmentation=True)
            for key in full:
                np.testing.assert_array_equal(culled[key], full[key], err_msg=f"{key} at {pose}")
        sim.doorways = doorways
        assert sum(drawn) < 0.7 * sum(frustum), (sum(drawn), sum(frustum))
    finally:
        sim.close()


def test_every_geom_a_pixel_ray_hits_first_is_drawn_in_a_house():
    """GL-free: at poses on and beside every doorway of a house (the eye on the line between
    two rooms, 0.25 m to either side, and off the lattice inside the gap), and at every heading
    and horizon, the first geom that a ray through each of 48 x 48 pixel centres hits is among
    the geoms ``_in_view`` keeps."""
    sim = Simulator(build("house_p4"), size=32)
    try:
        m, d = sim.model, sim.data
        groups = np.zeros(6, dtype=np.uint8)
        groups[list(_EGO_GROUPS)] = 1
        n = 48
        u = (np.arange(n) + 0.5) / n * 2 - 1
        spots = []
        for x0, y0, x1, y1 in sim.scene.layout.doorways:
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            across = (1.0, 0.0) if x1 - x0 < y1 - y0 else (0.0, 1.0)  # through the wall
            for k in (-0.25, 0.0, 0.25):
                spots.append((cx + k * across[0], cy + k * across[1]))
            spots.append(
                (cx + 0.03 * across[0] + 0.2 * across[1], cy + 0.03 * across[1] + 0.2 * across[0])
            )
        checked = 0
        for x, y in spots:
            for yaw in range(0, 360, 45):
                for pitch in (-30.0, 0.0, 30.0, 60.0):
                    sim.set_pose(Pose(float(x), float(y), float(yaw), pitch))
                    keep = sim._in_view() & sim._ego_drawn
                    eye = d.cam_xpos[sim._ego_id].copy()
                    xmat = d.cam_xmat[sim._ego_id].reshape(3, 3)
                    right, up, fwd = xmat[:, 0], xmat[:, 1], -xmat[:, 2]
                    t = sim.fov_tan
                    vecs = fwd + t * u[None, :, None] * right + t * -u[:, None, None] * up
                    vecs = np.ascontiguousarray(vecs.reshape(-1, 3))
                    geom = np.full(len(vecs), -1, dtype=np.int32)
                    dist = np.zeros(len(vecs))
                    vecs /= np.linalg.norm(vecs, axis=1, keepdims=True)
                    mujoco.mj_multiRay(
                        m, d, eye, vecs.ravel(), groups, 1, -1, geom, dist, None, len(vecs), 100.0
                    )
                    hit = geom[geom >= 0]
                    assert keep[hit].all(), (
                        x,
                        y,
                        yaw,
                        pitch,
                        sorted(set(hit[~keep[hit]].tolist())),
                    )
                    checked += len(hit)
        assert checked > 100_000
    finally:
        sim.close()


def test_a_rooms_near_plane_stays_mujocos():
    """Rooms keep MuJoCo's near plane (0.01 x extent), as every shipped room result saw it,
    even where it lies beyond a house's limit (docs/spec.md §1)."""
    sim = Simulator(build("living_room_19"), size=16)
    try:
        assert sim.model.vis.map.znear == pytest.approx(0.01)
        assert sim.model.vis.map.znear * sim.model.stat.extent > near_plane_limit(sim.fov_tan)
    finally:
        sim.close()


def test_render_returns_fresh_arrays():
    """Each call returns new arrays (not views of the readback buffers)."""
    sim = Simulator(build("bathroom_07"), size=24)
    try:
        sim.set_pose(Pose(1.0, 1.0, 0.0, 0.0))
        a = sim.render(rgb=True, depth=True, segmentation=True)
        b = sim.render(rgb=True, depth=True, segmentation=True)
        for key in ("rgb", "depth", "instance"):
            assert not np.shares_memory(a[key], b[key]), key
    finally:
        sim.close()


def test_scene_met_again_reuses_compiled_model_and_gl_context():
    """A second simulator of the same scene neither composes MJCF nor makes a GL context, and
    renders what the first one did; closing one leaves the other working."""
    first = Simulator(build("bathroom_07"), size=24)
    pose = Pose(1.0, 1.0, 90.0, 30.0)
    first.set_pose(pose)
    ref = first.render(rgb=True, depth=True, segmentation=True)
    again_scene = build("bathroom_07")
    again = Simulator(again_scene, size=24)
    try:
        assert "mjcf" not in again_scene.__dict__, "the cached model should spare the MJCF"
        assert again.model.ngeom == first.model.ngeom
        again.set_pose(pose)
        out = again.render(rgb=True, depth=True, segmentation=True)
        assert again.physics.contexts.gl is first.physics.contexts.gl
        first.close()
        for key in ("rgb", "depth", "instance"):
            np.testing.assert_array_equal(out[key], ref[key])
        after = again.render(rgb=True)["rgb"]
        np.testing.assert_array_equal(after, ref["rgb"])
    finally:
        first.close()
        again.close()


def test_navmesh_of_a_scene_met_again_shares_its_grid():
    """Grids, the start lattice and fields are computed once per scene and process."""
    a = NavMesh(Simulator(build("bathroom_07"), size=16))
    pts = a.reachable_points()
    field = a.fields(a.sim.instance_category[0])
    b = NavMesh(Simulator(build("bathroom_07"), size=16))
    assert b.reachable_points() is pts
    assert b.fields(a.sim.instance_category[0]) is field
    a.sim.close()
    b.sim.close()


def test_envs_sharing_a_process_each_see_their_own_frames():
    """All scenes draw on one GL context: two envs stepped in lockstep each return the frames
    that the same env returns alone (not the other scene's, nor the previous frame)."""
    kw = {"scenes": "kitchen_01", "render_size": 32, "compute_optimal_length": False}
    kw["observations"] = ("rgb", "detections")
    actions = [1, 0, 4, 2, 0, 3, 1, 1, 0, 2]

    def frames(env: gym.Env, out: list) -> None:
        out.append(env.step(actions[len(out)])[0])

    solo = gym.make(ENV_ID, **kw)
    solo.reset(seed=3)
    alone: list = []
    for _ in actions:
        frames(solo, alone)
    solo.close()
    a, b = gym.make(ENV_ID, **kw), gym.make(ENV_ID, **{**kw, "scenes": "bathroom_07"})
    a.reset(seed=3)
    b.reset(seed=3)
    got_a: list = []
    got_b: list = []
    for _ in actions:
        frames(a, got_a)
        frames(b, got_b)
        b.unwrapped.world.sim.render_map(size=64)  # the map camera draws between them too
    for x, y in zip(alone, got_a, strict=True):
        np.testing.assert_array_equal(x["rgb"], y["rgb"])
        np.testing.assert_array_equal(x["detections"], y["detections"])
    assert not all(np.array_equal(x["rgb"], y["rgb"]) for x, y in zip(got_a, got_b, strict=True))
    a.close()
    b.close()


def test_new_scene_renders_after_a_mujoco_renderer_closed():
    """A ``mujoco.Renderer`` that closes terminates the process's EGL display; the next scene
    gets a fresh shared context instead of failing (in a subprocess: it leaves EGL broken)."""
    code = (
        "import gymnasium as gym, mujoco, numpy as np, mjnav\n"
        "a = gym.make(mjnav.ENV_ID, scenes='bathroom_07', render_size=16); a.reset(seed=0)\n"
        "m = a.unwrapped.world.sim.model\n"
        "r = mujoco.Renderer(m, 16, 16); r.update_scene(mujoco.MjData(m)); r.render(); r.close()\n"
        "b = gym.make(mjnav.ENV_ID, scenes='kitchen_01', render_size=16)\n"
        "obs, _ = b.reset(seed=0)\n"
        "assert obs['rgb'].std() > 0, 'blank frame'\n"
        "print('rendered')\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert "rendered" in run.stdout, run.stderr[-2000:]


_BESIDE_RENDERER = (
    "import gymnasium as gym, mujoco, numpy as np, mjnav\n"
    "kw = dict(scenes='kitchen_01', render_size=32, compute_optimal_length=False,\n"
    "          observations=('rgb', 'detections'))\n"
    "def run(env, between=lambda: None):\n"
    "    env.reset(seed=5); out = []\n"
    "    for i in range(12):\n"
    "        between(); o = env.step((1, 0, 4, 2, 3)[i % 5])[0]\n"
    "        out.append((o['rgb'], o['detections']))\n"
    "    return out\n"
    "alone = run(gym.make(mjnav.ENV_ID, **kw))\n"
    "other = gym.make(mjnav.ENV_ID, **{**kw, 'scenes': 'bathroom_07'}); other.reset(seed=0)\n"
    "m = other.unwrapped.world.sim.model; d = mujoco.MjData(m); mujoco.mj_forward(m, d)\n"
    "r = mujoco.Renderer(m, 32, 32)\n"
    "def draw():\n"
    "    r.update_scene(d); r.render(); r.enable_segmentation_rendering()\n"
    "    r.update_scene(d); r.render(); r.disable_segmentation_rendering()\n"
    "mixed = run(gym.make(mjnav.ENV_ID, **kw), draw)\n"
    "KEY = {'rgb': 0, 'detections': 1}[CHECK]\n"
    "same = [np.array_equal(a[KEY], b[KEY]) for a, b in zip(alone, mixed)]\n"
    "bad = [i for i, ok in enumerate(same) if not ok]\n"
    "print('same frames' if not bad else f'{CHECK} differs at steps {bad}')\n"
)


def _beside_renderer(check: str) -> str:
    code = f"CHECK = {check!r}\n" + _BESIDE_RENDERER
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert "same frames" in run.stdout or "differs" in run.stdout, run.stderr[-3000:]
    return run.stdout


@pytest.mark.parametrize("check", ["rgb", "detections"])
def test_frames_stay_right_beside_a_mujoco_renderer(check):
    """A ``mujoco.Renderer`` drawing in the same process makes its own GL context current, and
    dm_control then skips ``eglMakeCurrent``; the env must still make its scenes' buffers and
    textures on, and draw into, its own context (it once read back the other's segmentation and
    shaded the floor with the other's texture). In a subprocess: the renderer's close leaves EGL
    broken."""
    assert "same frames" in _beside_renderer(check)


def test_render_before_any_set_pose_equals_dm_control():
    """Culling follows the camera as posed in ``data`` (what GL draws), not a cached pose."""
    sim = Simulator(build("living_room_22"), size=32)
    try:
        fast = sim.render(rgb=True)["rgb"]
        sim.bind_framebuffer()
        ref = sim._camera("ego", 32).render(scene_option=sim._ego_option).copy()
        np.testing.assert_array_equal(fast, ref)
        assert not NavMesh(sim).reachable_points().flags.writeable  # shared per scene
    finally:
        sim.close()


def test_one_field_of_view_constant_moves_image_visibility_and_viewer(monkeypatch, tmp_path):
    """``rules.FOV_Y_DEG`` is the camera's one home: a scene composed with another value compiles
    that camera (the image changes), the visibility rule narrows to it, and a recording's
    pinhole takes it, with no other edit."""
    import math

    from rrd_helpers import read_rrd

    from mjnav import _gl as gl_module
    from mjnav import rules
    from mjnav._cache import LRU
    from mjnav.layout import plan
    from mjnav.scenes import EGO_CAMERA, build_from_layout
    from viz import RerunRecorder

    layout = plan("bathroom_07")
    wide = Simulator(build_from_layout(layout), size=32)
    monkeypatch.setattr(rules, "FOV_Y_DEG", 60)
    narrow = Simulator(build_from_layout(layout), size=32)
    ego = mujoco.mj_name2id(narrow.model, mujoco.mjtObj.mjOBJ_CAMERA, EGO_CAMERA)
    assert narrow.model.cam_fovy[ego] == 60 and wide.model.cam_fovy[ego] == 90
    assert wide.fov_tan == 1.0 and narrow.fov_tan == pytest.approx(math.tan(math.radians(30)))
    nav = NavMesh(wide)
    fewer = 0
    images_differ = False
    for x, y in nav.reachable_points()[::3]:
        for yaw in range(0, 360, 45):
            pose = Pose(float(x), float(y), float(yaw), 0.0)
            seen90, seen60 = set(wide.visible_instances(pose)), set(narrow.visible_instances(pose))
            assert seen60 <= seen90
            fewer += seen60 < seen90
            if not images_differ:
                wide.set_pose(pose)
                narrow.set_pose(pose)
                images_differ = not np.array_equal(wide.render()["rgb"], narrow.render()["rgb"])
    assert fewer > 0 and images_differ
    wide.close()
    narrow.close()

    # The viewer: a recording made while the constant is 60 logs a 60-degree pinhole.
    monkeypatch.setattr(gl_module, "_MODELS", LRU(4))  # compile afresh
    path = tmp_path / "fov.rrd"
    env = RerunRecorder(gym.make(ENV_ID, scenes="bathroom_07", render_size=32), path, map_size=32)
    env.reset(seed=0)
    while not any(env.step(5)[2:4]):
        pass
    env.close()
    logged = read_rrd(path)["/world/agent/camera"]["Pinhole:image_from_camera"]
    matrices = [np.asarray(m[0], dtype=float).reshape(3, 3) for m in logged if m is not None]
    assert matrices and all(
        m[0, 0] == pytest.approx(16 / math.tan(math.radians(30))) for m in matrices
    )


def test_a_model_from_the_disk_cache_is_the_compiled_one(tmp_path, monkeypatch):
    """A stored ``.mjb`` loads into the very model the compiler made (every array equal, the
    same frames); an unreadable file is compiled again and replaced; an empty
    ``MJNAV_CACHE_DIR`` turns the cache off; a changed rule value reads another folder."""
    from mjnav import _gl, _model_cache, rules

    monkeypatch.setenv("MJNAV_CACHE_DIR", str(tmp_path))
    scene = build("bathroom_07")
    compiled = _gl._load_or_compile(scene)
    stored = list(tmp_path.rglob("*.mjb"))
    assert len(stored) == 1 and stored[0].name == "bathroom_07-None.mjb"
    loaded = _model_cache.load(scene.key)
    for name in dir(compiled):
        a = getattr(compiled, name, None)
        if isinstance(a, np.ndarray) and not name.startswith("_"):
            np.testing.assert_array_equal(a, getattr(loaded, name), err_msg=name)
    frames = []
    for model in (compiled, loaded):
        monkeypatch.setattr(_gl, "_MODELS", _gl.LRU(4))
        _gl._MODELS.put(scene.key, model)
        sim = Simulator(scene, size=32)
        sim.set_pose(Pose(1.0, 1.0, 45.0, 30.0))
        frames.append(sim.render(rgb=True, depth=True, segmentation=True))
        sim.close()
    for key in frames[0]:
        np.testing.assert_array_equal(frames[0][key], frames[1][key])

    stored[0].write_bytes(b"not a model")
    assert _model_cache.load(scene.key) is None
    _gl._load_or_compile(scene)
    assert _model_cache.load(scene.key) is not None  # replaced
    before = _model_cache.fingerprint()
    monkeypatch.setattr(rules, "FOV_Y_DEG", 60)
    assert _model_cache.fingerprint() != before
    monkeypatch.setenv("MJNAV_CACHE_DIR", "")
    assert _model_cache.cache_dir() is None and _model_cache.load(scene.key) is None
