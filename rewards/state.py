"""StepState: the privileged "supervisor" view of one env step.

Envs fill it; rewards and evaluation metrics read it. It holds plain numbers and
tuples only, so `rewards` imports nothing from `driving` (imports run one way:
envs -> rewards).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class StepState:
    """Everything a reward term or a metric may read after one env step."""

    step: int = 0
    """Index of this step in the episode (1 on the first step after reset)."""
    dt: float = 1.0 / 30.0
    """Simulated seconds this step covered."""
    x: float = 0.0
    """Robot position east, metres."""
    y: float = 0.0
    """Robot position along the world y axis, metres."""
    heading: float = 0.0
    """Robot heading, radians counter-clockwise from +x."""
    v: float = 0.0
    """Measured forward speed of the robot, m/s (signed)."""
    omega: float = 0.0
    """Measured yaw rate, rad/s."""
    wheels: tuple[float, float] = (0.0, 0.0)
    """Wheel commands (left, right) actually applied, in [-1, 1]."""
    action: tuple[float, ...] = ()
    """The raw action the agent sent."""
    # Lane pose (None/NaN-free: when off the lane, on_lane is False and the
    # lane fields are 0).
    on_lane: bool = False
    """True when the robot centre is on a drivable tile with a lane pose."""
    lane_dist: float = 0.0
    """Signed metres from the right-lane centre, + to the left."""
    lane_dot_dir: float = 0.0
    """cos of the angle between heading and lane tangent."""
    lane_angle: float = 0.0
    """Signed heading error to the lane tangent, radians."""
    lane_speed: float = 0.0
    """Velocity projected on the lane tangent, m/s (v . d of the paper)."""
    progress: float = 0.0
    """Metres travelled along the lane direction during this step (the lane the robot faces)."""
    directed_progress: float = 0.0
    """Metres travelled along the direction of travel the episode started in (signed: a U-turn
    then driving on is negative, circles cancel; driving.world.lanes.DirectionOfTravel). Only
    computed where the reward asks for it (its `needs`), else 0."""
    tile: tuple[int, int] | None = None
    """(i, j) = (column, row) of the tile under the robot, None off the map."""
    new_tile: bool = False
    """True when this step entered a different tile than the previous step."""
    prev_tile: tuple[int, int] | None = None
    """The previous step's tile (at the first step: the start tile; None at reset or off the map)."""
    collided: bool = False
    """The robot footprint overlaps an obstacle footprint."""
    off_road: bool = False
    """The robot left the drivable tiles."""
    proximity_penalty: float = 0.0
    """C <= 0: how far the robot footprint intrudes into obstacle safety zones."""
    # Goal navigation.
    goal_distance: float = 0.0
    """Metres from the robot to the goal."""
    prev_goal_distance: float = 0.0
    """goal_distance one step earlier."""
    goal_angle: float = 0.0
    """Goal bearing relative to heading, radians."""
    reached_goal: bool = False
    """The robot is within the goal radius."""
    ranges: tuple[float, ...] = ()
    """Range sensor readings, metres."""
    max_range: float = 1.0
    """Maximum range of the range sensors, metres."""
    max_steps: int = 500
    """Episode step limit."""

    def as_dict(self) -> dict:
        return asdict(self)
