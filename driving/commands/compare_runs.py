"""Markdown table and reward curves for run or sweep folders.

    duckdrive compare 'runs=[multirun/DATE/TIME]' out=docs/results/sweep
"""

import logging

import hydra
from omegaconf import DictConfig

from driving.analysis.report import write_report
from driving.commands import CONFIG_PATH
from driving.commands.help import explained

log = logging.getLogger("compare_runs")


@explained("compare")
@hydra.main(config_path=CONFIG_PATH, config_name="compare", version_base="1.3")
def main(cfg: DictConfig) -> None:
    runs = list(cfg.runs) if not isinstance(cfg.runs, str) else [cfg.runs]
    md = write_report(runs, cfg.out, cfg.title, int(cfg.window), cfg.notes, cfg.reference)
    log.info("wrote %s", md)
