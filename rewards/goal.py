"""Goal navigation reward of the TD3 navigation seed (seed 000).

As the seed's video states it: +100 on reaching the goal, -100 on a collision,
and otherwise `v - |omega|` per step, "to make the robot move forward as much as
possible" (and not turn for nothing).

The code the video is based on (DRL-robot-navigation's `get_reward`) differs:

    action[0] / 2 - abs(action[1]) / 2 - r3(min_laser) / 2,
    r3(x) = 1 - x if x < 1 else 0

that is, halved weights, an obstacle term that grows linearly once the nearest
range reading is closer than 1 m, and the *commanded* linear and angular
velocities rather than measured ones. `linear_weight = angular_weight =
obstacle_weight = 0.5` with `velocity_source = "action"` reproduces it
(conf/reward/goal_published.yaml); "action" reads action[0] and action[1] as
(v, omega) commands, which fits the velocity_steering action mode.

The goal is checked before the collision, as in that code; the terminal value
replaces the dense one on that step.
"""

from __future__ import annotations

from rewards.base import Outcome, Reward, TerminalOverride, WeightedSum
from rewards.state import StepState

VELOCITY_SOURCES = ("measured", "action")


def _check_source(velocity_source: str) -> None:
    if velocity_source not in VELOCITY_SOURCES:
        raise ValueError(
            f"velocity_source must be one of {VELOCITY_SOURCES}, got {velocity_source!r}"
        )


def _commanded(state: StepState, index: int) -> float:
    if len(state.action) < 2:
        raise ValueError(
            f"velocity_source='action' needs a 2-d (v, omega) action, got {state.action!r}"
        )
    # Seed 000's published code drives with v = (a0 + 1) / 2 in [0, 1] and
    # omega = a1: read the commanded velocities, not the raw action.
    return (float(state.action[0]) + 1.0) / 2.0 if index == 0 else float(state.action[index])


class ForwardSpeed:
    """v: forward speed, m/s (measured) or the commanded action[0]."""

    def __init__(self, velocity_source: str = "measured") -> None:
        _check_source(velocity_source)
        self.velocity_source = velocity_source

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return _commanded(state, 0) if self.velocity_source == "action" else state.v


class TurnRate:
    """-|omega|: yaw rate as a penalty, rad/s (measured) or the commanded action[1]."""

    def __init__(self, velocity_source: str = "measured") -> None:
        _check_source(velocity_source)
        self.velocity_source = velocity_source

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        omega = _commanded(state, 1) if self.velocity_source == "action" else state.omega
        return -abs(omega)


class ObstacleClearance:
    """-r3 = -max(0, obstacle_distance - d_min), d_min the nearest range reading (m).

    0 without range sensors, so the term is harmless on camera-only envs.
    """

    def __init__(self, obstacle_distance: float = 1.0) -> None:
        self.obstacle_distance = float(obstacle_distance)

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        if not state.ranges:
            return 0.0
        return -max(0.0, self.obstacle_distance - min(state.ranges))


def goal_reward(
    goal_value: float = 100.0,
    collision_value: float = -100.0,
    linear_weight: float = 1.0,
    angular_weight: float = 1.0,
    obstacle_weight: float = 0.0,
    obstacle_distance: float = 1.0,
    velocity_source: str = "measured",
) -> Reward:
    """Seed 000's reward; defaults are the video's `v - |omega|`.

    Term keys: linear (linear_weight * v), angular (-angular_weight * |omega|),
    obstacle (-obstacle_weight * r3), goal, collision.
    """
    terms = {
        "linear": ForwardSpeed(velocity_source),
        "angular": TurnRate(velocity_source),
        "obstacle": ObstacleClearance(obstacle_distance),
    }
    weights = {"linear": linear_weight, "angular": angular_weight, "obstacle": obstacle_weight}
    outcomes = [
        Outcome("goal", "reached_goal", goal_value),
        Outcome("collision", "collided", collision_value),
    ]
    return TerminalOverride(WeightedSum(terms, weights), outcomes)
