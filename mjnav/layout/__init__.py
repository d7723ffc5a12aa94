"""Scene layout: where walls, furniture and objects go, as pure numpy (no MuJoCo).

A layout is a deterministic function of the scene name and an attempt number. It plans with the
nominal footprints of ``mjnav.catalog.PREFABS``; the builder turns it into MJCF and the simulator
derives collisions and visibility from the compiled geometry, so this package only has to be a
good plan, not the ground truth.

Modules: ``types`` (what a layout is), ``planner`` (placing prefabs), ``rooms`` (the recipe of
each scene kind, and ``plan``), ``houses`` (multi-room houses from the room recipes),
``findability`` (the planner's visibility check).
"""

from __future__ import annotations

from mjnav.layout.findability import unfindable
from mjnav.layout.rooms import plan, problems
from mjnav.layout.types import (
    ROOM_SIZES,
    WALL_HEIGHT,
    WALL_THICKNESS,
    Layout,
    Placement,
    Rect,
    Room,
    Style,
    targets_present,
)

__all__ = [
    "ROOM_SIZES",
    "WALL_HEIGHT",
    "WALL_THICKNESS",
    "Layout",
    "Placement",
    "Rect",
    "Room",
    "Style",
    "plan",
    "problems",
    "targets_present",
    "unfindable",
]
