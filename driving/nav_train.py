"""Goal-navigation training with several robots feeding one replay, through gymnasium.vector.

The e-puck seed's "several robots to one supervisor": `nav.num_envs` envs run
side by side (AsyncVectorEnv with spawned workers, or SyncVectorEnv), every
robot's transitions go to the same replay (one ring per robot, so each ring
keeps its episodes contiguous, sampled in proportion to their sizes), and one
agent learns from it. Beside what driving/workspace.py does, this loop has the
navigation seeds' extras: exploration noise decaying linearly from
`nav.noise_start` to `nav.noise_end` (seed 000: 1.0 -> 0.1), the goal-distance
curriculum driven by the run's step count, and evaluation over fixed seeded
scenarios (driving/nav_evaluate.py) whose goal / collision / time-out rates form
the learning curve in eval.jsonl.

Run folder: train.jsonl (one record per finished episode), eval.jsonl (one per
evaluation), checkpoints/latest.pt (agent state_dict, step, resolved config, in
the workspace's format), results.json and videos/ of the final evaluation.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import time
from collections import deque
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from driving import checkpoint
from driving.agents.networks import obs_kind
from driving.logger import Logger
from driving.nav_evaluate import agent_policy, evaluate_navigation, make_eval_env, scenario_seeds
from driving.replay import Batch, ReplayBuffer
from driving.video import VideoRecorder
from driving.workspace import set_global_state

log = logging.getLogger(__name__)


def _plain(node: Any) -> Any:
    return OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node


def make_vector_env(env_cfg: Any, reward_cfg: Any, num_envs: int, asynchronous: bool = True
                    ) -> gym.vector.VectorEnv:
    """num_envs copies of the env; the reward travels as its config and each worker builds it.

    Workers are spawned, not forked (a fork of a process holding an EGL context
    can hang), and the "module:id" form makes a spawned worker import the module
    that registers the id. Autoreset is SAME_STEP: a finished episode's true final
    observation comes in info["final_obs"].
    """
    env_cfg = _plain(env_cfg)
    kwargs = dict(env_cfg.get("kwargs") or {})
    if reward_cfg is not None:
        kwargs["reward"] = _plain(reward_cfg)
    make = functools.partial(gym.make, f"driving.envs:{env_cfg['id']}",
                             max_episode_steps=env_cfg.get("max_episode_steps"), **kwargs)
    mode = gym.vector.AutoresetMode.SAME_STEP
    if asynchronous:
        return gym.vector.AsyncVectorEnv([make] * num_envs, context="spawn", autoreset_mode=mode)
    return gym.vector.SyncVectorEnv([make] * num_envs, autoreset_mode=mode)


class MultiReplay:
    """One ReplayBuffer ring per robot, sampled as one buffer."""

    def __init__(self, num: int, obs_shape, obs_dtype, action_dim: int, capacity: int, seed: int):
        per = max(2, int(capacity) // num)
        self.buffers = [ReplayBuffer(obs_shape, obs_dtype, action_dim, per, seed=seed + k)
                        for k in range(num)]
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return sum(len(b) for b in self.buffers)

    def sample(self, batch_size: int) -> Batch:
        sizes = np.array([len(b) for b in self.buffers], dtype=np.float64)
        counts = self.rng.multinomial(batch_size, sizes / sizes.sum())
        parts = [b.sample(int(c)) for b, c in zip(self.buffers, counts, strict=True) if c > 0]
        return Batch(*(np.concatenate(field) for field in zip(*parts, strict=True)))


def build_agent(cfg: DictConfig, obs_space, action_space):
    algo = OmegaConf.to_container(cfg.algo, resolve=True)
    algo.update(obs_shape=list(obs_space.shape), obs_kind=obs_kind(obs_space.shape, obs_space.dtype),
                action_low=action_space.low.astype(float).tolist(),
                action_high=action_space.high.astype(float).tolist())
    if cfg.nav.get("hidden"):
        algo["vector_hidden"] = [int(w) for w in cfg.nav.hidden]  # seed 000 publishes 800-600
    return instantiate(algo, _convert_="all")


def noise_at(step: int, start: float, end: float, decay_steps: int) -> float:
    if decay_steps <= 0:
        return end
    return start + (end - start) * min(1.0, step / decay_steps)


def train(cfg: DictConfig, run_dir: str | Path) -> dict[str, float]:
    """Train to train.total_steps (all robots' steps together); return the final evaluation."""
    run_dir = Path(run_dir)
    nav = cfg.nav
    set_global_state(cfg.seed, cfg.train.num_threads)
    n = int(nav.num_envs)
    envs = make_vector_env(cfg.env, cfg.get("reward"), n, bool(nav.asynchronous))
    eval_env = make_eval_env(cfg.env, cfg.get("reward"), render_mode="rgb_array")
    obs_space, action_space = envs.single_observation_space, envs.single_action_space
    agent = build_agent(cfg, obs_space, action_space)
    replay = MultiReplay(n, obs_space.shape, obs_space.dtype, action_space.shape[0],
                         int(cfg.replay.capacity), seed=int(cfg.seed))
    config = OmegaConf.to_container(cfg, resolve=True)
    logger = Logger(run_dir, cfg.logger, config)
    rng = np.random.default_rng(cfg.seed)
    total, start_steps = int(cfg.train.total_steps), int(cfg.train.start_steps)
    updates_per_step = float(cfg.train.updates_per_step)
    eval_every, curriculum_steps = int(nav.eval_every), int(nav.get("curriculum_steps") or 0)
    eval_seeds = scenario_seeds(int(nav.eval_scenarios), int(nav.scenario_seed))

    def evaluate(step: int, seeds, video=None, episodes=0):
        result = evaluate_navigation(eval_env, agent_policy(agent), seeds, video, episodes,
                                     video_name=f"step_{step:08d}")
        summary = result.summary()
        logger.log("eval", {**summary, "wall_s": time.perf_counter() - t_start}, step)
        log.info("eval at step %d: goal %.0f%%, collision %.0f%%, time-out %.0f%%", step,
                 100 * summary["goal_rate"], 100 * summary["collision_rate"],
                 100 * summary["timeout_rate"])
        return summary, result

    t_start = time.perf_counter()
    obs, _ = envs.reset(seed=int(cfg.seed))
    for k in range(n):
        replay.buffers[k].start_episode(obs[k])
    returns, lengths = np.zeros(n), np.zeros(n, dtype=int)
    recent = deque(maxlen=100)
    step, episodes, next_eval, owed_updates = 0, 0, eval_every, 0.0
    metrics_sum: dict[str, float] = {}
    metrics_count = 0
    while step < total:
        if curriculum_steps > 0 and step % max(n, 500 // n * n) == 0:
            envs.call("set_curriculum_progress", min(1.0, step / curriculum_steps))
        agent.exploration_noise = noise_at(step, float(nav.noise_start), float(nav.noise_end),
                                           int(nav.noise_decay_steps))
        if step < start_steps:
            actions = rng.uniform(action_space.low, action_space.high, (n, *action_space.shape))
        else:
            actions = agent.act(obs, explore=True)
        actions = actions.astype(np.float32)
        next_obs, rewards, terminated, truncated, info = envs.step(actions)
        step += n
        for k in range(n):
            done = bool(terminated[k] or truncated[k])
            final = info["final_obs"][k] if done else next_obs[k]
            replay.buffers[k].add(actions[k], float(rewards[k]), final, bool(terminated[k]),
                                  bool(truncated[k]))
            returns[k] += rewards[k]
            lengths[k] += 1
            if done:
                fi = info["final_info"]
                outcome = ("goal" if fi["reached_goal"][k] else
                           "collision" if fi["collided"][k] else "timeout")
                recent.append(outcome)
                episodes += 1
                record = {"episode": episodes, "episode_reward": float(returns[k]),
                          "episode_length": int(lengths[k]), "outcome": outcome,
                          "goal_rate_100": recent.count("goal") / len(recent),
                          "collision_rate_100": recent.count("collision") / len(recent),
                          "exploration_noise": agent.exploration_noise,
                          "steps_per_s": step / (time.perf_counter() - t_start)}
                if metrics_count:
                    record.update({key: v / metrics_count for key, v in metrics_sum.items()})
                    metrics_sum, metrics_count = {}, 0
                logger.log("train", record, step)
                replay.buffers[k].start_episode(next_obs[k])
                returns[k], lengths[k] = 0.0, 0
        obs = next_obs
        if step >= start_steps and len(replay) >= agent.batch_size:
            owed_updates += updates_per_step * n
            while owed_updates >= 1:
                for key, value in agent.update(replay.sample(agent.batch_size)).items():
                    metrics_sum[key] = metrics_sum.get(key, 0.0) + value
                metrics_count += 1
                owed_updates -= 1
        if step >= next_eval:
            evaluate(step, eval_seeds)
            next_eval += eval_every
            checkpoint.save(run_dir / "checkpoints" / "latest.pt",
                            {"agent": agent.state_dict(), "step": step, "config": config})
    train_wall = time.perf_counter() - t_start
    envs.close()

    final_seeds = scenario_seeds(int(nav.final_scenarios), int(nav.scenario_seed))
    video = VideoRecorder(run_dir / "videos", fps=10, max_frames=600)
    summary, result = evaluate(step, final_seeds, video, int(nav.get("video_episodes", 3)))
    checkpoint.save(run_dir / "checkpoints" / "latest.pt",
                    {"agent": agent.state_dict(), "step": step, "config": config})
    out = {**summary, "steps": step, "episodes": episodes, "train_wall_s": train_wall,
           "num_envs": n}
    (run_dir / "results.json").write_text(json.dumps(
        {"summary": out, "episodes": result.as_records()}, indent=1, default=float))
    logger.close()
    eval_env.close()
    log.info("trained %d steps (%d episodes) in %.0f s", step, episodes, train_wall)
    return {k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in out.items()}
