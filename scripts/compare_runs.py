"""Markdown table and reward curves for run or sweep folders.

    python scripts/compare_runs.py 'runs=[multirun/DATE/TIME]' out=docs/results/sweep
"""

from __future__ import annotations

import logging

import hydra
from omegaconf import DictConfig

from driving.analysis.report import write_report

log = logging.getLogger("compare_runs")


@hydra.main(config_path="../conf", config_name="compare", version_base="1.3")
def main(cfg: DictConfig) -> None:
    runs = list(cfg.runs) if not isinstance(cfg.runs, str) else [cfg.runs]
    md = write_report(runs, cfg.out, cfg.title, int(cfg.window), cfg.notes, cfg.reference)
    log.info("wrote %s", md)


if __name__ == "__main__":
    main()
