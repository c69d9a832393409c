"""The comparison report on fixture logs: table rows, config diffs, smoothing, plot."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from driving.analysis.report import find_runs, smooth, wall_minutes, write_report

ROOT = Path(__file__).resolve().parents[1]


def fake_run(folder: Path, overrides: list[str], rewards: list[float], extra: dict | None = None):
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    (folder / ".hydra" / "config.yaml").write_text("seed: 0\n")
    lines = [json.dumps({"step": 1000 * (k + 1), "episode_return": r, **(extra or {})})
             for k, r in enumerate(rewards)]
    (folder / "eval.jsonl").write_text("\n".join(lines) + "\n")
    (folder / "train.jsonl").write_text(json.dumps({"step": 1000 * len(rewards)}) + "\n")


def test_smooth_is_the_running_mean_of_five():
    v = np.arange(10, dtype=float)
    s = smooth(v, 5)
    assert s[0] == 0 and s[2] == 1 and s[4] == 2 and s[9] == 7


def test_report_rows_and_diffs(tmp_path):
    sweep = tmp_path / "sweep"
    for k, (algo, seed) in enumerate([("ddpg", 0), ("ddpg", 1), ("td3", 0)]):
        fake_run(sweep / str(k), [f"algo={algo}", f"seed={seed}", "reward.beta=10"],
                 [-100.0, -50.0, float(10 * k)], {"lane_distance_m": 3.5, "laps": 1.0})
    runs = find_runs([sweep])
    assert len(runs) == 3 and {r.label for r in runs} == {"algo=ddpg", "algo=td3"}
    md = write_report([sweep], tmp_path / "out", title="t")
    text = md.read_text()
    assert "`reward.beta=10`" in text  # shared settings listed once
    assert "| `algo=td3` | 0 | 3000 |" in text and "| 20 | 3.5 | 1 |" in text
    assert (tmp_path / "out" / "eval_reward.png").stat().st_size > 1000


def test_wall_time_leaves_out_the_pause_before_a_resume(tmp_path):
    """Two training processes in one log (stopped at 10:30, resumed at 11:00): 30 + 20 minutes,
    not the 80 from the first line to the last."""
    log = [
        "[2026-12-16 10:00:00,000][driving.training.replay][INFO] - replay: 10 slots of (3,) float32 need 0.00 GB",
        "[2026-12-16 10:30:00,000][driving.training.workspace][INFO] - checkpoint at step 5",
        "not a stamped line",
        "[2026-12-16 11:00:00,000][driving.training.replay][INFO] - replay: 10 slots of (3,) float32 need 0.00 GB",
        "[2026-12-16 11:00:05,000][driving.training.workspace][INFO] - resumed latest.pt at step 5",
        "[2026-12-16 11:20:00,000][driving.training.workspace][INFO] - checkpoint at step 10",
    ]
    (tmp_path / "train.log").write_text("\n".join(log) + "\n")
    assert wall_minutes(tmp_path) == pytest.approx(50.0)
    (tmp_path / "train.log").write_text("\n".join(log[:2]) + "\n")
    assert wall_minutes(tmp_path) == pytest.approx(30.0)
    (tmp_path / "train.log").write_text("no stamps\n")
    assert np.isnan(wall_minutes(tmp_path))


def test_bad_log_line_names_the_file(tmp_path):
    fake_run(tmp_path / "r", ["seed=0"], [1.0])
    with open(tmp_path / "r" / "eval.jsonl", "a") as f:
        f.write("{not json\n" + json.dumps({"step": 2000, "episode_return": 2.0}) + "\n")
    with pytest.raises(ValueError, match=r"eval.jsonl, line 2: not a JSON record"):
        find_runs([tmp_path])


def test_a_bad_overrides_file_names_itself_and_a_stray_byte_in_a_log_is_read_past(tmp_path):
    fake_run(tmp_path / "r", ["seed=0"], [1.0])
    overrides = tmp_path / "r" / ".hydra" / "overrides.yaml"
    overrides.write_text("seed: 3\n")  # a mapping once read as the override 'seed'
    with pytest.raises(ValueError, match=r"overrides.yaml: holds a dict, not Hydra's list"):
        find_runs([tmp_path])
    overrides.write_text("- [unclosed\n")
    with pytest.raises(ValueError, match=r"overrides.yaml: not readable YAML"):
        find_runs([tmp_path])
    stamp = "[2026-12-16 10:00:00,000][x][INFO] - start"
    (tmp_path / "r" / "train.log").write_bytes(
        (stamp + "\n").encode() + b"\xff\xfe torn\n" + b"[2026-12-16 10:10:00,000][x][INFO] - end\n")
    assert wall_minutes(tmp_path / "r") == pytest.approx(10.0)


def test_compare_runs_script(tmp_path):
    fake_run(tmp_path / "runs" / "a", ["seed=0"], [1.0, 2.0])
    out = tmp_path / "out"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "compare_runs.py"),
                    f"runs=[{tmp_path / 'runs'}]", f"out={out}"], check=True, cwd=tmp_path)
    assert (out / "report.md").exists() and (out / "eval_reward.png").exists()


def test_bootstrap_band_holds_the_mean_and_vanishes_for_equal_seeds():
    from driving.analysis.report import bootstrap_band

    curves = np.array([[0.0, 1.0, 2.0], [2.0, 3.0, 4.0], [4.0, 5.0, 9.0]])
    lo, hi = bootstrap_band(curves)
    mean = curves.mean(axis=0)
    assert np.all(lo <= mean) and np.all(mean <= hi) and np.all(hi - lo > 0)
    lo, hi = bootstrap_band(np.ones((3, 4)))
    assert np.allclose(lo, 1.0) and np.allclose(hi, 1.0)


def test_episode_trace_plots_the_lane_world_steps(tmp_path):
    from driving.analysis.trace import EpisodeTrace

    trace = EpisodeTrace()
    for k in range(1, 40):
        trace.on_step(None, {"step": k, "dt": 1 / 30, "lane_dist": 0.01 * np.sin(k / 5),
                             "lane_angle": 0.1, "v": 0.5, "omega": 0.2}, 0.0, 0.0)
    assert trace.save(tmp_path / "t.png").stat().st_size > 1000
    assert EpisodeTrace().save(tmp_path / "none.png") is None  # no lane steps, no plot


def test_table_sorts_numbers_by_value_and_adds_a_mean_row_and_the_criterion(tmp_path):
    from driving.analysis.report import markdown_table

    sweep = tmp_path / "sweep"
    for k, (beta, seed, ret) in enumerate([(10, 0, 1.0), (3, 0, 2.0), (3, 1, 4.0), (10, 1, 3.0)]):
        fake_run(sweep / str(k), [f"reward.beta={beta}", f"seed={seed}"], [ret],
                 {"criterion": "clean_net_lane_distance_m", "laps": float(seed)})
    lines = markdown_table(find_runs([sweep])).splitlines()
    labels = [line.split(" | ")[0] for line in lines[2:]]
    assert labels == ["| `reward.beta=3`"] * 3 + ["| `reward.beta=10`"] * 3  # 3 before 10
    head = lines[0]
    assert "criterion" in head
    mean3 = lines[4].split(" | ")
    assert mean3[1] == "mean of 2" and "clean_net_lane_distance_m" in lines[4]
    assert " 3 " in lines[4] and " 0.5 " in lines[4]  # mean return (2 + 4) / 2, mean laps


def test_the_controller_reference_is_evaluated_as_each_run_was(tmp_path):
    """One reference row per distinct evaluation setting, each with that run's own episode
    length and reward (it used the env's 500 steps and the first run's reward)."""
    from hydra import compose, initialize_config_dir

    import driving.training.schema  # noqa: F401
    from driving.training.workspace import Workspace

    root = Path(__file__).resolve().parents[1]
    base = ["obs=state", "env.kwargs.map=loop", "train.total_steps=40", "train.start_steps=20",
            "eval.every=40", "eval.episodes=1", "eval.final_episodes=0", "checkpoint.every=40",
            "logger=none", "train.progress=false", "replay.save=false"]
    for name, extra in (("short", ["eval.max_episode_steps=30"]),
                        ("lane", ["eval.max_episode_steps=45", "reward=lane"])):
        with initialize_config_dir(str(root / "conf"), version_base="1.3"):
            cfg = compose("train", overrides=[*base, *extra])
        Workspace(cfg, run_dir=tmp_path / "runs" / name).train()
    text = write_report([tmp_path / "runs"], tmp_path / "out", reference="controller").read_text()
    rows = [line for line in text.splitlines() if "PD controller" in line]
    assert len(rows) == 2
    assert {line.split("as ")[1].split(")")[0] for line in rows} == {"short", "lane"}
    from driving.analysis.report import controller_reference

    runs = {r.path.name: r for r in find_runs([tmp_path / "runs"])}
    short, lane = controller_reference(runs["short"]), controller_reference(runs["lane"])
    # the PD expert drives every step: its episodes last the run's own evaluation limit
    assert short["episode_length"] == 30 and lane["episode_length"] == 45
    assert short["terminated"] == 0 and lane["terminated"] == 0
