"""Evaluate a trained run or a scripted policy on seeded starts: lane following or navigation.

    duckdrive evaluate run=outputs/train/DATE/TIME episodes=20
    duckdrive evaluate run=RUN map=zigzag          # the same agent on another map
    duckdrive evaluate policy=expert               # the PD lane follower
    duckdrive evaluate suite=heldout 'runs=[RUN1,RUN2,RUN3]' out=docs/results/heldout

Writes eval.json (summary and every episode, the eval schema of
driving/training/metrics.py), eval.md (one table row) and videos/. With suite=NAME, the
runs (seeds of one agent; or {name: [runs]} for several agents) and the baselines over the
suite conf/evaluate.yaml's suites.NAME defines (driving/analysis/suite.py): README.md (its
command line at the top), profile.png and suite.json in `out`.
"""

import shlex
from pathlib import Path

import hydra
from omegaconf import DictConfig

from driving.analysis.evaluation import evaluate_policy
from driving.commands import CONFIG_PATH, set_torch_threads
from driving.commands.help import explained
from driving.training.factory import plain


@explained("evaluate")
@hydra.main(config_path=CONFIG_PATH, config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> float:
    set_torch_threads(cfg.get("num_threads"), "conf/evaluate.yaml")
    if cfg.get("suite"):
        return _suite(cfg)
    summary = evaluate_policy(cfg, Path(cfg.out))
    return float(summary["success"])


def _suite(cfg: DictConfig) -> float:
    """The held-out suite over cfg.runs; the first row's overall IQM."""
    from hydra.core.hydra_config import HydraConfig

    from driving.analysis.suite import SuiteSpec, write_suite_report

    suites = plain(cfg.get("suites"))
    if cfg.suite not in suites:
        raise ValueError(f"evaluate: suite={cfg.suite!r} is not in conf/evaluate.yaml's suites "
                         f"({', '.join(suites)})")
    runs = cfg.get("runs")
    if not runs:
        raise ValueError("evaluate: suite=... needs 'runs=[RUN1,RUN2,...]' (seeds of one agent) "
                         "or 'runs={name: [RUN1,...]}' (several agents)")
    runs = plain(runs) if not isinstance(runs, str) else [runs]
    groups = ({str(k): [Path(r) for r in v] for k, v in runs.items()} if isinstance(runs, dict)
              else {str(cfg.name or "agent"): [Path(r) for r in runs]})
    command = " ".join(["duckdrive evaluate", *map(shlex.quote, HydraConfig.get().overrides.task)])
    overall = write_suite_report(groups, SuiteSpec.from_config(suites[cfg.suite]), Path(cfg.out), command)
    return next(iter(overall.values()))
