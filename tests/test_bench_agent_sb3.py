"""scripts/benchmark.py agent: ours against Stable-Baselines3's TD3, on tiny sizes."""

import importlib.util

import pytest

from driving.analysis import bench_agent

KEYS = {"obs", "obs_shape", "batch_size", "torch_threads", "recipe", "ours_config", "networks",
        "ours_updates_per_s", "sb3_updates_per_s", "ours_over_sb3", "ours_over_sb3_per_window",
        "ours_over_sb3_cpu_time", "sb3_replay_sample_ms", "blocks", "ours_phases",
        "ours_profile", "sb3_profile"}


@pytest.fixture(autouse=True)
def _sb3():
    pytest.importorskip("stable_baselines3")


def test_vector_comparison_reports_both_rates_on_equal_networks():
    row = bench_agent.compare_sb3("vector", 4, updates=2, windows=2, warmup=2, profile_updates=2)
    assert KEYS <= row.keys()
    from driving.envs.lane_following import STATE_FIELDS

    assert row["obs_shape"] == [len(STATE_FIELDS)] and row["torch_threads"] == 1
    assert row["ours_updates_per_s"] > 0 and row["sb3_updates_per_s"] > 0
    assert row["ours_over_sb3"] > 0 and len(row["ours_over_sb3_per_window"]) == 2
    for block in row["blocks"]["ours"] + row["blocks"]["sb3"]:
        assert "loadavg_before" in block and "loadavg_after" in block
    ours, sb3 = row["networks"]["ours"], row["networks"]["sb3"]
    assert ours["policy_delay"] == sb3["policy_delay"] == 2
    assert ours["hidden"] == sb3["net_arch"] == [400, 300]
    # The same MLPs: 400-300 actor, twin 400-300 critics.
    assert ours["actor_parameters"] == sb3["actor_parameters"]
    assert ours["critic_parameters"] == sb3["critic_parameters"]
    assert row["ours_profile"]["counted_gflop_per_update"] > 0


def test_pixel_comparison_builds_the_recipes_agent_and_sb3s_cnn():
    row = bench_agent.compare_sb3("pixels", 4, updates=2, windows=1, warmup=2,
                                  image_shape=(56, 64, 3), profile_updates=2)
    assert KEYS <= row.keys()
    assert row["recipe"] == "pixels_drq" and row["ours_config"]["shared_encoder"] is True
    assert row["ours_config"]["augment_shift"] == 4 and row["ours_config"]["channels_last"]
    assert row["ours_updates_per_s"] > 0 and row["sb3_updates_per_s"] > 0
    nets = row["networks"]
    assert nets["ours"]["cnn"].startswith("PaperCNN") and nets["sb3"]["cnn"].startswith("NatureCNN")
    assert nets["ours"]["cnn_macs_per_image"] > 0 and nets["sb3"]["cnn_macs_per_image"] > 0
    phases = row["ours_phases"]["phases_ms_per_update"]
    assert phases["random_shift"] > 0 and phases["target_q"] > 0


def test_phase_timers_leave_the_agents_own_methods_in_place():
    agent_cls = bench_agent.TD3Agent
    agent = agent_cls((6,), "vector", [-1.0, -1.0], [1.0, 1.0], batch_size=4)
    row = bench_agent.update_phases(agent, bench_agent._batch((6,), 4), updates=2)
    assert row["ms_per_update"] > 0 and row["phases_ms_per_update"]["critic_adam"] > 0
    assert "target_q" not in vars(agent) and "forward" not in vars(agent.critic)
    assert "step" not in vars(agent.critic_opt)
    from driving.agents import ddpg
    assert ddpg.random_shift.__name__ == "random_shift"


def test_without_sb3_the_default_run_skips_it_and_parts_sb3_fails(monkeypatch):
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "stable_baselines3" else find_spec(name, *a))
    assert "skipped" in bench_agent.vs_sb3()
    with pytest.raises(ModuleNotFoundError, match="stable_baselines3"):
        bench_agent.run(parts="sb3")
    with pytest.raises(ValueError, match="parts"):
        bench_agent.run(parts="sb2")


def test_resolution_part_times_every_size_against_the_papers(monkeypatch):
    monkeypatch.setattr(bench_agent, "RESOLUTIONS", ((64, 64), (56, 56)))
    result = bench_agent.resolution(batches=(2,), updates=2, windows=2, warmup=1)
    rows = result["rows"]
    assert [(r["height"], r["width"]) for r in rows] == [(64, 64), (56, 56)]
    assert rows[0]["over_120x160"] == 1.0 and rows[1]["updates_per_s"] > 0
    assert all(len(r["blocks"]) == 2 and "loadavg_before" in r["blocks"][0] for r in rows)
    assert result["recipe"] == "pixels_drq"
