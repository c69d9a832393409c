"""The e-puck target-reaching reward table (seed 001), on our StepState.

    condition                                              reward
    steps > 6000                                           -10
    distance to target < 0.1 units                         +10
    |action| > 1.5 for more than 10 steps                  -1
    distance to target grew for more than 10 steps         -1
    a distance sensor reads > 500 for more than 10 steps   -1
    a distance sensor reads > 100 for more than 10 steps   -0.5
    final reward = reward - steps / 6000

How the table is read here:

* The rows add up; each is its own term key. The two sensor rows are one ladder,
  not two penalties: when the > 500 row fires, the > 100 row pays nothing.
* "for more than 10 steps" means on more than `window` consecutive steps, this
  one included: the row pays on the 11th such step in a row and on each one after,
  and any step without the condition starts the count again.
* |action| is the L1 norm by default: the e-puck's motors run at gas +/- turning,
  so |gas| + |turning| is the larger motor command, and > 1.5 means "spinning
  hard" ("the robot will keep on rotating"). "l2" and "max" are options; with our
  actions in [-1, 1]^2, only L1 (and L2 barely: at most 1.41) can pass 1.5.
* "steps" is StepState.step, so the time row is -step/6000 on each step and the
  -10 row fires on the step that reaches `step_limit` (the step a TimeLimit of
  the same length truncates; with 500-step episodes lower step_limit to match).
* The table has no collision row (a collision just ends the episode, so with the
  time penalty an early crash can look attractive); `collision_penalty` adds one
  and defaults to 0, the table's value.

Sensor readings. The e-puck's infra-red proximity sensors read about 0 with
nothing near and up to 4095 at contact; ours are range sensors in metres up to
`max_range`. `range_to_reading` maps one onto the other:

    reading = max_reading * (1 - clip(range / max_range, 0, 1)) ** exponent

Linear (exponent 1, the default) puts the 500 threshold at 0.878 * max_range and
the 100 threshold at 0.976 * max_range: almost anything the sensor sees counts as
near. The real sensor falls off steeply with distance; exponent 4 bends the curve
that way (500 at 0.41, 100 at 0.61 of max_range).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from rewards.base import Reward, WeightedSum
from rewards.state import StepState

ACTION_NORMS = ("l1", "l2", "max")

Condition = Callable[[StepState], bool]


def range_to_reading(
    distance: float, max_range: float, max_reading: float = 4095.0, exponent: float = 1.0
) -> float:
    """An e-puck-style proximity reading (0 far .. max_reading at contact) for a
    range in metres, so that the table's 100 / 500 thresholds apply to our sensors."""
    if max_range <= 0.0:
        raise ValueError(f"max_range must be positive, got {max_range}")
    closeness = 1.0 - min(max(distance / max_range, 0.0), 1.0)
    return max_reading * closeness**exponent


def action_magnitude(action: Sequence[float], norm: str = "l1") -> float:
    """|action| under the chosen norm (0 for an empty action)."""
    if norm not in ACTION_NORMS:
        raise ValueError(f"action norm must be one of {ACTION_NORMS}, got {norm!r}")
    if len(action) == 0:
        return 0.0
    if norm == "l1":
        return float(sum(abs(a) for a in action))
    if norm == "l2":
        return math.sqrt(sum(a * a for a in action))
    return float(max(abs(a) for a in action))


class Indicator:
    """1.0 when `condition` holds this step, else 0.0 (sign set by `sign`)."""

    def __init__(self, condition: Condition, sign: float = 1.0) -> None:
        self.condition = condition
        self.sign = sign

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return self.sign if self.condition(state) else 0.0


class Streak:
    """-1.0 on each step on which `condition` has held for more than `window`
    consecutive steps (this step included), else 0.0.

    `outranked_by` is another streak whose firing silences this one (the sensor
    ladder: > 500 outranks > 100); it is advanced on every step either way.
    """

    def __init__(
        self, condition: Condition, window: int = 10, outranked_by: Streak | None = None
    ) -> None:
        if window < 0:
            raise ValueError(f"window must be >= 0, got {window}")
        self.condition = condition
        self.window = int(window)
        self.outranked_by = outranked_by
        self.reset()

    def reset(self) -> None:
        self.run = 0
        if self.outranked_by is not None:
            self.outranked_by.reset()

    def active(self, state: StepState) -> bool:
        """Advance the count by this step; True while the streak exceeds the window."""
        self.run = self.run + 1 if self.condition(state) else 0
        return self.run > self.window

    def __call__(self, state: StepState) -> float:
        fired = self.active(state)
        outranked = self.outranked_by is not None and self.outranked_by.active(state)
        return -1.0 if fired and not outranked else 0.0


class TimePenalty:
    """-step / step_limit: the table's "- Total_Steps / 6000"."""

    def __init__(self, step_limit: int = 6000) -> None:
        self.step_limit = step_limit

    def reset(self) -> None:
        pass

    def __call__(self, state: StepState) -> float:
        return -state.step / self.step_limit


def epuck_reward(
    target_reward: float = 10.0,
    timeout_penalty: float = 10.0,
    spin_penalty: float = 1.0,
    receding_penalty: float = 1.0,
    sensor_near_penalty: float = 1.0,
    sensor_far_penalty: float = 0.5,
    time_penalty: float = 1.0,
    collision_penalty: float = 0.0,
    window: int = 10,
    step_limit: int = 6000,
    target_radius: float = 0.1,
    action_threshold: float = 1.5,
    action_norm: str = "l1",
    near_reading: float = 500.0,
    far_reading: float = 100.0,
    max_reading: float = 4095.0,
    reading_exponent: float = 1.0,
) -> Reward:
    """Seed 001's table as a weighted sum; the weights are the table's magnitudes.

    Long for a reason: one keyword per row and threshold of the seed's reward table
    (18 lines of signature), then one term and one weight per row, read side by side.

    Term keys: target, timeout, spin, receding, sensor_near, sensor_far, time, collision.
    """
    if step_limit <= 0:
        raise ValueError(f"step_limit must be positive, got {step_limit}")
    action_magnitude((), action_norm)  # validate the norm name at build time

    def max_reading_of(state: StepState) -> float:
        if not state.ranges:
            return 0.0
        nearest = min(state.ranges)
        return range_to_reading(nearest, state.max_range, max_reading, reading_exponent)

    def sensor_above(threshold: float) -> Condition:
        return lambda state: max_reading_of(state) > threshold

    terms = {
        "target": Indicator(lambda s: s.goal_distance < target_radius),
        # On the last allowed step: a TimeLimit of step_limit ends the episode
        # there, so "past 6000 steps" would never be seen.
        "timeout": Indicator(lambda s: s.step >= step_limit, sign=-1.0),
        "spin": Streak(
            lambda s: action_magnitude(s.action, action_norm) > action_threshold, window
        ),
        "receding": Streak(lambda s: s.goal_distance > s.prev_goal_distance, window),
        "sensor_near": Streak(sensor_above(near_reading), window),
        "sensor_far": Streak(
            sensor_above(far_reading),
            window,
            outranked_by=Streak(sensor_above(near_reading), window),
        ),
        "time": TimePenalty(step_limit),
        "collision": Indicator(lambda s: s.collided, sign=-1.0),
    }
    weights = {
        "target": target_reward,
        "timeout": timeout_penalty,
        "spin": spin_penalty,
        "receding": receding_penalty,
        "sensor_near": sensor_near_penalty,
        "sensor_far": sensor_far_penalty,
        "time": time_penalty,
        "collision": collision_penalty,
    }
    reward = WeightedSum(terms, weights)
    # What the env checks against its own goal radius and episode limit (the two live apart).
    reward.target_radius, reward.step_limit = float(target_radius), int(step_limit)
    return reward
