"""Static scene content as Rerun archetypes: the room in 3D, the top-down map, class colours."""

from __future__ import annotations

import colorsys
import io
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import rerun as rr
from PIL import Image

from mjnav.catalog import CATEGORIES
from mjnav.rules import Pose
from mjnav.scenes import GROUP_OBJECTS, GROUP_STRUCTURE

#: Colour of the target instances' boxes and labels.
TARGET_COLOR = (255, 200, 0, 255)
#: Segmentation class id of "no target category" (category id + 1 for the others).
BACKGROUND_CLASS = 0


def category_colors() -> np.ndarray:
    """A fixed, well-spread RGB colour per category, (22, 3) uint8."""
    # Golden-ratio hue steps keep neighbouring ids apart; fixed so every recording agrees.
    hues = (np.arange(len(CATEGORIES)) * 0.618034) % 1.0
    rgb = [colorsys.hsv_to_rgb(h, 0.75 if i % 2 else 0.95, 0.95) for i, h in enumerate(hues)]
    return (np.asarray(rgb) * 255).round().astype(np.uint8)


def annotation_context() -> rr.AnnotationContext:
    """Class 0 = background, class ``i + 1`` = ``CATEGORIES[i]`` (as in the logged segmentation)."""
    colors = category_colors()
    classes = [rr.AnnotationInfo(id=BACKGROUND_CLASS, label="none", color=(0, 0, 0))]
    classes += [
        rr.AnnotationInfo(id=i + 1, label=name, color=tuple(int(c) for c in colors[i]))
        for i, name in enumerate(CATEGORIES)
    ]
    return rr.AnnotationContext(classes)


def world_of(env: Any) -> Any:
    """The env's current compiled world (scene + simulator): ``env.unwrapped.world``."""
    world = getattr(env.unwrapped, "world", None)
    if world is None:
        raise RuntimeError("the env has no current world: call reset() first")
    return world


@dataclass(frozen=True)
class RoomGeometry:
    """Axis-aligned boxes of everything in a room, grouped for display."""

    floor: rr.Boxes3D
    walls: rr.Boxes3D
    furniture: rr.Boxes3D
    objects: rr.Boxes3D
    instances: rr.Boxes3D
    targets: rr.Boxes3D
    target_names: tuple[str, ...]


def _geom_rgba(model: mujoco.MjModel) -> np.ndarray:
    """Display colour per geom, from its material when it has one, as (ngeom, 4) uint8."""
    rgba = model.geom_rgba.copy()
    has_mat = model.geom_matid >= 0
    rgba[has_mat] = model.mat_rgba[model.geom_matid[has_mat]]
    return (np.clip(rgba, 0.0, 1.0) * 255).round().astype(np.uint8)


def _boxes(aabb: np.ndarray, **kw: Any) -> rr.Boxes3D:
    lo, hi = aabb[:, :3], aabb[:, 3:]
    return rr.Boxes3D(centers=(lo + hi) / 2, half_sizes=np.maximum((hi - lo) / 2, 1e-3), **kw)


def room_geometry(world: Any, target: int) -> RoomGeometry:
    """Boxes for the floor, walls, furniture, target-category objects and the episode's targets.

    Args:
        world: The env's world (``world_of(env)``): ``.scene`` and ``.sim``.
        target: Category index of the episode's target.
    """
    sim, model = world.sim, world.sim.model
    aabb = sim.geom_aabb_world
    rgba = _geom_rgba(model)
    names = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)
    ]
    group = model.geom_group
    floor = np.array([n.startswith("floor_") for n in names])
    structure = (group == GROUP_STRUCTURE) & ~floor
    inst = sim.geom_instance
    furniture = (group == GROUP_OBJECTS) & (inst < 0)
    objects = (group == GROUP_OBJECTS) & (inst >= 0)
    # The floor is a checker texture on a white material: use the room's floor colour instead
    # (a house's floor_{i} is room i's own).
    layout = world.scene.layout
    rooms = {f"floor_{i}": r.style.floor_rgb for i, r in enumerate(layout.rooms)}
    floor_rgb = np.array(
        [rooms.get(n, layout.style.floor_rgb) for n, f in zip(names, floor, strict=True) if f]
    )
    floor_rgba = np.concatenate(
        [(floor_rgb * 255).round().astype(np.uint8), np.full((len(floor_rgb), 1), 255, np.uint8)],
        axis=1,
    )
    # One box per target instance: the union of its geoms' boxes.
    n_inst = len(sim.instance_names)
    inst_box = np.zeros((n_inst, 6))
    for i in range(n_inst):
        g = aabb[inst == i]
        inst_box[i] = [*g[:, :3].min(axis=0), *g[:, 3:].max(axis=0)]
    cats = np.asarray(sim.instance_category, dtype=int)
    is_target = cats == target
    names_t = tuple(n for n, t in zip(sim.instance_names, is_target, strict=True) if t)
    others = ~is_target
    return RoomGeometry(
        floor=_boxes(aabb[floor], colors=floor_rgba, fill_mode="solid"),
        walls=_boxes(
            aabb[structure], colors=rgba[structure], fill_mode="majorwireframe", radii=0.01
        ),
        furniture=_boxes(aabb[furniture], colors=rgba[furniture], fill_mode="solid"),
        objects=_boxes(aabb[objects], colors=rgba[objects], fill_mode="solid"),
        instances=_boxes(
            inst_box[others],
            class_ids=cats[others] + 1,
            labels=[n for n, o in zip(sim.instance_names, others, strict=True) if o],
            fill_mode="majorwireframe",
            radii=0.005,
            show_labels=False,
        ),
        targets=_boxes(
            inst_box[is_target] + np.array([-0.03, -0.03, -0.03, 0.03, 0.03, 0.03]),
            colors=np.tile(TARGET_COLOR, (len(names_t), 1)),
            labels=[f"target: {n}" for n in names_t],
            fill_mode="majorwireframe",
            radii=0.02,
            show_labels=True,
        ),
        target_names=names_t,
    )


def render_map(world: Any, size: int) -> np.ndarray:
    """Top-down image of the room without the agent marker, (size, size, 3) uint8."""
    # The map camera draws the agent marker at the given pose: park it far outside the view.
    return world.sim.render_map(Pose(-1e3, -1e3, 0.0, 0.0), size=size)


def encode_image(image: np.ndarray, *, jpeg_quality: int | None, png: bool = False) -> Any:
    """An RGB frame as a JPEG (`jpeg_quality` 1-100), a PNG (``png=True``) or a raw ``rr.Image``."""
    if jpeg_quality:
        buf = io.BytesIO()
        Image.fromarray(image).save(buf, format="JPEG", quality=int(jpeg_quality))
        return rr.EncodedImage(contents=buf.getvalue(), media_type="image/jpeg")
    if png:
        buf = io.BytesIO()
        Image.fromarray(image).save(buf, format="PNG", compress_level=1)
        return rr.EncodedImage(contents=buf.getvalue(), media_type="image/png")
    return rr.Image(image)
