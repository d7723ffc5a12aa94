"""Per-step logging of mjnav episodes: ego frames, pose, path, action, reward and room, per episode.

Entity layout (all under the ``episode`` and ``step`` timelines; ``step`` counts observations
across the whole recording, so one episode of N actions spans N + 1 ticks, the first being the
reset observation):

* ``world/room/{floor,walls,furniture,objects,instances,targets}`` - the room as boxes, logged at
  each episode's first tick; ``targets`` are the episode's target instances, labelled.
* ``world/agent`` - the agent's floor pose (Transform3D); ``world/agent/camera`` - the eye
  (Transform3D + a static Pinhole with the compiled camera's field of view), with ``rgb``,
  ``depth``, ``segmentation`` (class id = category + 1, 0 = none) and ``detections`` (Boxes2D)
  below it.
* ``world/trajectory`` - the path so far (LineStrips3D).
* ``map/image`` (top-down render, per episode), ``map/path``, ``map/agent``, ``map/heading``.
* ``metrics/{reward,return,success,last_action_success,distance_to_success,action}`` (Scalars),
  ``episodes/{success,spl,length}`` at each episode's last tick.
* ``log/actions`` (TextLog per step), ``episode/info`` (TextDocument: scene, target, outcome).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import rerun as rr

from mjnav.catalog import CATEGORIES
from mjnav.geometry import camera_frame
from mjnav.metrics import spl as spl_of
from mjnav.rules import EYE_HEIGHT, Action
from viz.rrd import RrdWriter
from viz.scene import annotation_context, encode_image, render_map, room_geometry, world_of

#: Height of the logged trajectory above the floor, so it is not hidden in the floor box.
PATH_Z = 0.03


def camera_rotation(pitch_deg: float) -> np.ndarray:
    """Rotation from the camera's RDF axes (right, down, forward) to the agent's frame (x ahead)."""
    fwd, right, up = camera_frame(0.0, pitch_deg)
    return np.stack([right, -up, fwd], axis=1)


class EpisodeLogger:
    """Logs mjnav episodes into an ``RrdWriter``; each episode is committed when it ends.

    Call ``begin`` after ``env.reset`` and ``step`` after every ``env.step``; an episode that ends
    (terminated or truncated) is written and flushed at once. ``abort`` drops an unfinished one.

    Args:
        writer: Where to log.
        jpeg_quality: JPEG quality (1-100) for the egocentric RGB; None or 0 logs raw pixels.
        depth: Log the depth observation when the env provides it.
        segmentation: Log the segmentation and detections when the env provides them.
        map_size: Side of the top-down map image in pixels.
    """

    def __init__(
        self,
        writer: RrdWriter,
        *,
        jpeg_quality: int | None = 90,
        depth: bool = True,
        segmentation: bool = True,
        map_size: int = 512,
    ):
        if jpeg_quality is not None and not 0 <= int(jpeg_quality) <= 100:
            raise ValueError(
                f"jpeg_quality must be in 1..100, or 0/None for raw frames; got {jpeg_quality!r}"
            )
        self.writer = writer
        self.jpeg_quality = int(jpeg_quality) if jpeg_quality else None
        self.log_depth = depth
        self.log_segmentation = segmentation
        self.map_size = map_size
        #: Committed episodes and ticks (observations) so far.
        self.episodes = 0
        self.steps = 0
        #: (image size, tan of half the field of view) of the logged camera intrinsics.
        self._setup: tuple[int, float] | None = None
        self._active = False
        self._extra: dict[str, int] = {}

    # ------------------------------------------------------------------------- episode API

    @property
    def active(self) -> bool:
        """Whether an episode has begun and not yet ended."""
        return self._active

    def begin(self, env: Any, obs: dict[str, Any], info: dict[str, Any], **times: int) -> None:
        """Start an episode from the reset observation (drops an unfinished previous one).

        Args:
            env: The mjnav env (any wrapper) that produced `obs`.
            obs: Observation returned by ``reset``.
            info: Info returned by ``reset``.
            **times: Extra sequence timelines for this episode (e.g. ``train_step=12000``).
        """
        if self._active:
            self.abort()
        w = self.writer
        world = world_of(env)
        size = int(env.unwrapped.config.render_size)
        if self._setup != (size, world.sim.fov_tan):
            self._log_setup(size, world.sim.fov_tan)
        self._extra = {k: int(v) for k, v in times.items()}
        self._tick = 0
        self._return = 0.0
        self._path: list[tuple[float, float]] = []
        self._map_px: list[tuple[float, float]] = []
        self._world = world
        self._info0 = info
        self._active = True
        w.set_time(episode=self.episodes, step=self.steps, **self._extra)
        target = CATEGORIES.index(info["target_name"])
        room = room_geometry(world, target)
        self._targets = room.target_names
        for name in ("floor", "walls", "furniture", "objects", "instances", "targets"):
            w.log(f"world/room/{name}", getattr(room, name))
        w.log(
            "map/image",
            encode_image(
                render_map(world, self.map_size), jpeg_quality=self.jpeg_quality, png=True
            ),
        )
        w.log(
            "episode/info",
            rr.TextDocument(
                self._episode_text(info, room.target_names), media_type="text/markdown"
            ),
        )
        w.log(
            "log/actions",
            rr.TextLog(
                f"episode {self.episodes}: {info['scene']}, find {info['target_name']} "
                f"(optimal {_optimal_text(int(info['optimal_length']))})",
                level="INFO",
            ),
        )
        self._log_tick(obs, info, action=None, reward=0.0)

    def step(
        self,
        obs: dict[str, Any],
        action: Any,
        reward: float,
        terminated: bool,
        truncated: bool,
        info: dict[str, Any],
    ) -> None:
        """Log one step; commit the episode when it ends."""
        if not self._active:
            raise RuntimeError("EpisodeLogger.step() before begin()")
        self._tick += 1
        self._return += float(reward)
        self.writer.set_time(episode=self.episodes, step=self.steps + self._tick, **self._extra)
        self._log_tick(obs, info, action=action, reward=float(reward))
        if terminated or truncated:
            self._finish(info, truncated=truncated and not terminated)

    def abort(self) -> None:
        """Drop the episode in progress (nothing of it reaches the file)."""
        self.writer.discard()
        self._active = False

    # ------------------------------------------------------------------------- internals

    def _log_setup(self, size: int, fov_tan: float) -> None:
        """Static data shared by all episodes: axes, class names, camera intrinsics (the compiled
        camera's field of view: ``fov_tan`` is the tangent of its half), agent body."""
        w = self.writer
        w.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, now=True)
        w.log("/", annotation_context(), static=True, now=True)
        focal = size / 2 / fov_tan
        w.log(
            "world/agent/camera",
            rr.Pinhole(
                focal_length=focal,
                width=size,
                height=size,
                camera_xyz=rr.ViewCoordinates.RDF,
                image_plane_distance=0.4,
            ),
            static=True,
            now=True,
        )
        w.log(
            "world/agent/body",
            rr.Cylinders3D(
                lengths=[EYE_HEIGHT],
                radii=[0.2],
                centers=[[0.0, 0.0, EYE_HEIGHT / 2]],
                colors=[(30, 115, 240, 255)],
                fill_mode="majorwireframe",
            ),
            static=True,
            now=True,
        )
        self._setup = (size, fov_tan)

    def _log_tick(
        self, obs: dict[str, Any], info: dict[str, Any], *, action: Any, reward: float
    ) -> None:
        w = self.writer
        x, y, yaw, pitch = (float(v) for v in info["pose"])
        w.log(
            "world/agent",
            rr.Transform3D(
                translation=[x, y, 0.0],
                rotation_axis_angle=rr.RotationAxisAngle(axis=[0, 0, 1], degrees=yaw),
            ),
        )
        w.log(
            "world/agent/camera",
            rr.Transform3D(translation=[0.0, 0.0, EYE_HEIGHT], mat3x3=camera_rotation(pitch)),
        )
        if "rgb" in obs:
            w.log(
                "world/agent/camera/rgb",
                encode_image(np.asarray(obs["rgb"]), jpeg_quality=self.jpeg_quality),
            )
        if self.log_depth and "depth" in obs:
            # Millimetres in uint16: half the bytes of float32, exact to 1 mm, up to 65 m.
            mm = np.clip(np.asarray(obs["depth"]) * 1000.0, 0, 65535).astype(np.uint16)
            w.log("world/agent/camera/depth", rr.DepthImage(mm, meter=1000.0, colormap="turbo"))
        if self.log_segmentation and "segmentation" in obs:
            cls = (np.asarray(obs["segmentation"]).astype(np.int16) + 1).astype(np.uint8)
            w.log("world/agent/camera/segmentation", rr.SegmentationImage(cls, opacity=0.5))
        if self.log_segmentation and "detections" in obs:
            w.log(
                "world/agent/camera/detections",
                self._detections(np.asarray(obs["detections"]), obs),
            )
        if not self._path or self._path[-1] != (x, y):
            self._path.append((x, y))
            self._map_px.append(self._world.sim.map_pixel(x, y, self.map_size))
        w.log(
            "world/trajectory",
            rr.LineStrips3D(
                [[(px, py, PATH_Z) for px, py in self._path]], colors=[(30, 115, 240)], radii=0.025
            ),
        )
        col, row = self._map_px[-1]
        heading = (
            np.array([math.cos(math.radians(yaw)), -math.sin(math.radians(yaw))])
            * self.map_size
            * 0.04
        )
        w.log("map/path", rr.LineStrips2D([self._map_px], colors=[(30, 115, 240)], radii=1.5))
        w.log(
            "map/agent",
            rr.Points2D([[col, row]], colors=[(30, 115, 240)], radii=self.map_size * 0.015),
        )
        w.log(
            "map/heading",
            rr.Arrows2D(origins=[[col, row]], vectors=[heading], colors=[(230, 40, 20)]),
        )
        ok = bool(info["last_action_success"])
        w.log("metrics/reward", rr.Scalars(reward))
        w.log("metrics/return", rr.Scalars(self._return))
        w.log("metrics/success", rr.Scalars(float(info["success"])))
        w.log("metrics/last_action_success", rr.Scalars(float(ok)))
        if "distance_to_success" in info:  # absent mid-episode with distance_every_step=False
            w.log("metrics/distance_to_success", rr.Scalars(float(info["distance_to_success"])))
        if action is not None:
            name = Action(int(action)).name
            w.log("metrics/action", rr.Scalars(float(int(action))))
            w.log(
                "log/actions",
                rr.TextLog(
                    f"step {self._tick}: {name} ({'ok' if ok else 'failed'}), "
                    f"reward {reward:+.3f}, "
                    f"return {self._return:+.3f}",
                    level="DEBUG" if ok else "WARN",
                ),
            )

    def _detections(self, rows: np.ndarray, obs: dict[str, Any]) -> rr.Boxes2D:
        if "rgb" in obs:
            size = np.asarray(obs["rgb"]).shape[1]
        else:
            size = self._setup[0] if self._setup else 1
        hit = np.flatnonzero(rows[:, 0] > 0)
        mins = rows[hit, 1:3] * size
        sizes = (rows[hit, 3:5] - rows[hit, 1:3]) * size
        return rr.Boxes2D(mins=mins.reshape(-1, 2), sizes=sizes.reshape(-1, 2), class_ids=hit + 1)

    def _finish(self, info: dict[str, Any], *, truncated: bool) -> None:
        w = self.writer
        success = bool(info["success"])
        length, optimal = int(info["episode_length"]), int(info["optimal_length"])
        spl = spl_of([success], [optimal], [length]) if optimal > 0 else float("nan")
        w.log("episodes/success", rr.Scalars(float(success)))
        w.log("episodes/length", rr.Scalars(float(length)))
        if optimal > 0:
            w.log("episodes/spl", rr.Scalars(spl))
        outcome = (
            "success" if success else ("truncated (step limit)" if truncated else "failed DONE")
        )
        w.log(
            "log/actions",
            rr.TextLog(
                f"episode {self.episodes} ended: {outcome} after {length} actions"
                + (f", SPL {spl:.3f}" if optimal > 0 else ""),
                level="INFO" if success else "WARN",
            ),
        )
        text = self._episode_text(self._info0, self._targets) + (
            f"\n\n**Outcome:** {outcome}; {length} actions (optimal {_optimal_text(optimal)})"
            + (f", SPL {spl:.3f}" if optimal > 0 else "")
            + f", return {self._return:+.3f}, "
            f"final distance to success {info['distance_to_success']:.2f} m"
        )
        w.log("episode/info", rr.TextDocument(text, media_type="text/markdown"))
        w.commit()
        self.episodes += 1
        self.steps += self._tick + 1
        self._active = False

    def _episode_text(self, info: dict[str, Any], targets: tuple[str, ...]) -> str:
        x, y, yaw, pitch = info["pose"]
        return (
            f"## Episode {self.episodes}\n\n"
            f"**Scene:** {info['scene']}  \n**Target:** {info['target_name']} "
            f"({', '.join(targets)})  \n**Start:** x {x:.2f} m, y {y:.2f} m, yaw {yaw:.0f} deg, "
            f"pitch {pitch:.0f} deg  \n"
            f"**Optimal length:** {_optimal_text(int(info['optimal_length']))}"
        )


def _optimal_text(optimal: int) -> str:
    # An env made with compute_optimal_length=False (e.g. a trainer's, for speed) reports -1.
    return f"{optimal} actions" if optimal > 0 else "not computed"
