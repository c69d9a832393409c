"""Scripted experts: the PD lane follower (the proof that the geometry works), the greedy
goal seeker, and the baselines any learned lane follower must beat (both wheels at one speed,
uniform random actions), each usable as a policy (`ExpertPolicy`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class LaneFollowingController:
    """PD steering on (lane distance, heading error), constant forward speed.

    Reads the env's privileged lane pose (it is an expert, not a policy from
    pixels). Outputs actions for either action mode of LaneFollowingEnv.
    """

    speed: float = 0.35
    """Forward wheel command (fraction of top speed)."""
    k_dist: float = 30.0
    """rad/s of yaw rate per metre of lateral error."""
    k_angle: float = 6.0
    """rad/s of yaw rate per radian of heading error."""
    k_d: float = 0.0
    """Derivative gain on the lateral error (rad/s per m/s)."""

    def __post_init__(self) -> None:
        self._prev_dist: float | None = None

    def reset(self) -> None:
        self._prev_dist = None

    feedforward: bool = True
    """Add v * lane curvature, the yaw rate that holds a curve with zero error."""

    def omega(self, dist: float, angle: float, dt: float, v: float = 0.0, curvature: float = 0.0) -> float:
        d_rate = 0.0 if self._prev_dist is None else (dist - self._prev_dist) / dt
        self._prev_dist = dist
        ff = v * curvature if self.feedforward else 0.0
        # dist > 0: left of the lane centre -> turn right (negative omega).
        return ff - self.k_dist * dist - self.k_angle * angle - self.k_d * d_rate

    def act(self, env) -> np.ndarray:
        """Action for `env` (a LaneFollowingEnv, possibly wrapped)."""
        base = env.unwrapped
        lp = base.lane_pose()
        dt = base.dt * base.frame_skip
        if lp is None:
            omega, v = 0.0, 0.0
        else:
            v = self.speed
            omega = self.omega(lp.dist, lp.angle, dt, v * base.robot.max_wheel_speed, lp.curvature)
        return lane_action(base, v, omega)


def lane_action(base, v: float, omega: float) -> np.ndarray:
    """The LaneFollowingEnv action (either action mode, either action range) for a forward
    command v (fraction of top speed) and a yaw rate omega (rad/s)."""
    if base.action_mode == "velocity_steering":
        command = np.array([v, np.clip(omega / base.max_omega, -1, 1)], np.float32)
    else:
        r = base.robot
        half = 0.5 * omega * r.wheel_baseline / r.max_wheel_speed
        wheels = np.array([v - half, v + half])
        low, high = base.command_low, base.command_high
        # Keep the turn when a wheel saturates: shift both commands together.
        over = max(0.0, wheels.max() - high[0])
        under = max(0.0, low[0] - wheels.min())
        command = np.clip(wheels - over + under, low, high).astype(np.float32)
    if base.symmetric_actions:  # the env's [-1, 1] actions map onto the command range
        low, high = base.command_low, base.command_high
        return (2.0 * (command - low) / (high - low) - 1.0).astype(np.float32)
    return command


@dataclass
class DriveStraight:
    """Both wheels at one constant speed, blind to the lane: the floor a lane follower must
    beat (it drives a straight road's length and leaves a loop at its first curve)."""

    speed: float = 0.35
    """Wheel command of both wheels (fraction of top speed), the PD expert's default."""

    def reset(self) -> None:
        pass

    def act(self, env) -> np.ndarray:
        """Action for `env` (a LaneFollowingEnv, possibly wrapped)."""
        return lane_action(env.unwrapped, self.speed, 0.0)


class GreedyGoalSeeker:
    """Turn toward the goal and drive, blind to obstacles (the navigation baseline)."""

    def reset(self) -> None:
        pass

    def act(self, env) -> np.ndarray:
        base = env.unwrapped
        _, angle = base.goal_polar()
        turn = float(np.clip(2.0 * angle, -1.0, 1.0))
        if base.action_mode == "gas_turning":  # left = gas + turning: + turns clockwise
            return np.array([0.6 * (1 - abs(turn)), -0.5 * turn], np.float32)
        return np.array([1.0 - 2.0 * abs(turn), turn], np.float32)


class RandomActions:
    """Uniform random actions from the env's action space (the floor of a table)."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def act(self, env) -> np.ndarray:
        space = env.action_space
        return self.rng.uniform(space.low, space.high).astype(np.float32)


class ExpertPolicy:
    """A scripted expert (it reads the env's privileged state) as a policy obs -> action."""

    def __init__(self, env, expert):
        self.env, self.expert = env, expert

    def reset(self) -> None:
        self.expert.reset()

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.expert.act(self.env)
