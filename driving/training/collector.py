"""The training envs behind one face: one in-process env, or a vector env of spawned workers.

`num_envs=1, overlap=false` steps one env in the learner's process (today's lane
runs, bit for bit). Otherwise a gymnasium vector env (SAME_STEP autoreset) runs
the envs; with `overlap=true` it is asynchronous and the workspace splits each
step into `step_async` (the workers render and simulate) and `step_wait`, doing
its gradient updates in between, so env stepping and learning use both cores.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from driving.training.factory import make_env, make_vector_env


def episode_seed(seed: int, stream: int, index: int) -> int:
    """Independent, reproducible reset seeds: stream 0 trains, stream 1 evaluates."""
    return int(np.random.SeedSequence([seed, stream, index]).generate_state(1)[0])


def env_info(info: dict, k: int) -> dict:
    """Env k's entries of a vector env's batched info dict (masks `_key` dropped)."""
    out = {}
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}")
        if mask is not None and not mask[k]:
            continue
        out[key] = env_info(value, k) if isinstance(value, dict) else value[k]
    return out


@dataclass
class Steps:
    """One step of every env; for a finished episode, next_obs is the next episode's first
    observation and final_obs its true last one."""

    next_obs: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    infos: list[dict]
    final_obs: list[Any]


class Collector:
    def __init__(self, env_cfg: Any, reward_cfg: Any, obs_cfg: Any, num_envs: int, seed: int,
                 overlap: bool = False, asynchronous: bool = True):
        self.num_envs, self.seed = int(num_envs), int(seed)
        self.env: gym.Env | None = None
        self.vector: gym.vector.VectorEnv | None = None
        if self.num_envs == 1 and not overlap:
            self.env = make_env(env_cfg, reward_cfg, obs_cfg)
            self.observation_space, self.action_space = self.env.observation_space, self.env.action_space
        else:
            self.vector = make_vector_env(env_cfg, reward_cfg, obs_cfg, self.num_envs,
                                          asynchronous=overlap or asynchronous)
            self.observation_space = self.vector.single_observation_space
            self.action_space = self.vector.single_action_space
        self._resets = 0
        self._actions: np.ndarray | None = None

    def reset(self, resets_so_far: int) -> np.ndarray:
        """First observations; `resets_so_far` continues a resumed run's reset seeds."""
        self._resets = int(resets_so_far)
        if self.env is not None:
            return self._reset_one()[None]
        obs, _ = self.vector.reset(seed=episode_seed(self.seed, 0, self._resets))
        return obs

    def _reset_one(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=episode_seed(self.seed, 0, self._resets))
        return obs

    def random_actions(self) -> np.ndarray:
        return np.stack([self.action_space.sample() for _ in range(self.num_envs)])

    def expert_actions(self, expert: Any, noise: float, rng: np.random.Generator) -> np.ndarray:
        """The scripted expert's action for the in-process env, plus Gaussian noise of std
        `noise` half-widths of the action space, clipped to it; shape (1, action_dim)."""
        if self.env is None:
            raise RuntimeError("expert actions read the in-process env: train.num_envs=1, overlap=false")
        low, high = self.action_space.low, self.action_space.high
        action = np.asarray(expert.act(self.env), dtype=np.float64)
        if noise > 0:
            action = action + rng.normal(0.0, noise, action.shape) * (high - low) / 2
        return np.clip(action, low, high).astype(np.float32)[None]

    def step_async(self, actions: np.ndarray) -> None:
        if isinstance(self.vector, gym.vector.AsyncVectorEnv):
            self.vector.step_async(actions)
        self._actions = actions

    def step_wait(self) -> Steps:
        if self.vector is None:
            obs, reward, terminated, truncated, info = self.env.step(self._actions[0])
            final = [None]
            if terminated or truncated:
                self._resets += 1
                final = [obs]
                obs = self._reset_one()
            return Steps(obs[None], np.array([reward]), np.array([terminated]), np.array([truncated]),
                         [info], final)
        if isinstance(self.vector, gym.vector.AsyncVectorEnv):
            obs, reward, terminated, truncated, info = self.vector.step_wait()
        else:
            obs, reward, terminated, truncated, info = self.vector.step(self._actions)
        done = np.logical_or(terminated, truncated)
        infos, final = [], []
        for k in range(self.num_envs):
            if done[k]:
                infos.append(env_info(info["final_info"], k))
                final.append(info["final_obs"][k])
            else:
                infos.append(env_info(info, k))
                final.append(None)
        return Steps(obs, reward, terminated, truncated, infos, final)

    def call(self, name: str, *args: Any) -> None:
        """Call a method of every env (curriculum hooks)."""
        if self.vector is not None:
            self.vector.call(name, *args)
        else:
            getattr(self.env.unwrapped, name)(*args)

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
        if self.vector is not None:
            self.vector.close()
