"""The agent's rules (docs/spec.md §3): its actions, its body and how each action moves a pose.

Pure Python: the env's ``step``, the A* of ``mjnav.navigation`` and the oracle all move poses
with ``LatticePose.after``; only collisions (``NavMesh.can_move``) need the scene.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

#: Length of one MOVE_AHEAD in metres, and the spacing of the start lattice.
STEP = 0.25
#: Degrees of one ROTATE_LEFT / ROTATE_RIGHT.
YAW_STEP = 45
#: Degrees of one LOOK_UP / LOOK_DOWN, and the horizon's limits (AI2-THOR: down is positive).
PITCH_STEP = 30
PITCH_MIN, PITCH_MAX = -30, 60
#: The horizons the agent can take, as multiples of PITCH_STEP.
PITCH_LEVELS = range(PITCH_MIN // PITCH_STEP, PITCH_MAX // PITCH_STEP + 1)
#: Radius of the agent's disc and height of its body: geoms whose bounding box starts below it
#: block the footprint.
AGENT_RADIUS = 0.2
AGENT_HEIGHT = 1.8
#: Height of the camera above the floor.
EYE_HEIGHT = 1.5
#: Vertical field of view of the egocentric camera in degrees (images are square, so the
#: horizontal one is the same). Read at call time as ``rules.FOV_Y_DEG`` by the scene composer;
#: the visibility rule and the viewer's frustum read the compiled model's ``cam_fovy``.
FOV_Y_DEG = 90
#: Horizontal distance within which a visible instance counts (AI2-THOR's visibilityDistance).
VISIBILITY_DISTANCE = 1.5
#: Default step limits per scene kind.
DEFAULT_MAX_STEPS: dict[str, int] = {
    "kitchen": 100,
    "living_room": 200,
    "bedroom": 100,
    "bathroom": 100,
    "house": 500,  # ProcTHOR's ObjectNav limit
}


class Action(enum.IntEnum):
    """The six ObjectNav actions (docs/spec.md §3), as ``Discrete(6)`` indices."""

    MOVE_AHEAD = 0
    """Translate 0.25 m along the heading; blocked moves leave the pose unchanged."""
    ROTATE_LEFT = 1
    """Yaw +45 degrees (counter-clockwise)."""
    ROTATE_RIGHT = 2
    """Yaw -45 degrees."""
    LOOK_UP = 3
    """Horizon -30 degrees (limited to [-30, 60])."""
    LOOK_DOWN = 4
    """Horizon +30 degrees."""
    DONE = 5
    """End the episode; it succeeds iff a target instance is visible (the 1.5 m rule)."""


@dataclass(frozen=True)
class Pose:
    """Agent pose: position on the floor, heading (0 = +x, CCW) and AI2-THOR horizon (down +)."""

    x: float
    y: float
    yaw_deg: float
    pitch_deg: float


#: 1/sqrt(2): the share of a diagonal step along each axis.
SQRT_HALF = math.sqrt(0.5)
#: Lattice increments (x_steps, x_diagonals, y_steps, y_diagonals) of one MOVE_AHEAD at heading
#: index k (k * 45 degrees); see ``LatticePose``.
MOVES: tuple[tuple[int, int, int, int], ...] = (
    (1, 0, 0, 0),
    (0, 1, 0, 1),
    (0, 0, 1, 0),
    (0, -1, 0, 1),
    (-1, 0, 0, 0),
    (0, -1, 0, -1),
    (0, 0, -1, 0),
    (0, 1, 0, -1),
)
#: Heading change (in YAW_STEPs) and horizon change (in PITCH_STEPs) of each action.
_TURNS = {Action.ROTATE_LEFT: 1, Action.ROTATE_RIGHT: -1}
_LOOKS = {Action.LOOK_UP: -1, Action.LOOK_DOWN: 1}


@dataclass(frozen=True)
class LatticePose:
    """An exact pose: origin, integer lattice offsets, heading (x45 deg) and horizon (x30 deg).

    A position is the origin plus integer multiples of 0.25 m along x and y and of 0.25/sqrt(2) m
    along each axis (diagonal steps), kept as four integers so that states compare exactly and
    never drift.
    """

    x0: float
    y0: float
    x_steps: int = 0
    """Axis-aligned steps along x: x = x0 + STEP * (x_steps + x_diagonals / sqrt(2))."""
    x_diagonals: int = 0
    y_steps: int = 0
    """Axis-aligned steps along y: y = y0 + STEP * (y_steps + y_diagonals / sqrt(2))."""
    y_diagonals: int = 0
    yaw: int = 0
    """Heading in YAW_STEPs (0-7, counter-clockwise from +x)."""
    pitch: int = 0
    """Horizon in PITCH_STEPs (-1 to 2, down positive)."""

    @classmethod
    def at(cls, x: float, y: float, yaw_deg: float, pitch_deg: float) -> LatticePose:
        """The lattice pose of a continuous one, whose angles must be on the action grid.

        Raises:
            ValueError: for a heading off the 45-degree grid or a horizon other than -30, 0, 30, 60.
        """
        if not math.isclose(yaw_deg / YAW_STEP, round(yaw_deg / YAW_STEP), abs_tol=1e-6):
            raise ValueError(
                f"start_pose yaw must be a multiple of {YAW_STEP} degrees, got {yaw_deg}"
            )
        if not math.isclose(
            pitch_deg / PITCH_STEP, round(pitch_deg / PITCH_STEP), abs_tol=1e-6
        ) or not (PITCH_MIN <= pitch_deg <= PITCH_MAX):
            raise ValueError(
                f"start_pose pitch must be one of -30, 0, 30, 60 degrees, got {pitch_deg}"
            )
        return cls(x, y, yaw=round(yaw_deg / YAW_STEP) % 8, pitch=round(pitch_deg / PITCH_STEP))

    @property
    def x(self) -> float:
        """World x in metres."""
        return self.x0 + STEP * (self.x_steps + self.x_diagonals * SQRT_HALF)

    @property
    def y(self) -> float:
        """World y in metres."""
        return self.y0 + STEP * (self.y_steps + self.y_diagonals * SQRT_HALF)

    def key(self) -> tuple:
        """A hashable key equal for equal poses, whatever the origin they were reached from.

        Computed once per pose (the env's step asks for it several times: the move, visibility
        and geodesic memos and the observation cache) and kept in the instance's ``__dict__``,
        which a frozen dataclass allows; its eq and hash read the fields only, never this.
        """
        try:
            return self.__dict__["_key"]
        except KeyError:
            key = self.__dict__["_key"] = self._make_key()
            return key

    def _make_key(self) -> tuple:
        ix, iy = self.x0 / STEP, self.y0 / STEP
        if ix.is_integer() and iy.is_integer():  # lattice origin: fold it into the integers
            return (
                int(ix) + self.x_steps,
                self.x_diagonals,
                int(iy) + self.y_steps,
                self.y_diagonals,
                self.yaw,
                self.pitch,
            )
        return (self.x0, self.y0, *self.offsets(), self.yaw, self.pitch)

    def offsets(self) -> tuple[int, int, int, int]:
        """(x_steps, x_diagonals, y_steps, y_diagonals): the position relative to the origin."""
        return (self.x_steps, self.x_diagonals, self.y_steps, self.y_diagonals)

    def pose(self) -> Pose:
        """The continuous pose (degrees)."""
        return Pose(self.x, self.y, float(self.yaw * YAW_STEP), float(self.pitch * PITCH_STEP))

    def with_pitch(self, pitch: int) -> LatticePose:
        """The same position and heading at horizon ``pitch`` (in PITCH_STEPs)."""
        return LatticePose(self.x0, self.y0, *self.offsets(), self.yaw, pitch)

    def after(self, action: Action | int) -> LatticePose:
        """The pose after `action`, were nothing in the way (the one transition of the rules).

        MOVE_AHEAD steps 0.25 m along the heading (whether the disc fits is the scene's question,
        ``NavMesh.can_move``); a look past [-30, 60] degrees and DONE leave the pose unchanged.
        """
        if action == Action.MOVE_AHEAD:
            dxs, dxd, dys, dyd = MOVES[self.yaw]
            return LatticePose(
                self.x0,
                self.y0,
                self.x_steps + dxs,
                self.x_diagonals + dxd,
                self.y_steps + dys,
                self.y_diagonals + dyd,
                self.yaw,
                self.pitch,
            )
        turn = _TURNS.get(action)
        if turn is not None:
            return LatticePose(self.x0, self.y0, *self.offsets(), (self.yaw + turn) % 8, self.pitch)
        look = _LOOKS.get(action)
        if look is not None:
            pitch = self.pitch + look
            return self.with_pitch(pitch) if pitch in PITCH_LEVELS else self
        return self


def look_actions(pitch_from: int, pitch_to: int) -> list[Action]:
    """The LOOK_UP / LOOK_DOWN actions that take the horizon from one level to another."""
    look = Action.LOOK_DOWN if pitch_to > pitch_from else Action.LOOK_UP
    return [look] * abs(pitch_to - pitch_from)
