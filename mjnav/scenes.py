"""The 120 scenes as MJCF, built from a layout and the prefabs in ``models/xml``.

``build(name)`` composes the prefabs with ``dm_control.mjcf`` (one attachment per instance, named
after the instance, so compiled names read ``Fridge_0/...``). The same name always gives the same
XML, byte for byte.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjnav import rules
from mjnav._cache import LRU
from mjnav._dm import mjcf
from mjnav.catalog import is_procedural
from mjnav.geometry import Wall, wall_boxes
from mjnav.layout import (
    WALL_HEIGHT,
    WALL_THICKNESS,
    Layout,
    Placement,
    Style,
    plan,
    targets_present,
)
from mjnav.rules import AGENT_RADIUS, EYE_HEIGHT

#: Geom groups: what each camera shows (ego: 0-2, map: 0, 1, 3) and what rays hit (0, 1).
GROUP_OBJECTS, GROUP_STRUCTURE, GROUP_CEILING, GROUP_MARKER = 0, 1, 2, 3
#: Name of the egocentric camera, the top-down map camera and the agent marker body.
EGO_CAMERA, MAP_CAMERA, AGENT_BODY = "ego", "map", "agent"


def xml_dir() -> Path:
    """Folder of the prefab MJCF: inside the installed package, or ``models/xml`` in a checkout."""
    installed = Path(__file__).parent / "xml"
    if (installed / "Fridge.xml").exists():
        return installed
    checkout = Path(__file__).resolve().parents[1] / "models" / "xml"
    if (checkout / "Fridge.xml").exists():
        return checkout
    raise FileNotFoundError(
        f"mjnav's prefab MJCF files were found neither in {installed} nor in {checkout}; "
        "reinstall the package (pip install mjnav) or run from a full checkout"
    )


@dataclass(frozen=True, kw_only=True)
class SceneObject:
    """A target instance in a scene, with its nominal bounding box (from the prefab catalogue)."""

    name: str
    category: str
    position: tuple[float, float, float]
    aabb_min: tuple[float, float, float]
    aabb_max: tuple[float, float, float]


@dataclass(frozen=True, kw_only=True, eq=False)
class Scene:
    """A built scene: its layout, the target instances in it and (on first use) its MJCF model.

    ``key`` names the scene's deterministic recipe (``(name, attempt)`` for ``build``) so that a
    compiled model can be cached per process; ``None`` for a scene built from a custom layout.
    """

    name: str
    kind: str
    layout: Layout
    objects: tuple[SceneObject, ...]
    key: tuple[str, int | None] | None = None

    @functools.cached_property
    def mjcf(self) -> mjcf.RootElement:
        """The MJCF model (composing it is most of a scene's build time, so it is made lazily:
        a simulator whose compiled model is cached never needs it)."""
        return _compose(self.layout)

    @property
    def targets(self) -> list[str]:
        """Target categories present in this scene, in the kind's order."""
        return targets_present(self.layout)

    def to_xml(self) -> str:
        """The scene as one self-contained MJCF document (no external assets). Composed afresh
        unless the tree is held already: exporting many scenes keeps none of their trees."""
        tree = self.__dict__.get("mjcf") or _compose(self.layout)
        return tree.to_xml_string(precision=6)


@functools.cache
def _prefab_text(prefab: str) -> str:
    path = xml_dir() / f"{prefab}.xml"
    return path.read_text()


def _scale_tree(model: mjcf.RootElement, s: float) -> None:
    if s == 1.0:
        return
    for el in (*model.find_all("geom"), *model.find_all("body")):
        if el.pos is not None:
            el.pos = np.asarray(el.pos) * s
        if getattr(el, "fromto", None) is not None:
            el.fromto = np.asarray(el.fromto) * s
        if el.tag == "geom" and el.size is not None:
            el.size = np.asarray(el.size) * s


def _instance(p: Placement) -> mjcf.RootElement:
    child = mjcf.from_xml_string(_prefab_text(p.prefab))
    child.model = p.name
    _scale_tree(child, p.scale)
    main = child.find("material", "main")
    if main is not None and main.rgba is not None:
        rgba = np.asarray(main.rgba, dtype=float).copy()
        rgba[:3] = np.clip(rgba[:3] * np.asarray(p.tint), 0.0, 1.0)
        main.rgba = np.round(rgba, 4)
    return child


def _yaw_quat(yaw: int) -> list[float]:
    half = yaw * math.pi / 4
    return [round(math.cos(half), 6), 0.0, 0.0, round(math.sin(half), 6)]


def _floor_rects(layout: Layout) -> list[tuple[float, float, float, float]]:
    """The room outline as one or two axis-aligned rectangles."""
    w, d = layout.size
    if layout.cut is None:
        return [(0.0, 0.0, w, d)]
    cx0, cy0, cx1, cy1 = layout.cut
    # Split along x at the cut's inner x edge: a full-depth strip and a partial strip.
    if cx0 <= 0.0:
        full, part_x = (cx1, 0.0, w, d), (0.0, cx1)
    else:
        full, part_x = (0.0, 0.0, cx0, d), (cx0, w)
    part_y = (cy1, d) if cy0 <= 0.0 else (0.0, cy0)
    return [full, (part_x[0], part_y[0], part_x[1], part_y[1])]


def _box(body, name: str, rect, z0: float, z1: float, **kw) -> None:
    x0, y0, x1, y1 = rect
    body.add(
        "geom",
        name=name,
        type="box",
        pos=[round((x0 + x1) / 2, 5), round((y0 + y1) / 2, 5), round((z0 + z1) / 2, 5)],
        size=[round((x1 - x0) / 2, 5), round((y1 - y0) / 2, 5), round((z1 - z0) / 2, 5)],
        **kw,
    )


def _structure(root: mjcf.RootElement, layout: Layout) -> None:
    st = layout.style
    w, d = layout.size
    if not layout.rooms:  # a house's floors are its rooms' (``_room_floors``)
        _floor_material(root, st, "floor_tex", "floor")
    root.asset.add("material", name="wall", rgba=[*st.wall_rgb, 1.0], specular=0.05)
    root.asset.add("material", name="ceiling", rgba=[*st.ceiling_rgb, 1.0], specular=0.0)
    root.asset.add("material", name="skirting", rgba=[0.35, 0.33, 0.3, 1.0])
    wb = root.worldbody
    if layout.rooms:
        _room_floors(root, layout)
    for i, rect in enumerate(_floor_rects(layout)):
        if not layout.rooms:
            _box(wb, f"floor_{i}", rect, -0.05, 0.0, material="floor", group=GROUP_STRUCTURE)
        _box(
            wb,
            f"ceiling_{i}",
            rect,
            WALL_HEIGHT,
            WALL_HEIGHT + 0.05,
            material="ceiling",
            group=GROUP_CEILING,
        )
    for i, (rect, rgb) in enumerate(layout.rugs):
        root.asset.add("material", name=f"rug_{i}", rgba=[*rgb, 1.0], specular=0.0)
        _box(wb, f"rug_{i}", rect, 0.0, 0.006, material=f"rug_{i}", group=GROUP_STRUCTURE)
    walls = layout.walls()
    # Walls overlap at the corners; the skirting is a 15 mm strip on the inner face.
    boxes = wall_boxes(walls, WALL_THICKNESS, overlap=WALL_THICKNESS).tolist()
    skirts = wall_boxes(walls, -0.015).tolist()
    for i, (rect, skirt) in enumerate(zip(boxes, skirts, strict=True)):
        _box(wb, f"wall_{i}", rect, 0.0, WALL_HEIGHT, material="wall", group=GROUP_STRUCTURE)
        _box(wb, f"skirting_{i}", skirt, 0.0, 0.08, material="skirting", group=GROUP_STRUCTURE)
    # A house's interior walls end at the doorways (no corner overlap); skirting on both faces.
    inner = layout.interior
    inner_boxes = wall_boxes(inner, WALL_THICKNESS).tolist()
    faces = [*wall_boxes(inner, -0.015).tolist(), *wall_boxes(_mirrored(inner), -0.015).tolist()]
    for i, rect in enumerate(inner_boxes):
        _box(wb, f"inner_wall_{i}", rect, 0.0, WALL_HEIGHT, material="wall", group=GROUP_STRUCTURE)
    for i, skirt in enumerate(faces):
        _box(
            wb, f"inner_skirting_{i}", skirt, 0.0, 0.08, material="skirting", group=GROUP_STRUCTURE
        )
    # Lights: no shadows (docs/spec.md §1: shadows cost ~5x on a CPU).
    cx, cy = w / 2, d / 2
    wb.add(
        "light",
        name="sun",
        directional=True,
        pos=[cx, cy, WALL_HEIGHT],
        dir=[0.3, 0.2, -1.0],
        diffuse=[0.45, 0.45, 0.42],
        specular=[0.05] * 3,
        castshadow=False,
    )
    lamps = ((w * 0.3, d * 0.3), (w * 0.7, d * 0.7))
    if layout.rooms:  # a house: over its first two rooms (each light costs every pixel)
        lamps = tuple(
            ((r[0] + r[2]) / 2, (r[1] + r[3]) / 2) for r in (x.rect for x in layout.rooms[:2])
        )
    for i, (lx, ly) in enumerate(lamps):
        if layout.inside(lx, ly):
            wb.add(
                "light",
                name=f"lamp_{i}",
                pos=[round(lx, 4), round(ly, 4), WALL_HEIGHT - 0.1],
                dir=[0, 0, -1],
                diffuse=[0.25, 0.25, 0.23],
                attenuation=[1, 0.1, 0.02],
                castshadow=False,
            )


def _mirrored(walls: Sequence[Wall]) -> list[Wall]:
    """Interior wall pieces seen from their other face: the skirting strip on that side."""
    t = WALL_THICKNESS
    out = []
    for (x0, y0), (x1, y1), (nx, ny) in walls:
        out.append(((x0 - nx * t, y0 - ny * t), (x1 - nx * t, y1 - ny * t), (-nx, -ny)))
    return out


def _floor_material(root: mjcf.RootElement, st: Style, texture: str, material: str) -> None:
    """The checker texture and material of a floor in style `st`."""
    root.asset.add(
        "texture",
        name=texture,
        type="2d",
        builtin="checker",
        width=64,
        height=64,
        rgb1=list(st.floor_rgb),
        rgb2=list(st.floor_rgb2),
    )
    root.asset.add(
        "material",
        name=material,
        texture=texture,
        texrepeat=[st.floor_tiles] * 2,
        texuniform=True,
        specular=0.1,
        shininess=0.1,
    )


def _room_floors(root: mjcf.RootElement, layout: Layout) -> None:
    """A house's floors: each room's cell in that room's own floor."""
    for i, room in enumerate(layout.rooms):
        _floor_material(root, room.style, f"floor_tex_{i}", f"floor_{i}")
        _box(
            root.worldbody,
            f"floor_{i}",
            room.rect,
            -0.05,
            0.0,
            material=f"floor_{i}",
            group=GROUP_STRUCTURE,
        )


def _cameras(root: mjcf.RootElement, layout: Layout) -> None:
    w, d = layout.size
    root.worldbody.add(
        "camera", name=EGO_CAMERA, pos=[w / 2, d / 2, EYE_HEIGHT], fovy=rules.FOV_Y_DEG
    )
    extent = max(w, d) + 0.6
    root.worldbody.add(
        "camera",
        name=MAP_CAMERA,
        projection="orthographic",
        fovy=round(extent, 3),
        pos=[round(w / 2, 4), round(d / 2, 4), 8.0],
        quat=[1, 0, 0, 0],
    )
    # The agent as the map sees it: a disc of the footprint radius plus a heading wedge.
    marker = root.worldbody.add("body", name=AGENT_BODY, mocap=True, pos=[w / 2, d / 2, 0.0])
    root.asset.add("material", name="agent", rgba=[0.1, 0.45, 0.95, 1.0])
    root.asset.add("material", name="agent_nose", rgba=[0.95, 0.2, 0.1, 1.0])
    marker.add(
        "geom",
        name="agent_disc",
        type="cylinder",
        size=[AGENT_RADIUS, 0.01],
        pos=[0, 0, 2.0],
        material="agent",
        group=GROUP_MARKER,
        contype=0,
        conaffinity=0,
    )
    marker.add(
        "geom",
        name="agent_nose",
        type="box",
        size=[0.1, 0.03, 0.012],
        pos=[0.12, 0, 2.0],
        material="agent_nose",
        group=GROUP_MARKER,
        contype=0,
        conaffinity=0,
    )


#: The offscreen buffer a composed scene's MJCF asks for; a simulator sets its own model's to the
#: render size and grows it for a larger image (a map).
OFFSCREEN_SIZE = 1024


def _settings(root: mjcf.RootElement) -> None:
    root.option.flag.contact = "disable"
    root.option.flag.gravity = "disable"
    q = root.visual.quality
    # No shadows, no MSAA, coarse tessellation: each costs up to several x on a CPU rasteriser
    # (docs/spec.md §1); two stacks per cylinder instead of six (docs/performance.md has the cost).
    q.shadowsize, q.offsamples, q.numslices, q.numstacks, q.numquads = 0, 0, 12, 2, 1
    g = root.visual.get_children("global")
    g.offwidth, g.offheight = OFFSCREEN_SIZE, OFFSCREEN_SIZE
    hl = root.visual.headlight
    hl.ambient, hl.diffuse, hl.specular = [0.35] * 3, [0.35] * 3, [0.05] * 3
    root.visual.map.znear = 0.01


def _compose(layout: Layout) -> mjcf.RootElement:
    """The MJCF of a planned layout: settings, structure, cameras and one attachment per
    placement."""
    root = mjcf.RootElement(model=layout.name)
    _settings(root)
    _structure(root, layout)
    _cameras(root, layout)
    for p in layout.placements:
        frame = root.worldbody.attach(_instance(p))
        frame.pos = list(p.pos)
        frame.quat = _yaw_quat(p.yaw)
    return root


def build_from_layout(layout: Layout, *, key: tuple[str, int | None] | None = None) -> Scene:
    """The scene of a planned layout (the seam used by tests and by ``build``); its MJCF is
    composed on first use of ``Scene.mjcf``."""
    objects = []
    for p in layout.placements:
        if p.category is not None:
            x0, y0, x1, y1 = p.footprint()
            objects.append(
                SceneObject(
                    name=p.name,
                    category=p.category,
                    position=p.pos,
                    aabb_min=(x0, y0, p.pos[2]),
                    aabb_max=(x1, y1, p.top()),
                )
            )
    return Scene(name=layout.name, kind=layout.kind, layout=layout, objects=tuple(objects), key=key)


#: Built scenes per recipe: planning a room (about 20 ms) happens once per process.
_SCENES: LRU[tuple[str, int | None], Scene] = LRU(512)


def build(name: str, *, attempt: int | None = None) -> Scene:
    """Build scene `name` (e.g. ``"kitchen_07"``); the same recipe gives the same (shared)
    ``Scene`` object in a process: treat it as read-only.

    Raises:
        ValueError: if the name is neither one of ``mjnav.catalog.scene_names()`` nor a
            procedural room's (``kitchen_p42``).
    """
    key = (name, attempt)
    if is_procedural(name):
        # A stream's rooms are met once: no process cache keeps them (scenes here, compiled
        # models, navmesh grids, the disk: all keyed by ``Scene.key``), or they would pile up.
        return build_from_layout(plan(name, attempt), key=None)
    return _SCENES.get_or_make(key, lambda: build_from_layout(plan(name, attempt), key=key))
