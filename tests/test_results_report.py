"""The learning report: rows of seeded runs evaluated under one protocol, intervals across seeds."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from driving.analysis.results import (
    _expert_env,
    ablation_table,
    first_step,
    gif_slugs,
    grid_table,
    interval,
    median_gif,
    table,
    turned_back,
    write_report,
)
from driving.training.workspace import Workspace

os.environ["WANDB_MODE"] = "disabled"
ROOT = Path(__file__).resolve().parents[1]
TINY = ("+recipe=state", "env.kwargs.map=loop", "env.max_episode_steps=30", "train.total_steps=120",
        "train.start_steps=60", "algo.batch_size=16", "algo.vector_hidden=[16,16]", "eval.every=60",
        "eval.episodes=1", "eval.final_episodes=1", "checkpoint.every=60", "replay.capacity=500",
        "logger=none", "train.progress=false")


def test_interval_is_the_t_interval_of_the_mean():
    mean, half = interval([1.0, 2.0, 3.0])
    assert mean == 2.0 and half == pytest.approx(4.303 * 1.0 / 3 ** 0.5, rel=1e-3)
    assert interval([5.0]) == (5.0, 0.0)


def test_report_evaluates_every_seed_once_and_caches_it(tmp_path):
    for seed in (0, 1):
        with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
            cfg = compose("train", overrides=[*TINY, f"seed={seed}"])
        Workspace(cfg, run_dir=tmp_path / "runs" / f"tiny_s{seed}").train()
    protocol = {"episodes": 2, "seed": 7, "max_episode_steps": 40}
    rows = {"tiny state": ["tiny_s0", "tiny_s1", "missing_s2"]}
    readme = write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False,
                          "t", "notes", conclusions="what it means")
    text = readme.read_text()
    assert "| tiny state | 2 | 120 |" in text and "PD expert (reference)" in text
    assert text.rstrip().endswith("what it means")
    assert (tmp_path / "out" / "curves.png").stat().st_size > 1000
    cache = tmp_path / "runs" / "tiny_s0" / "report_eval_own.json"
    before = cache.stat().st_mtime_ns
    write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "")
    assert cache.stat().st_mtime_ns == before  # read, not rerun
    # A cache written before the env and reward configs were kept gets them back from the
    # checkpoint (an archived run's PD expert row needs them), its numbers untouched.
    saved = json.loads(cache.read_text())
    kept_configs = {key: saved.pop(key) for key in ("env", "reward")}
    cache.write_text(json.dumps(saved))
    write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "")
    backfilled = json.loads(cache.read_text())
    assert {key: backfilled[key] for key in kept_configs} == kept_configs
    assert backfilled["summary"] == saved["summary"] and backfilled["episodes"] == saved["episodes"]
    # A run resumed since, its best.pt unchanged: the cache keeps its numbers but takes the
    # run's budget now (it reported the steps it had when it was written).
    saved = json.loads(cache.read_text())
    cache.write_text(json.dumps({**saved, "train_steps": 60}))
    resumed = write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False,
                           "t", "")
    assert "| tiny state | 2 | 120 |" in resumed.read_text()
    assert json.loads(cache.read_text())["summary"] == saved["summary"]
    # A cache written before a metric existed: its cell reads "-" until asked to refresh.
    saved = json.loads(cache.read_text())
    del saved["summary"]["net_lane_distance_m"]
    cache.write_text(json.dumps(saved))
    stale = write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "")
    assert "| tiny state | 2 |" in stale.read_text() and "net lane m" in stale.read_text()
    row = next(line for line in stale.read_text().splitlines() if line.startswith("| tiny state"))
    assert row.split(" | ")[9] == "-"  # the net lane m cell of the two seeds
    write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "",
                 refresh_missing_metrics=True)
    assert "net_lane_distance_m" in json.loads(cache.read_text())["summary"]  # rerun
    # A torn cache (a copy cut short, a crash under an older version) is evaluated again.
    cache.write_text(cache.read_text()[:50])
    write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "")
    assert "net_lane_distance_m" in json.loads(cache.read_text())["summary"]
    # "turned back": episodes whose lane metres exceed their net lane metres (U-turn, circles)
    ahead = {"lane_distance_m": 10.0, "net_lane_distance_m": 10.0}
    back = {"lane_distance_m": 10.0, "net_lane_distance_m": 7.0}
    assert turned_back({"episodes": [ahead, back, ahead, ahead]}) == 0.25
    assert math.isnan(turned_back({"episodes": [{"lane_distance_m": 1.0}]}))
    fresh = next(line for line in (tmp_path / "out" / "README.md").read_text().splitlines()
                 if line.startswith("| tiny state"))
    assert fresh.split(" | ")[10] == "0% ± 0"  # the state agent never turns back
    assert "laps without termination" in table({"r": [{"summary": {
        "success": 1.0, "lane_distance_m": 2.0, "terminated": 0.0, "mean_abs_lateral_m": 0.01,
        "mean_abs_omega": 0.5, "episode_return": 3.0}}]})

    # The appearance section: the same runs under named env kwargs, cached per condition.
    appearance = {"rows": {"tiny state": ["tiny_s0", "tiny_s1"]}, "episodes": 1,
                  "conditions": {"held-out": {"randomize": {"enabled": True, "exposure": [1.3, 1.4]}}},
                  "notes": "appearance notes"}
    ablations = {"cells": {"base": ["tiny_s0", "tiny_s1"], "gone": ["missing_s0"]}, "notes": "levers"}
    text = write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "",
                        appearance=appearance, ablations=ablations).read_text()
    assert "### held-out" in text and "appearance notes" in text and "## Lever ablations" in text
    saved = (tmp_path / "runs" / "tiny_s0" / "report_eval_appearance_held-out.json").read_text()
    assert '"exposure"' in saved  # the condition is part of the cached protocol
    assert "| base | 2 |" in text and "| gone |" not in text

    # A new machine: the run folders are gone; the archive beside the report holds their
    # evaluations and curves, and the report regenerates from it alone, the same numbers.
    kept = tmp_path / "out" / "data" / "tiny_s0"
    assert {"report_eval_own.json", "report_eval_appearance_held-out.json", "eval.jsonl",
            "results.json"} <= {p.name for p in kept.iterdir()}
    (tmp_path / "runs").rename(tmp_path / "moved")
    again = write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], True, "t", "",
                         appearance=appearance, ablations=ablations).read_text()

    def rows_of(report):
        return [line for line in report.splitlines() if line.startswith(("| tiny", "| base", "| PD"))]

    assert rows_of(again) == rows_of(text) and len(rows_of(text)) == 4
    assert "![tiny state]" not in again  # no checkpoint to draw the GIF from, none drawn before
    # The PD expert row drives the first run's env under that run's reward (its return then
    # compares with the row's), read from the checkpoint or from the archived evaluation.
    cached = json.loads((kept / "report_eval_own.json").read_text())
    env_cfg, reward_cfg = _expert_env({"r": [tmp_path / "moved" / "tiny_s0"]}, {})
    assert reward_cfg["_target_"] == "rewards.progress.driving_reward" and reward_cfg["terminal"] == "add"
    assert _expert_env({"r": [kept]}, {"r": [cached]}) == (env_cfg, reward_cfg)
    with pytest.raises(ValueError, match="tiny_s0 is only archived"):
        write_report(tmp_path / "runs", tmp_path / "out", rows, {**protocol, "episodes": 3}, [], [],
                     False, "t", "")
    # an archived cache cannot be rerun: torn, it is an error naming it
    (kept / "report_eval_own.json").write_text("[1, 2")
    with pytest.raises(ValueError, match=r"tiny_s0/report_eval_own\.json: not readable JSON"):
        write_report(tmp_path / "runs", tmp_path / "out", rows, protocol, [], [], False, "t", "")


def test_gif_names_come_from_each_rows_name_alone():
    long = "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), lane reward"
    names = [long, long + ", first 20,000 steps", "State TD3 (recipe, control)"]
    slugs = gif_slugs(names)
    assert slugs == gif_slugs(names[::-1])  # order does not hand one row's GIF to another
    assert len(set(slugs.values())) == 3 and all(len(s) <= 60 for s in slugs.values())
    assert slugs["State TD3 (recipe, control)"] == "state_td3__recipe__control"
    assert gif_slugs([long]) == {long: "raw_cnn_td3__recipe__drq_shifts__3_step_returns___lane_rewar"}  # as before


def test_a_gif_drawn_from_another_run_is_not_shown_for_an_archived_median(tmp_path, caplog):
    runs = [tmp_path / "data" / f"r_s{s}" for s in range(3)]
    for run in runs:
        run.mkdir(parents=True)  # archived: no checkpoints/ folder
    results = [{"summary": {"lane_distance_m": m}} for m in (1.0, 5.0, 3.0)]  # median: r_s2
    gif = tmp_path / "row.gif"
    gif.write_bytes(b"GIF89a")
    assert median_gif(runs, results, gif, {}) == gif  # drawn before gifs.json: kept
    (tmp_path / "gifs.json").write_text(json.dumps({"row.gif": {"run": "r_s2", "checkpoint": "best.pt"}}))
    assert median_gif(runs, results, gif, {}) == gif
    (tmp_path / "gifs.json").write_text(json.dumps({"row.gif": {"run": "r_s1", "checkpoint": "best.pt"}}))
    assert median_gif(runs, results, gif, {}) is None  # the row's median seed is another now
    assert "its GIF is r_s1's" in caplog.text


def test_first_step_and_the_ablation_table_read_the_curve(tmp_path):
    evals = [{"step": 1000, "success": 0.2}, {"step": 2000, "success": 0.9}, {"step": 3000, "success": 1.0}]
    assert first_step(evals, "success", 0.9) == 2000 and first_step(evals, "success", 1.1) is None
    run = tmp_path / "a_s0"
    run.mkdir()
    (run / "eval.jsonl").write_text("\n".join(__import__("json").dumps(e) for e in evals) + "\n")
    summary = {"success": 0.95, "clean_lane_distance_m": 20.0, "mean_abs_lateral_m": 0.02,
               "mean_abs_omega": 0.7, "terminated": 0.05}
    (run / "results.json").write_text(__import__("json").dumps({"summary": summary, "episodes": []}))
    text = ablation_table(tmp_path, {"a": ["a_s0"]})
    assert "| a | 1 | 95% | 20.0 | 0.020 | 0.70 | 5% | 2000 | 70% |" in text
    # "|lateral|" is escaped: every line of the table has the same number of columns
    assert "\\|lateral\\| m" in text
    assert len({len(re.findall(r"(?<!\\)\|", line)) for line in text.splitlines()}) == 1


def test_the_grid_reads_each_cell_from_its_row_and_names_the_missing_ones():
    def run(success, metres, steps=15000):
        return {"train_steps": steps, "summary": {"success": success, "lane_distance_m": metres}}

    results = {"enc lane": [run(1.0, 28.0), run(0.9, 27.0), run(0.8, 26.0)], "px lane": [run(0.4, 11.7)]}
    grid = {"encoded": {"lane": "enc lane", "tile": "enc tile"}, "raw CNN": {"lane": "px lane", "tile": None}}
    text = grid_table(grid, results, {"enc tile": ["a_s0", "a_s1", "a_s2"]})
    lines = text.splitlines()
    assert lines[0] == "| input | lane | tile |"
    assert lines[2].startswith("| encoded | laps 90% ± 25 (100%/90%/80%), 27.0 ± 2.5 m; 3 seeds, 15000 steps |")
    assert lines[2].endswith("| not run (3 seeds planned) |")
    assert lines[3] == "| raw CNN | laps 40%, 11.7 m; 1 seed, 15000 steps | - |"
    # net lane metres once every seed's evaluation has them
    results["px lane"][0]["summary"]["net_lane_distance_m"] = 2.5
    assert "| raw CNN | laps 40%, 2.5 net m; 1 seed, 15000 steps | - |" in grid_table(grid, results)


def test_a_grid_naming_an_unknown_row_is_an_error(tmp_path):
    run = tmp_path / "runs" / "r_s0"
    (run / "checkpoints").mkdir(parents=True)
    with pytest.raises(ValueError, match="typo row"):
        write_report(tmp_path / "runs", tmp_path / "out", {"row": ["missing"], "r": ["r_s0"]},
                     {"episodes": 1, "seed": 0, "max_episode_steps": 5}, [], [], False, "t", "",
                     grid={"encoded": {"lane": "typo row"}})


@pytest.mark.parametrize("report", ["learning", "pixel_levers", "avx2"])
def test_every_run_a_report_reads_has_the_command_that_made_it(report):
    """Each run folder the report's rows, appearance and ablation cells name appears as the
    comment of a command in its notes (`# <folder>`, `_s$s` for the seeds, `<cell>` a word), so
    the report can be regenerated from scratch; and the spec composes with the command."""
    from driving.commands.results_report import load_spec

    spec = ROOT / "docs" / "results" / report / "spec.yaml"
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = load_spec(compose("results", overrides=["runs_root=/runs", f"spec={spec}"]), spec)
    assert cfg.out == str(spec.parent)
    sections = [cfg, cfg.get("appearance") or {}, cfg.get("ablations") or {}]
    notes = "\n".join(str(s.get("notes") or "") for s in sections)

    def pattern(token: str) -> re.Pattern:
        return re.compile("".join(r"\w+" if part.startswith("<") else r"\d+" if part == "$s"
                                  else re.escape(part) for part in re.split(r"(<\w+>|\$s)", token)))

    named = [pattern(token) for token in re.findall(r"# ([^\s,;]+)", notes)]
    folders = {f for s in sections for key in ("rows", "cells") for runs in (s.get(key) or {}).values()
               for f in runs}
    assert folders
    assert sorted(f for f in folders if not any(p.fullmatch(f) for p in named)) == []


def test_time_to_first_clean_lap_from_records_or_the_log(tmp_path):
    from driving.analysis.results import _first_lap_cells, first_clean_lap

    logged = tmp_path / "logged"
    logged.mkdir()
    (logged / "eval.jsonl").write_text("\n".join(json.dumps(r) for r in [
        {"step": 5000, "success": 0.4, "train_wall_min": 2.0},
        {"step": 10000, "success": 1.0, "train_wall_min": 4.5, "loadavg": "3.1 2.0 1.0 1/2 3"},
        {"step": 15000, "success": 1.0, "train_wall_min": 7.0}]) + "\n")
    old = tmp_path / "old"  # a run from before the minutes were recorded: its log has them
    old.mkdir()
    (old / "eval.jsonl").write_text(json.dumps({"step": 5000, "success": 1.0}) + "\n")
    (old / "train.log").write_text(
        "[2026-12-01 10:00:00,000][driving.training.replay][INFO] - replay: 10 slots of (3,)\n"
        "[2026-12-01 10:03:00,000][driving.training.workspace][INFO] - eval at step 5000: x\n")
    never = tmp_path / "never"
    never.mkdir()
    (never / "eval.jsonl").write_text(json.dumps({"step": 5000, "success": 0.0}) + "\n")
    assert first_clean_lap(logged) == {"step": 10000, "wall_min": 4.5, "loadavg": "3.1 2.0 1.0 1/2 3"}
    assert first_clean_lap(old)["wall_min"] == pytest.approx(3.0)
    assert first_clean_lap(never) is None
    cells = _first_lap_cells([{"first_clean_lap": first_clean_lap(p)} for p in (logged, old, never)])
    assert cells == ("7500 (5000-10000) [2 of 3]", "3.8 (3.0-4.5)")


def test_curve_panels_follow_the_grid_with_at_most_six_series():
    from driving.analysis.results import PANEL_SERIES, curve_panels

    rows = [f"row {k}" for k in range(15)]
    grid = {"raw CNN": {"lane": "row 0", "tile": "row 1"}, "encoded": {"lane": "row 2"}}
    panels = curve_panels(rows, grid)
    assert panels[0] == ("raw CNN", ["row 0", "row 1"]) and panels[1] == ("encoded", ["row 2"])
    assert all(len(names) <= PANEL_SERIES for _, names in panels)
    assert sorted(n for _, names in panels for n in names) == sorted(rows)  # each row once


def test_runs_named_by_a_nested_folder_are_archived_apart(tmp_path):
    from driving.analysis.results import archive_run

    for seed in (0, 1):
        run = tmp_path / "runs" / f"seed{seed}" / "td3"
        run.mkdir(parents=True)
        (run / "report_eval_own.json").write_text(f'{{"seed": {seed}}}')
        archive_run(run, tmp_path / "data", f"seed{seed}/td3")
    kept = sorted(p.relative_to(tmp_path / "data").as_posix()
                  for p in (tmp_path / "data").rglob("report_eval_own.json"))
    assert kept == ["seed0/td3/report_eval_own.json", "seed1/td3/report_eval_own.json"]
    assert (tmp_path / "data" / "seed1" / "td3" / "report_eval_own.json").read_text() == '{"seed": 1}'
