"""Independent geometry of a compiled scene for the spec tests: obstacle boxes from the model's
own geoms and a floor probe by ``mujoco.mj_ray``, written here, never with ``mjnav``'s
functions (tests/mjnav/test_motion.py, tests/mjnav/test_visibility.py)."""

from __future__ import annotations

import mujoco
import numpy as np


class SceneGeometry:
    """World boxes of a compiled scene's geoms (the agent's marker left out).

    ``wide``: anything between the floor and 2 m (a superset of what can block the agent);
    ``narrow``: what certainly blocks it (standing from below 1 m to above 0.1 m). Both as
    (N, 4) [x0, y0, x1, y1].
    """

    def __init__(self, model: mujoco.MjModel):
        self.m = model
        self.d = mujoco.MjData(model)
        mujoco.mj_kinematics(model, self.d)
        self.agent_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "agent")
        xmat = self.d.geom_xmat.reshape(-1, 3, 3)
        centre = self.d.geom_xpos + np.einsum("nij,nj->ni", xmat, model.geom_aabb[:, :3])
        half = np.einsum("nij,nj->ni", np.abs(xmat), model.geom_aabb[:, 3:])
        lo, hi = centre - half, centre + half
        not_agent = model.geom_bodyid != self.agent_body
        wide = not_agent & (hi[:, 2] > 0.02) & (lo[:, 2] < 2.0)
        narrow = not_agent & (hi[:, 2] > 0.1) & (lo[:, 2] < 1.0)
        self.wide = np.stack([lo[wide, 0], lo[wide, 1], hi[wide, 0], hi[wide, 1]], 1)
        self.narrow = np.stack([lo[narrow, 0], lo[narrow, 1], hi[narrow, 0], hi[narrow, 1]], 1)

    @staticmethod
    def box_clearance(x: float, y: float, boxes: np.ndarray) -> float:
        """Distance from (x, y) to the nearest box (0 inside one)."""
        dx = np.maximum(np.maximum(boxes[:, 0] - x, 0.0), x - boxes[:, 2])
        dy = np.maximum(np.maximum(boxes[:, 1] - y, 0.0), y - boxes[:, 3])
        return float(np.hypot(dx, dy).min())

    def on_floor(self, x: float, y: float) -> bool:
        """Inside the room: a ray straight down from 1 m meets the floor (and nothing else)."""
        geomid = np.zeros(1, dtype=np.int32)
        dist = mujoco.mj_ray(
            self.m,
            self.d,
            np.array([x, y, 1.0]),
            np.array([0.0, 0.0, -1.0]),
            None,
            1,
            self.agent_body,
            geomid,
        )
        return 0.99 <= dist <= 1.0 + 1e-9
