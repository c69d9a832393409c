"""Progress along the lane: an extra term the seeds lack.

The paper's agents learned to spin in place in the lane centre, where the lane
reward is neutral and nothing is ever risked. This term pays for metres actually
driven along the lane direction since the last step (StepState.progress), so
standing, spinning and wiggling earn nothing and driving against the lane costs.
Beside v.d it is the distance rather than the speed: summed over an episode it is
the metres driven along the lane, a number one can read off a video.

With the default dt of 1/30 s, progress_weight = 30 makes one metre per second of
progress worth as much as alpha = 1 on v.d.
"""

from __future__ import annotations

from rewards.base import Reward, TerminalOverride, WeightedSum
from rewards.lane import lane_outcomes, lane_terms
from rewards.state import StepState

PROGRESS_DIRECTIONS = ("heading", "start")


class LaneProgress:
    """Metres travelled along the lane direction during this step (signed).

    direction="heading": along the lane the robot faces (StepState.progress; as v.d, each
    half of a circle counts as driving along one of the two lanes). direction="start": along
    the direction of travel the episode started in (StepState.directed_progress): a circle
    earns nothing and a U-turn then driving on costs.
    """

    def __init__(self, direction: str = "heading") -> None:
        if direction not in PROGRESS_DIRECTIONS:
            raise ValueError(f"reward.progress_direction: {direction!r} is not one of "
                             f"{PROGRESS_DIRECTIONS}")
        self.direction = direction
        self.needs = ("directed_progress",) if direction == "start" else ()

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return state.directed_progress if self.direction == "start" else state.progress


class YawRate:
    """|omega| in rad/s (a cost: its weight is negative)."""

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return abs(state.omega)


def progress_reward(
    alpha: float = 1.0,
    beta: float = 10.0,
    gamma: float = 40.0,
    progress_weight: float = 30.0,
    omega_weight: float = 0.0,
    off_road_value: float = -1000.0,
    collision_value: float = -1000.0,
    terminal: str = "replace",
    progress_direction: str = "heading",
) -> Reward:
    """The lane reward plus progress_weight * (metres along the lane this step).

    progress_direction="start" measures those metres along the episode's first direction of
    travel (LaneProgress); with alpha=0 nothing in the reward then pays for circles.

    omega_weight > 0 adds -omega_weight * |omega| (rad/s): nothing else
    penalises a bang-bang zigzag, which drives as far as a smooth policy.
    Term keys: lane_speed, lane_dist, proximity, progress, turn, collision, off_road.
    """
    terms, weights = lane_terms(alpha, beta, gamma)
    terms["progress"] = LaneProgress(progress_direction)
    weights["progress"] = progress_weight
    terms["turn"] = YawRate()
    weights["turn"] = -omega_weight
    return TerminalOverride(
        WeightedSum(terms, weights), lane_outcomes(off_road_value, collision_value),
        terminal,
    )


def driving_reward(
    alpha: float = 1.0,
    beta: float = 3.0,
    gamma: float = 40.0,
    progress_weight: float = 0.0,
    omega_weight: float = 0.0,
    off_road_value: float = -10.0,
    collision_value: float = -10.0,
    terminal: str = "add",
    progress_direction: str = "heading",
) -> Reward:
    """The recipe's reward (`reward="driving"`): equation 1's terms with a moderate terminal
    penalty *added* to the step's reward, where the paper's -1000 replaces it.

        r = alpha * v.d - beta * |l| + gamma * C (+ off_road_value | collision_value at the end)

    Why -10 added: -1000 is about 8x the best discounted return of driving
    (1.2 / (1 - 0.99) = 120), so the critic ranks standing still above any policy that
    drives and then fails. beta 3: at 15 a step more than about 5 cm off the lane centre costs
    more than it earns, and pixel agents learned to leave the road (docs/results).
    """
    return progress_reward(alpha, beta, gamma, progress_weight, omega_weight, off_road_value,
                           collision_value, terminal, progress_direction)
