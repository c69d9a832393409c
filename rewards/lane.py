"""The lane-following reward: the paper's equation 1, gym-duckietown's default.

    r_t = alpha * v.d - beta * |l| + gamma * C,     C <= 0

with v.d the robot's velocity along the lane tangent (m/s), l the signed distance
from the right-lane centre (m) and C the proximity penalty (how far the robot
intrudes into obstacle safety zones, never positive).

Sign convention (documented here once; tile_penalty.py and the configs refer to
it). Every weight in this package is a non-negative importance and each term
carries its own sign, so `beta = 10` means "penalise |l| ten times". Equation 1
writes `- beta l - gamma C` with {alpha, beta, gamma} > 0, but section 3.5 then
lists beta = -10: the paper's numbers are the coefficients as gym-duckietown's
code writes them, `+1.0 * speed * dot_dir + -10 * |dist| + 40 * col_penalty`,
where col_penalty <= 0. So the paper's beta = -10 is our beta = 10 (coefficient
-10 on |l|), and its gamma = 40 is our gamma = 40 on C <= 0 (equation 1's
"- gamma C" reads C as a non-negative vicinity; gym-duckietown's C, and ours, is
the negated one, hence "+ gamma C").

One deliberate difference from gym-duckietown: it multiplies dot_dir by a
constant, `Simulator(robot_speed=1.2)` (DEFAULT_ROBOT_SPEED), not by the speed
the robot actually has, so a robot standing still but aligned with the lane earns
1.2 per step. Here the first term is the measured velocity projected on the lane
tangent (StepState.lane_speed), which is zero when standing or spinning in place
and negative when driving against the lane.

Terminal values (gym-duckietown: REWARD_INVALID_POSE = -1000 for leaving the
drivable area or hitting an object) replace the dense value on that step; when
both flags are set the collision value is used, so the two never stack.
"""

from __future__ import annotations

from rewards.base import Outcome, Reward, TerminalOverride, WeightedSum
from rewards.state import StepState


class LaneSpeed:
    """v.d: measured velocity along the lane tangent, m/s (0 off the lane)."""

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return state.lane_speed if state.on_lane else 0.0


class LaneDeviation:
    """-|l|: metres from the right-lane centre, as a penalty (0 off the lane)."""

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return -abs(state.lane_dist) if state.on_lane else 0.0


class Proximity:
    """C <= 0: the env's proximity penalty, passed through unchanged (gamma > 0
    then penalises crowding obstacles; the env owns the sign)."""

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return state.proximity_penalty


def lane_terms(alpha: float, beta: float, gamma: float) -> tuple[dict, dict[str, float]]:
    """The three dense terms of equation 1 and their weights, for builders that
    add terms of their own (tile_penalty, progress)."""
    terms = {"lane_speed": LaneSpeed(), "lane_dist": LaneDeviation(), "proximity": Proximity()}
    weights = {"lane_speed": alpha, "lane_dist": beta, "proximity": gamma}
    return terms, weights


def lane_outcomes(off_road_value: float, collision_value: float) -> list[Outcome]:
    """Collision first: when both hold, a crash is the more specific failure."""
    return [
        Outcome("collision", "collided", collision_value),
        Outcome("off_road", "off_road", off_road_value),
    ]


def lane_reward(
    alpha: float = 1.0,
    beta: float = 10.0,
    gamma: float = 40.0,
    off_road_value: float = -1000.0,
    collision_value: float = -1000.0,
    terminal: str = "replace",
) -> Reward:
    """Equation 1 with terminal values.

    Term keys: lane_speed (alpha * v.d), lane_dist (-beta * |l|),
    proximity (gamma * C), collision, off_road.
    """
    terms, weights = lane_terms(alpha, beta, gamma)
    return TerminalOverride(
        WeightedSum(terms, weights), lane_outcomes(off_road_value, collision_value),
        terminal,
    )
