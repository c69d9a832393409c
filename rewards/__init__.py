"""Reward shaping for duckdrive, kept outside the envs.

Envs fill a `StepState` each step; a reward built from `conf/reward/*.yaml`
turns it into `(total, terms)`. Importing this package has no side effects and
imports nothing from `driving` (see rewards/state.py).
"""

from rewards.base import Outcome, Reward, RewardTerm, TerminalOverride, WeightedSum
from rewards.epuck import epuck_reward, range_to_reading
from rewards.goal import goal_reward
from rewards.lane import lane_reward
from rewards.progress import progress_reward
from rewards.registry import REWARDS, make_reward
from rewards.state import StepState
from rewards.tile_penalty import TileVisits, tile_penalty_reward

__all__ = [
    "REWARDS",
    "Outcome",
    "Reward",
    "RewardTerm",
    "StepState",
    "TerminalOverride",
    "TileVisits",
    "WeightedSum",
    "epuck_reward",
    "goal_reward",
    "lane_reward",
    "make_reward",
    "progress_reward",
    "range_to_reading",
    "tile_penalty_reward",
]
