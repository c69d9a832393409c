"""Reward terms and the two ways they compose.

A *term* is a small object that maps one `StepState` to one number and may keep a
little state of its own across an episode (tile visits, sliding windows); the env
calls `reset()` on every env reset. Each term returns a value whose sign already
says good (+) or bad (-), so every weight is a plain, non-negative importance:
`beta = 10` reads "ten times |l|, as a penalty", with no sign hidden in the config.

A *reward* is what a `conf/reward/*.yaml` instantiates and the env holds. It has
`reset()`, `compute(state) -> (total, terms)` with `terms` the weighted value of
every named term (what the env puts into `info["reward_terms"]`), and
`__call__(state) -> total`. Each call to either advances the terms' state exactly
once, so the env must call one of them once per step, never both.

The key set of `terms` is the same on every step (a term that does not fire
reports 0.0), so loggers can average per key without gaps, and
`sum(terms.values()) == total` always holds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Protocol, runtime_checkable

from rewards.state import StepState


@runtime_checkable
class RewardTerm(Protocol):
    """One shaping term: a number per step, plus optional per-episode state."""

    def reset(self) -> None:
        """Forget everything from the previous episode."""

    def __call__(self, state: StepState) -> float:
        """Value of the term for this step (unweighted, signed: + is good)."""


@runtime_checkable
class Reward(Protocol):
    """What the env holds: a total per step and its per-term breakdown."""

    def reset(self) -> None:
        """Forget everything from the previous episode."""

    def compute(self, state: StepState) -> tuple[float, dict[str, float]]:
        """(total, weighted value of each named term); advances state once."""

    def __call__(self, state: StepState) -> float:
        """The total alone; advances state once, like `compute`."""


class WeightedSum:
    """`total = sum_k weights[k] * terms[k](state)`: the generic composition.

    Every term is called on every step, zero-weighted ones included, so stateful
    terms never miss a step when a sweep sets their weight to 0.
    """

    def __init__(self, terms: Mapping[str, RewardTerm], weights: Mapping[str, float]) -> None:
        if set(terms) != set(weights):
            # A silently missing weight would drop a term from a run unnoticed.
            raise ValueError(
                f"reward terms {sorted(terms)} and weights {sorted(weights)} must name the same keys"
            )
        self.terms = dict(terms)
        self.weights = {name: float(weights[name]) for name in self.terms}

    @property
    def needs(self) -> frozenset[str]:
        """StepState fields that cost the env extra work and some term reads."""
        return frozenset().union(*(getattr(t, "needs", ()) for t in self.terms.values()))

    def reset(self) -> None:
        for term in self.terms.values():
            term.reset()

    def compute(self, state: StepState) -> tuple[float, dict[str, float]]:
        values = {
            name: self.weights[name] * float(term(state)) for name, term in self.terms.items()
        }
        return sum(values.values()), values

    def __call__(self, state: StepState) -> float:
        return self.compute(state)[0]

    def __repr__(self) -> str:
        parts = ", ".join(f"{w:g}*{name}" for name, w in self.weights.items())
        return f"WeightedSum({parts})"


_BOOL_FIELDS = frozenset(f.name for f in fields(StepState) if f.type in ("bool", bool))


@dataclass(frozen=True)
class Outcome:
    """A terminal event: when `state.<flag>` is true, the step is worth `value`."""

    key: str
    """Name under which the value is reported in `terms`."""
    flag: str
    """A boolean StepState field, e.g. "collided", "off_road", "reached_goal"."""
    value: float
    """What the step is worth when the flag is set (replaces the dense reward)."""

    def __post_init__(self) -> None:
        if self.flag not in _BOOL_FIELDS:
            raise ValueError(
                f"outcome {self.key!r}: {self.flag!r} is not a boolean StepState field "
                f"(one of {sorted(_BOOL_FIELDS)})"
            )


TERMINAL_MODES = ("replace", "add")


class TerminalOverride:
    """A dense reward whose value is replaced (or, with terminal="add", offset) on terminal steps.

    gym-duckietown returns -1000 instead of the shaped reward on the step the
    robot leaves the road; the TD3 navigation seed returns +100 / -100 instead of
    `v - |omega|` at the goal or on a collision. Outcomes are checked in order and
    the first whose flag is set wins, so the values never stack. The dense terms
    are still computed on terminal steps (their state advances once per step) and
    are reported as 0.0 there, keeping `sum(terms) == total`.

    terminal="add": the terminal value is a penalty added to the step's dense
    reward, which is kept. A replacement of -1000 dwarfs any discounted return of
    driving (1.2 / (1 - 0.99) = 120) and ranks standing still above a policy that
    drives and then fails; an added, moderate penalty keeps the ranking.
    """

    def __init__(self, dense: Reward, outcomes: Sequence[Outcome], terminal: str = "replace") -> None:
        keys = [o.key for o in outcomes]
        if len(set(keys)) != len(keys):
            raise ValueError(f"outcome keys must be unique, got {keys}")
        if terminal not in TERMINAL_MODES:
            raise ValueError(f"reward.terminal: {terminal!r} is not one of {TERMINAL_MODES}")
        self.dense = dense
        self.outcomes = tuple(outcomes)
        self.terminal = terminal

    @property
    def needs(self) -> frozenset[str]:
        return frozenset(getattr(self.dense, "needs", ()))

    def reset(self) -> None:
        self.dense.reset()

    def compute(self, state: StepState) -> tuple[float, dict[str, float]]:
        total, terms = self.dense.compute(state)
        fired = next((o for o in self.outcomes if getattr(state, o.flag)), None)
        if fired is not None and self.terminal == "replace":
            terms = dict.fromkeys(terms, 0.0)
            total = fired.value
        elif fired is not None:
            total += fired.value
        for outcome in self.outcomes:
            terms[outcome.key] = outcome.value if outcome is fired else 0.0
        return total, terms

    def __call__(self, state: StepState) -> float:
        return self.compute(state)[0]

    def __repr__(self) -> str:
        parts = ", ".join(f"{o.key}={o.value:g} if {o.flag}" for o in self.outcomes)
        return f"TerminalOverride({self.dense!r}; {parts})"
