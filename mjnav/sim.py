"""The simulator: one compiled scene, its egocentric camera, collisions and ray-cast visibility.

The scene is static (nothing is ever stepped): after one ``mj_kinematics`` every geom has its world
pose, so collisions are 2D disc-versus-box tests against the geoms' world bounding boxes, and
visibility is one batch of ``mj_multiRay`` calls from the camera. The camera pose is written into
``data.cam_xpos``/``cam_xmat`` directly, which is all the renderer reads.
"""

from __future__ import annotations

import atexit
import math
import weakref
from collections.abc import Sequence

import mujoco
import numpy as np

from mjnav._dm import engine, wrapper
from mjnav._gl import (
    RenderingUnavailableError,  # noqa: F401 - raised by render(); importable from here
    compiled_physics,
    make_current,
    new_camera,
    really_current,
    segid_table,
)
from mjnav.catalog import CATEGORY_INDEX
from mjnav.geometry import (
    Arc,
    Doorways,
    boxes_meet,
    camera_frame,
    camera_xmat,
    discs_in_arcs,
    lattice_points,
    segment_box_distance,
    spheres_in_view,
    spheres_screen_rect,
    view_arc,
)
from mjnav.layout import WALL_HEIGHT
from mjnav.rules import (
    AGENT_HEIGHT,
    AGENT_RADIUS,
    EYE_HEIGHT,
    STEP,
    VISIBILITY_DISTANCE,
    Pose,
)
from mjnav.scenes import (
    AGENT_BODY,
    EGO_CAMERA,
    GROUP_CEILING,
    GROUP_MARKER,
    GROUP_OBJECTS,
    GROUP_STRUCTURE,
    MAP_CAMERA,
    Scene,
)


def near_plane_limit(fov_tan: float) -> float:
    """Metres: the farthest a house's egocentric near clipping plane may lie, for a square view
    whose half field of view has tangent `fov_tan` (0.115 m at 90 degrees).

    At a pose the agent can take, nothing drawn comes nearer the eye than AGENT_RADIUS
    sideways (walls and furniture below AGENT_HEIGHT are obstacles), AGENT_HEIGHT - EYE_HEIGHT
    upward (what hangs above the body) or WALL_HEIGHT - EYE_HEIGHT (the ceiling); a point at
    distance r lies at least r / sqrt(1 + 2 fov_tan^2) along the view axis (at the image's
    corners), so nothing drawn is clipped. Floored to the millimetre. Rooms keep MuJoCo's
    0.01 x extent (0.10 to 0.18 m), which every shipped room result was measured with:
    docs/spec.md §1 says what that costs them.
    """
    nearest = min(AGENT_RADIUS, AGENT_HEIGHT - EYE_HEIGHT, WALL_HEIGHT - EYE_HEIGHT)
    return math.floor(1e3 * nearest / math.sqrt(1.0 + 2.0 * fov_tan * fov_tan)) / 1e3


#: A geom group no camera draws: frustum culling parks the geoms out of view there.
GROUP_CULLED = 5
#: The geom groups the egocentric camera draws.
_EGO_GROUPS = (GROUP_OBJECTS, GROUP_STRUCTURE, GROUP_CEILING)
#: Metres each ray-blocking box is shrunk by on every side (``ray_blocking_boxes``), so that a
#: segment counted as crossing one truly passes through its geom, float edges aside.
_BLOCK_SHRINK = 1e-3
#: Metres by which a house's room cells grow when geoms are assigned to rooms: the outer walls
#: lie just outside the cells, touching them.
_ROOM_PAD = 1e-3

#: Every simulator not yet closed: closed at interpreter exit, before the modules and
#: dm_control's GL contexts are torn down (a script that never calls ``env.close()`` would
#: otherwise see ``Exception ignored in Simulator.__del__`` once per compiled scene).
_LIVE: weakref.WeakSet[Simulator] = weakref.WeakSet()


@atexit.register
def _close_live_simulators() -> None:
    # Registered after dm_control's own exit hooks (imported above), so it runs before them.
    for sim in list(_LIVE):
        try:  # noqa: SIM105 - best effort at exit, and no module global (see __del__)
            sim.close()
        except Exception:
            pass


class _TargetRegion:
    """The readback buffers of a target-only segmentation pass over one pixel rectangle.

    Args:
        rect: (left, bottom, width, height) in GL order (``spheres_screen_rect``).
        own_depth: read the colour pass's depth over the rectangle too (when the full depth
            image is not being read anyway).
    """

    __slots__ = ("depth", "rect", "seg", "target_depth")

    def __init__(self, rect: tuple[int, int, int, int], *, own_depth: bool) -> None:
        self.rect = rect
        _, _, w, h = rect
        self.seg = np.empty((h, w, 3), dtype=np.uint8)
        self.target_depth = np.empty((h, w), dtype=np.float32)
        self.depth = np.empty((h, w), dtype=np.float32) if own_depth else None


def _decode_segments(table: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Instance ids (int32, GL row order) of a segmentation readback through its segid table."""
    if len(table) <= 256:  # every colour fits the red channel: no 24-bit decode
        return table[seg[..., 0]]
    seg = seg.astype(np.int32)
    return table[seg[..., 0] | (seg[..., 1] << 8) | (seg[..., 2] << 16)]


class Simulator:
    """A compiled scene with an egocentric camera.

    Args:
        scene: The scene from ``mjnav.scenes.build``.
        size: Side of the square egocentric image in pixels.
    """

    def __init__(self, scene: Scene, *, size: int = 224):
        self.scene = scene
        self.size = size
        self.physics = compiled_physics(scene)
        self.model, self.data = self.physics.model.ptr, self.physics.data.ptr
        # The offscreen buffer holds the ego image (GL contexts are made later); a larger image
        # (a top-down map) grows it when first asked for (``_camera``). A buffer of the scene's
        # own 1024 x 1024 would cost every kept scene about 8 MB more at 224 px.
        vis = self.model.vis.global_
        vis.offwidth = vis.offheight = size
        mujoco.mj_kinematics(self.model, self.data)
        m = self.model
        self._ego_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, EGO_CAMERA)
        #: tan of half the ego camera's field of view, as compiled (square image: both axes);
        #: rounded so that 90 degrees gives exactly 1.
        self.fov_tan = round(math.tan(math.radians(float(m.cam_fovy[self._ego_id])) / 2), 12)
        # MuJoCo puts the near clipping plane at znear x the model's extent, which grows with
        # the scene (0.23 to 0.30 m in houses): a wall nearer than that along the view axis is
        # clipped, and the rooms behind it show through. A house's is capped.
        vmap, extent, limit = m.vis.map, float(m.stat.extent), near_plane_limit(self.fov_tan)
        if scene.layout.rooms and vmap.znear * extent > limit:
            vmap.znear = limit / extent
        self._map_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, MAP_CAMERA)
        self._agent_mocap = int(
            m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, AGENT_BODY)]
        )
        self._index_instances()
        self._index_obstacles()
        self._index_rooms()
        #: Geoms of target instances: all that the target-only segmentation pass draws.
        self._target_geom = self.geom_instance >= 0
        self._targets: mujoco.MjvScene | None = None
        self._cameras: dict[tuple[str, int], engine.Camera] = {}
        # Readback buffers of the ego camera (GL writes them in place, bottom row first).
        self._rgb_buffer = np.empty((size, size, 3), dtype=np.uint8)
        self._seg_buffer = np.empty((size, size, 3), dtype=np.uint8)
        self._depth_buffer = np.empty((size, size), dtype=np.float32)
        # Static geom data for frustum culling: groups, world centres, bounding radii.
        self._geom_groups = self.model.geom_group.copy()
        self._geom_centre = self.data.geom_xpos.copy()
        self._geom_radius = self.model.geom_rbound.copy()
        self._ego_drawn = np.isin(self._geom_groups, _EGO_GROUPS)
        self._ego_option = self._scene_option(_EGO_GROUPS)
        self._map_option = self._scene_option((GROUP_OBJECTS, GROUP_STRUCTURE, GROUP_MARKER))
        self._ray_groups = np.zeros(6, dtype=np.uint8)
        self._ray_groups[[GROUP_OBJECTS, GROUP_STRUCTURE]] = 1
        self.pose = Pose(0.0, 0.0, 0.0, 0.0)
        _LIVE.add(self)

    # ------------------------------------------------------------------------- indexing

    def _index_instances(self) -> None:
        """Map every geom to its target instance (or -1), and each instance to its category."""
        m = self.model
        targets = {o.name: o for o in self.scene.objects}
        self.instance_names: list[str] = []
        self.instance_category: list[int] = []
        by_root: dict[int, int] = {}
        for body in range(1, m.nbody):
            if m.body_parentid[body] != 0:
                continue
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body) or ""
            inst = name.rstrip("/")
            if inst in targets:
                by_root[body] = len(self.instance_names)
                self.instance_names.append(inst)
                self.instance_category.append(CATEGORY_INDEX[targets[inst].category])
        roots = m.body_rootid[m.geom_bodyid]
        self.geom_instance = np.array([by_root.get(int(r), -1) for r in roots], dtype=np.int32)
        # Visibility probe points: the centre of every geom of the instance.
        xpos = self.data.geom_xpos
        self.instance_points = [
            xpos[self.geom_instance == i].copy() for i in range(len(self.instance_names))
        ]
        self._blocking: tuple[np.ndarray, np.ndarray] | None = None
        # The instances of each category, for the visibility queries that name one (a house has
        # ~200 instances, and A* asks a query per state).
        self._instances_of: dict[int, list[int]] = {}
        for i, cat in enumerate(self.instance_category):
            self._instances_of.setdefault(cat, []).append(i)

    def _index_obstacles(self) -> None:
        """World bounding boxes of everything that stands in the agent's way."""
        m, d = self.model, self.data
        centre_local, half_local = m.geom_aabb[:, :3], m.geom_aabb[:, 3:]
        xmat = d.geom_xmat.reshape(-1, 3, 3)
        centre = d.geom_xpos + np.einsum("nij,nj->ni", xmat, centre_local)
        half = np.einsum("nij,nj->ni", np.abs(xmat), half_local)
        lo, hi = centre - half, centre + half
        self.geom_aabb_world = np.concatenate([lo, hi], axis=1)
        groups = m.geom_group
        keep = (
            ((groups == GROUP_OBJECTS) | (groups == GROUP_STRUCTURE))
            & (lo[:, 2] < AGENT_HEIGHT)
            & (hi[:, 2] > 0.01)
        )
        self.obstacles = np.ascontiguousarray(
            np.stack([lo[keep, 0], lo[keep, 1], hi[keep, 0], hi[keep, 1]], 1)
        )

    def _index_rooms(self) -> None:
        """A house's rooms and doorways, and the rooms that each geom's floor box meets: the
        culling of ``_in_view``. A room, or a model with shadows or reflections (which would
        show what no straight line of sight reaches), leaves ``doorways`` None."""
        layout, m = self.scene.layout, self.model
        self.doorways: Doorways | None = None
        self._geom_rooms: np.ndarray | None = None
        if not layout.rooms or (m.mat_reflectance > 0).any() or m.light_castshadow.any():
            return
        self.doorways = Doorways(
            np.array([room.rect for room in layout.rooms]), np.array(layout.doorways)
        )
        box = self.geom_aabb_world[:, [0, 1, 3, 4]]  # each geom's floor box, and the disc round it
        self._geom_disc = np.stack([box[:, 0] + box[:, 2], box[:, 1] + box[:, 3]], axis=1) / 2
        self._geom_disc_radius = np.hypot(box[:, 2] - box[:, 0], box[:, 3] - box[:, 1]) / 2
        meets = boxes_meet(box, self.doorways.rooms, pad=_ROOM_PAD)
        # A geom in no room's cell, or without a bound (a plane), is drawn whatever the rooms.
        meets[~meets.any(axis=1) | (m.geom_rbound <= 0)] = True
        self._geom_rooms = meets

    # ------------------------------------------------------------------------- geometry queries

    def is_free(self, x: float, y: float) -> bool:
        """Whether the agent's disc fits at (x, y) inside the room without overlapping anything
        (tangent is free: docs/spec.md §3)."""
        return self.scene.layout.inside(x, y) and self.path_free(x, y, x, y)

    def path_free(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """Whether the disc can slide in a straight line from (x0, y0) to (x1, y1): no box comes
        closer than the radius to the segment (exactly the radius is free, docs/spec.md §3)."""
        r = AGENT_RADIUS
        b = self.obstacles
        # Only boxes within reach of the segment's bounding box can touch the disc.
        near = (
            (b[:, 0] < max(x0, x1) + r)
            & (b[:, 2] > min(x0, x1) - r)
            & (b[:, 1] < max(y0, y1) + r)
            & (b[:, 3] > min(y0, y1) - r)
        )
        if not near.any():
            return True
        d = segment_box_distance(np.array([x0, y0]), np.array([x1, y1]), b[near])
        return bool(d.min() >= r)

    def grid_points(self) -> np.ndarray:
        """All lattice points strictly inside the room's bounding box, as (N, 2)."""
        return lattice_points(*self.scene.layout.size, STEP)

    # ------------------------------------------------------------------------- visibility

    def eye(self, x: float, y: float) -> np.ndarray:
        return np.array([x, y, EYE_HEIGHT])

    def visible_instances(
        self,
        pose: Pose,
        *,
        category: int | None = None,
        in_frustum: bool = True,
    ) -> list[int]:
        """Instances visible from `pose` (docs/spec.md §4).

        An instance is visible when one of its probe points is inside the camera frustum (skipped
        when ``in_frustum`` is False), within ``VISIBILITY_DISTANCE`` horizontally of the agent's
        axis, and the ray from the camera towards that point hits the instance first.
        """
        eye = self.eye(pose.x, pose.y)
        fwd, right, up = camera_frame(pose.yaw_deg, pose.pitch_deg)
        found = []
        pool = range(len(self.instance_points)) if category is None else self.instances_of(category)
        for inst in pool:
            v = self.instance_points[inst] - eye
            mask = np.hypot(v[:, 0], v[:, 1]) <= VISIBILITY_DISTANCE
            if in_frustum:
                z = v @ fwd
                t = self.fov_tan
                mask &= (z > 1e-6) & (np.abs(v @ right) <= t * z) & (np.abs(v @ up) <= t * z)
            if mask.any() and self._rays_hit(eye, v[mask], inst):
                found.append(inst)
        return found

    def instances_of(self, category: int) -> Sequence[int]:
        """The target instances of `category`, in instance order (empty if it has none)."""
        return self._instances_of.get(category, ())

    def ray_blocking_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """The axis-aligned box geoms that stop the visibility rays, each shrunk by
        ``_BLOCK_SHRINK`` on every side (computed once per simulator).

        Box geoms in the rays' groups, opaque (alpha > 0, their material's too) and axis-aligned
        in the world, so that their world bounding box is the geom itself: a segment through the
        inside of one (shrunk, against float edges) meets that geom. Returns boxes (N, 6) as
        (x0, y0, z0, x1, y1, z1) and the target instance of each (-1 for none). ``NavMesh``
        bounds the visibility rule with them (``NavMesh.fields``).
        """
        if self._blocking is None:
            m = self.model
            rgba_alpha = np.where(
                m.geom_matid >= 0, m.mat_rgba[np.maximum(m.geom_matid, 0), 3], m.geom_rgba[:, 3]
            )
            xmat = np.abs(self.data.geom_xmat.reshape(-1, 3, 3))
            aligned = (np.abs(xmat - np.round(xmat)) < 1e-9).all(axis=(1, 2))
            keep = (
                (m.geom_type == mujoco.mjtGeom.mjGEOM_BOX)
                & (self._ray_groups[m.geom_group] == 1)
                & (rgba_alpha > 0)
                & (m.geom_rgba[:, 3] > 0)
                & aligned
            )
            boxes = self.geom_aabb_world[keep].copy()
            boxes[:, :3] += _BLOCK_SHRINK
            boxes[:, 3:] -= _BLOCK_SHRINK
            ok = (boxes[:, 3:] > boxes[:, :3]).all(axis=1)
            self._blocking = (boxes[ok], self.geom_instance[keep][ok].copy())
        return self._blocking

    def _rays_hit(self, eye: np.ndarray, vecs: np.ndarray, inst: int) -> bool:
        n = len(vecs)
        dirs = vecs / np.linalg.norm(vecs, axis=1, keepdims=True)
        geomid = np.full(n, -1, dtype=np.int32)
        dist = np.zeros(n)
        mujoco.mj_multiRay(
            self.model,
            self.data,
            eye,
            dirs.ravel(),
            self._ray_groups,
            1,
            -1,
            geomid,
            dist,
            None,
            n,
            100.0,
        )
        hit = geomid[geomid >= 0]
        return bool((self.geom_instance[hit] == inst).any())

    # ------------------------------------------------------------------------- rendering

    def _scene_option(self, groups: tuple[int, ...]) -> wrapper.MjvOption:
        opt = wrapper.MjvOption()
        opt.geomgroup[:] = 0
        for g in groups:
            opt.geomgroup[g] = 1
        return opt

    def _camera(self, which: str, size: int) -> engine.Camera:
        key = (which, size)
        cam = self._cameras.get(key)
        if cam is None:
            vis = self.model.vis.global_
            if size > min(vis.offwidth, vis.offheight):
                vis.offwidth = vis.offheight = max(vis.offwidth, vis.offheight, size)
                if self.physics._contexts is not None:  # the buffer exists: grow it
                    with self.physics.contexts.gl.make_current() as gl:
                        gl.call(self._resize_offscreen)
            cam_id = self._ego_id if which == "ego" else self._map_id
            cam = self._cameras[key] = new_camera(self.physics, size, cam_id)
        return cam

    def _resize_offscreen(self) -> None:
        """On the GL thread: this scene's offscreen buffer to the model's offwidth x offheight."""
        ctx = self.physics.contexts
        make_current(ctx.gl)
        vis = self.model.vis.global_
        mujoco.mjr_resizeOffscreen(vis.offwidth, vis.offheight, ctx.mujoco.ptr)

    def set_pose(self, pose: Pose) -> None:
        """Put the egocentric camera at the agent's eye with the pose's heading and horizon."""
        self.data.cam_xpos[self._ego_id] = self.eye(pose.x, pose.y)
        self.data.cam_xmat[self._ego_id] = camera_xmat(pose.yaw_deg, pose.pitch_deg)
        self.pose = pose

    def render(
        self, *, rgb: bool = True, depth: bool = False, segmentation: bool = False
    ) -> dict[str, np.ndarray]:
        """Egocentric frames at the current pose: any of rgb (H, W, 3) uint8, depth (H, W)
        float32 metres, and ``instance`` (H, W) int32 target-instance ids (-1 elsewhere).

        At most two GL passes per call: rgb and depth come from the same colour pass
        (dm_control's ``Camera.render`` would draw once per image). The instance map needs a
        segmentation pass. Beside a colour pass, that pass draws only the target geoms in view
        (a second, small scene: a second scene update), is read back only over the rectangle
        that their bounding spheres cover, and a target pixel counts where it is no farther
        than the colour pass's depth there: the map a segmentation pass of the whole scene
        gives (tested frame by frame), at a fraction of its cost (docs/performance.md,
        "Detections without a second full pass"). With no colour pass, it is one segmentation
        pass of the whole scene.
        """
        size = self.size
        cam = self._camera("ego", size)
        # Frustum culling: geoms whose bounding sphere lies wholly outside the view are moved to
        # a group the ego camera does not draw, for the scene update only (rays and collisions
        # read the groups too, and never run meanwhile). llvmpipe pays for every vertex, seen
        # or not; a 90 deg view sees a third or so of a room. No visible pixel changes.
        drawn = self._in_view() & self._ego_drawn
        colour = rgb or depth
        targets_only = segmentation and colour
        groups = self.model.geom_group
        try:
            groups[~drawn] = GROUP_CULLED
            cam.update(scene_option=self._ego_option)
            if targets_only:
                # Transparent geoms write no depth in the colour pass (MuJoCo), so a transparent
                # non-target could not hide a target here as it does in a full segmentation
                # pass; the scenes' only one (the CoffeeMachine's glass) is part of a target.
                drawn = drawn & self._target_geom
                groups[~drawn] = GROUP_CULLED
                mujoco.mjv_updateScene(
                    self.model,
                    self.data,
                    self._ego_option.ptr,
                    cam._perturb.ptr,
                    cam._render_camera.ptr,
                    mujoco.mjtCatBit.mjCAT_ALL,
                    self._target_scene(),
                )
        finally:
            groups[:] = self._geom_groups
        region: _TargetRegion | None = None
        if targets_only and self._targets.ngeom:
            ids = np.flatnonzero(drawn)
            rect = spheres_screen_rect(
                self._geom_centre[ids],
                self._geom_radius[ids],
                self.data.cam_xpos[self._ego_id],
                self.data.cam_xmat[self._ego_id].reshape(3, 3),
                self.fov_tan,
                size,
            )
            if rect is not None:
                region = _TargetRegion(rect, own_depth=not depth)
        ctx = self.physics.contexts
        with ctx.gl.make_current() as gl:
            gl.call(self._draw, cam, colour, depth, segmentation and not targets_only, region)
        out: dict[str, np.ndarray] = {}
        if rgb:
            out["rgb"] = self._rgb_buffer[::-1].copy()  # GL's first row is the image's bottom
        if depth:
            extent = self.model.stat.extent
            near = self.model.vis.map.znear * extent
            far = self.model.vis.map.zfar * extent
            # dm_control's conversion from the [0, 1] depth buffer to metres, in float32.
            out["depth"] = (near / (1 - self._depth_buffer[::-1] * (1 - near / far))).astype(
                np.float32
            )
        if not segmentation:
            return out
        if not targets_only:
            table = segid_table(cam.scene.ptr, np.flatnonzero(drawn), self.geom_instance)
            out["instance"] = np.ascontiguousarray(_decode_segments(table, self._seg_buffer)[::-1])
            return out
        instance = np.full((size, size), -1, dtype=np.int32)
        if region is not None:
            c0, r0, w, h = region.rect
            table = segid_table(self._targets, np.flatnonzero(drawn), self.geom_instance)
            found = _decode_segments(table, region.seg)
            # Occlusion: the target pass drew the targets alone, so whatever the colour pass
            # drew nearer hides them; the same triangles give the same depth in both passes.
            scene_depth = region.depth
            if scene_depth is None:  # the full depth image was read: its part over the rect
                scene_depth = self._depth_buffer[r0 : r0 + h, c0 : c0 + w]
            found[region.target_depth > scene_depth] = -1
            instance[size - r0 - h : size - r0, c0 : c0 + w] = found[::-1]
        out["instance"] = instance
        return out

    def _target_scene(self) -> mujoco.MjvScene:
        """The small ``mjvScene`` of the target-only segmentation pass (made on first use)."""
        if self._targets is None:
            self._targets = mujoco.MjvScene(self.model, maxgeom=int(self._target_geom.sum()) + 8)
            for f in (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR):
                self._targets.flags[f] = 1
        return self._targets

    def _in_view(self) -> np.ndarray:
        """Geoms that the ego camera may see, as posed in ``data`` (what GL draws): those whose
        bounding sphere meets the view (a square image with the camera's vertical field of
        view) and, in a house, that a line of sight through the doorways can reach
        (``_through_doorways``). Conservative at every pose the agent can take (nothing within
        AGENT_RADIUS of the eye): every pixel stays as it was (tested).

        ``geom_rbound`` bounds a geom around ``geom_xpos`` for every geom type the scenes use;
        it is 0 for planes (infinite), which are therefore never culled.
        """
        cam = self._ego_id
        xmat = self.data.cam_xmat[cam].reshape(3, 3)
        eye = self.data.cam_xpos[cam]
        seen = spheres_in_view(self._geom_centre, self._geom_radius, eye, xmat, self.fov_tan)
        if self.doorways is not None:
            seen = self._through_doorways(seen, eye, view_arc(xmat, self.fov_tan))
        return seen

    def _through_doorways(self, seen: np.ndarray, eye: np.ndarray, view: Arc) -> np.ndarray:
        """`seen` less the geoms of a house that no line of sight in `view` reaches: a geom in
        the eye's room stays; one in another room stays if the arc of headings of the disc round
        its floor box meets an arc along which the eye sees into that room
        (``Doorways.sight_arcs``)."""
        sight = self.doorways.sight_arcs(eye, view)
        if sight is None:
            return seen
        own, arcs = sight
        rooms = self._geom_rooms
        keep = rooms[:, own].any(axis=1)
        into = [(k, arc) for k, room_arcs in enumerate(arcs) if k not in own for arc in room_arcs]
        if into:
            ids = np.flatnonzero(seen & ~keep)
            sighted = rooms[ids][:, [k for k, _ in into]] & discs_in_arcs(
                eye,
                self._geom_disc[ids],
                self._geom_disc_radius[ids],
                np.array([arc for _, arc in into]),
            )
            keep[ids[sighted.any(axis=1)]] = True
        return seen & keep

    def _draw(
        self,
        cam: engine.Camera,
        colour: bool,
        depth: bool,
        segmentation: bool,
        region: _TargetRegion | None,
    ) -> None:
        """The GL passes of ``render`` (runs on dm_control's GL thread): the colour pass, then
        either a segmentation pass of the whole scene or the target-only pass over `region`."""
        size = self.size
        rect, scn = mujoco.MjrRect(0, 0, size, size), cam.scene.ptr
        con = self.physics.contexts.mujoco.ptr
        self._bind()
        if colour:
            mujoco.mjr_render(rect, scn, con)
            depth_buffer = self._depth_buffer if depth else None
            mujoco.mjr_readPixels(self._rgb_buffer, depth_buffer, rect, con)
        if region is not None:
            sub = mujoco.MjrRect(*region.rect)
            if region.depth is not None:  # the colour pass's depth, where the targets can be
                mujoco.mjr_readPixels(None, region.depth, sub, con)
            mujoco.mjr_render(rect, self._targets, con)
            mujoco.mjr_readPixels(region.seg, region.target_depth, sub, con)
        if not segmentation:
            return
        flags = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)
        before = [scn.flags[f] for f in flags]
        for f in flags:
            scn.flags[f] = 1
        try:
            mujoco.mjr_render(rect, scn, con)
            mujoco.mjr_readPixels(self._seg_buffer, None, rect, con)
        finally:
            for f, v in zip(flags, before, strict=True):
                scn.flags[f] = v

    def render_map(self, pose: Pose | None = None, size: int = 512) -> np.ndarray:
        """Top-down orthographic view of the room with the agent marker at `pose`."""
        pose = pose or self.pose
        self.data.mocap_pos[self._agent_mocap] = [pose.x, pose.y, 0.0]
        half = math.radians(pose.yaw_deg) / 2
        self.data.mocap_quat[self._agent_mocap] = [math.cos(half), 0.0, 0.0, math.sin(half)]
        mujoco.mj_kinematics(self.model, self.data)
        self.set_pose(self.pose)  # mj_kinematics recomputed the ego camera from the model
        cam = self._camera("map", size)
        self.bind_framebuffer()
        return cam.render(scene_option=self._map_option).copy()

    def bind_framebuffer(self) -> None:
        """Make this scene's offscreen framebuffer the shared GL context's target, so that a
        dm_control ``Camera.render`` of this scene draws here (``render`` does it itself)."""
        with self.physics.contexts.gl.make_current() as gl:
            gl.call(self._bind)

    def _bind(self) -> None:
        """On the GL thread: make the shared context current for real and bind this scene's
        offscreen framebuffer (every scene's MjrContext has its own on the one shared context,
        whichever scene drew last)."""
        ctx = self.physics.contexts
        make_current(ctx.gl)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, ctx.mujoco.ptr)

    def map_pixel(self, x: float, y: float, size: int = 512) -> tuple[float, float]:
        """Pixel (column, row) of a floor point in ``render_map(size=size)``."""
        cam = self.model.cam_fovy[self._map_id]
        cx, cy = self.model.cam_pos[self._map_id][:2]
        scale = size / cam
        return ((x - cx) * scale + size / 2, size / 2 - (y - cy) * scale)

    def close(self) -> None:
        """Free the cameras and GL contexts (in order: no EGL tracebacks at exit)."""
        for cam in self._cameras.values():
            cam._scene.free()
        self._cameras.clear()
        self._targets = None
        if self.physics is not None:
            contexts = self.physics._contexts
            if contexts is not None:
                # Free this scene's MjrContext only (on the shared context, whatever another GL
                # user made current); the shared GL context stays for the other scenes.
                if not contexts.gl.terminated:
                    really_current(contexts.gl)
                contexts.mujoco.free()
                self.physics._contexts = None
            self.physics.free()
            self.physics = None

    def __del__(self):
        # No module globals here (``contextlib`` may already be None when a leftover
        # simulator is collected during interpreter shutdown).
        try:  # noqa: SIM105
            self.close()
        except Exception:
            pass
