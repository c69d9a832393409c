"""Actuation between the policy and the wheels (env.kwargs.actuation): delay, trim, gain, noise.

The ideal model (the default) passes the wheel commands through unchanged. A real
Duckiebot executes a command some tens of milliseconds late, its wheels differ
(trim), its motors are stronger or weaker than nominal (gain), and its commands
are noisy; gym-duckietown's DB18 model has the same knobs. Trim and gain follow
its convention: left *= gain - trim, right *= gain + trim.

Actuation randomisation: a `*_range` field draws that knob anew at every reset, uniformly,
from the env's seeded RNG (delay in seconds, rounded to whole env steps), so one robot in
training is many robots. A range replaces its fixed field, which must then stay at its
default. No range set: nothing is drawn, and seeded episodes stay what they were.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass, replace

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
    delay_s_range: tuple[float, float] | None = None
    """Per-episode delay in seconds, drawn in [lo, hi] at each reset (replaces delay_s)."""
    gain_range: tuple[float, float] | None = None
    """Per-episode gain, drawn in [lo, hi] at each reset (replaces gain)."""
    trim_range: tuple[float, float] | None = None
    """Per-episode trim, drawn in [lo, hi] at each reset (replaces trim)."""


_RANGES = (("delay_s_range", "delay_s"), ("gain_range", "gain"), ("trim_range", "trim"))
"""Each ranged knob and the fixed field it replaces, in the order they are drawn."""


def _checked_range(params: ActuationParams, name: str, fixed: str):
    value = getattr(params, name)
    default = getattr(ActuationParams(), fixed)
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"env.actuation.{name}: need [lo, hi], got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"env.actuation.{name}: need finite lo <= hi, got {value!r}")
    if name == "delay_s_range" and lo < 0:
        raise ValueError(f"env.actuation.{name}: a delay must be >= 0, got {value!r}")
    if getattr(params, fixed) != default:
        raise ValueError(f"env.actuation.{name} replaces env.actuation.{fixed}: set one of them, "
                         f"not both ({fixed}={getattr(params, fixed)})")
    return lo, hi


class Actuator:
    """Turns the commanded wheels of each step into the executed ones."""

    def __init__(self, params: ActuationParams, step_seconds: float):
        for name in ("delay_steps", "delay_s", "noise_std"):
            value = getattr(params, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"env.actuation.{name}: must be a finite number >= 0, got {value}")
        self.ranges = {name: r for name, fixed in _RANGES
                       if (r := _checked_range(params, name, fixed)) is not None}
        self.base = params
        self.step_seconds = step_seconds
        if params.delay_s > 0 and round(params.delay_s / step_seconds) == 0:
            logging.getLogger(__name__).warning(
                "env.actuation.delay_s=%g is under half an env step (%.3f s) and rounds to no delay; "
                "use delay_steps, or a smaller env dt", params.delay_s, step_seconds)
        self._use(params)
        self._queue: deque[tuple[float, float]] = deque()

    def _use(self, params: ActuationParams) -> None:
        self.params = params
        self.delay = int(params.delay_steps) + int(round(params.delay_s / self.step_seconds))
        self.ideal = (self.delay == 0 and params.gain == 1.0 and params.trim == 0.0
                      and params.noise_std == 0.0)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Draw this episode's ranged knobs (in the order delay, gain, trim) from `rng`; until the
        first command arrives, the wheels stand still."""
        if self.ranges:
            if rng is None:
                raise ValueError("Actuator.reset: env.actuation has *_range fields; pass the env's RNG")
            drawn = {fixed: float(rng.uniform(*self.ranges[name]))
                     for name, fixed in _RANGES if name in self.ranges}
            self._use(replace(self.base, **drawn))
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
