"""Envs, vector envs, agents and policies from the Hydra `env`, `reward`, `obs`, `algo` nodes.

The workspace, the evaluator, the frame collector and render_video all build
here, so a run trains and evaluates on exactly the same env (same renderer,
size, reward and encoder), and `load_policy` rebuilds a run's agent from its
checkpoint alone.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from omegaconf import OmegaConf

from driving.agents.networks import obs_kind
from driving.files import file_sha256

log = logging.getLogger(__name__)
OBS_KINDS = ("pixels", "encoded", "vector", "state")
AUTOENCODER_COPY = "autoencoder.pt"
"""An encoded run's copy of its frozen encoder, in the run folder (the run is self-contained)."""


def run_obs(config: dict, run_dir: Path) -> dict:
    """A saved run's obs node, its encoder pointing at the run folder's own copy when it has one.

    The encoder must be the one the run trained on: where the config records its sha256 (every
    encoded run since the copy exists), another file (an autoencoder re-pretrained into the
    same folder) is an error, not embeddings the policy never saw."""
    obs = dict(config.get("obs") or {})
    if obs.get("kind") != "encoded":
        return obs
    copy = run_dir / AUTOENCODER_COPY
    if copy.is_file():
        obs["checkpoint"] = str(copy)
    expected = obs.get("sha256")
    if expected and obs.get("checkpoint") and Path(obs["checkpoint"]).is_file():
        if file_sha256(obs["checkpoint"]) != expected:
            raise ValueError(
                f"run {run_dir}: its encoder {obs['checkpoint']} is not the one it trained on "
                f"(obs.sha256 {expected[:12]}...): the autoencoder was replaced since; put the "
                f"run's own encoder back as {copy}")
    return obs


def plain(node: Any) -> dict:
    """A config node (or None, or a mapping) as a plain dict."""
    if node is None:
        return {}
    if OmegaConf.is_config(node):
        return OmegaConf.to_container(node, resolve=True)  # type: ignore[return-value]
    return dict(node)


def _time_limit(env: gym.Env) -> int | None:
    """The step limit of the TimeLimit among an env's wrappers (None without one)."""
    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.TimeLimit):
            return int(env._max_episode_steps)
        env = env.env
    return None


def _reward_name(reward_cfg: Any) -> str:
    if isinstance(reward_cfg, str):
        return reward_cfg
    target = str(plain(reward_cfg).get("_target_", "?"))
    return target.rpartition(".")[2]


def make_env(env_cfg: Any, reward_cfg: Any = None, obs_cfg: Any = None,
             render_mode: str | None = None) -> gym.Env:
    """A ready env.

    env_cfg: {id: gymnasium id, kwargs: {...}, max_episode_steps: optional}.
    reward_cfg: a `_target_` node or a reward name (envs that take one), or None.
    obs_cfg: {kind: pixels|encoded|vector|state, height, width, checkpoint}.
    """
    env_cfg, obs = plain(env_cfg), plain(obs_cfg)
    env_id = env_cfg.get("id")
    if not env_id:
        raise ValueError("env config: field 'id' is missing (e.g. duckdrive/LaneFollowing-v0)")
    kind = obs.get("kind", "pixels")
    if kind not in OBS_KINDS:
        raise ValueError(f"obs.kind: {kind!r} is not one of {OBS_KINDS}")
    kwargs = dict(env_cfg.get("kwargs") or {})
    if env_id.startswith("duckdrive/"):
        import driving.envs  # noqa: F401  (registers the duckdrive ids)

        if reward_cfg is not None:
            kwargs["reward"] = plain(reward_cfg) if not isinstance(reward_cfg, str) else reward_cfg
        if kind in ("pixels", "encoded"):
            kwargs.setdefault("obs_height", int(obs.get("height", 120)))
            kwargs.setdefault("obs_width", int(obs.get("width", 160)))
        if kind == "state":
            if env_id != "duckdrive/LaneFollowing-v0":
                raise ValueError(f"obs=state: only duckdrive/LaneFollowing-v0 has a privileged state "
                                 f"observation, not {env_id}")
            kwargs["observation"] = "state"
            if (kwargs.get("randomize") or {}).get("enabled"):
                log.warning("obs=state reads the lane pose, not the camera: env.kwargs.randomize "
                            "changes only the videos of this run, not what the agent sees")
    elif reward_cfg is not None:
        raise ValueError(f"reward: {env_id} computes its own reward, so reward={_reward_name(reward_cfg)} "
                         "would be ignored; leave reward unset for it (env=pendulum does)")
    make_kwargs = {}
    if env_cfg.get("max_episode_steps"):
        make_kwargs["max_episode_steps"] = int(env_cfg["max_episode_steps"])
    env = gym.make(env_id, render_mode=render_mode, **make_kwargs, **kwargs)
    if hasattr(env.unwrapped, "episode_limit"):  # the lane env reports it in StepState.max_steps
        env.unwrapped.episode_limit = _time_limit(env)
    space = env.observation_space
    if kind == "vector" and not (isinstance(space, gym.spaces.Box) and len(space.shape) == 1):
        raise ValueError(f"obs=vector: {env_id} has no vector observation (its observation space is "
                         f"{space}); use obs=pixels, obs=encoded or, on the lane world, obs=state")
    if kind == "pixels" and isinstance(space, gym.spaces.Box) and len(space.shape) == 1:
        raise ValueError(f"obs=pixels: {env_id} has a vector observation ({space}), not camera "
                         "frames; use obs=vector")
    if kind == "encoded":
        from driving.envs.wrappers import EncodeObservation

        env = EncodeObservation(env, checkpoint=obs["checkpoint"], device=obs.get("device", "cpu"))
    stack = int(obs.get("frame_stack") or 1)
    if stack > 1:
        if kind != "pixels":
            raise ValueError(f"obs.frame_stack={stack}: frame stacks are for obs=pixels, not {kind}")
        from driving.envs.wrappers import StackFrames

        env = StackFrames(env, stack)
    return env


def _worker_env(env_cfg: dict, reward_cfg: Any, obs_cfg: dict) -> gym.Env:
    """A vector-env worker's env: one torch thread (an encoder in each worker would otherwise
    take every core each, against the learner and the other workers)."""
    import torch

    torch.set_num_threads(1)
    return make_env(env_cfg, reward_cfg, obs_cfg)


def run_env(config: dict, run_dir: Path, render_mode: str | None = None,
            max_episode_steps: int | None = None, **env_kwargs: Any) -> gym.Env:
    """A saved run's env from its resolved config (env_kwargs and max_episode_steps override it)."""
    env_cfg = dict(config["env"])
    saved = dict(env_cfg.get("kwargs") or {})
    if env_cfg.get("id") == "duckdrive/LaneFollowing-v0":
        render = dict(saved.get("render") or {})
        if "ground" not in render:
            # saved before render.ground existed: it trained on the ground baked per map
            saved["render"] = {**render, "ground": "baked"}
    if ("map" in env_kwargs and env_kwargs["map"] != saved.get("map")
            and saved.get("start_pose") is not None and "start_pose" not in env_kwargs):
        # the pose the run started from belongs to its own map: on another, draw the starts
        log.info("run %s started from env.kwargs.start_pose on map %s; on map %s its starts "
                 "are drawn", run_dir, saved.get("map"), env_kwargs["map"])
        env_kwargs = {**env_kwargs, "start_pose": None}
    env_cfg["kwargs"] = {**saved, **env_kwargs}
    if max_episode_steps is not None:
        env_cfg["max_episode_steps"] = int(max_episode_steps)
    return make_env(env_cfg, _saved_reward(config, run_dir), run_obs(config, run_dir), render_mode)


def _saved_reward(config: dict, run_dir: Path) -> Any:
    """A saved run's reward, less one that its env could not have used: runs written before each
    env config brought its reward recorded the lane reward for Pendulum (which computes its own)
    and for the goal arena (where it paid only its terminal). Those are rebuilt with the env's
    own reward, with a warning, rather than refused: the run's driving metrics do not depend
    on it, its returns do."""
    reward = config.get("reward")
    env_id = str((config.get("env") or {}).get("id", ""))
    if reward is None:
        return None
    from rewards.registry import world_of

    if not env_id.startswith("duckdrive/"):
        log.warning("run %s: its config names reward %s for %s, which computes its own; ignored",
                    run_dir, _reward_name(reward), env_id)
        return None
    spec = reward if isinstance(reward, str) else plain(reward)
    if env_id == "duckdrive/GoalNavigation-v0" and world_of(spec) == "lane":
        log.warning("run %s trained %s with the lane reward %s (the old default, which reads no "
                    "lane there); evaluated with the env's goal reward: its returns differ from "
                    "its training's", run_dir, env_id, _reward_name(reward))
        return None
    return reward


def make_vector_env(env_cfg: Any, reward_cfg: Any, obs_cfg: Any, num_envs: int,
                    asynchronous: bool = True) -> gym.vector.VectorEnv:
    """num_envs copies of make_env's env; each worker builds its own from plain config.

    Workers are spawned, not forked (a fork of a process holding an EGL context
    can hang); make_env is importable, so a spawned worker can rebuild it.
    Autoreset is SAME_STEP: a finished episode's true final observation comes in
    info["final_obs"] and its last info in info["final_info"].
    """
    make = functools.partial(_worker_env, plain(env_cfg),
                             reward_cfg if isinstance(reward_cfg, str) else plain(reward_cfg) or None,
                             plain(obs_cfg))
    mode = gym.vector.AutoresetMode.SAME_STEP
    if asynchronous:
        return gym.vector.AsyncVectorEnv([make] * num_envs, context="spawn", autoreset_mode=mode)
    return gym.vector.SyncVectorEnv([make] * num_envs, autoreset_mode=mode)


def make_agent(algo_cfg: Any, obs_space: gym.spaces.Box, action_space: gym.spaces.Box):
    """The agent of an `algo` node, with the `???` fields filled from the env's spaces."""
    from hydra.utils import instantiate

    algo = plain(algo_cfg)
    algo.update(obs_shape=list(obs_space.shape), obs_kind=obs_kind(obs_space.shape, obs_space.dtype),
                action_low=np.asarray(action_space.low, float).tolist(),
                action_high=np.asarray(action_space.high, float).tolist())
    return instantiate(algo, _convert_="all")


@dataclass
class LoadedPolicy:
    """A trained agent as a policy: `act(obs)` without exploration noise, plus what it expects."""

    agent: Any
    config: dict
    """The run's resolved config (env, obs, reward, algo)."""
    checkpoint: Path
    step: int

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.agent.act(obs, explore=False)

    __call__ = act

    def make_env(self, render_mode: str | None = None, max_episode_steps: int | None = None,
                 **env_kwargs: Any) -> gym.Env:
        """The env this policy was trained on (env_kwargs override its kwargs, e.g. map)."""
        return run_env(self.config, self.checkpoint.parent.parent, render_mode, max_episode_steps,
                       **env_kwargs)


def resolve_checkpoint(path: str | Path, name: str = "best.pt") -> Path:
    """A checkpoint file, or a run folder's checkpoints/<name>. Only the default best.pt falls
    back to latest.pt (a run stopped before its first evaluation has none), with a log line;
    any other name must exist, so a typo is an error, not another checkpoint evaluated."""
    path = Path(path)
    if path.is_dir():
        wanted = path / "checkpoints" / name
        if wanted.is_file():
            return wanted
        latest = path / "checkpoints" / "latest.pt"
        if name == "best.pt" and latest.is_file():
            log.info("run folder %s has no checkpoints/best.pt: using %s", path, latest)
            return latest
        held = sorted(p.name for p in (path / "checkpoints").glob("*.pt"))
        raise FileNotFoundError(f"run folder {path} holds no checkpoints/{name} (it holds "
                                f"{held or 'no checkpoints'})")
    return path


def load_policy(checkpoint_or_run_dir: str | Path, device: str = "cpu") -> LoadedPolicy:
    """A run's agent from its checkpoint (or run folder), ready to act.

    The checkpoint is read as data (driving.training.saved): its agent class comes from an
    allowlist by name, its env id must be registered, and nothing it names is imported or
    instantiated; NaN or infinite weights are refused."""
    from driving import checkpoint
    from driving.training import saved

    path = resolve_checkpoint(checkpoint_or_run_dir)
    state = checkpoint.load(path, keys=("agent", "config"))  # not an autoencoder's or replay.pt
    config = state["config"]
    if not isinstance(config, dict) or "algo" not in config:
        raise checkpoint.CheckpointError(f"checkpoint {path}: its config has no algo node, so it "
                                         "is not a training run's checkpoint")
    config = saved.check_config(config, f"checkpoint {path}")
    saved.check_finite(state["agent"], path)
    import torch

    if str(device).startswith("cuda") and not torch.cuda.is_available():
        raise RuntimeError(f"device={device} but torch sees no CUDA device")
    # The workspace saved the algo node with its spaces filled in: no env is needed.
    with checkpoint.naming(path):
        agent = saved.build_agent(config["algo"], f"checkpoint {path}", device)
        agent.load_state_dict(state["agent"])
    return LoadedPolicy(agent, config, path, int(state.get("step", 0)))


def load_run_config(run_dir: str | Path) -> tuple[dict, Path]:
    """A run's resolved config from its checkpoint, checked to ask for data only
    (driving.training.saved), and the checkpoint it came from."""
    from driving import checkpoint
    from driving.training import saved

    path = resolve_checkpoint(run_dir)
    config = checkpoint.load(path, keys=("config",))["config"]
    return saved.check_config(config, f"checkpoint {path}"), path


def make_env_from_run(run_dir: str | Path, render_mode: str | None = None, **env_kwargs: Any) -> gym.Env:
    """Exactly the env a run trained on (map, reward, observation, encoder), from its checkpoint."""
    config, path = load_run_config(run_dir)
    return run_env(config, path.parent.parent, render_mode, None, **env_kwargs)
