"""Evaluate a trained run or a scripted policy on seeded starts: lane following or navigation.

    duckdrive evaluate run=outputs/train/DATE/TIME episodes=20
    duckdrive evaluate run=RUN map=zigzag          # the same agent on another map
    duckdrive evaluate policy=expert               # the PD lane follower

Writes eval.json (summary and every episode, the eval schema of
driving/training/metrics.py), eval.md (one table row) and videos/.
"""

from pathlib import Path

import hydra
from omegaconf import DictConfig

from driving.analysis.evaluation import evaluate_policy
from driving.commands import CONFIG_PATH, set_torch_threads
from driving.commands.help import explained


@explained("evaluate")
@hydra.main(config_path=CONFIG_PATH, config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> float:
    set_torch_threads(cfg.get("num_threads"), "conf/evaluate.yaml")
    summary = evaluate_policy(cfg, Path(cfg.out))
    return float(summary["success"])
