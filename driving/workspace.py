"""The workspace owns a training run: env, agent, replay, logger, videos, checkpoints.

Built from the composed Hydra config (`conf/train.yaml`); everything a run
writes goes into its run folder:

    train.jsonl eval.jsonl    one record per training episode / per evaluation
    checkpoints/latest.pt     agent, optimisers, counters, RNG states, resolved config
    checkpoints/replay.pt     the replay buffer, only with replay.save=true
    videos/step_00005000.mp4  one episode of each evaluation, named by step (eval.video=true)
    wandb/                    the wandb run (offline unless WANDB_MODE says otherwise)

`train.resume=true` continues the run whose folder this is, from its last
checkpoint (a run with no checkpoint yet starts afresh, with a warning). The
episode in flight at the checkpoint is lost: training goes on with a new one.
"""

from __future__ import annotations

import logging
import math
import os
import random
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

from driving import checkpoint
from driving.agents.networks import obs_kind
from driving.envs.factory import make_env
from driving.logger import Logger
from driving.replay import ReplayBuffer
from driving.video import VideoRecorder

log = logging.getLogger(__name__)


def _hydra_run_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def _episode_seed(seed: int, stream: int, index: int) -> int:
    """Independent, reproducible reset seeds: stream 0 trains, stream 1 evaluates."""
    return int(np.random.SeedSequence([seed, stream, index]).generate_state(1)[0])


def _sweep_threads() -> int | None:
    """One torch thread per job in a multirun (jobs run side by side); None otherwise."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN:
        return 1
    return None


def set_global_state(seed: int, num_threads: int | None) -> None:
    """Per job: multirun jobs share one process, so nothing may leak between them."""
    torch.set_num_threads(int(num_threads) if num_threads else os.cpu_count() or 1)
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


class Workspace:
    def __init__(self, cfg: DictConfig, run_dir: str | os.PathLike | None = None):
        self.cfg = cfg
        self.run_dir = Path(run_dir) if run_dir is not None else _hydra_run_dir()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.checkpoint_path = self.run_dir / "checkpoints" / "latest.pt"
        self.replay_path = self.run_dir / "checkpoints" / "replay.pt"
        if str(cfg.device).startswith("cuda") and not torch.cuda.is_available():
            raise RuntimeError(f"device={cfg.device} but torch sees no CUDA device")
        set_global_state(cfg.seed, cfg.train.num_threads or _sweep_threads())

        self.env = make_env(cfg.env, cfg.get("reward"), cfg.obs)
        self.eval_env = make_env(cfg.env, cfg.get("reward"), cfg.obs,
                                 render_mode="rgb_array" if cfg.eval.video else None)
        obs_space, action_space = self.env.observation_space, self.env.action_space
        action_space.seed(cfg.seed)
        # Values only known now: the agent's `???` fields.
        cfg.algo.obs_shape = list(obs_space.shape)
        cfg.algo.obs_kind = obs_kind(obs_space.shape, obs_space.dtype)
        cfg.algo.action_low = action_space.low.astype(float).tolist()
        cfg.algo.action_high = action_space.high.astype(float).tolist()
        self.agent = instantiate(cfg.algo, _convert_="all")
        self.replay = ReplayBuffer(obs_space.shape, obs_space.dtype, action_space.shape[0],
                                   cfg.replay.capacity, seed=cfg.seed)
        self.config = OmegaConf.to_container(cfg, resolve=True)

        self.step = 0
        self.episode = 0
        self.last_eval = math.nan
        self.best_eval = -math.inf
        self.last_eval_step = -1
        self.last_save_step = -1
        self._eval_poses = None  # fixed start poses of the lane world, drawn once
        resume_step = None
        if cfg.train.resume:
            if self.checkpoint_path.exists():
                self.load()
                resume_step = self.step
            else:
                log.warning("train.resume=true but %s does not exist: starting afresh",
                            self.checkpoint_path)
        self.logger = Logger(self.run_dir, cfg.logger, self.config, resume_step=resume_step)
        self.video = VideoRecorder(self.run_dir / "videos" if cfg.eval.video else None,
                                   fps=cfg.eval.video_fps, max_frames=cfg.eval.video_max_frames)

    # -- the loop -------------------------------------------------------------------------
    def train(self) -> float:
        """Train to train.total_steps; return the last mean evaluation return."""
        cfg = self.cfg
        total, start_steps = int(cfg.train.total_steps), int(cfg.train.start_steps)
        eval_every, ckpt_every = int(cfg.eval.every), int(cfg.checkpoint.every)
        batch_size = self.agent.batch_size
        obs = self._reset()
        episode_reward, episode_length, episode_terms = 0.0, 0, defaultdict(float)
        sums, counts = defaultdict(float), defaultdict(int)
        env_time = update_time = 0.0
        steps_since, updates_since, since = 0, 0, time.perf_counter()

        with logging_redirect_tqdm(), tqdm(total=total, initial=self.step, unit="step",
                                           disable=not cfg.train.progress, mininterval=1.0,
                                           dynamic_ncols=True) as bar:
            while self.step < total:
                if self.step < start_steps:
                    action = self.env.action_space.sample()
                else:
                    action = self.agent.act(obs, explore=True)
                t0 = time.perf_counter()
                next_obs, reward, terminated, truncated, info = self.env.step(action)
                self.replay.add(action, reward, next_obs, terminated, truncated)
                env_time += time.perf_counter() - t0
                self.step += 1
                steps_since += 1
                episode_reward += float(reward)
                episode_length += 1
                for name, value in (info.get("reward_terms") or {}).items():
                    episode_terms[name] += float(value)

                if self.step >= start_steps and len(self.replay) >= batch_size:
                    t0 = time.perf_counter()
                    for _ in range(int(cfg.train.updates_per_step)):
                        for key, value in self.agent.update(self.replay.sample(batch_size)).items():
                            sums[key] += value
                            counts[key] += 1
                        updates_since += 1
                    update_time += time.perf_counter() - t0

                if terminated or truncated:
                    self.episode += 1
                    wall = time.perf_counter() - since
                    metrics = {
                        "episode": self.episode,
                        "episode_reward": episode_reward,
                        "episode_length": episode_length,
                        "terminated": float(terminated),
                        **{f"reward_terms/{k}": v for k, v in episode_terms.items()},
                        **{key: sums[key] / counts[key] for key in sums},
                        "env_steps_per_s": steps_since / env_time if env_time else math.nan,
                        "updates_per_s": updates_since / update_time if update_time else math.nan,
                        "steps_per_s": steps_since / wall,
                        "updates": self.agent.num_updates,
                    }
                    self.logger.log("train", metrics, self.step)
                    obs = self._reset()
                    episode_reward, episode_length, episode_terms = 0.0, 0, defaultdict(float)
                    sums, counts = defaultdict(float), defaultdict(int)
                    env_time = update_time = 0.0
                    steps_since, updates_since, since = 0, 0, time.perf_counter()
                else:
                    obs = next_obs

                if self.step % eval_every == 0:
                    self.evaluate()
                    bar.set_postfix(eval=f"{self.last_eval:.1f}", refresh=False)
                if self.step % ckpt_every == 0:
                    self.save()
                bar.update(1)

        if self.last_eval_step != self.step:
            self.evaluate()
        if self.last_save_step != self.step:
            self.save()
        self.close()
        return self.last_eval

    def _reset(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=_episode_seed(self.cfg.seed, 0, self.episode))
        self.replay.start_episode(obs)
        return obs

    def evaluate(self) -> dict[str, float]:
        """eval.episodes episodes without exploration noise, on fixed reset seeds.

        On the lane world the episodes start from fixed seeded poses and the
        record carries the driving metrics of driving/evaluate.py (lane
        distance, laps, deviation, collisions, spinning) beside the reward.
        """
        cfg = self.cfg.eval
        if hasattr(self.eval_env.unwrapped, "sample_pose"):
            return self._evaluate_driving()
        returns, lengths, ended = [], [], []
        terms: dict[str, list[float]] = defaultdict(list)
        video_path = None
        for index in range(int(cfg.episodes)):
            obs, _ = self.eval_env.reset(seed=_episode_seed(self.cfg.seed, 1, index))
            self.video.init(self.eval_env, f"step_{self.step:08d}", enabled=index == 0)
            episode_return, length, episode_terms = 0.0, 0, defaultdict(float)
            terminated = truncated = False
            while not (terminated or truncated):
                action = self.agent.act(obs, explore=False)
                obs, reward, terminated, truncated, info = self.eval_env.step(action)
                self.video.record(self.eval_env)
                episode_return += float(reward)
                length += 1
                for name, value in (info.get("reward_terms") or {}).items():
                    episode_terms[name] += float(value)
            if index == 0:
                video_path = self.video.save()
            returns.append(episode_return)
            lengths.append(length)
            ended.append(float(terminated))
            for name, value in episode_terms.items():
                terms[name].append(value)
        metrics = {
            "episode_length": float(np.mean(lengths)),
            "terminated": float(np.mean(ended)),
            **{f"reward_terms/{k}": float(np.mean(v)) for k, v in terms.items()},
        }
        return self._log_eval(returns, metrics, video_path)

    def _evaluate_driving(self) -> dict[str, float]:
        from driving import evaluate as ev

        cfg = self.cfg.eval
        if self._eval_poses is None:
            self._eval_poses = ev.start_poses(self.eval_env, int(cfg.episodes), int(self.cfg.seed) + 10_000)
        current = {"index": 0}

        def on_start(index: int) -> None:
            current["index"] = index
            self.video.init(self.eval_env, f"step_{self.step:08d}", enabled=index == 0)

        def on_step(env, info, reward) -> None:
            if current["index"] == 0:
                self.video.record(env)

        result = ev.evaluate(self.eval_env, lambda obs: self.agent.act(obs, explore=False),
                             episodes=int(cfg.episodes), seed=_episode_seed(self.cfg.seed, 1, 0) % 2**31,
                             poses=self._eval_poses, on_step=on_step, on_episode_start=on_start)
        video_path = self.video.save()
        summary = result.summary()
        returns = [e.reward for e in result.episodes]
        metrics = {k: v for k, v in summary.items() if not k.startswith(("reward/", "episodes", "term/"))}
        metrics["episode_length"] = summary["steps/mean"]
        metrics["terminated"] = float(np.mean([e.collided or e.off_road for e in result.episodes]))
        metrics.update({f"reward_terms/{k.split('/')[1]}": v for k, v in summary.items()
                        if k.startswith("term/")})
        return self._log_eval(returns, metrics, video_path)

    def _log_eval(self, returns: list[float], metrics: dict, video_path) -> dict[str, float]:
        self.last_eval = float(np.mean(returns))
        self.best_eval = max(self.best_eval, self.last_eval)
        self.last_eval_step = self.step
        metrics = {
            "episode_reward": self.last_eval,
            "episode_reward_std": float(np.std(returns)),
            "episode_reward_min": float(np.min(returns)),
            "episode_reward_max": float(np.max(returns)),
            "best_episode_reward": self.best_eval,
            **metrics,
        }
        if video_path is not None:
            metrics["video"] = str(video_path.relative_to(self.run_dir))
        self.logger.log("eval", metrics, self.step)
        log.info("eval at step %d: return %.2f +- %.2f over %d episodes", self.step,
                 self.last_eval, metrics["episode_reward_std"], len(returns))
        return metrics

    # -- checkpoints ----------------------------------------------------------------------
    def save(self) -> Path:
        payload = {
            "agent": self.agent.state_dict(),
            "step": self.step,
            "episode": self.episode,
            "last_eval": self.last_eval,
            "best_eval": self.best_eval,
            "last_eval_step": self.last_eval_step,
            "rng": checkpoint.rng_state(),
            "replay_rng": self.replay.rng_state(),
            "action_space_rng": self.env.action_space.np_random.bit_generator.state,
            "config": self.config,
        }
        path = checkpoint.save(self.checkpoint_path, payload)
        self.last_save_step = self.step
        if self.cfg.replay.save:
            checkpoint.save(self.replay_path, self.replay.state_dict())
        log.info("checkpoint at step %d: %s", self.step, path)
        return path

    def load(self) -> None:
        state = checkpoint.load(self.checkpoint_path)
        self.agent.load_state_dict(state["agent"])
        self.step, self.episode = int(state["step"]), int(state["episode"])
        self.last_eval, self.best_eval = float(state["last_eval"]), float(state["best_eval"])
        self.last_eval_step = int(state["last_eval_step"])
        checkpoint.set_rng_state(state["rng"])
        self.replay.set_rng_state(state["replay_rng"])
        self.env.action_space.np_random.bit_generator.state = state["action_space_rng"]
        if self.replay_path.exists():
            self.replay.load_state_dict(checkpoint.load(self.replay_path))
            log.info("resumed replay buffer: %d transitions", len(self.replay))
        else:
            log.warning("resuming without a saved replay buffer (replay.save=false): "
                        "it refills from empty")
        log.info("resumed %s at step %d", self.checkpoint_path, self.step)

    def close(self) -> None:
        self.logger.close()
        self.env.close()
        self.eval_env.close()


def run(cfg: DictConfig) -> float:
    """Entry point for scripts/train.py."""
    return Workspace(cfg).train()

