"""Typed config for training runs: Hydra structured configs, a docstring per field.

`conf/train.yaml` starts its defaults list with `train_schema`, so a value of the
wrong type (`train.total_steps=abc`) fails at composition naming the key, and
`validate` rejects impossible values (negative steps, batch 0, every=0) before
any env is built. Importing this module registers the schema in Hydra's
ConfigStore; the entry points and tests import it before composing.
"""

from __future__ import annotations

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
    total_steps: int = 100_000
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
    episodes: int = 5
    """Episodes per evaluation, without exploration noise."""
    final_episodes: int = 0
    """Episodes of a final evaluation after training, into results.json (0: none)."""
    seed: int | None = None
    """Seed of the evaluation starts (lane poses, navigation scenarios); null: the run's seed + 10,000."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Env kwargs the evaluation env overrides (e.g. no curriculum)."""
    max_episode_steps: int | None = None
    """Episode limit of the evaluation env; null: the env's (lane: 500 steps, which at the speed
    floor's 0.9 m/s is about one lap of large_loop, so a lap needs a longer evaluation)."""
    criterion: str | None = None
    """The evaluation summary key best.pt maximises; null: the env's own (lane following:
    clean_net_lane_distance_m, the lane metres of episodes that did not terminate counted in the
    start's direction of travel, so circles score nothing (before 2026-12-18:
    clean_lane_distance_m, which counts them); centred_lane_distance_m also weighs each metre by
    how near the lane centre it was driven; navigation: reached_goal; other envs:
    episode_return). The run's config saves the criterion it resolved to."""
    video: bool = True
    """An mp4 of the first episode of each evaluation, in videos/."""
    video_fps: int = 30
    """Frames per second of the videos."""
    video_max_frames: int = 1000
    """Longest video, in frames."""


@dataclass
class CheckpointConfig:
    every: int = 10_000
    """Write checkpoints/latest.pt every this many environment steps (and at the end)."""


@dataclass
class ReplayConfig:
    capacity: int = 100_000
    """Slots (frames) of the replay, shared out among the envs."""
    n_step: int = 1
    """Returns over this many steps (r_t + g r_t+1 + ... + g^n Q), cut at episode ends; 1: one-step TD."""
    save: bool = False
    """Also write checkpoints/replay.pt (large for pixels: about 5.8 GB at 100,000 frames of 120 x 160)."""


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
    device: str = "cpu"
    """Where the networks live and update."""
    actor_lr: float = 1e-4
    """Adam learning rate of the actor."""
    critic_lr: float = 1e-3
    """Adam learning rate of the critic (and a shared encoder)."""
    tau: float = 0.005
    """Polyak rate of the target networks."""
    discount: float = 0.99
    """The TD discount."""
    exploration_noise: float = 0.1
    """Std of the Gaussian exploration noise, in normalised action units (the schedule's start)."""
    batch_size: int = 64
    """Transitions per update."""
    shared_encoder: bool = False
    """One CNN for actor and critic (the critic trains it); false: the paper's separate CNNs."""
    dropout: float = 0.5
    """Dropout between the CNN and the heads (pixels only)."""
    modified_critic: bool = False
    """The paper's modified critic: a fully connected layer on the action."""
    action_hidden: int = 64
    """Width of that action layer."""
    vector_hidden: list[int] | None = None
    """MLP widths for vector observations (null: the paper's 400-300)."""
    layer_norm: bool = False
    """LayerNorm + tanh on the features before the MLPs (DrQ-v2's trunk): on vector observations,
    or on the CNN's flat output for pixels."""
    augment_shift: int = 0
    """DrQ random-shift augmentation of image observations in every update: each frame shifted
    by up to this many pixels per axis, edges replicated (DrQ-v2: 4 at 84 x 84); 0: none."""
    preact_penalty: float = 0.0
    """Weight of the actor's mean squared pre-tanh output added to its loss: keeps it off the
    tanh's flat corners (a saturated actor gets no gradient from the critic); 0: none."""
    bf16: Any = False
    """bf16 autocast: true, false, or auto (on where the device runs bf16 natively: a GPU, or a
    CPU with AMX or AVX512-BF16; elsewhere it is emulated and several times slower)."""
    channels_last: bool = False
    """channels_last convolutions."""
    # Neutral defaults (plain DDPG); algo/td3.yaml sets TD3's 0.2 / 0.5 / 2.
    policy_noise: float = 0.0
    """TD3: std of the target policy smoothing noise (0: none, DDPG)."""
    noise_clip: float = 0.5
    """TD3: clip of that noise."""
    policy_delay: int = 1
    """TD3: critic updates per actor and target update (1: every update, DDPG)."""


@dataclass
class RunSchema:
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
