"""A run folder holds one history: records never mix, torn lines are cut, checkpoints
keep their previous version and say what is wrong with them."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from driving import checkpoint
from driving.checkpoint import CheckpointError, config_mismatch
from driving.files import JsonlError, read_jsonl
from driving.training.logger import Logger

NO_WANDB = {"wandb": False}
ROOT = Path(__file__).resolve().parents[1]


def write_run(run_dir, steps, kinds=("train", "eval")):
    logger = Logger(run_dir, NO_WANDB)
    for step in steps:
        for kind in kinds:
            logger.log(kind, {"episode_reward": float(step)}, step)
    logger.close()


def steps_in(path):
    return [row["step"] for row in read_jsonl(path)]


# -- records -----------------------------------------------------------------------------
def test_a_new_run_moves_the_old_records_aside_instead_of_appending(tmp_path, caplog):
    write_run(tmp_path, [100, 200, 300])
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "latest.pt").write_bytes(b"old run")
    with caplog.at_level(logging.WARNING):
        write_run(tmp_path, [10, 20])
    assert steps_in(tmp_path / "train.jsonl") == [10, 20]
    assert steps_in(tmp_path / "eval.jsonl") == [10, 20]
    [previous] = (tmp_path / "previous").iterdir()
    assert str(previous) in caplog.text
    assert steps_in(previous / "train.jsonl") == [100, 200, 300]
    assert steps_in(previous / "eval.jsonl") == [100, 200, 300]
    # The old checkpoint goes too, so it can never become the new run's fallback.
    assert (previous / "checkpoints" / "latest.pt").read_bytes() == b"old run"
    assert not (tmp_path / "checkpoints").exists()


def test_two_fresh_starts_keep_both_old_histories(tmp_path):
    write_run(tmp_path, [1])
    write_run(tmp_path, [2])
    write_run(tmp_path, [3])
    kept = sorted(steps_in(p / "train.jsonl") for p in (tmp_path / "previous").iterdir())
    assert kept == [[1], [2]] and steps_in(tmp_path / "train.jsonl") == [3]


def test_an_empty_folder_or_empty_record_files_move_nothing(tmp_path):
    (tmp_path / "train.jsonl").touch()
    write_run(tmp_path, [5])
    assert not (tmp_path / "previous").exists()
    assert steps_in(tmp_path / "train.jsonl") == [5]


def test_a_resume_keeps_records_up_to_its_step_and_moves_nothing(tmp_path):
    write_run(tmp_path, [100, 200, 300])
    logger = Logger(tmp_path, NO_WANDB, resume_step=200)
    logger.log("train", {}, 300)
    logger.close()
    assert steps_in(tmp_path / "train.jsonl") == [100, 200, 300]
    assert steps_in(tmp_path / "eval.jsonl") == [100, 200]
    assert not (tmp_path / "previous").exists()


def test_a_resume_cuts_a_torn_last_line_with_a_warning_naming_the_file(tmp_path, caplog):
    write_run(tmp_path, [100, 200])
    train = tmp_path / "train.jsonl"
    with open(train, "a") as f:
        f.write('{"step": 300, "episode_rew')  # killed mid-write
    with caplog.at_level(logging.WARNING):
        logger = Logger(tmp_path, NO_WANDB, resume_step=200)
    assert str(train) in caplog.text
    logger.log("train", {"episode_reward": 3.0}, 300)
    logger.close()
    # The next record starts on its own line, not glued onto the torn one.
    assert [json.loads(line)["step"] for line in train.read_text().splitlines()] == [100, 200, 300]


def test_a_resume_refuses_a_torn_line_in_the_middle_naming_file_and_line(tmp_path):
    write_run(tmp_path, [100, 200])
    eval_path = tmp_path / "eval.jsonl"
    lines = eval_path.read_text().splitlines()
    eval_path.write_text("\n".join([lines[0][:-5], lines[1]]) + "\n")
    with pytest.raises(JsonlError, match=r"eval\.jsonl, line 1"):
        Logger(tmp_path, NO_WANDB, resume_step=200)
    assert eval_path.read_text().splitlines()[1] == lines[1]  # left as it was, for a person


def test_a_resume_with_nothing_to_cut_leaves_the_files_byte_identical(tmp_path):
    write_run(tmp_path, [100, 200])
    before = {kind: (tmp_path / f"{kind}.jsonl").stat().st_mtime_ns for kind in ("train", "eval")}
    Logger(tmp_path, NO_WANDB, resume_step=200).close()
    after = {kind: (tmp_path / f"{kind}.jsonl").stat().st_mtime_ns for kind in ("train", "eval")}
    assert before == after


def test_a_resume_refuses_a_record_whose_step_is_not_a_number_naming_file_and_line(tmp_path):
    write_run(tmp_path, [100, 200])
    train = tmp_path / "train.jsonl"
    lines = train.read_text().splitlines()
    train.write_text("\n".join([lines[0], '{"step": "abc"}', lines[1]]) + "\n")
    with pytest.raises(JsonlError, match=r"train\.jsonl, line 2: 'step' is 'abc'"):
        Logger(tmp_path, NO_WANDB, resume_step=200)


def test_an_eval_record_after_the_checkpoints_last_evaluation_is_dropped(tmp_path):
    # An evaluation at the checkpoint's own step, written after that checkpoint was saved.
    write_run(tmp_path, [100, 200])
    Logger(tmp_path, NO_WANDB, resume_step=200, resume_eval_step=100).close()
    assert steps_in(tmp_path / "train.jsonl") == [100, 200]
    assert steps_in(tmp_path / "eval.jsonl") == [100]


def test_a_full_disk_while_logging_names_the_records_file_and_the_free_space(tmp_path):
    import errno

    from driving.files import WriteError

    class FullFile:
        name = str(tmp_path / "train.jsonl")

        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

        def close(self):
            pass

    logger = Logger(tmp_path, NO_WANDB)
    logger._files["train"].close()
    logger._files["train"] = FullFile()
    with pytest.raises(WriteError, match=r"cannot write .*train\.jsonl: No space left on device "
                                         r"\(.* free on its file system\)"):
        logger.log("train", {"episode_return": 1.0}, 10)
    logger.close()


def test_a_new_run_moves_all_of_the_old_one_aside(tmp_path):
    """Records, results.json, Hydra's train.log and .hydra/, the wandb and tensorboard folders:
    compare_runs must find the old run whole in previous/, with its own seed."""
    run_dir = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), "env=pendulum", "obs=vector",
           "algo=td3", "logger=none", "train.progress=false", "train.num_threads=1",
           "env.max_episode_steps=20", "train.total_steps=40", "train.start_steps=20",
           "algo.batch_size=8", "algo.vector_hidden=[16,16]", "eval.every=40", "eval.episodes=1",
           "eval.final_episodes=1", "eval.video=false", "replay.capacity=100",
           f"hydra.run.dir={run_dir}"]
    env = {**os.environ, "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}
    subprocess.run([*cmd, "seed=7"], check=True, env=env, cwd=tmp_path, capture_output=True,
                   timeout=300)
    for folder in ("wandb/offline-run-1", "tensorboard"):  # as logger=offline/tensorboard leave
        (run_dir / folder).mkdir(parents=True)
        (run_dir / folder / "events").write_text("the old run's")
    (run_dir / "report_eval_own.json").write_text("{}")  # the results report's cache
    old = {name: (run_dir / name).read_bytes() for name in
           ("train.jsonl", "eval.jsonl", "results.json", "train.log", ".hydra/overrides.yaml")}
    assert b"seed=7" in old[".hydra/overrides.yaml"] and b"checkpoint at step 40" in old["train.log"]
    subprocess.run([*cmd, "seed=8"], check=True, env=env, cwd=tmp_path, capture_output=True,
                   timeout=300)
    [previous] = (run_dir / "previous").iterdir()
    for name, content in old.items():
        assert (previous / name).read_bytes() == content, name
    assert (previous / "wandb" / "offline-run-1" / "events").exists()
    assert (previous / "tensorboard" / "events").exists()
    assert (previous / "report_eval_own.json").exists()
    assert (previous / "checkpoints" / "latest.pt").exists()
    assert not (run_dir / "wandb").exists() and not (run_dir / "tensorboard").exists()
    assert b"seed=8" in (run_dir / ".hydra" / "overrides.yaml").read_bytes()
    new_log = (run_dir / "train.log").read_text()
    assert "checkpoint at step 40" in new_log and old["train.log"].decode() not in new_log
    assert (run_dir / "results.json").read_bytes() != old["results.json"]
    # A resume of the finished run: nothing to do, and Hydra's rewrite of .hydra/ is undone.
    finished = {name: (run_dir / name).read_bytes() for name in
                ("train.jsonl", "eval.jsonl", "results.json", ".hydra/overrides.yaml",
                 "checkpoints/latest.pt")}
    done = subprocess.run([*cmd, "seed=8", "train.resume=true"], check=True, env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert "finished at step 40" in done.stdout + done.stderr
    for name, content in finished.items():
        assert (run_dir / name).read_bytes() == content, name
    assert len(list((run_dir / "previous").iterdir())) == 1


# -- checkpoints -------------------------------------------------------------------------
def payload(step):
    return {"step": step, "agent": {"w": torch.full((3,), float(step))}}


def test_save_keeps_the_previous_checkpoint(tmp_path):
    path = tmp_path / "checkpoints" / "latest.pt"
    for step in (1, 2, 3):
        checkpoint.save(path, payload(step))
    assert checkpoint.load(path)["step"] == 3
    assert checkpoint.load(checkpoint.previous_path(path))["step"] == 2
    assert checkpoint.previous_path(path).name == "latest.prev.pt"
    assert sorted(p.name for p in path.parent.iterdir()) == ["latest.prev.pt", "latest.pt"]


def test_save_without_keep_previous_keeps_one_file(tmp_path):
    path = tmp_path / "replay.pt"
    checkpoint.save(path, payload(1), keep_previous=False)
    checkpoint.save(path, payload(2), keep_previous=False)
    assert [p.name for p in tmp_path.iterdir()] == ["replay.pt"]


def test_load_latest_reads_latest_when_it_is_good(tmp_path):
    path = tmp_path / "latest.pt"
    checkpoint.save(path, payload(1))
    checkpoint.save(path, payload(2))
    state, source = checkpoint.load_latest(path, keys=("step", "agent"))
    assert state["step"] == 2 and source == path


def test_load_latest_falls_back_to_previous_when_latest_is_corrupt(tmp_path, caplog):
    path = tmp_path / "latest.pt"
    checkpoint.save(path, payload(1))
    checkpoint.save(path, payload(2))
    path.write_bytes(path.read_bytes()[:100])  # truncated
    with caplog.at_level(logging.WARNING):
        state, source = checkpoint.load_latest(path)
    assert state["step"] == 1 and source == checkpoint.previous_path(path)
    assert str(path) in caplog.text and str(checkpoint.previous_path(path)) in caplog.text


def test_load_latest_falls_back_when_latest_vanished_between_renames(tmp_path, caplog):
    path = tmp_path / "latest.pt"
    checkpoint.save(path, payload(1))
    checkpoint.save(path, payload(2))
    path.unlink()
    assert checkpoint.has_checkpoint(path)
    with caplog.at_level(logging.WARNING):
        state, _ = checkpoint.load_latest(path)
    assert state["step"] == 1 and "does not exist" in caplog.text


def test_load_latest_falls_back_when_latest_lacks_the_keys(tmp_path):
    path = tmp_path / "latest.pt"
    checkpoint.save(path, payload(1))
    checkpoint.save(path, {"something": "else"})
    state, _ = checkpoint.load_latest(path, keys=("step", "agent"))
    assert state["step"] == 1


def test_load_latest_names_both_files_when_neither_is_usable(tmp_path):
    path = tmp_path / "latest.pt"
    checkpoint.save(path, payload(1))
    checkpoint.save(path, payload(2))
    path.write_text("junk")
    checkpoint.previous_path(path).write_bytes(b"")
    with pytest.raises(CheckpointError) as err:
        checkpoint.load_latest(path)
    assert "latest.pt" in str(err.value) and "latest.prev.pt" in str(err.value)


def test_load_latest_without_any_file_says_it_does_not_exist(tmp_path):
    assert not checkpoint.has_checkpoint(tmp_path / "latest.pt")
    with pytest.raises(CheckpointError, match="does not exist"):
        checkpoint.load_latest(tmp_path / "latest.pt")


@pytest.mark.parametrize("junk", [
    b"hello world\nthis is a text file\n",  # KeyError: 101 before
    b"seed: 0\nalgo: td3\n",  # IndexError
    b"",  # EOFError
    b'{"step": 1}',  # UnpicklingError
    bytes(range(256)) * 8,
    b"\0" * 1000,  # "legacy .tar format" RuntimeError
], ids=["text", "yaml", "empty", "json", "bytes", "zeros"])
def test_junk_as_a_checkpoint_is_a_checkpoint_error_naming_the_file(tmp_path, junk):
    path = tmp_path / "latest.pt"
    path.write_bytes(junk)
    with pytest.raises(CheckpointError, match="latest.pt"):
        checkpoint.load(path)


def test_a_checkpoint_that_is_not_a_dict_is_refused(tmp_path):
    path = tmp_path / "weights.pt"
    torch.save(torch.zeros(3), path)
    with pytest.raises(CheckpointError, match=r"weights\.pt holds a Tensor"):
        checkpoint.load(path, keys=("agent",))


def test_require_keys_names_the_file_and_the_missing_keys(tmp_path):
    with pytest.raises(CheckpointError, match=r"ae\.pt lacks \['agent', 'rng'\]"):
        checkpoint.require_keys({"step": 1, "model": {}}, ["agent", "step", "rng"],
                                tmp_path / "ae.pt")
    checkpoint.require_keys({"agent": {}, "step": 1}, ["agent", "step"], tmp_path / "ok.pt")


# -- config comparison -------------------------------------------------------------------
def run_config(**changes):
    cfg = {
        "algo": {"_target_": "driving.agents.td3.TD3Agent", "lr": 1e-3, "hidden": [400, 300],
                 "policy_delay": 2},
        "obs": {"height": 120, "width": 160},
        "env": {"id": "DuckieLane-v0", "kwargs": {"map": "loop", "dt": 0.05}},
        "reward": {"weights": {"progress": 1.0, "collision": -10.0}},
        "train": {"total_steps": 1000, "resume": False, "progress": True, "start_steps": 100},
        "eval": {"every": 100}, "logger": {"mode": "offline"}, "checkpoint": {"every": 100},
        "device": "cpu", "hydra": {"run": {"dir": "outputs/a"}}, "seed": 0,
    }
    for dotted, value in changes.items():
        *parents, leaf = dotted.split("__")
        node = cfg
        for key in parents:
            node = node[key]
        if value is DROP:
            del node[leaf]
        else:
            node[leaf] = value
    return cfg


DROP = object()


def test_the_same_config_has_no_mismatch():
    assert config_mismatch(run_config(), run_config()) == []


def test_another_algorithm_is_named_with_saved_and_current_target():
    saved = run_config()
    current = run_config(algo___target_="driving.agents.ddpg.DDPGAgent", algo__policy_delay=DROP)
    assert config_mismatch(saved, current) == [
        "algo._target_: 'driving.agents.td3.TD3Agent' -> 'driving.agents.ddpg.DDPGAgent'",
        "algo.policy_delay: 2 -> (absent)",
    ]


def test_nested_env_and_reward_changes_are_reported_by_dotted_key():
    current = run_config(env__kwargs__map="zigzag", reward__weights__collision=-5.0,
                         obs__width=80)
    assert config_mismatch(run_config(), current) == [
        "env.kwargs.map: 'loop' -> 'zigzag'",
        "obs.width: 160 -> 80",
        "reward.weights.collision: -10.0 -> -5.0",
    ]


def test_a_key_only_the_current_run_has_is_reported_as_absent_before():
    current = run_config(algo__tau=0.005)
    assert config_mismatch(run_config(), current) == ["algo.tau: (absent) -> 0.005"]


def test_lists_are_compared_whole():
    current = run_config(algo__hidden=[800, 600])
    assert config_mismatch(run_config(), current) == ["algo.hidden: [400, 300] -> [800, 600]"]


def test_an_int_and_the_same_float_are_the_same_setting_but_a_bool_is_not():
    assert config_mismatch(run_config(obs__width=160.0), run_config()) == []
    assert config_mismatch(run_config(algo__policy_delay=True),
                           run_config(algo__policy_delay=1)) == ["algo.policy_delay: True -> 1"]


def test_settings_a_resume_may_change_are_ignored_even_when_every_section_is_compared():
    current = run_config(train__total_steps=5000, train__resume=True, train__progress=False,
                         eval__every=50, logger__mode="disabled", checkpoint__every=10,
                         device="cuda", hydra__run={"dir": "outputs/b"})
    assert config_mismatch(run_config(), current, keys=None) == []
    # but not how best.pt is chosen: another criterion, seed or episode length is another scale
    assert config_mismatch(run_config(), run_config(eval__seed=5, eval__criterion="laps"),
                           keys=None) == ["eval.criterion: (absent) -> 'laps'",
                                          "eval.seed: (absent) -> 5"]


def test_a_setting_added_since_is_no_difference_while_it_keeps_its_default():
    """A checkpoint written before a setting existed lacks it: resuming with the setting at
    its default (what the old code did) is fine, with another value it is a difference."""
    defaults = {"train": {"start_steps": 100, "warmup": {"policy": "random"}}}
    current = run_config(train__warmup={"policy": "random"})
    assert config_mismatch(run_config(), current, keys=None, defaults=defaults) == []
    assert config_mismatch(run_config(), current, keys=None) == [
        "train.warmup.policy: (absent) -> 'random'"]
    expert = run_config(train__warmup={"policy": "expert"})
    assert config_mismatch(run_config(), expert, keys=None, defaults=defaults) == [
        "train.warmup.policy: (absent) -> 'expert'"]


def test_sections_outside_keys_are_not_compared_unless_asked():
    current = run_config(train__start_steps=5, seed=1)
    assert config_mismatch(run_config(), current) == []
    assert config_mismatch(run_config(), current, keys=None) == [
        "seed: 0 -> 1", "train.start_steps: 100 -> 5"]
    assert config_mismatch(run_config(), current, keys=("train",)) == [
        "train.start_steps: 100 -> 5"]


def test_a_missing_section_is_one_absent_line_per_key():
    saved = run_config()
    current = run_config(reward=DROP)
    assert config_mismatch(saved, current) == [
        "reward.weights.collision: -10.0 -> (absent)",
        "reward.weights.progress: 1.0 -> (absent)",
    ]


def test_long_values_are_shortened_in_the_message():
    current = run_config(env__kwargs__map="x" * 500)
    [line] = config_mismatch(run_config(), current)
    assert len(line) < 200 and line.startswith("env.kwargs.map: 'loop' -> 'xxx")


def test_values_the_run_has_not_filled_in_yet_are_not_compared():
    saved = run_config(algo__obs_shape=[120, 160, 3])
    current = run_config(algo__obs_shape="???")
    assert config_mismatch(saved, current) == []
