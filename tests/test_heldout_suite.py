"""The held-out suite: rliable's aggregates on hand-computed data, the suite's conditions, and
one tiny end-to-end run of `duckdrive evaluate suite=heldout`."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

import driving.training.schema  # noqa: F401
from driving.analysis.suite import (
    SuiteSpec,
    conditions,
    held_out_maps,
    iqm,
    iqm_interval,
    knob_conditions,
    performance_profile,
    scored,
    stratified_resamples,
    trained_maps,
)
from driving.training.factory import plain
from driving.world.generate import SPLITS, parse_generated
from driving.world.map import available_maps

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]


# -- aggregates --------------------------------------------------------------------------------

def test_iqm_of_one_to_eight_is_the_mean_of_three_to_six():
    assert iqm(np.array([8, 1, 7, 2, 6, 3, 5, 4])) == pytest.approx(np.mean([3, 4, 5, 6]))


def test_iqm_cuts_floor_of_a_quarter_from_each_end():
    # five scores: one cut each side (scipy.stats.trim_mean(x, 0.25)), the outlier gone
    assert iqm(np.array([1.0, 2.0, 3.0, 4.0, 100.0])) == pytest.approx(3.0)
    # three scores: nothing cut, the plain mean
    assert iqm(np.array([0.0, 0.0, 0.9])) == pytest.approx(0.3)


def test_iqm_of_a_matrix_pools_every_run_and_condition():
    scores = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])  # 2 runs x 4 conditions
    point, _, _ = iqm_interval(scores, reps=100, rng=np.random.default_rng(0))
    assert point == pytest.approx(4.5)


def test_stratified_resamples_draw_runs_within_each_condition():
    runs, n_conditions = 5, 3
    scores = np.array([[100.0 * c + r for c in range(n_conditions)] for r in range(runs)])
    resampled = stratified_resamples(scores, 400, np.random.default_rng(1))
    assert resampled.shape == (400, runs, n_conditions)
    for c in range(n_conditions):  # a condition's column holds only that condition's scores
        assert set(np.unique(resampled[:, :, c])) <= set(scores[:, c])
    # each condition draws its own runs: the run drawn for one condition does not fix the other's
    run_of = resampled % 100
    assert (run_of[:, :, 0] != run_of[:, :, 1]).mean() > 0.5


def test_bootstrap_interval_holds_the_point_and_shrinks_with_more_runs():
    rng = np.random.default_rng(2)
    widths = []
    for runs in (4, 64):
        scores = rng.uniform(0.0, 1.0, size=(runs, 6))
        point, lo, hi = iqm_interval(scores, reps=4000, rng=np.random.default_rng(3))
        assert lo <= point <= hi
        widths.append(hi - lo)
    assert widths[1] < widths[0] / 2  # 16x the runs: about a quarter of the width


def test_one_run_has_no_interval():
    assert iqm_interval(np.array([[0.2, 0.4, 0.9, 1.0]]), 100, np.random.default_rng(0)) == \
        pytest.approx((0.65, 0.65, 0.65))


def test_performance_profile_is_the_fraction_of_scores_above_tau():
    scores = np.array([[0.0, 0.5], [1.0, 1.0]])
    taus = np.array([0.0, 0.5, 0.99, 1.0])
    profile, lo, hi = performance_profile(scores, taus, 500, np.random.default_rng(0))
    np.testing.assert_allclose(profile, [0.75, 0.5, 0.5, 0.0])
    assert np.all(lo <= profile) and np.all(profile <= hi)


# -- conditions --------------------------------------------------------------------------------

def _heldout(*overrides: str) -> SuiteSpec:
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=list(overrides))
    return SuiteSpec.from_config(plain(cfg.suites.heldout))


def test_suite_holds_20_distinct_test_maps_disjoint_from_train():
    suite = conditions(_heldout(), trained={"loop"})
    maps = [c.env_kwargs["map"] for c in suite if c.kind == "test_map"]
    assert len(maps) == 20 and len(set(maps)) == 20
    lo, hi = SPLITS["test"]
    for name in maps:
        spec, seed = parse_generated(name)
        assert spec.split == "test" and lo <= seed < hi
    assert held_out_maps(20, 0) == maps  # fixed by the suite's seed: every run sees the same maps


def test_suite_has_the_shipped_maps_but_the_trained_ones():
    suite = conditions(_heldout(), trained={"loop", "town"})
    shipped = [c.env_kwargs["map"] for c in suite if c.kind == "shipped_map"]
    assert shipped == [m for m in available_maps() if m not in ("loop", "town")]
    assert [c.name for c in suite][0] == "train_map"


def test_suite_perturbations_are_the_issues_and_camera_jitter_alone():
    suite = {c.name: c for c in conditions(_heldout(), trained=set())}
    actuation = {c.name: c.env_kwargs["actuation"] for c in suite.values() if c.kind == "actuation"}
    assert sorted(actuation.values(), key=str) == sorted(
        [{"delay_s": 0.1}, {"trim": 0.05}, {"trim": -0.05}, {"gain": 1.1}, {"gain": 0.9}], key=str)
    camera = suite["camera_jitter"].env_kwargs["randomize"]
    drawn = {k for k, v in camera.items() if v is not None and k != "enabled"}
    assert camera["enabled"] and drawn and all(k.startswith("camera_") for k in drawn)
    assert suite["appearance_held_out"].env_kwargs["randomize"]["light_intensity"] == [0.5, 0.75]
    assert len(set(suite)) == len(suite)  # names are the caches' file names


def test_appearance_knobs_are_diagnostics_one_knob_at_a_time():
    spec = _heldout()
    plain_suite = conditions(spec, trained=set())
    assert not [c for c in plain_suite if c.kind == "appearance_knob"]  # off by default
    knobs = {c.name: c.env_kwargs["randomize"] for c in knob_conditions(dict(spec.appearance))}
    for name in ("knob_light_intensity", "knob_exposure", "knob_blur_sigma", "knob_distractors"):
        assert name in knobs
    for changed in knobs.values():
        assert changed["enabled"] and len(changed) == 2  # one knob over the training ranges
    # held-out ranges equal to the training ones (azimuth 0-360) and camera knobs are no row
    assert "knob_light_azimuth_deg" not in knobs and not any("camera" in n for n in knobs)
    assert knobs["knob_light_intensity"]["light_intensity"] == [0.5, 0.75]
    from dataclasses import replace
    with_knobs = conditions(replace(spec, appearance_knobs=True), trained=set())
    counted = scored(with_knobs)
    assert len(with_knobs) == len(plain_suite) + len(knobs)
    assert [with_knobs[k] for k in counted] == plain_suite  # the overall counts what it did


def test_trained_maps_refuse_the_test_split():
    assert trained_maps({"kwargs": {"map": "loop"}}) == {"loop"}
    assert trained_maps({"kwargs": {"map": ["town", "driving/world/maps/zigzag.yaml"]}}) == {"town", "zigzag"}
    assert trained_maps({"kwargs": {"map": {"split": "train", "size": [6, 8]}}}) == set()
    with pytest.raises(ValueError, match="test"):
        trained_maps({"kwargs": {"map": {"split": "test"}}})
    with pytest.raises(ValueError, match="test:1000007"):
        trained_maps({"kwargs": {"map": ["loop", "test:1000007"]}})


def test_unknown_suite_field_is_an_error():
    with pytest.raises(ValueError, match="episods"):
        SuiteSpec.from_config({"episods": 3})


# -- end to end --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """A real, tiny trained run: TD3 on the lane pose of `loop`, 40 steps."""
    from driving.training.workspace import Workspace

    out = tmp_path_factory.mktemp("run")
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[
            "obs=state", "env.kwargs.map=loop", "train.num_threads=1", "train.progress=false",
            "logger=none", "train.total_steps=40", "train.start_steps=20", "eval.every=40",
            "eval.episodes=1", "eval.final_episodes=0", "checkpoint.every=40", "eval.max_episode_steps=20"])
    Workspace(cfg, run_dir=out).train()
    return out


def test_one_command_writes_table_profile_and_caches(tiny_run, tmp_path):
    from driving.cli import main

    out = tmp_path / "suite"
    args = ["evaluate", "suite=heldout", f"runs=[{tiny_run}]", f"out={out}",
            "suites.heldout.episodes=1", "suites.heldout.test_maps=1", "suites.heldout.shipped_maps=false",
            "suites.heldout.appearance=null", "suites.heldout.camera=null", "~suites.heldout.actuation",
            "+suites.heldout.actuation={delay_0.1s: {delay_s: 0.1}}", "suites.heldout.max_episode_steps=60",
            "suites.heldout.reps=200", "suites.heldout.profile_reps=50"]
    out.mkdir()
    (out / "notes.md").write_text("How the runs were made.\n")
    assert main(args) == 0
    readme = (out / "README.md").read_text()
    assert readme.splitlines()[2].strip().startswith("duckdrive evaluate suite=heldout")
    assert "\n\nHow the runs were made.\n\n|" in readme
    for row in ("| train_map |", "| map_test_", "| actuation_delay_0.1s |", "overall (3 conditions)"):
        assert row in readme
    assert "| agent (n=1) | PD expert | straight | random |" in readme
    assert (out / "profile.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((out / "suite.json").read_text())
    assert np.array(data["rows"]["agent"]["scores"]).shape == (1, 3)
    caches = sorted(tiny_run.glob("report_eval_suite_*.json"))
    assert len(caches) == 3
    # a rerun of the same protocol reads the caches rather than driving again
    stamps = [p.stat().st_mtime_ns for p in caches]
    assert main(args) == 0
    assert [p.stat().st_mtime_ns for p in caches] == stamps
