"""Actuation between the policy and the wheels (env.kwargs.actuation): delay, trim, gain, noise.

The ideal model (the default) passes the wheel commands through unchanged. A real
Duckiebot executes a command some tens of milliseconds late, its wheels differ
(trim), its motors are stronger or weaker than nominal (gain), and its commands
are noisy; gym-duckietown's DB18 model has the same knobs. Trim and gain follow
its convention: left *= gain - trim, right *= gain + trim.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ActuationParams:
    delay_steps: int = 0
    """Env steps between a command and the step it first drives (0: the same step)."""
    delay_s: float = 0.0
    """The delay in simulated seconds instead, rounded to whole env steps (adds to delay_steps)."""
    gain: float = 1.0
    """Motor gain: both wheels' commands are multiplied by it (with the trim)."""
    trim: float = 0.0
    """Wheel imbalance: left *= gain - trim, right *= gain + trim (> 0 pulls to the left)."""
    noise_std: float = 0.0
    """Std of Gaussian noise added to each executed wheel command, per step (in command units)."""


class Actuator:
    """Turns the commanded wheels of each step into the executed ones."""

    def __init__(self, params: ActuationParams, step_seconds: float):
        for name in ("delay_steps", "delay_s", "noise_std"):
            value = getattr(params, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"env.actuation.{name}: must be a finite number >= 0, got {value}")
        self.params = params
        self.delay = int(params.delay_steps) + int(round(params.delay_s / step_seconds))
        if params.delay_s > 0 and round(params.delay_s / step_seconds) == 0:
            logging.getLogger(__name__).warning(
                "env.actuation.delay_s=%g is under half an env step (%.3f s) and rounds to no delay; "
                "use delay_steps, or a smaller env dt", params.delay_s, step_seconds)
        self.ideal = (self.delay == 0 and params.gain == 1.0 and params.trim == 0.0
                      and params.noise_std == 0.0)
        self._queue: deque[tuple[float, float]] = deque()

    def reset(self) -> None:
        """Until the first command arrives, the wheels stand still."""
        self._queue = deque([(0.0, 0.0)] * self.delay)

    def __call__(self, left: float, right: float, rng: np.random.Generator) -> tuple[float, float]:
        if self.ideal:
            return left, right
        self._queue.append((left, right))
        left, right = self._queue.popleft()
        p = self.params
        left, right = left * (p.gain - p.trim), right * (p.gain + p.trim)
        if p.noise_std > 0:
            dl, dr = rng.normal(0.0, p.noise_std, 2)
            left, right = left + float(dl), right + float(dr)
        return float(np.clip(left, -1.0, 1.0)), float(np.clip(right, -1.0, 1.0))
