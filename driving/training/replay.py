"""A preallocated replay buffer that stores each frame once.

Frames of an episode lie in consecutive slots of a ring: slot i holds the
observation at which action[i] was taken, and the next observation is slot
i + 1. When an episode ends, its true final observation takes the following
slot, which starts no transition (`valid` is False there), and the next
episode begins one slot further on. So a frame costs one slot whether it is
an observation, a next observation or both, and episode ends keep the truth:
`terminated` apart from `truncated` (only `terminated` stops bootstrapping).

Images stay uint8; vectors are float32. The buffer says how much memory it
needs before it allocates, and refuses a size that will not fit.

Frame stacks (`frame_stack=k`, observations HxWx(c*k) from StackFrames, newest
frame last) are stored as their newest frame only, with the frame's position in
its episode: a sample rebuilds each stack from the k - 1 slots before it (the
episode's first frame repeated before it starts, as StackFrames does), so a
stack costs one frame of memory, not k. Overwriting the oldest slot also retires
the k - 1 slots after it whose stacks reach back into it.
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

import numpy as np
import torch

from driving.files import available_memory

log = logging.getLogger(__name__)


class Batch(NamedTuple):
    obs: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray
    discount: np.ndarray | None = None
    """Per-transition bootstrap discount (gamma^k of an n-step return); None: the agent's own."""


def _obs_dtype(obs_dtype: Any) -> np.dtype:
    dtype = np.dtype(obs_dtype)
    return dtype if dtype == np.uint8 else np.dtype(np.float32)


def _frame_shape(obs_shape: tuple[int, ...], frame_stack: int) -> tuple[int, ...]:
    """What one slot stores: the observation, or the newest frame of a stack of k."""
    k = int(frame_stack)
    if k < 1:
        raise ValueError(f"replay frame_stack must be >= 1, got {frame_stack}")
    if k == 1:
        return obs_shape
    if len(obs_shape) != 3 or obs_shape[-1] % k:
        raise ValueError(f"replay frame_stack={k} needs HxWx(c*{k}) observations, got {obs_shape}")
    return (*obs_shape[:-1], obs_shape[-1] // k)


class ReplayBuffer:
    def __init__(self, obs_shape: tuple[int, ...], obs_dtype: Any, action_dim: int,
                 capacity: int, seed: int = 0, max_memory_fraction: float = 0.9,
                 n_step: int = 1, discount: float = 0.99, frame_stack: int = 1):
        if capacity < 2:
            raise ValueError(f"replay capacity must be at least 2, got {capacity}")
        if n_step < 1:
            raise ValueError(f"replay n_step must be >= 1, got {n_step}")
        self.n_step, self.discount = int(n_step), float(discount)
        self.obs_shape = tuple(obs_shape)
        self.obs_dtype = _obs_dtype(obs_dtype)
        self.capacity = int(capacity)
        self.frame_stack = int(frame_stack)
        frame_shape = _frame_shape(self.obs_shape, self.frame_stack)
        need = self.bytes_needed(self.obs_shape, self.obs_dtype, action_dim, self.capacity,
                                 self.frame_stack)
        free = available_memory()
        # a slot holds one frame: say so for stacks (the observation is k of them)
        stacked = f" (stacks of {self.frame_stack} rebuilt when sampled)" if self.frame_stack > 1 else ""
        log.info("replay: %d slots of %s %s%s need %.2f GB (%.2f GB available)",
                 self.capacity, frame_shape, self.obs_dtype, stacked, need / 1e9, free / 1e9)
        if need > max_memory_fraction * free:
            raise MemoryError(
                f"replay buffer of capacity {self.capacity} needs {need / 1e9:.2f} GB, but only "
                f"{free / 1e9:.2f} GB is available ({max_memory_fraction:.0%} may be used): "
                "lower replay.capacity"
            )
        self.obs = np.empty((self.capacity, *frame_shape), dtype=self.obs_dtype)
        # each slot's position in its episode (frame stacks only: how far back its stack reaches)
        self.pos = np.zeros(self.capacity if self.frame_stack > 1 else 0, dtype=np.int32)
        self._pos = 0  # the newest frame's position in its episode
        self.action = np.zeros((self.capacity, action_dim), dtype=np.float32)
        self.reward = np.zeros(self.capacity, dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=np.float32)
        self.valid = np.zeros(self.capacity, dtype=bool)
        self.rng = np.random.default_rng(seed)
        self._head = -1  # slot of the newest frame; -1 before the first episode
        self._filled = 0  # slots ever written, at most capacity
        self._num_valid = 0
        self._open = False  # an episode is running and its latest frame is at _head

    @staticmethod
    def bytes_needed(obs_shape: tuple[int, ...], obs_dtype: Any, action_dim: int,
                     capacity: int, frame_stack: int = 1) -> int:
        return capacity * ReplayBuffer.bytes_per_slot(obs_shape, obs_dtype, action_dim,
                                                      frame_stack)

    @staticmethod
    def bytes_per_slot(obs_shape: tuple[int, ...], obs_dtype: Any, action_dim: int,
                       frame_stack: int = 1) -> int:
        frame = int(np.prod(_frame_shape(tuple(obs_shape), frame_stack)))
        frame *= _obs_dtype(obs_dtype).itemsize
        # action (float32), reward (float32), terminated (float32), valid (bool); a stack's
        # position in its episode (int32)
        return frame + 4 * action_dim + 4 + 4 + 1 + (4 if frame_stack > 1 else 0)

    def __len__(self) -> int:
        """Number of transitions that can be sampled."""
        return self._num_valid

    def _write_frame(self, obs: np.ndarray, pos: int) -> None:
        self._head = (self._head + 1) % self.capacity
        self._filled = min(self._filled + 1, self.capacity)
        # The overwritten slot no longer starts a transition.
        self._retire(self._head)
        if self.frame_stack > 1:
            # the slots after it whose stacks reach back into it (the oldest episode's) neither
            for back in range(1, self.frame_stack):
                slot = (self._head + back) % self.capacity
                if self.pos[slot] >= back:
                    self._retire(slot)
            self.pos[self._head] = pos
            obs = obs[..., -self.obs.shape[-1]:]  # the newest frame of the stack
        self.obs[self._head] = obs
        self._pos = pos

    def _retire(self, slot: int) -> None:
        if self.valid[slot]:
            self.valid[slot] = False
            self._num_valid -= 1

    def _stacks(self, idx: np.ndarray) -> np.ndarray:
        """Observations at slots idx: the stored frames, or rebuilt stacks (oldest first)."""
        if self.frame_stack == 1:
            return self.obs[idx]
        import cv2  # merges a stack's frames along the channels 5-10x faster than numpy here

        pos = self.pos[idx]
        sources = [(idx - np.minimum(back, pos)) % self.capacity
                   for back in range(self.frame_stack - 1, -1, -1)]
        out = np.empty((len(idx), *self.obs_shape), dtype=self.obs.dtype)
        for i in range(len(idx)):
            cv2.merge([self.obs[source[i]] for source in sources], dst=out[i])
        return out

    def start_episode(self, obs: np.ndarray) -> None:
        """Store the first observation of an episode (after env.reset)."""
        self._write_frame(obs, 0)
        self._open = True

    def add(self, action: np.ndarray, reward: float, next_obs: np.ndarray, terminated: bool,
            truncated: bool) -> None:
        """Store one step: the action taken at the latest frame and what followed."""
        if not self._open:
            raise RuntimeError("replay: call start_episode(obs) after each env reset, before add")
        slot = self._head
        self.action[slot] = action
        self.reward[slot] = reward
        self.terminated[slot] = float(terminated)
        self._write_frame(next_obs, self._pos + 1)
        self.valid[slot] = True
        self._num_valid += 1
        if terminated or truncated:
            self._open = False

    def sample(self, batch_size: int) -> Batch:
        if self._num_valid == 0:
            raise RuntimeError("replay: no transitions to sample yet")
        idx = self.rng.integers(0, self._filled, size=batch_size)
        bad = ~self.valid[idx]
        # Invalid slots (episode ends, the newest frame) are few: redraw them.
        while bad.any():
            idx[bad] = self.rng.integers(0, self._filled, size=int(bad.sum()))
            bad = ~self.valid[idx]
        if self.n_step > 1:
            return self._n_step_batch(idx)
        next_idx = (idx + 1) % self.capacity
        return Batch(self._stacks(idx), self.action[idx], self.reward[idx],
                     self._stacks(next_idx), self.terminated[idx])

    def _n_step_batch(self, idx: np.ndarray) -> Batch:
        """n-step returns from slots idx: follow each episode's consecutive slots for up to
        n transitions, stopping after a termination and at an episode's end (its final frame
        starts no transition) or at the newest frame, then bootstrap with gamma^k."""
        ret = self.reward[idx].astype(np.float64)
        discount = np.full(len(idx), self.discount)
        last = idx.copy()
        going = self.terminated[idx] == 0
        for _ in range(self.n_step - 1):
            nxt = (last + 1) % self.capacity
            going &= self.valid[nxt]
            if not going.any():
                break
            ret[going] += discount[going] * self.reward[nxt[going]]
            discount[going] *= self.discount
            last[going] = nxt[going]
            going &= self.terminated[nxt] == 0
        return Batch(self._stacks(idx), self.action[idx], ret.astype(np.float32),
                     self._stacks((last + 1) % self.capacity), self.terminated[last],
                     discount.astype(np.float32))

    # -- state -------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue: arrays as tensors (no copies), counters, RNG."""
        n = self._filled
        stack = {} if self.frame_stack == 1 else {
            "frame_stack": self.frame_stack, "pos": torch.from_numpy(self.pos[:n]),
            "episode_pos": self._pos}
        return {
            **stack,
            "obs": torch.from_numpy(self.obs[:n]),
            "action": torch.from_numpy(self.action[:n]),
            "reward": torch.from_numpy(self.reward[:n]),
            "terminated": torch.from_numpy(self.terminated[:n]),
            "valid": torch.from_numpy(self.valid[:n]),
            "capacity": self.capacity,
            "head": self._head,
            "filled": self._filled,
            "open": self._open,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"replay: the saved buffer has capacity {int(state['capacity'])}, "
                             f"this one {self.capacity}: resume with the same replay.capacity")
        saved_stack = int(state.get("frame_stack", 1))
        if saved_stack != self.frame_stack:
            raise ValueError(f"replay: the saved buffer stores frame stacks of {saved_stack}, "
                             f"this one {self.frame_stack}: resume with the same obs.frame_stack")
        n, head = int(state["filled"]), int(state["head"])
        if not (0 <= n <= self.capacity and -1 <= head < self.capacity and (head >= 0 or n == 0)):
            raise ValueError(f"replay: the saved buffer's filled={n} / head={head} do not fit its "
                             f"capacity {self.capacity}")
        names = ("obs", "action", "reward", "terminated", "valid")
        for name in names + (("pos",) if self.frame_stack > 1 else ()):
            getattr(self, name)[:n] = state[name].numpy()
        self._pos = int(state.get("episode_pos", 0))
        self.valid[n:] = False
        self._head, self._filled, self._open = head, n, bool(state["open"])
        self._num_valid = int(self.valid.sum())
        self.rng.bit_generator.state = state["rng"]

    def rng_state(self) -> dict[str, Any]:
        return self.rng.bit_generator.state

    def set_rng_state(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state


class VectorReplay:
    """One ReplayBuffer ring per env of a vector env, sampled as one buffer.

    Each ring keeps its env's episodes contiguous (one slot per frame, the truth
    about episode ends); a batch draws from the rings in proportion to their
    sizes. With one env it is that env's ring, sampled exactly as a ReplayBuffer.
    """

    def __init__(self, num_envs: int, obs_shape: tuple[int, ...], obs_dtype: Any, action_dim: int,
                 capacity: int, seed: int = 0, n_step: int = 1, discount: float = 0.99,
                 frame_stack: int = 1):
        if num_envs < 1:
            raise ValueError(f"replay: num_envs must be >= 1, got {num_envs}")
        per = max(2, int(capacity) // num_envs)
        seeds = [seed] if num_envs == 1 else [seed + k for k in range(num_envs)]
        self.buffers = [ReplayBuffer(obs_shape, obs_dtype, action_dim, per, seed=s, n_step=n_step,
                                     discount=discount, frame_stack=frame_stack) for s in seeds]
        self.rng = np.random.default_rng([seed, num_envs])

    def __len__(self) -> int:
        return sum(len(b) for b in self.buffers)

    def start_episode(self, env: int, obs: np.ndarray) -> None:
        self.buffers[env].start_episode(obs)

    def add(self, env: int, action: np.ndarray, reward: float, next_obs: np.ndarray,
            terminated: bool, truncated: bool) -> None:
        self.buffers[env].add(action, reward, next_obs, terminated, truncated)

    def sample(self, batch_size: int) -> Batch:
        if len(self.buffers) == 1:
            return self.buffers[0].sample(batch_size)
        sizes = np.array([len(b) for b in self.buffers], dtype=np.float64)
        counts = self.rng.multinomial(batch_size, sizes / sizes.sum())
        parts = [b.sample(int(c)) for b, c in zip(self.buffers, counts, strict=True) if c > 0]
        return Batch(*(None if field[0] is None else np.concatenate(field)
                       for field in zip(*parts, strict=True)))

    def state_dict(self) -> dict[str, Any]:
        return {"buffers": [b.state_dict() for b in self.buffers], "rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if len(state["buffers"]) != len(self.buffers):
            raise ValueError(f"replay: the saved replay has {len(state['buffers'])} rings, this run "
                             f"{len(self.buffers)}: resume with the same train.num_envs")
        for buffer, saved in zip(self.buffers, state["buffers"], strict=True):
            buffer.load_state_dict(saved)
        self.rng.bit_generator.state = state["rng"]

    def rng_state(self) -> dict[str, Any]:
        return {"buffers": [b.rng_state() for b in self.buffers], "rng": self.rng.bit_generator.state}

    def set_rng_state(self, state: dict[str, Any]) -> None:
        for buffer, saved in zip(self.buffers, state["buffers"], strict=True):
            buffer.set_rng_state(saved)
        self.rng.bit_generator.state = state["rng"]
