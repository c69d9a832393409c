"""Typed config for training runs: Hydra structured configs, a docstring per field.

`conf/train.yaml` starts its defaults list with `train_schema`, so a value of the
wrong type (`train.total_steps=abc`) fails at composition naming the key, and
`validate` rejects impossible values (negative steps, batch 0, every=0) before
any env is built. Importing this module registers the schema in Hydra's
ConfigStore; the entry points and tests import it before composing.
"""

from __future__ import annotations

import dataclasses
import inspect
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig


@dataclass
class ExplorationConfig:
    final: float | None = None
    """Exploration noise reached after decay_steps (linear from algo.exploration_noise); null: constant."""
    decay_steps: int = 0
    """Environment steps over which the noise decays."""


@dataclass
class WarmupConfig:
    policy: str = "random"
    """What acts for the first train.start_steps: random (uniform actions) or expert (the scripted
    expert below plus Gaussian noise; needs train.num_envs=1 and train.overlap=false)."""
    noise: float = 0.3
    """Std of the noise on the expert's actions, in half-widths of the action space (the agent's
    [-1, 1] units); actions are clipped to the space."""
    expert: Any = field(default_factory=lambda: {"_target_": "driving.experts.LaneFollowingController"})
    """The expert (`act(env)`, `reset()`), a `_target_` node."""


@dataclass
class CurriculumConfig:
    method: str | None = None
    """A method of the env called with the run's progress in [0, 1] (e.g. set_curriculum_progress); null: none."""
    steps: int = 1
    """Environment steps after which the progress is 1."""
    every: int = 500
    """Call the method every this many environment steps."""


@dataclass
class TrainConfig:
    total_steps: int = 30_000
    """Environment steps in all (all envs together)."""
    start_steps: int = 1000
    """Uniform random actions (and no updates) for the first steps."""
    updates_per_step: float = 1.0
    """Gradient updates per environment step once training starts."""
    num_envs: int = 1
    """Envs feeding the one replay (1: in the learner's process; more: spawned workers)."""
    overlap: bool = False
    """Step the envs in spawned workers while the learner updates (both cores at work)."""
    asynchronous: bool = True
    """num_envs > 1: the envs run in spawned workers; false: all in this process (SyncVectorEnv;
    not with train.overlap, which needs the workers)."""
    num_threads: int = 1
    """torch threads of the learner. One by default: on this 2-core machine the renderer wants a core,
    and two threads measured 3-7x slower than one under a busy neighbour."""
    flush_denormal: bool = True
    """Flush denormal floats to zero (torch.set_flush_denormal) in the learner's process.
    Adam's moments of inputs that are often exactly zero (a ReLU embedding) decay into denormals,
    and x86 arithmetic on them is slow: the fused Adam step measured 6x faster with this on."""
    render_threads: int | None = 1
    """Threads of Mesa's CPU renderer (LP_NUM_THREADS) in this process and its env workers, unless
    the environment already sets it; null: Mesa's default (every core, against the learner)."""
    resume: bool = False
    """Continue the run in this folder from checkpoints/latest.pt."""
    progress: bool = True
    """A tqdm bar with steps/s and the last evaluation."""
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    """The exploration-noise schedule."""
    warmup: WarmupConfig = field(default_factory=WarmupConfig)
    """Who acts during the first start_steps."""
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    """A curriculum hook driven by the run's step count."""


@dataclass
class EvalConfig:
    every: int = 5000
    """Evaluate every this many environment steps (and at the end)."""
    episodes: int = 10
    """Episodes per evaluation, without exploration noise."""
    final_episodes: int = 20
    """Episodes of a final evaluation after training, into results.json (0: none)."""
    seed: int | None = 1_000_000
    """Seed of the evaluation starts (lane poses, navigation scenarios), the same for every run
    and seed so that rows compare; null: the run's seed + 10,000."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Env kwargs the evaluation env overrides (e.g. no curriculum)."""
    max_episode_steps: int | None = None
    """Episode limit of the evaluation env; null: the env's. conf/train.yaml sets it to the env
    config's `eval_max_episode_steps` where one has it (lane: 1000 steps, 33 s: room for a lap of
    large_loop, 14.2 m, from any start at the speed floor's 0.9 m/s)."""
    criterion: str | None = None
    """The evaluation summary key best.pt maximises; null: the env's own (lane following:
    clean_net_lane_distance_m, the lane metres of episodes that did not terminate counted in the
    start's direction of travel, so circles score nothing; centred_lane_distance_m also weighs each metre by
    how near the lane centre it was driven; navigation: reached_goal; other envs:
    episode_return). The run's config saves the criterion it resolved to."""
    video: bool = False
    """An mp4 of the first episode of each evaluation, in videos/ (off by default: rendering it
    costs as much as the evaluation; `duckdrive render checkpoint=RUN` draws one afterwards)."""
    video_fps: int = 30
    """Frames per second of the videos."""
    video_max_frames: int = 1000
    """Longest video, in frames."""


@dataclass
class CheckpointConfig:
    every: int = 5000
    """Write checkpoints/latest.pt every this many environment steps (and at the end)."""


@dataclass
class ReplayConfig:
    capacity: int = 100_000
    """Slots (frames) of the replay, shared out among the envs."""
    n_step: int = 1
    """Returns over this many steps (r_t + g r_t+1 + ... + g^n Q), cut at episode ends; 1: one-step TD."""
    save: bool = True
    """Also write checkpoints/replay.pt, so that train.resume=true continues the run it stopped (a
    raw-CNN run resumed with an empty replay fell from 40 % laps to none). Only the filled part is
    written: 19 MB at 10,000 embeddings, about 0.6 GB at 10,000 pixel frames of 120 x 160."""


def _agent_defaults() -> dict[str, Any]:
    from driving.agents.ddpg import DDPGAgent

    return {p.name: p.default for p in inspect.signature(DDPGAgent.__init__).parameters.values()
            if p.default is not inspect.Parameter.empty}


_AGENT = _agent_defaults()
"""The agent constructor's defaults: the one source of AlgoConfig's (a run built by Hydra and an
agent built in Python get the same networks)."""


@dataclass
class AlgoConfig:
    _target_: str = "driving.agents.td3.TD3Agent"
    """The agent class."""
    obs_shape: Any = MISSING
    """Filled in by the workspace from the env."""
    obs_kind: Any = MISSING
    """Filled in by the workspace from the env."""
    action_low: Any = MISSING
    """Filled in by the workspace from the env."""
    action_high: Any = MISSING
    """Filled in by the workspace from the env."""
    device: str = _AGENT['device']
    """Where the networks live and update."""
    actor_lr: float = _AGENT['actor_lr']
    """Adam learning rate of the actor."""
    critic_lr: float = _AGENT['critic_lr']
    """Adam learning rate of the critic (and a shared encoder)."""
    tau: float = _AGENT['tau']
    """Polyak rate of the target networks."""
    discount: float = _AGENT['discount']
    """The TD discount."""
    exploration_noise: float = _AGENT['exploration_noise']
    """Std of the Gaussian exploration noise, in normalised action units (the schedule's start)."""
    batch_size: int = _AGENT['batch_size']
    """Transitions per update."""
    shared_encoder: bool = _AGENT['shared_encoder']
    """One CNN for actor and critic (the critic trains it); false: the paper's separate CNNs."""
    dropout: float = _AGENT['dropout']
    """Dropout between the CNN and the heads (pixels only)."""
    modified_critic: bool = _AGENT['modified_critic']
    """The paper's modified critic: a fully connected layer on the action."""
    action_hidden: int = _AGENT['action_hidden']
    """Width of that action layer."""
    vector_hidden: list[int] | None = _AGENT['vector_hidden']
    """MLP widths for vector observations (null: the paper's 400-300)."""
    layer_norm: bool = _AGENT['layer_norm']
    """LayerNorm + tanh on the features before the MLPs (DrQ-v2's trunk): on vector observations,
    or on the CNN's flat output for pixels."""
    augment_shift: int = _AGENT['augment_shift']
    """DrQ random-shift augmentation of image observations in every update: each frame shifted
    by up to this many pixels per axis, edges replicated (DrQ-v2: 4 at 84 x 84); 0: none."""
    preact_penalty: float = _AGENT['preact_penalty']
    """Weight of the actor's mean squared pre-tanh output added to its loss: keeps it off the
    tanh's flat corners (a saturated actor gets no gradient from the critic); 0: none."""
    bf16: Any = _AGENT['bf16']
    """bf16 autocast: true, false, or auto (on where the device runs bf16 natively: a GPU, or a
    CPU with AMX or AVX512-BF16; elsewhere it is emulated and several times slower)."""
    channels_last: bool = _AGENT['channels_last']
    """channels_last convolutions."""
    # Plain DDPG's; algo/td3.yaml sets TD3's 0.2 / 0.5 / 2.
    policy_noise: float = _AGENT['policy_noise']
    """TD3: std of the target policy smoothing noise (0: none, DDPG)."""
    noise_clip: float = _AGENT['noise_clip']
    """TD3: clip of that noise."""
    policy_delay: int = _AGENT['policy_delay']
    """TD3: critic updates per actor and target update (1: every update, DDPG)."""


@dataclass
class RunSchema:
    map: str | None = None
    """Shorthand for env.kwargs.map (a shipped map name or a path), as evaluate and render take it;
    null: the env config's."""
    seed: int = 0
    """Seeds torch, numpy, python, the envs' resets and the replay."""
    device: str = "cpu"
    """cpu or cuda[:N]."""
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    env: Any = MISSING
    obs: Any = MISSING
    reward: Any = None
    logger: Any = None


ConfigStore.instance().store(name="train_schema", node=RunSchema)


ENV_FROM_OBS = ("obs_height", "obs_width", "observation")
"""Lane env kwargs that the obs node sets (driving.training.factory.make_env), not the env node."""


def lane_env_node() -> dict[str, Any]:
    """duckdrive/LaneFollowing-v0's config node with every kwarg at the env's own default (its
    constructor's signature and its parameter dataclasses): the one source of those values.
    conf/env/lane_following.yaml extends it (`lane_following_defaults`) with only what differs,
    and the keys are there so that the command line can override any of them."""
    from driving.envs import ENVS
    from driving.envs.actuation import ActuationParams
    from driving.envs.lane_following import LaneFollowingEnv
    from driving.envs.movers import MoverParams
    from driving.envs.randomization import RandomizeParams
    from driving.sim.camera import CameraParams
    from driving.sim.lens import LensParams
    from driving.sim.robot import RobotParams
    from driving.sim.scene import RenderParams

    nested = {"render": RenderParams, "camera": CameraParams, "robot": RobotParams,
              "randomize": RandomizeParams, "actuation": ActuationParams, "movers": MoverParams}
    kwargs: dict[str, Any] = {}
    for p in inspect.signature(LaneFollowingEnv.__init__).parameters.values():
        if p.name in ("self", "reward", "reward_kwargs", "render_mode", *ENV_FROM_OBS):
            continue
        if p.name in nested:
            node = dataclasses.asdict(nested[p.name]())
            if p.name == "camera":
                node["lens"] = dataclasses.asdict(LensParams())
            kwargs[p.name] = node
        else:
            kwargs[p.name] = p.default
    env_id = "duckdrive/LaneFollowing-v0"
    return {"id": env_id, "max_episode_steps": ENVS[env_id][1], "kwargs": kwargs}


ConfigStore.instance().store(group="env", name="lane_following_defaults", node=lane_env_node())


def defaults() -> dict[str, Any]:
    """The schema's default for every typed key, as a plain nested dict."""
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.structured(RunSchema), resolve=False)  # type: ignore[return-value]

_POSITIVE = ("train.total_steps", "eval.every", "eval.episodes", "checkpoint.every",
             "replay.capacity", "algo.batch_size", "train.num_envs", "train.num_threads",
             "algo.policy_delay", "eval.video_fps", "replay.n_step", "eval.max_episode_steps",
             "env.max_episode_steps")
_NON_NEGATIVE = ("train.start_steps", "train.updates_per_step", "eval.final_episodes",
                 "train.exploration.decay_steps", "algo.exploration_noise", "algo.actor_lr",
                 "algo.critic_lr", "algo.tau", "algo.dropout", "train.warmup.noise",
                 "algo.augment_shift", "algo.preact_penalty", "algo.policy_noise", "algo.noise_clip",
                 "train.exploration.final", "seed", "eval.seed")


def validate(cfg: DictConfig) -> None:
    """Impossible values fail here, naming the key, before anything is built."""
    from omegaconf import OmegaConf

    def get(key: str) -> Any:
        return OmegaConf.select(cfg, key)

    for key in _POSITIVE:
        if get(key) is not None and not get(key) > 0:
            raise ValueError(f"config: {key} must be > 0, got {get(key)}")
    for key in _NON_NEGATIVE:
        if get(key) is not None and get(key) < 0:
            raise ValueError(f"config: {key} must be >= 0, got {get(key)}")
    if not 0 < get("algo.discount") <= 1:
        raise ValueError(f"config: algo.discount must be in (0, 1], got {get('algo.discount')}")
    if get("algo.dropout") is not None and not get("algo.dropout") < 1:
        raise ValueError(f"config: algo.dropout must be in [0, 1), got {get('algo.dropout')}")
    if not 0 < get("algo.tau") <= 1:
        raise ValueError(f"config: algo.tau must be in (0, 1], got {get('algo.tau')}")
    if get("algo.bf16") is not None:
        from driving.agents.device import check_bf16
        check_bf16(get("algo.bf16"), "algo.bf16")
    warmup = get("train.warmup.policy")
    if warmup is not None and warmup not in ("random", "expert"):
        raise ValueError(f"config: train.warmup.policy must be random or expert, got {warmup!r}")
    if warmup == "expert" and (get("train.num_envs") != 1 or get("train.overlap")):
        raise ValueError("config: train.warmup.policy=expert reads the env's privileged state in the "
                         "learner's process: it needs train.num_envs=1 and train.overlap=false")
    if get("train.exploration.final") is not None and not get("train.exploration.decay_steps"):
        raise ValueError("config: train.exploration.final is set but train.exploration.decay_steps is "
                         "0, so the noise would be the final value from the first step and "
                         "algo.exploration_noise unused; set decay_steps (env steps of the decay)")
    if get("train.curriculum.method") is not None and not get("train.curriculum.steps") > 1:
        raise ValueError("config: train.curriculum.method is set but train.curriculum.steps is "
                         f"{get('train.curriculum.steps')}: the curriculum would be complete at the "
                         "first call; set steps (env steps until its progress reaches 1)")
    if get("train.overlap") and get("train.asynchronous") is False:
        raise ValueError("config: train.overlap=true steps the envs in worker processes while the "
                         "learner updates; train.asynchronous=false (all envs in this process) "
                         "cannot overlap: drop one of them")
    criterion = get("eval.criterion")
    if criterion is not None:
        from driving.training.metrics import COMMON_KEYS, metrics_class

        known = (*COMMON_KEYS, *metrics_class(str(get("env.id"))).KEYS)
        if criterion not in known:
            raise ValueError(f"config: eval.criterion={criterion!r} is not a metric of "
                             f"{get('env.id')}'s evaluation; its metrics: {', '.join(known)}")
    if get("replay.capacity") < 2 * get("train.num_envs"):
        raise ValueError("config: replay.capacity must hold at least 2 frames per env")
