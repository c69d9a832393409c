"""End to end: the workspace trains, evaluates, records, checkpoints and resumes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from hydra import compose, initialize_config_dir

import driving.training.schema  # noqa: F401
from driving.checkpoint import CheckpointError
from driving.training.workspace import Workspace, set_global_state

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]
DUMMY_ID = "duckdrive_test/DummyImage-v0"


class DummyImageEnv(gym.Env):
    """A dot that the action moves across a small image; reward for staying near the centre."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, render_mode=None, height=60, width=80):
        self.render_mode = render_mode
        self.height, self.width = height, width
        self.observation_space = spaces.Box(0, 255, (height, width, 3), np.uint8)
        self.action_space = spaces.Box(np.array([0.0, -1.0], np.float32),
                                       np.array([1.0, 1.0], np.float32))
        self.pos = np.zeros(2)

    def _obs(self) -> np.ndarray:
        img = np.zeros((self.height, self.width, 3), np.uint8)
        row = int((self.pos[0] + 1) / 2 * (self.height - 4))
        col = int((self.pos[1] + 1) / 2 * (self.width - 4))
        img[row:row + 4, col:col + 4] = 255
        return img

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(-0.5, 0.5, 2)
        return self._obs(), {}

    def step(self, action):
        self.pos = self.pos + 0.1 * (np.asarray(action, float) - [0.5, 0.0])
        off = bool(np.any(np.abs(self.pos) > 1.0))
        self.pos = np.clip(self.pos, -1, 1)
        centre = -float(np.abs(self.pos).sum())
        terms = {"centre": centre, "off": -10.0 * off}
        return self._obs(), centre - 10.0 * off, off, False, {"reward_terms": terms}

    def render(self):
        return self._obs()


if DUMMY_ID not in gym.registry:
    gym.register(id=DUMMY_ID, entry_point=DummyImageEnv, max_episode_steps=40)


def config(*overrides: str):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=["env=pendulum", "train.num_threads=1",
                                           "train.progress=false", "logger=none", *overrides])


def read(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


PIXELS = (f"env.id={DUMMY_ID}", "obs=pixels", "env.max_episode_steps=40", "algo.batch_size=8",
          "train.start_steps=30", "eval.every=50", "eval.episodes=2", "checkpoint.every=50")


def test_pixels_train_checkpoint_resume(tmp_path):
    ws = Workspace(config(*PIXELS, "train.total_steps=100", "eval.video=true",
                          "eval.final_episodes=0"), run_dir=tmp_path)
    assert ws.config["algo"]["obs_kind"] == "pixels"
    assert ws.train() == pytest.approx(read(tmp_path / "eval.jsonl")[-1]["episode_return"])
    train_rows, eval_rows = read(tmp_path / "train.jsonl"), read(tmp_path / "eval.jsonl")
    assert [r["step"] for r in eval_rows] == [50, 100]
    assert {"episode_return", "episode_length", "reward_terms/centre", "critic_loss", "q",
            "updates_per_s", "env_steps_per_s"} <= set(train_rows[-1])
    assert "reward_terms/off" in eval_rows[0]
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["step_00000050.mp4", "step_00000100.mp4"]
    assert videos[0].stat().st_size > 0
    state = torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=True)
    assert state["step"] == 100 and state["config"]["algo"]["obs_shape"] == [60, 80, 3]
    updates = state["agent"]["num_updates"]

    ws = Workspace(config(*PIXELS, "train.total_steps=150", "eval.video=false",
                          "train.resume=true"), run_dir=tmp_path)
    assert ws.step == 100 and ws.agent.num_updates == updates
    ws.train()
    steps = [r["step"] for r in read(tmp_path / "eval.jsonl")]
    assert steps == [50, 100, 150]
    train_steps = [r["step"] for r in read(tmp_path / "train.jsonl")]
    assert train_steps == sorted(set(train_steps)) and train_steps[-1] <= 150
    assert torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=True)["step"] == 150


def test_vector_resume_with_replay_and_rng(tmp_path):
    overrides = ("algo=ddpg", "algo.batch_size=16", "train.start_steps=50", "eval.every=100",
                 "eval.episodes=1", "eval.video=false", "checkpoint.every=100", "replay.save=true")
    ws = Workspace(config(*overrides, "train.total_steps=200"), run_dir=tmp_path)
    assert ws.cfg.obs.kind == "vector" and ws.config["algo"]["obs_kind"] == "vector"
    ws.train()
    filled = len(ws.replay)
    torch_rng = torch.get_rng_state()
    ws = Workspace(config(*overrides, "train.total_steps=300", "train.resume=true"),
                   run_dir=tmp_path)
    assert len(ws.replay) == filled and ws.step == 200
    assert torch.equal(torch.get_rng_state(), torch_rng)
    ws.train()
    assert [r["step"] for r in read(tmp_path / "eval.jsonl")] == [100, 200, 300]


RESUME = ("algo=ddpg", "algo.batch_size=16", "train.start_steps=50", "eval.episodes=1",
          "eval.video=false", "replay.save=true")


def test_a_resume_from_an_older_latest_pt_keeps_best_pt_s_score(tmp_path, caplog):
    """latest.pt can predate the last best evaluation (evaluations every 50 steps, checkpoints
    every 100, or a fallback to latest.prev.pt): its best score must not let a worse
    evaluation replace best.pt. And a replay from another step than the checkpoint's warns."""
    every = ("eval.every=50", "checkpoint.every=100")
    Workspace(config(*RESUME, *every, "train.total_steps=200"), run_dir=tmp_path).train()
    checkpoints = tmp_path / "checkpoints"
    best = torch.load(checkpoints / "best.pt", weights_only=True)["best_score"]
    latest = torch.load(checkpoints / "latest.pt", weights_only=True)
    torch.save({**latest, "best_score": best - 100.0}, checkpoints / "latest.pt")
    replay = torch.load(checkpoints / "replay.pt", weights_only=True)
    torch.save({**replay, "step": 150}, checkpoints / "replay.pt")
    with caplog.at_level("WARNING"):
        ws = Workspace(config(*RESUME, *every, "train.total_steps=300", "train.resume=true"),
                       run_dir=tmp_path)
    assert ws.step == 200 and ws.best_score == best
    assert "replay.pt holds the buffer of step 150" in caplog.text
    ws.close()


def test_a_resume_with_another_seed_or_warm_up_is_refused_naming_the_keys(tmp_path):
    every = ("eval.every=100", "checkpoint.every=100")
    Workspace(config(*RESUME, *every, "train.total_steps=100"), run_dir=tmp_path).train()
    before = (tmp_path / "train.jsonl").read_bytes()
    with pytest.raises(CheckpointError, match=r"seed: 0 -> 1\n  train\.start_steps: 50 -> 60"):
        Workspace(config(*RESUME, *every, "seed=1", "train.start_steps=60", "train.resume=true"),
                  run_dir=tmp_path)
    assert (tmp_path / "train.jsonl").read_bytes() == before  # nothing written is lost
    # what a resume may change: the budget, threads, evaluation frequency, videos
    ws = Workspace(config(*RESUME, "eval.every=50", "checkpoint.every=100", "train.num_threads=2",
                          "train.total_steps=150", "train.resume=true"), run_dir=tmp_path)
    assert ws.step == 100
    ws.close()


def test_a_misspelt_checkpoint_is_an_error_and_an_autoencoder_is_not_a_policy(tmp_path):
    from driving.training.factory import load_policy, resolve_checkpoint

    Workspace(config(*RESUME, "eval.every=100", "checkpoint.every=100", "train.total_steps=100"),
              run_dir=tmp_path).train()
    assert resolve_checkpoint(tmp_path).name == "best.pt"
    with pytest.raises(FileNotFoundError, match=r"no checkpoints/bset\.pt \(it holds \['best"):
        resolve_checkpoint(tmp_path, "bset.pt")
    (tmp_path / "checkpoints" / "best.pt").unlink()
    assert resolve_checkpoint(tmp_path).name == "latest.pt"  # the default falls back, logged
    with pytest.raises(CheckpointError, match=r"replay\.pt lacks \['agent', 'config'\]"):
        load_policy(tmp_path / "checkpoints" / "replay.pt")


def test_resume_without_checkpoint_starts_afresh(tmp_path):
    ws = Workspace(config("train.resume=true", "train.total_steps=10", "eval.video=false"),
                   run_dir=tmp_path)
    assert ws.step == 0
    ws.close()


def test_corrupt_checkpoint_names_the_file(tmp_path):
    path = tmp_path / "checkpoints" / "latest.pt"
    path.parent.mkdir(parents=True)
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="latest.pt"):
        Workspace(config("train.resume=true", "eval.video=false"), run_dir=tmp_path)


def test_a_flipped_bit_in_a_weight_is_caught_and_the_previous_checkpoint_used(tmp_path):
    # torch.load reads tensor data unchecked: one flipped byte once loaded as a wrong weight.
    from driving import checkpoint as ckpt

    path = tmp_path / "latest.pt"
    weight = torch.arange(4096, dtype=torch.float32)
    ckpt.save(path, {"w": weight, "step": 1})
    ckpt.save(path, {"w": weight + 1, "step": 2})  # the first becomes latest.prev.pt
    raw = bytearray(path.read_bytes())
    at = raw.find((weight + 1)[1000:1004].numpy().tobytes())
    assert at > 0
    raw[at] ^= 0x10
    path.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match=r"latest.pt is corrupt: .* fails its CRC"):
        ckpt.load(path)
    state, used = ckpt.load_latest(path)
    assert used.name == "latest.prev.pt" and state["step"] == 1
    assert torch.equal(state["w"], weight)
    # a file written with torch's CRCs turned off has none to check: it loads
    torch.serialization.set_crc32_options(False)
    try:
        ckpt.save(tmp_path / "no_crc.pt", {"w": weight})
    finally:
        torch.serialization.set_crc32_options(True)
    assert torch.equal(ckpt.load(tmp_path / "no_crc.pt")["w"], weight)


def test_a_replay_pt_that_is_not_this_runs_buffer_is_an_error_naming_it(tmp_path):
    from driving import checkpoint as ckpt

    args = ("train.total_steps=60", "train.start_steps=30", "checkpoint.every=60",
            "replay.save=true", "eval.every=60", "eval.episodes=1", "eval.final_episodes=0")
    Workspace(config(*args), run_dir=tmp_path).train()
    replay_pt = tmp_path / "checkpoints" / "replay.pt"
    good = ckpt.load(replay_pt)
    for broken in ({k: v for k, v in good.items() if k != "buffers"},  # latest.pt-like
                   {**good, "buffers": [{**good["buffers"][0], "head": 10 ** 6}]}):
        ckpt.save(replay_pt, broken, keep_previous=False)
        with pytest.raises(CheckpointError, match=r"replay\.pt does not fit this run"):
            Workspace(config(*args, "train.total_steps=90", "train.resume=true"),
                      run_dir=tmp_path)


def test_a_checkpoint_whose_agent_does_not_fit_names_the_file(tmp_path):
    from driving import checkpoint as ckpt
    from driving.training.factory import load_policy

    Workspace(config("train.total_steps=40", "train.start_steps=20", "eval.every=40",
                     "eval.episodes=1", "eval.final_episodes=0", "checkpoint.every=40"),
              run_dir=tmp_path).train()
    latest = tmp_path / "checkpoints" / "latest.pt"
    state = ckpt.load(latest)
    for broken in ({**state, "agent": {}},
                   {**state, "config": {**state["config"],
                                        "algo": {**state["config"]["algo"], "no_such_arg": 1}}}):
        ckpt.save(latest, broken, keep_previous=False)
        with pytest.raises(CheckpointError, match=r"latest\.pt does not fit this run"):
            load_policy(latest)
    # a device this machine lacks is not the file's fault
    if not torch.cuda.is_available():
        ckpt.save(latest, state, keep_previous=False)
        with pytest.raises(RuntimeError, match="torch sees no CUDA device") as err:
            load_policy(latest, device="cuda")
        assert not isinstance(err.value, CheckpointError)


def test_global_state_is_reset_per_job():
    set_global_state(3, 1)
    a = torch.rand(3)
    set_global_state(3, 2)
    assert torch.get_num_threads() == 2
    torch.testing.assert_close(a, torch.rand(3))
    torch.set_num_threads(1)


def test_denormals_are_flushed_per_job_unless_asked_not_to():
    from driving.analysis.bench_agent import flushes_denormals

    set_global_state(0, 1, flush_denormal=False)
    assert not flushes_denormals()
    set_global_state(0, 1)  # the default, as train.flush_denormal
    assert flushes_denormals()
    assert config().train.flush_denormal is True
    ws_cfg = config("train.flush_denormal=false")
    assert ws_cfg.train.flush_denormal is False


def test_modified_configs_and_replay_sizes():
    assert config().replay.capacity == 100_000  # the recipe's; the paper's baseline sets its own
    assert config("+experiment=paper_ddpg_baseline").replay.capacity == 10_000
    cfg = config("algo=td3_modified")
    assert cfg.replay.capacity == 100_000 and cfg.algo.modified_critic
    assert cfg.algo._target_ == "driving.agents.td3.TD3Agent"
    assert config("algo=ddpg_modified").algo._target_ == "driving.agents.ddpg.DDPGAgent"
    assert config("obs=pixels").obs.kind == "pixels"


def test_train_script(tmp_path):
    env = dict(os.environ, WANDB_MODE="disabled", OMP_NUM_THREADS="1")
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), "env=pendulum", "algo=td3",
           "train.total_steps=120", "train.start_steps=60", "eval.every=120", "eval.episodes=1",
           "eval.video=false", "train.num_threads=1", "train.progress=false",
           f"hydra.run.dir={tmp_path}"]
    subprocess.run(cmd, check=True, env=env, cwd=tmp_path, capture_output=True, timeout=120)
    assert read(tmp_path / "eval.jsonl")[0]["step"] == 120
    assert (tmp_path / "checkpoints" / "latest.pt").exists()
    assert (tmp_path / ".hydra" / "config.yaml").exists()


def test_same_seed_same_run(tmp_path):
    overrides = ("algo.batch_size=16", "train.start_steps=100", "train.total_steps=400",
                 "eval.every=400", "eval.episodes=1", "eval.video=false", "seed=7")
    keys = ("step", "episode_return", "critic_loss", "q", "actor_loss")
    rows = []
    for name in ("a", "b"):
        Workspace(config(*overrides), run_dir=tmp_path / name).train()
        rows.append([{k: r.get(k) for k in keys} for r in read(tmp_path / name / "train.jsonl")]
                    + [{k: r.get(k) for k in ("step", "episode_return", "score")}
                       for r in read(tmp_path / name / "eval.jsonl")])
    assert rows[0] == rows[1]


def test_a_frame_stack_trains_and_loads_back_with_its_stack(tmp_path):
    from driving.training.factory import load_policy, make_env

    env = make_env({"id": DUMMY_ID}, None, {"kind": "pixels", "frame_stack": 3})
    first, _ = env.reset(seed=0)
    assert first.shape == (60, 80, 9)
    assert np.array_equal(first[..., :3], first[..., 6:])  # the first frame in every slot
    nxt, *_ = env.step(np.array([1.0, 1.0], np.float32))
    assert np.array_equal(nxt[..., :6], first[..., 3:]) and not np.array_equal(nxt[..., 6:], first[..., 6:])
    # The replay stores each stack's newest frame and rebuilds the stacks StackFrames made
    # (reward t keys each transition to the observations it saw).
    from driving.training.replay import ReplayBuffer

    lean = ReplayBuffer((60, 80, 9), np.uint8, 2, capacity=10, frame_stack=3)
    seen, t = {}, 0
    for episode in range(3):
        obs, _ = env.reset(seed=episode)
        lean.start_episode(obs)
        for i in range(4):
            nxt, *_ = env.step(np.array([1.0, 0.5], np.float32))
            seen[t] = (obs, nxt)
            lean.add(np.zeros(2, np.float32), float(t), nxt, terminated=False, truncated=i == 3)
            obs, t = nxt, t + 1
    batch = lean.sample(64)
    assert lean.obs.shape[-1] == 3 and len(lean) < 12  # 15 frames in 10 slots
    for obs, reward, nxt in zip(batch.obs, batch.reward, batch.next_obs, strict=True):
        assert np.array_equal(obs, seen[int(reward)][0]) and np.array_equal(nxt, seen[int(reward)][1])
    env.close()
    with pytest.raises(ValueError, match="frame stacks are for obs=pixels"):
        make_env({"id": "Pendulum-v1"}, None, {"kind": "vector", "frame_stack": 2})

    ws = Workspace(config(*PIXELS, "obs.frame_stack=2", "train.total_steps=60"), run_dir=tmp_path)
    ws.train()
    assert ws.config["algo"]["obs_shape"] == [60, 80, 6]
    assert ws.replay.buffers[0].obs.shape[1:] == (60, 80, 3)  # one frame per slot
    policy = load_policy(tmp_path / "checkpoints" / "latest.pt")
    env = policy.make_env()
    obs, _ = env.reset(seed=1)
    assert obs.shape == (60, 80, 6) and policy(obs).shape == (2,)
    env.close()


def test_a_job_sets_its_environment_without_leaking_into_the_next(monkeypatch):
    # Jobs that share a process (a reused joblib worker) once kept the first job's
    # WANDB_MODE / LP_NUM_THREADS: os.environ.setdefault let the earlier job win.
    from driving.training import jobenv

    for name in ("DUCKDRIVE_TEST_VAR", "DUCKDRIVE_USER_VAR"):  # restored (absent) at teardown
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(jobenv, "_SET_BY_JOBS", {})
    assert jobenv.set_for_job("DUCKDRIVE_TEST_VAR", "online") == "online"
    assert jobenv.set_for_job("DUCKDRIVE_TEST_VAR", "offline") == "offline"
    assert jobenv.set_for_job("DUCKDRIVE_TEST_VAR", None) is None
    assert "DUCKDRIVE_TEST_VAR" not in os.environ
    # a value the user (or a caller) set wins over every job's setting
    monkeypatch.setenv("DUCKDRIVE_USER_VAR", "user")
    assert jobenv.set_for_job("DUCKDRIVE_USER_VAR", "online") == "user"
    assert jobenv.set_for_job("DUCKDRIVE_USER_VAR", None) == "user"


def test_two_runs_in_one_process_each_get_their_render_threads(tmp_path, monkeypatch):
    from driving.training import jobenv

    monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    monkeypatch.setattr(jobenv, "_SET_BY_JOBS", {})
    first = Workspace(config("train.render_threads=3"), run_dir=tmp_path / "a")
    assert os.environ["LP_NUM_THREADS"] == "3"
    first.close()
    second = Workspace(config("train.render_threads=null"), run_dir=tmp_path / "b")
    assert "LP_NUM_THREADS" not in os.environ  # not the first run's 3
    second.close()


# -- the end of a run and what a resume makes of it ------------------------------------------
# The case: total_steps not a multiple of eval.every, so the run's last evaluation
# (at 500) comes from finish(), after the loop's checkpoint at 500.
END = ("algo=ddpg", "algo.batch_size=16", "algo.vector_hidden=[32,32]", "train.start_steps=50",
       "eval.every=200", "eval.episodes=1", "eval.final_episodes=1", "eval.video=false",
       "checkpoint.every=100", "train.total_steps=500", "env.max_episode_steps=50")


def _eval_steps(run_dir: Path) -> list[int]:
    return [r["step"] for r in read(run_dir / "eval.jsonl")]


def _contents(run_dir: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in sorted(run_dir.rglob("*"))
            if p.is_file()}


def test_a_resume_of_a_finished_run_says_so_and_changes_nothing(tmp_path, caplog):
    Workspace(config(*END), run_dir=tmp_path).train()
    assert _eval_steps(tmp_path) == [200, 400, 500]
    assert (tmp_path / "results.json").exists()
    before = _contents(tmp_path)
    with caplog.at_level("WARNING"):
        Workspace(config(*END, "train.resume=true"), run_dir=tmp_path).train()
    assert "finished at step 500" in caplog.text and "nothing to do" in caplog.text
    assert _contents(tmp_path) == before  # records, checkpoints, results: byte for byte


@pytest.mark.parametrize("killed_in", ["final_evaluation", "save_after_last_evaluation"])
def test_a_run_killed_at_its_end_repeats_no_record_when_resumed(tmp_path, monkeypatch, killed_in):
    class Killed(BaseException):
        pass

    evaluate, save = Workspace.evaluate, Workspace.save

    def dies_in_final_evaluation(self, episodes=None, final=False):
        if final:
            raise Killed
        return evaluate(self, episodes, final)

    def dies_saving_the_last_evaluation(self, path=None, quiet=False):
        if path is None and self.step == 500 and self.last_eval_step == 500:
            raise Killed
        return save(self, path, quiet)

    monkeypatch.setattr(Workspace, "evaluate" if killed_in == "final_evaluation" else "save",
                        dies_in_final_evaluation if killed_in == "final_evaluation"
                        else dies_saving_the_last_evaluation)
    with pytest.raises(Killed):
        Workspace(config(*END), run_dir=tmp_path).train()
    assert not (tmp_path / "run.lock").exists()  # an error closes the run folder too
    monkeypatch.undo()
    Workspace(config(*END, "train.resume=true"), run_dir=tmp_path).train()
    assert _eval_steps(tmp_path) == [200, 400, 500]
    assert (tmp_path / "results.json").exists()
    assert torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=True)["finished"]


def test_after_a_fallback_to_latest_prev_the_next_save_keeps_that_good_checkpoint(tmp_path):
    from driving import checkpoint as ckpt

    Workspace(config(*END, "train.total_steps=200", "eval.final_episodes=0"),
              run_dir=tmp_path).train()
    latest = tmp_path / "checkpoints" / "latest.pt"
    good = ckpt.load(ckpt.previous_path(latest))["step"]
    latest.write_bytes(b"torn" + latest.read_bytes()[4:])  # corrupt: load_latest falls back
    ws = Workspace(config(*END, "train.total_steps=300", "train.resume=true",
                          "eval.final_episodes=0"), run_dir=tmp_path)
    try:
        assert ws.step == good
        ws.save()
        assert ckpt.load(ckpt.previous_path(latest))["step"] == good  # still the good one
        assert ckpt.load(latest)["step"] == good
    finally:
        ws.close()


def test_orphan_temporaries_of_a_killed_save_are_removed_at_start(tmp_path):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    orphan = folder / ".replay.pt.ab12cd34.tmp"
    orphan.write_bytes(b"half a replay buffer")
    ws = Workspace(config(*END, "train.resume=true"), run_dir=tmp_path)
    ws.close()
    assert list(tmp_path.rglob("*.tmp")) == []  # removed, not moved aside with the folder


def test_spawned_env_workers_leave_sigint_and_sigterm_to_the_loop(tmp_path):
    # A Ctrl-C reaches the whole process group: a worker killed mid-step would fail the step
    # the loop finishes before it saves. The loop closes its workers itself.
    import signal

    ws = Workspace(config("train.num_envs=2", "train.overlap=true", "eval.video=false"),
                   run_dir=tmp_path)
    try:
        for process in ws.envs.vector.processes:
            status = Path(f"/proc/{process.pid}/status").read_text()
            ignored = int(next(line for line in status.splitlines()
                               if line.startswith("SigIgn:")).split()[1], 16)
            for signum in (signal.SIGINT, signal.SIGTERM):
                assert ignored & (1 << (signum - 1)), (process.pid, signum)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back here
    finally:
        ws.close()


def test_a_stop_during_an_evaluation_ends_it_and_the_resume_runs_it_once(tmp_path):
    # A pixel evaluation can outlast a scheduler's grace time: a SIGTERM ends it before its
    # next episode (the checkpoint owes it) instead of waiting for all of them.
    import os
    import signal

    ws = Workspace(config(*END, "eval.episodes=3"), run_dir=tmp_path)
    act, episodes_started = ws.agent.act, []

    def act_and_get_stopped(obs, explore):
        if not explore and ws.step == 200 and not episodes_started:
            episodes_started.append(ws.step)
            os.kill(os.getpid(), signal.SIGTERM)  # a real signal, to this process
        return act(obs, explore)

    ws.agent.act = act_and_get_stopped
    with pytest.raises(SystemExit) as stopped:
        ws.train()
    assert stopped.value.code == 128 + signal.SIGTERM
    assert not (tmp_path / "eval.jsonl").read_text()  # the cut evaluation left no record
    state = torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=True)
    assert state["step"] == 200 and state["eval_owed_step"] == 200
    Workspace(config(*END, "eval.episodes=3", "train.resume=true"), run_dir=tmp_path).train()
    assert _eval_steps(tmp_path) == [200, 400, 500]


def test_time_to_the_first_clean_lap_is_logged_and_survives_a_resume(tmp_path):
    """Every evaluation record carries the training wall minutes and the load; the first one in
    which every episode succeeds records its step and minutes, and a resume keeps them."""
    args = ("train.total_steps=60", "train.start_steps=20", "eval.every=20", "eval.episodes=1",
            "eval.final_episodes=0", "checkpoint.every=20", "replay.save=true")
    Workspace(config(*args), run_dir=tmp_path).train()
    evals = read(tmp_path / "eval.jsonl")
    assert all(e["train_wall_min"] > 0 and e["loadavg"] for e in evals)
    assert [e["train_wall_min"] for e in evals] == sorted(e["train_wall_min"] for e in evals)
    first = next((e for e in evals if e["success"] == 1.0), None)  # pendulum: not terminated
    assert first is not None and first["first_clean_lap_step"] == first["step"]
    assert all(e["first_clean_lap_step"] == first["step"] for e in evals[evals.index(first):])
    Workspace(config(*args[1:], "train.total_steps=80", "train.resume=true"), run_dir=tmp_path).train()
    last = read(tmp_path / "eval.jsonl")[-1]
    assert last["step"] == 80 and last["first_clean_lap_step"] == first["step"]
    assert last["train_wall_min"] > evals[-1]["train_wall_min"]  # the resume adds to it
