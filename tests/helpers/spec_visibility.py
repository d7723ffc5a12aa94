"""The spec's own visibility oracle (docs/spec.md §4), written from the spec and not from
``mjnav``'s code: instances are the compiled model's root bodies named ``{Category}_{n}``, their
points their geoms' centres, the camera frame rebuilt from yaw and pitch with numpy, a 90 degree
square field of view, the range as the horizontal distance from the agent's axis, and occlusion by
``mujoco.mj_ray`` from the eye (tests/mjnav/test_visibility.py, test_observations.py)."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
from spec_geometry import SceneGeometry

from mjnav import CATEGORIES

#: docs/spec.md §3-§4, stated here, not read from mjnav.rules.
EYE = 1.5
RANGE = 1.5
RADIUS = 0.2


def compiled_model(env) -> mujoco.MjModel:
    """The one internal this file reads: the env's compiled MuJoCo model."""
    return env.unwrapped.world.sim.model


class Oracle(SceneGeometry):
    """Independent geometry of one compiled scene: instances, obstacles, rays, frustum."""

    def __init__(self, model: mujoco.MjModel):
        super().__init__(model)  # boxes and the floor probe: tests/helpers/spec_geometry.py
        m = self.m
        self.instances: list[tuple[str, int, np.ndarray]] = []  # (category, root body, geom ids)
        pat = re.compile(r"^([A-Za-z]+)_(\d+)/?$")
        for body in range(1, m.nbody):
            if m.body_parentid[body] != 0:
                continue
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body) or ""
            hit = pat.match(name)
            if hit and hit.group(1) in CATEGORIES:
                geoms = np.flatnonzero(m.body_rootid[m.geom_bodyid] == body)
                self.instances.append((hit.group(1), body, geoms))
        self.geom_root = m.body_rootid[m.geom_bodyid]

    def points(self, inst: int) -> np.ndarray:
        return self.d.geom_xpos[self.instances[inst][2]]

    def clearance(self, x: float, y: float, boxes: np.ndarray | None = None) -> float:
        return self.box_clearance(x, y, self.wide if boxes is None else boxes)

    def ray_hits(self, eye: np.ndarray, point: np.ndarray, inst: int) -> bool:
        vec = point - eye
        dist = float(np.linalg.norm(vec))
        geomid = np.zeros(1, dtype=np.int32)
        mujoco.mj_ray(self.m, self.d, eye, vec / dist, None, 1, self.agent_body, geomid)
        return bool(geomid[0] >= 0 and self.geom_root[geomid[0]] == self.instances[inst][1])

    def point_status(
        self, pose, point: np.ndarray, inst: int, tan: float = 1.0
    ) -> dict[str, bool | None]:
        """Per rule: True (clearly passes), False (clearly fails), None (too close to call)."""
        x, y, yaw, pitch = pose
        eye = np.array([x, y, EYE])
        yw, pt = math.radians(yaw), math.radians(pitch)
        fwd = np.array([math.cos(pt) * math.cos(yw), math.cos(pt) * math.sin(yw), -math.sin(pt)])
        right = np.array([math.sin(yw), -math.cos(yw), 0.0])
        up = np.cross(right, fwd)
        v = point - eye
        horiz = math.hypot(v[0], v[1])
        rng = True if horiz <= RANGE - 0.03 else False if horiz >= RANGE + 0.03 else None
        z = v @ fwd
        spread = max(abs(v @ right), abs(v @ up))  # tan(45 deg) = 1: vertical FOV 90, square
        fov = (
            True
            if spread <= 0.95 * tan * z and z > 0
            else False
            if spread >= 1.05 * tan * z
            else None
        )
        occ = self.ray_hits(eye, point, inst)
        return {"range": rng, "fov": fov, "ray": occ}

    def instance_verdict(
        self, pose, inst: int, drop: str | None = None, tan: float = 1.0
    ) -> bool | None:
        """Visible (True), not visible (False) or undecided (None), optionally ignoring a rule."""
        decided_false = True
        for p in self.points(inst):
            st = self.point_status(pose, p, inst, tan)
            if drop is not None:
                st[drop] = True
            vals = (st["range"], st["fov"], st["ray"])
            if all(v is True for v in vals):
                return True
            if not any(v is False for v in vals):
                decided_false = False
        return False if decided_false else None

    def category_verdict(
        self, pose, category: str, drop: str | None = None, tan: float = 1.0
    ) -> bool | None:
        out: bool | None = False
        for i, (cat, _, _) in enumerate(self.instances):
            if cat != category:
                continue
            v = self.instance_verdict(pose, i, drop, tan)
            if v is True:
                return True
            if v is None:
                out = None
        return out
