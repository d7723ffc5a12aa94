"""Building, compiling, rendering and the findability of every target instance."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjnav import scenes
from mjnav.catalog import CATEGORY_INDEX, scene_names


@pytest.mark.parametrize("name", scene_names())
def test_every_scene_compiles_and_every_target_is_findable(name, world_cache):
    world = world_cache(name)
    sim, nav = world.sim, world.nav
    assert sim.model.ngeom > 30
    assert sorted(o.name for o in world.scene.objects) == sorted(sim.instance_names)
    reach = nav.reachable_points()
    assert len(reach) >= 20
    for x, y in reach[:: max(1, len(reach) // 10)]:
        assert sim.is_free(x, y)
    for inst, inst_name in enumerate(sim.instance_names):
        spot = nav.view_spot(inst)
        assert spot is not None, f"{name}: {inst_name} is not visible from any reachable pose"
        # The spot is a reachable lattice point and the instance passes the 1.5 m rule there.
        assert any(np.allclose(p, (spot.x, spot.y)) for p in reach)
        assert inst in sim.visible_instances(spot.pose(), category=sim.instance_category[inst])


def test_xml_is_deterministic_across_processes():
    xml = scenes.build("living_room_07").to_xml()
    assert xml == scenes.build("living_room_07").to_xml()
    code = "import mjnav.scenes as s, sys; sys.stdout.write(s.build('living_room_07').to_xml())"
    other = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert other == xml
    assert xml != scenes.build("living_room_08").to_xml()


def test_exported_xml_loads_in_mujoco(tmp_path):
    xml = scenes.build("bathroom_03").to_xml()
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.ncam == 2 and model.ngeom > 10


def test_scene_objects_api():
    scene = scenes.build("kitchen_04")
    assert scene.name == "kitchen_04" and scene.kind == "kitchen"
    cats = {o.category for o in scene.objects}
    assert cats == set(scene.targets)
    for o in scene.objects:
        assert o.name.split("_")[0] == o.category
        assert all(
            lo <= p <= hi for lo, p, hi in zip(o.aabb_min, o.position, o.aabb_max, strict=True)
        )


def test_rendered_frames_are_not_blank_and_segmentation_shows_objects(world_cache):
    world = world_cache("kitchen_02", 96)
    sim, nav = world.sim, world.nav
    inst = sim.instance_names.index(next(n for n in sim.instance_names if n.startswith("Fridge")))
    spot = nav.view_spot(inst)
    sim.set_pose(spot.pose())
    out = sim.render(rgb=True, depth=True, segmentation=True)
    rgb, depth, seg = out["rgb"], out["depth"], out["instance"]
    assert rgb.shape == (96, 96, 3) and rgb.dtype == np.uint8
    assert rgb.std() > 10  # not a flat colour
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) >= 8  # shaded surfaces, not one colour
    assert 0.05 < depth.min() < depth.max() < 15
    assert (seg == inst).sum() > 20  # the fridge fills part of the frame
    assert sim.instance_category[inst] == CATEGORY_INDEX["Fridge"]
    # Frames are fresh arrays, not views of a reused buffer.
    again = sim.render()["rgb"]
    assert again is not rgb and not np.shares_memory(again, rgb)
