"""Evaluate a trained run or a scripted policy on seeded starts: lane following or navigation.

    python scripts/evaluate.py run=outputs/train/DATE/TIME episodes=20
    python scripts/evaluate.py run=RUN map=zigzag          # the same agent on another map
    python scripts/evaluate.py policy=expert               # the PD lane follower

Writes eval.json (summary and every episode, the eval schema of
driving/training/metrics.py), eval.md (one table row) and videos/.
"""

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from driving.analysis.evaluation import evaluate_policy

log = logging.getLogger("evaluate")


@hydra.main(config_path="../conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> float:
    summary = evaluate_policy(cfg, Path(cfg.out))
    return float(summary["success"])


if __name__ == "__main__":
    main()
