"""The tile penalty: the paper's equations 6 and 7 (section 3.5).

    r_t = alpha * v.d + delta * T_t^i - beta * |l| + gamma * C
    T_t^i = R            if i is a new tile
          = -N_{t-1}^i   otherwise

The paper added T because the lane reward alone let the robot spin in place in
the lane centre forever; its constants are alpha, delta, beta, gamma, R =
1, 0.2, -10, 40, 500 (beta = -10 is the coefficient of |l|: see the sign
convention in rewards/lane.py; here beta = 10).

What "visited" and N mean is not pinned down by the paper, so here it is:

* A *tile* is the (i, j) in StepState.tile. An *entry* is a step whose tile
  differs from the previous step's (this term keeps its own previous tile and
  reads `new_tile` only on the first step after reset). Steps off the map
  (tile None) are worth T = 0, and coming back counts as an entry.
* The *start tile* is counted as visited at reset and never pays R: the robot
  did nothing to reach it. The first state after reset names it, or, where that
  state has `new_tile` set (the first step already crossed into another tile,
  which then is a genuine entry and pays R), its `prev_tile`.
* mode "every_step" (default): T is paid on every step. The first step on a
  tile never visited this episode pays R; every other step pays -N, where N is
  the number of steps already spent on that tile this episode (all visits
  together, not counting this step). This is the paper's text, "penalizing it
  linearly with respect to time for being in the same tile", and it agrees with
  what the paper saw: with R = 500 and delta = 0.2, k steps on one tile sum to
  delta * (R - k(k-1)/2), which turns negative after 32 steps: the reason
  the paper's policy learned to end episodes early by leaving the lane
  (section 4.4).
* mode "on_entry": T is paid only on the step a tile is entered (0 on the
  other steps): R on the first entry this episode, -N on a re-entry, N being
  the number of earlier entries (the start tile counts as one). A gentler
  reading that only punishes driving in circles.
"""

from __future__ import annotations

from rewards.base import Reward, TerminalOverride, WeightedSum
from rewards.lane import lane_outcomes, lane_terms
from rewards.state import StepState

TILE_MODES = ("every_step", "on_entry")

Tile = tuple[int, int]


class TileVisits:
    """T_t^i of equation 7, with the episode's tile bookkeeping."""

    def __init__(self, R: float = 500.0, mode: str = "every_step") -> None:
        if mode not in TILE_MODES:
            raise ValueError(f"tile mode must be one of {TILE_MODES}, got {mode!r}")
        self.R = float(R)
        self.mode = mode
        self.reset()

    def reset(self) -> None:
        self._entries: dict[Tile, int] = {}
        self._steps: dict[Tile, int] = {}
        self._prev_tile: Tile | None = None
        self._at_start = True

    @property
    def tile_entries(self) -> dict[Tile, int]:
        """Entries into each tile this episode (the start tile counts as one)."""
        return dict(self._entries)

    @property
    def tile_steps(self) -> dict[Tile, int]:
        """Steps spent on each tile this episode."""
        return dict(self._steps)

    def __call__(self, state: StepState) -> float:
        tile = None if state.tile is None else (int(state.tile[0]), int(state.tile[1]))
        if self._at_start:
            self._at_start = False
            # The tile reset placed the robot on: visited, but not earned. Where the first step
            # already crossed into another tile, that is the previous step's.
            start = tile if not state.new_tile else state.prev_tile
            if start is not None:
                start = (int(start[0]), int(start[1]))
                self._entries[start] = 1
                self._prev_tile = start
        if tile is None:
            self._prev_tile = None
            return 0.0

        entered = tile != self._prev_tile
        self._prev_tile = tile
        earlier_entries = self._entries.get(tile, 0)
        steps_before = self._steps.get(tile, 0)
        if entered:
            self._entries[tile] = earlier_entries + 1
        self._steps[tile] = steps_before + 1

        if entered and earlier_entries == 0:
            return self.R
        if self.mode == "every_step":
            return -float(steps_before)
        return -float(earlier_entries) if entered else 0.0


def tile_penalty_reward(
    alpha: float = 1.0,
    beta: float = 10.0,
    gamma: float = 40.0,
    delta: float = 0.2,
    R: float = 500.0,
    mode: str = "every_step",
    off_road_value: float = -1000.0,
    collision_value: float = -1000.0,
    terminal: str = "replace",
) -> Reward:
    """Equation 6: the lane reward plus delta * T, with the lane reward's terminals.

    Term keys: lane_speed, lane_dist, proximity, tile (delta * T), collision, off_road.
    """
    terms, weights = lane_terms(alpha, beta, gamma)
    terms["tile"] = TileVisits(R=R, mode=mode)
    weights["tile"] = delta
    return TerminalOverride(
        WeightedSum(terms, weights), lane_outcomes(off_road_value, collision_value),
        terminal,
    )


def driving_tile_penalty_reward(
    alpha: float = 1.0,
    beta: float = 3.0,
    gamma: float = 40.0,
    delta: float = 0.2,
    R: float = 500.0,
    mode: str = "every_step",
    off_road_value: float = -10.0,
    collision_value: float = -10.0,
    terminal: str = "add",
) -> Reward:
    """The paper's tile penalty (equations 6-7, delta * T) on the recipe's reward (terminal
    penalty added, beta 3), so a comparison with `reward="driving"` isolates the tile term."""
    return tile_penalty_reward(alpha, beta, gamma, delta, R, mode, off_road_value,
                               collision_value, terminal)
