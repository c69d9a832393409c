"""The learning results report (docs/results/learning): rows of seeded runs, one protocol.

    duckdrive results runs_root=RUNS out=docs/results/learning
"""

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from driving.analysis.results import write_report
from driving.commands import CONFIG_PATH, set_torch_threads

log = logging.getLogger("results_report")


def _plain(node):
    return None if node is None else OmegaConf.to_container(node, resolve=True)


@hydra.main(config_path=CONFIG_PATH, config_name="results", version_base="1.3")
def main(cfg: DictConfig) -> None:
    set_torch_threads(cfg.get("num_threads"), "the results config")
    rows = OmegaConf.to_container(cfg.rows, resolve=True)
    away = cfg.get("generalisation") or {}  # none: no generalisation tables
    path = write_report(Path(cfg.runs_root), Path(cfg.out), rows,
                        OmegaConf.to_container(cfg.protocol, resolve=True),
                        list(away.get("maps") or []), list(away.get("rows") or []),
                        bool(cfg.gifs), str(cfg.title), str(cfg.notes),
                        away.get("episodes"), str(cfg.get("conclusions") or ""),
                        _plain(cfg.get("appearance")), _plain(cfg.get("ablations")),
                        _plain(cfg.get("grid")), bool(cfg.refresh_missing_metrics))
    log.info("wrote %s", path)
