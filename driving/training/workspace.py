"""THE training loop, for every env: lane following, goal navigation, Pendulum.

Built from the composed Hydra config (`conf/train.yaml`, typed by schema.py);
everything a run writes goes into its run folder:

    train.jsonl eval.jsonl    one record per training episode / per evaluation (schema: metrics.py)
    results.json              the final evaluation: summary and every episode's record
    checkpoints/latest.pt     agent, optimisers, counters, RNG states, resolved config
    checkpoints/best.pt       the agent at its best evaluation by the env's driving criterion
                              (lane: clean lane metres; navigation: goal rate; others: return)
    checkpoints/replay.pt     the replay buffer, only with replay.save=true
    videos/step_00005000.mp4  the first episode of each evaluation (eval.video=true)
    run.lock                  there while a process writes the folder: its PID, host, start
    .hydra_run/               the run's copy of Hydra's .hydra/ (Hydra overwrites .hydra/ first)
    previous/<time>/          an older run that this folder held, moved aside whole (logger.py)

`train.num_envs` envs feed one replay (one ring per env). `train.overlap=true`
steps them in spawned workers while the learner updates (collector.py). The
exploration noise follows `train.exploration` (constant at algo.exploration_noise
unless a final value is set) and `train.curriculum` calls a method of every env
with the run's progress. `train.resume=true` continues from checkpoints/latest.pt;
the episodes in flight at the checkpoint are lost (training goes on with new ones).

One writer per run folder: `run.lock` (files.FolderLock) is taken before anything in
it is moved, trimmed or cleaned, and a second writer is refused naming the holder's
PID. SIGTERM and SIGINT finish the current step (an evaluation in it ends before its
next episode and is owed to the resume), save a checkpoint (the replay too with
replay.save=true), close the logs and exit with 128 + the signal; in a submitit
job its preemption signal does the same and then lets submitit requeue the job, and
the requeued job (the same scheduler job id, saved in the checkpoint) resumes its own
run without train.resume=true. The end of a run is saved too: the last evaluation,
then the final one (results.json) and a checkpoint marked finished, so a resume
repeats no record, and a resume of a finished run says so and changes nothing.
"""

from __future__ import annotations

import logging
import math
import os
import random
import signal
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm.contrib.logging import logging_redirect_tqdm

from driving import checkpoint
from driving.agents.networks import obs_kind
from driving.files import (
    FolderLock,
    FolderLockedError,
    atomic_write,
    file_sha256,
    loadavg,
    remove_dead_process_folders,
    remove_orphan_temporaries,
    write_text,
)
from driving.progress import bar as progress_bar
from driving.sim.client import SCENE_FOLDER_PREFIX
from driving.training import schema
from driving.training.collector import Collector
from driving.training.factory import AUTOENCODER_COPY, make_agent, make_env
from driving.training.jobenv import StopSignals, job_id, requeued_job_id, set_for_job
from driving.training.logger import (
    Logger,
    keep_config_copy,
    move_history_aside,
    restore_config_copy,
)
from driving.training.metrics import EVAL_SEED_OFFSET, metrics_for
from driving.training.replay import VectorReplay
from driving.training.rollout import evaluate
from driving.training.video import VideoRecorder

log = logging.getLogger(__name__)

LOCK_FILE = "run.lock"
TIMING_KEYS = ("env_steps_per_s", "updates_per_s", "eval_wall_s", "train_wall_min", "loadavg",
               "first_clean_lap_wall_min", "first_clean_lap_loadavg", "best_wall_min")
"""Record fields that measure the machine, not the run: two runs of one seed differ in them."""


def _hydra_run_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def _hydra_config_subdir(run_dir: Path) -> str | None:
    """Where Hydra wrote this job's config in `run_dir` (.hydra); None where no Hydra job
    runs in that folder."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return None
    hydra = HydraConfig.get()
    if hydra.output_subdir is None or Path(hydra.runtime.output_dir).resolve() != run_dir.resolve():
        return None
    return str(hydra.output_subdir)


def set_global_state(seed: int, num_threads: int, flush_denormal: bool = True) -> None:
    """Per job: multirun jobs may share one process, so nothing may leak between them."""
    torch.set_num_threads(int(num_threads) if num_threads else os.cpu_count() or 1)
    torch.set_flush_denormal(bool(flush_denormal))
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def copy_autoencoder(checkpoint_path: str, run_dir: Path, digest: str) -> None:
    """Copy the frozen encoder's checkpoint (of sha256 `digest`, which the saved config records)
    into the run folder as autoencoder.pt, so the run is self-contained and movable. Atomic: a
    crash leaves the old copy or the new one."""
    import shutil

    source, copy = Path(checkpoint_path), run_dir / AUTOENCODER_COPY
    if not copy.exists() or file_sha256(copy) != digest:
        with open(source, "rb") as src:
            atomic_write(copy, lambda f: shutil.copyfileobj(src, f))


def exploration_at(step: int, start: float, final: float | None, decay_steps: int) -> float:
    """Linear decay from start to final over decay_steps (constant when final is None)."""
    if final is None or decay_steps <= 0:
        return start if final is None else final
    return start + (final - start) * min(1.0, step / decay_steps)


class Workspace:
    def __init__(self, cfg: DictConfig, run_dir: str | os.PathLike | None = None):
        schema.validate(cfg)
        self.cfg = cfg
        self.run_dir = Path(run_dir) if run_dir is not None else _hydra_run_dir()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.checkpoint_path = self.run_dir / "checkpoints" / "latest.pt"
        self.best_path = self.run_dir / "checkpoints" / "best.pt"
        self.replay_path = self.run_dir / "checkpoints" / "replay.pt"
        self.config_subdir = _hydra_config_subdir(self.run_dir)
        self.logger = self.envs = self.eval_env = None
        self.lock = FolderLock(self.run_dir, LOCK_FILE)
        try:
            self.lock.acquire()
        except FolderLockedError:
            # Hydra overwrote the holder's .hydra/ before this job began: put its copy back.
            restore_config_copy(self.run_dir, self.config_subdir)
            raise
        try:
            self._build(cfg)
        except BaseException:
            self.close()
            raise

    def _build(self, cfg: DictConfig) -> None:
        # Left by processes killed mid-write or before their cleanup; the lock says no live
        # process of ours writes here now.
        for folder in (self.run_dir, self.checkpoint_path.parent, self.run_dir / "videos"):
            remove_orphan_temporaries(folder)
        remove_dead_process_folders(SCENE_FOLDER_PREFIX)
        if str(cfg.device).startswith("cuda") and not torch.cuda.is_available():
            raise RuntimeError(f"device={cfg.device} but torch sees no CUDA device")
        self.job_id = job_id()
        state = self._state_to_resume(bool(cfg.train.resume))
        if state is None:  # a new run: first of all, before this run logs a line
            move_history_aside(self.run_dir, self.config_subdir)
        set_global_state(cfg.seed, cfg.train.num_threads, cfg.train.get("flush_denormal", True))
        # before any EGL context exists; spawned workers inherit it
        set_for_job("LP_NUM_THREADS",
                    str(int(cfg.train.render_threads)) if cfg.train.render_threads else None)

        t = cfg.train
        self.envs = _without_stop_signals(
            lambda: Collector(cfg.env, cfg.get("reward"), cfg.obs, t.num_envs, cfg.seed,
                              t.overlap, t.asynchronous))
        eval_env_cfg = OmegaConf.merge(cfg.env, {"kwargs": cfg.eval.env_kwargs or {}})
        if cfg.eval.max_episode_steps is not None:
            eval_env_cfg.max_episode_steps = int(cfg.eval.max_episode_steps)
        self.eval_env = make_env(eval_env_cfg, cfg.get("reward"), cfg.obs,
                                 render_mode="rgb_array" if cfg.eval.video else None)
        obs_space, action_space = self.envs.observation_space, self.envs.action_space
        action_space.seed(cfg.seed)
        self.agent = make_agent(cfg.algo, obs_space, action_space)
        # The spaces go into the saved config: load_policy rebuilds the agent from it alone.
        self.config = OmegaConf.to_container(cfg, resolve=True)
        self.config["algo"].update(
            obs_shape=list(obs_space.shape), obs_kind=obs_kind(obs_space.shape, obs_space.dtype),
            action_low=self.agent.action_low.tolist(), action_high=self.agent.action_high.tolist())
        if cfg.obs.kind == "encoded":  # copied below, once the run folder is known to be ours
            self.config["obs"]["sha256"] = file_sha256(cfg.obs.checkpoint)
        self.replay = VectorReplay(t.num_envs, obs_space.shape, obs_space.dtype, action_space.shape[0],
                                   cfg.replay.capacity, seed=cfg.seed,
                                   n_step=int(cfg.replay.n_step), discount=float(cfg.algo.discount),
                                   frame_stack=int(cfg.obs.get("frame_stack") or 1))
        # train.warmup.policy=expert: the scripted expert (plus noise) fills the first start_steps
        self.expert = instantiate(t.warmup.expert) if t.warmup.policy == "expert" else None
        self.warmup_rng = np.random.default_rng([int(cfg.seed), 7])
        self.eval_metrics = metrics_for(self.eval_env)
        self.criterion = str(cfg.eval.get("criterion") or self.eval_metrics.criterion)
        # saved as resolved: a later default must not change, on resume, what best.pt is kept by
        self.config["eval"]["criterion"] = self.criterion
        self.eval_seed = int(cfg.eval.seed if cfg.eval.seed is not None else cfg.seed + EVAL_SEED_OFFSET)
        self._eval_starts = None  # drawn once: every evaluation meets the same starts

        # What the loop reads every step, as plain Python (a DictConfig lookup costs about as
        # much as the state env's whole step would let it).
        plain = OmegaConf.to_object(cfg.train)  # the schema's TrainConfig (a dict if untyped)
        self._train = cfg.train if isinstance(plain, dict) else plain
        self._noise = float(cfg.algo.exploration_noise)
        self.step = self.episode = 0
        # Seconds of this process's loop spent stepping the envs and updating (overlapped:
        # env_s is the whole step, the updates done while the workers stepped included);
        # warmup_env_s is env_s's part before train.start_steps (no updates to overlap with)
        # and warmup_wall_s the loop's wall clock to the end of the warm-up.
        self.timing = {"env_s": 0.0, "update_s": 0.0, "warmup_env_s": 0.0, "warmup_wall_s": 0.0}
        self.last_eval, self.best_score = math.nan, -math.inf
        self.last_eval_step = -1
        self.finished = False  # the final evaluation is done and saved (see finish)
        # Wall time of training summed over this run's processes (a resume adds to the saved
        # one), and the first evaluation in which every episode lapped cleanly (success 1):
        # time to a driving agent, the headline of issue 38.
        self.wall_before_s, self._wall_t0 = 0.0, time.perf_counter()
        self.milestones: dict[str, Any] = {}
        # What latest.pt holds now (see _state_key): a save that would write the same is
        # skipped. None: latest.pt is unknown or unreadable.
        self._saved: tuple[int, int, bool, int] | None = None
        self._replay_saved_step = -1
        self._stop: StopSignals | None = None  # while train() runs
        self._owed_eval_step = -1  # the step of an evaluation a stop cut short
        # latest.pt is bad and the resume came from latest.prev.pt: the next save replaces
        # latest.pt without making it the previous version (which would lose the good one).
        self._latest_is_bad = False
        resume_step = None
        if state is not None:
            self.load(*state)
            resume_step = self.step
        self.nothing_to_do = self.finished and self.step >= int(t.total_steps)
        self.finished = self.nothing_to_do  # a larger train.total_steps: it goes on, unfinished
        if self.nothing_to_do:
            # Hydra rewrote .hydra/ for this job; the run it would continue ended already.
            restore_config_copy(self.run_dir, self.config_subdir)
            self.video = VideoRecorder(None)
            return
        self.logger = Logger(self.run_dir, cfg.logger, self.config, resume_step=resume_step,
                             resume_eval_step=self.last_eval_step if state is not None else None,
                             config_subdir=self.config_subdir, move_aside=False)
        keep_config_copy(self.run_dir, self.config_subdir)
        # After the resume's config check (a resume with another encoder is refused before it
        # touches the run's copy) and after an older run's history, its copy included, moved
        # aside (in _build).
        if cfg.obs.kind == "encoded":
            copy_autoencoder(cfg.obs.checkpoint, self.run_dir, self.config["obs"]["sha256"])
        self.video = VideoRecorder(self.run_dir / "videos" if cfg.eval.video else None,
                                   fps=cfg.eval.video_fps, max_frames=cfg.eval.video_max_frames)

    def _state_to_resume(self, resume: bool) -> tuple[dict[str, Any], Path] | None:
        """latest.pt's payload and the file it came from, where this job continues the run:
        train.resume=true, or a requeued scheduler job (the id latest.pt was saved by)."""
        if not checkpoint.has_checkpoint(self.checkpoint_path):
            if resume:
                log.warning("train.resume=true but %s does not exist: starting afresh",
                            self.checkpoint_path)
            return None
        if resume:
            return checkpoint.load_latest(self.checkpoint_path, keys=_CHECKPOINT_KEYS)
        requeued = requeued_job_id()
        if requeued is None:
            return None
        try:
            state, path = checkpoint.load_latest(self.checkpoint_path, keys=_CHECKPOINT_KEYS)
        except checkpoint.CheckpointError as err:
            log.warning("%s: starting afresh", err)
            return None
        if state.get("job_id") != requeued:
            return None
        log.warning("job %s was requeued: resuming its own run from %s", self.job_id, path)
        return state, path

    # -- the loop -------------------------------------------------------------------------
    def train(self) -> float:
        """Train to train.total_steps (all envs' steps); return the last evaluation's criterion.

        A SIGTERM or SIGINT stops it after the step in flight with a checkpoint, and exits
        (SystemExit 128 + the signal) once the run folder is closed."""
        if self.nothing_to_do:
            log.warning("%s finished at step %d (its final evaluation is results.json): "
                        "nothing to do, nothing changed (raise train.total_steps to train on)",
                        self.run_dir, self.step)
            self.close()
            return self.last_eval
        with StopSignals() as stop:
            self._stop = stop
            try:
                if self._owed_eval_step == self.step:  # a stop cut this evaluation short
                    self.evaluate()
                self._loop(stop)
                self.envs.close()  # the evaluations ahead need only eval_env
                if stop.signum is None:
                    self.finish(stop)
                elif self._saved != self._state_key():
                    self.save()
            finally:
                self._stop = None
                self.close()
            stop.exit()
        return self.last_eval

    def _loop(self, stop: StopSignals) -> None:
        cfg, t = self.cfg, self._train
        n, total = int(t.num_envs), int(t.total_steps)
        eval_every, checkpoint_every = int(cfg.eval.every), int(cfg.checkpoint.every)
        obs = self.envs.reset(self.episode)
        for k in range(n):
            self.replay.start_episode(k, obs[k])
        episodes = [_EpisodeStats() for _ in range(n)]
        self.update_stats = _Averages()
        owed = 0.0
        start_steps, loop_t0 = int(t.start_steps), time.perf_counter()
        with logging_redirect_tqdm(), progress_bar(total=total, initial=self.step, unit="step",
                                           disable=not t.progress, mininterval=1.0,
                                           dynamic_ncols=True) as bar:
            while self.step < total:
                self._schedules()
                actions = self._act(obs)
                t0 = time.perf_counter()
                self.envs.step_async(actions)
                if t.overlap:  # the workers step while the learner updates
                    owed = self._updates(owed, n)
                steps = self.envs.step_wait()
                env_time = time.perf_counter() - t0
                self.timing["env_s"] += env_time
                if self.step < start_steps:
                    self.timing["warmup_env_s"] += env_time
                    self.timing["warmup_wall_s"] = time.perf_counter() - loop_t0
                self.step += n
                for k in range(n):
                    done = bool(steps.terminated[k] or steps.truncated[k])
                    last = steps.final_obs[k] if done else steps.next_obs[k]
                    self.replay.add(k, actions[k], float(steps.reward[k]), last,
                                    bool(steps.terminated[k]), bool(steps.truncated[k]))
                    episodes[k].add(float(steps.reward[k]), steps.infos[k], env_time / n)
                if not t.overlap:
                    owed = self._updates(owed, n)
                for k in range(n):
                    if steps.terminated[k] or steps.truncated[k]:
                        self.episode += 1
                        self._log_episode(episodes[k], bool(steps.terminated[k]))
                        if self.expert is not None:
                            self.expert.reset()
                        episodes[k] = _EpisodeStats()
                        self.replay.start_episode(k, steps.next_obs[k])
                obs = steps.next_obs
                if self._crossed(eval_every):
                    self.evaluate()
                    bar.set_postfix(eval=f"{self.last_eval:.2f}", refresh=False)
                if self._crossed(checkpoint_every):
                    self.save()
                bar.update(n)
                if stop.signum is not None:
                    break

    def _crossed(self, every: int) -> bool:
        """True on the step that reaches a multiple of `every` (num_envs steps at a time)."""
        return self.step // every > (self.step - int(self._train.num_envs)) // every

    def _schedules(self) -> None:
        t = self._train
        e = t.exploration
        self.agent.exploration_noise = exploration_at(
            self.step, self._noise, e.final, int(e.decay_steps))
        c = t.curriculum
        if c.method and self.step % max(int(c.every), 1) < int(t.num_envs):
            self.envs.call(c.method, min(1.0, self.step / max(int(c.steps), 1)))

    def _act(self, obs: np.ndarray) -> np.ndarray:
        if self.step < int(self._train.start_steps):
            if self.expert is not None:
                return self.envs.expert_actions(self.expert, float(self._train.warmup.noise),
                                                self.warmup_rng)
            if self.envs.env is not None:  # one env: the action space's own stream, as before
                return self.envs.action_space.sample()[None]
            return self.envs.random_actions()
        return np.asarray(self.agent.act(obs, explore=True), dtype=np.float32).reshape(
            len(obs), -1)

    def _updates(self, owed: float, n: int) -> float:
        """Pay the updates owed for n env steps (updates_per_step each), once training starts."""
        t = self._train
        if self.step < int(t.start_steps) or len(self.replay) < self.agent.batch_size:
            return owed
        owed += float(t.updates_per_step) * n
        t0 = time.perf_counter()
        while owed >= 1:
            self.update_stats.add(self.agent.update(self.replay.sample(self.agent.batch_size)))
            owed -= 1
        elapsed = time.perf_counter() - t0
        self.update_stats.time += elapsed
        self.timing["update_s"] += elapsed
        return owed

    def _log_episode(self, episode: _EpisodeStats, terminated: bool) -> None:
        metrics = {
            "episode": self.episode,
            "episode_return": episode.ret,
            "episode_length": episode.length,
            "terminated": float(terminated),
            **{f"reward_terms/{k}": v for k, v in episode.terms.items()},
            **self.update_stats.means(),
            "exploration_noise": float(self.agent.exploration_noise),
            "env_steps_per_s": episode.length / episode.env_time if episode.env_time else math.nan,
            "updates": self.agent.num_updates,
        }
        self.logger.log("train", metrics, self.step)
        self.update_stats = _Averages()

    # -- evaluation -----------------------------------------------------------------------
    def evaluate(self, episodes: int | None = None, final: bool = False) -> dict[str, float] | None:
        """Episodes without exploration noise from fixed seeded starts (the same each time).

        A stop signal ends it before its next episode, with no record (None): the checkpoint
        the stop saves owes it, and the resume runs it first."""
        n = int(episodes or self.cfg.eval.episodes)
        if final:
            starts = self.eval_metrics.starts(self.eval_env, n, self.eval_seed)
        else:  # drawn once: every training-time evaluation meets the same starts
            if self._eval_starts is None:
                self._eval_starts = self.eval_metrics.starts(self.eval_env, n, self.eval_seed)
            starts = self._eval_starts
        name = f"{'final' if final else 'step'}_{self.step:08d}"
        stop = self._stop

        def on_episode(k: int):
            if stop is not None and stop.signum is not None:
                raise _EvaluationStopped
            if k != 0:
                return None, None
            return (lambda env, info, r, ret: self.video.record(env),
                    lambda env: self.video.init(env, name))

        t0 = time.perf_counter()
        try:
            summary, records = evaluate(self.eval_env,
                                        lambda obs: self.agent.act(obs, explore=False),
                                        n, self.eval_seed, on_episode, starts,
                                        progress=f"{'final ' if final else ''}eval at {self.step}"
                                        if self._train.progress else None)
        except _EvaluationStopped:
            self.video.save()  # the clip of a whole first episode, recorded again on resume
            if not final:  # the final one is left anyway: finish() stops before it
                self._owed_eval_step = self.step
            log.warning("%s at step %d stopped before its next episode: the resume runs it "
                        "again", "final evaluation" if final else "evaluation", self.step)
            return None
        self._owed_eval_step = -1
        video_path = self.video.save()
        score = float(summary.get(self.criterion, math.nan))
        self.last_eval, self.last_eval_step = score, self.step
        wall_min, load = self.train_wall_s() / 60, loadavg()
        if not final:
            if summary.get("success") == 1.0 and "first_clean_lap_step" not in self.milestones:
                self.milestones.update(first_clean_lap_step=self.step,
                                       first_clean_lap_wall_min=wall_min,
                                       first_clean_lap_loadavg=load)
                log.info("first evaluation in which every episode laps cleanly: step %d, "
                         "%.1f min of training (load %s)", self.step, wall_min, load)
            if score > self.best_score:
                self.milestones.update(best_step=self.step, best_wall_min=wall_min)
        if not final and score > self.best_score:
            self.best_score = score
            self.save(self.best_path, quiet=True)
        summary = {**summary, "criterion": self.criterion, "score": score,
                   "best_score": self.best_score, "eval_wall_s": time.perf_counter() - t0,
                   "train_wall_min": wall_min, "loadavg": load, **self.milestones}
        if video_path is not None:
            summary["video"] = str(video_path.relative_to(self.run_dir))
        if not final:  # the final evaluation's record is results.json
            self.logger.log("eval", summary, self.step)
        log.info("eval at step %d: %s %.3f (best %.3f), return %.2f over %d episodes", self.step,
                 self.criterion, score, self.best_score, summary["episode_return"], n)
        if final:
            write_text(self.run_dir / "results.json", _json({"summary": summary, "episodes": records}))
        return summary

    def finish(self, stop: StopSignals | None = None) -> float:
        """The end of the run, each part saved before the next: the last evaluation and a
        checkpoint after it, then the final evaluation (eval.final_episodes, results.json)
        and a checkpoint marked finished. A stop asked for before the final evaluation
        leaves it to the resume."""
        if self.last_eval_step != self.step:
            self.evaluate()
        if self._saved != self._state_key():
            self.save()
        if stop is not None and stop.signum is not None:
            return self.last_eval
        final_episodes = int(self.cfg.eval.final_episodes or 0)
        if final_episodes > 0 and self.evaluate(final_episodes, final=True) is None:
            return self.last_eval  # stopped during it: the resume runs it again
        self.finished = True
        self.save()
        return self.last_eval

    # -- checkpoints ----------------------------------------------------------------------
    def train_wall_s(self) -> float:
        """Seconds of training wall time, this process's plus the saved runs' before it."""
        return self.wall_before_s + (time.perf_counter() - self._wall_t0)

    def save(self, path: Path | None = None, quiet: bool = False) -> Path:
        payload = {
            "agent": self.agent.state_dict(),
            "step": self.step,
            "episode": self.episode,
            "last_eval": self.last_eval,
            "best_score": self.best_score,
            "last_eval_step": self.last_eval_step,
            "rng": checkpoint.rng_state(),
            "replay_rng": self.replay.rng_state(),
            "action_space_rng": self.envs.action_space.np_random.bit_generator.state,
            "warmup_rng": self.warmup_rng.bit_generator.state,
            "config": self.config,
            "finished": self.finished,
            "eval_owed_step": self._owed_eval_step,
            "job_id": self.job_id,  # a requeued job resumes the checkpoints it saved
            "train_wall_s": self.train_wall_s(),
            "milestones": dict(self.milestones),
        }
        latest = path is None
        path = checkpoint.save(path or self.checkpoint_path, payload,
                               keep_previous=latest and not self._latest_is_bad)
        if latest:
            self._saved, self._latest_is_bad = self._state_key(), False
            if self.cfg.replay.save and self._replay_saved_step != self.step:
                # The step says which checkpoint the buffer belongs to (see load).
                checkpoint.save(self.replay_path, {**self.replay.state_dict(), "step": self.step},
                                keep_previous=False)
                self._replay_saved_step = self.step
        if not quiet:
            log.info("checkpoint at step %d: %s", self.step, path)
        return path

    def _state_key(self) -> tuple[int, int, bool, int]:
        return self.step, self.last_eval_step, self.finished, self._owed_eval_step

    def load(self, state: dict[str, Any], path: Path) -> None:
        """Continue from `state`, the payload of checkpoint `path` (latest.pt or its fallback)."""
        # Every section: the seed, the warm-up, exploration and replay settings shape the run
        # as much as the weights do; what may change is checkpoint.RESUMABLE_KEYS, and a
        # setting added since the checkpoint was written may be absent from it if this run
        # leaves it at its default.
        saved_eval = state["config"].setdefault("eval", {})
        if saved_eval.get("criterion") is None:  # saved unresolved: the criterion it ran with
            saved_eval["criterion"] = getattr(self.eval_metrics, "saved_null_criterion",
                                              self.eval_metrics.criterion)
        mismatch = checkpoint.config_mismatch(state["config"], self.config, keys=None,
                                              defaults=schema.defaults())
        if mismatch:
            hint = ""
            if any(m.startswith("eval.criterion:") for m in mismatch):
                hint = (f"\n(its best.pt was kept by eval.criterion={saved_eval['criterion']}: pass "
                        "that to continue it)")
            raise checkpoint.CheckpointError(
                f"checkpoint {path} was trained with another config; differences "
                f"(saved -> this run):\n  " + "\n  ".join(mismatch) + hint)
        with checkpoint.naming(path):
            self.agent.load_state_dict(state["agent"])
            self.step, self.episode = int(state["step"]), int(state["episode"])
            self.last_eval, self.best_score = float(state["last_eval"]), float(state["best_score"])
            self.best_score = max(self.best_score, self._saved_best_score())
            self.last_eval_step = int(state["last_eval_step"])
            checkpoint.set_rng_state(state["rng"])
            self.replay.set_rng_state(state["replay_rng"])
            self.envs.action_space.np_random.bit_generator.state = state["action_space_rng"]
            if "warmup_rng" in state:  # checkpoints before it was saved draw the warm-up afresh
                self.warmup_rng.bit_generator.state = state["warmup_rng"]
            self.finished = bool(state.get("finished", False))
            self._owed_eval_step = int(state.get("eval_owed_step", -1))
            self.wall_before_s, self._wall_t0 = float(state.get("train_wall_s", 0.0)), time.perf_counter()
            self.milestones = dict(state.get("milestones") or {})
        self._latest_is_bad = path != self.checkpoint_path
        self._saved = None if self._latest_is_bad else self._state_key()
        if self.replay_path.exists():
            replay = checkpoint.load(self.replay_path)
            saved_step = replay.get("step")
            if saved_step is not None and int(saved_step) != self.step:
                log.warning("%s holds the buffer of step %d, the checkpoint %s step %d (a crash "
                            "between the two writes, or a fallback to the previous checkpoint): "
                            "continuing with it", self.replay_path, int(saved_step), path,
                            self.step)
            with checkpoint.naming(self.replay_path):
                self.replay.load_state_dict(replay)
            if saved_step is not None and int(saved_step) == self.step:
                self._replay_saved_step = self.step
            log.info("resumed replay buffer: %d transitions", len(self.replay))
        else:
            log.warning("resuming without a saved replay buffer (%s does not exist; "
                        "replay.save=true writes it): it refills from empty", self.replay_path)
        own = (self.config["env"].get("kwargs") or {}).get("curriculum_steps") or 0
        if int(own) > 0:  # the env's own curriculum counts its own steps: continue it too
            self.envs.call("restore_step_count", self.step // int(self._train.num_envs))
        log.info("resumed %s at step %d", path, self.step)

    def _saved_best_score(self) -> float:
        """best.pt's score: latest.pt can be older than the last best evaluation (eval.every
        below checkpoint.every, or a fallback to latest.prev.pt), and a resume must not let a
        worse evaluation replace best.pt."""
        if not self.best_path.is_file():
            return -math.inf
        try:
            return float(checkpoint.load(self.best_path, keys=("best_score",))["best_score"])
        except checkpoint.CheckpointError as err:
            log.warning("%s; the next evaluation that beats latest.pt's best score replaces it",
                        err)
            return -math.inf

    def close(self) -> None:
        """Close the logs and envs, then let go of the run folder (idempotent)."""
        try:
            for part in ("logger", "envs", "eval_env"):
                if getattr(self, part, None) is not None:
                    getattr(self, part).close()
                    setattr(self, part, None)
        finally:
            self.lock.release()


class _EvaluationStopped(Exception):
    """A stop signal arrived during an evaluation: it ends before its next episode."""


def _without_stop_signals(build: Callable[[], Any]) -> Any:
    """build() with SIGINT and SIGTERM ignored, so that the env workers it spawns inherit
    that: a Ctrl-C reaches the whole process group and SLURM signals every process of a job,
    and a worker killed mid-step would fail the step the loop is finishing. The workers end
    when the loop closes them, or when their pipe to it breaks."""
    if threading.current_thread() is not threading.main_thread():
        return build()
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return build()
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


_CHECKPOINT_KEYS = ("agent", "step", "episode", "last_eval", "best_score", "last_eval_step", "rng",
                    "replay_rng", "action_space_rng", "config")


class _EpisodeStats:
    """One training episode in flight: return, length, reward terms, env time."""

    def __init__(self) -> None:
        self.ret, self.length, self.env_time = 0.0, 0, 0.0
        self.terms: dict[str, float] = defaultdict(float)

    def add(self, reward: float, info: dict, env_time: float) -> None:
        self.ret += reward
        self.length += 1
        self.env_time += env_time
        for name, value in (info.get("reward_terms") or {}).items():
            self.terms[name] += float(value)


class _Averages:
    """Per-key means of the update metrics (TD3's actor_loss comes every policy_delay updates:
    it is averaged over the updates that produced it, not over all)."""

    def __init__(self) -> None:
        self.sums: dict[str, Any] = defaultdict(float)
        self.counts: dict[str, int] = defaultdict(int)
        self.updates, self.time = 0, 0.0

    def add(self, metrics: dict[str, float]) -> None:
        self.updates += 1
        for key, value in metrics.items():
            self.sums[key] += value
            self.counts[key] += 1

    def means(self) -> dict[str, Any]:
        # float(): on a GPU the sums are device tensors, read here, once per logged episode.
        out: dict[str, Any] = {key: float(self.sums[key]) / self.counts[key] for key in self.sums}
        out["updates_per_s"] = self.updates / self.time if self.time else math.nan
        return out


def _json(payload: dict) -> str:
    import json

    def clean(value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, list):
            return [clean(v) for v in value]
        return value

    return json.dumps(clean(payload), indent=1)
