"""A results report (docs/results/<report>): rows of seeded runs, one protocol.

    duckdrive results spec=docs/results/learning/spec.yaml runs_root=RUNS

The spec beside the report says which runs make each row and how they are evaluated; the
report's prose is the hand-written markdown its `notes` and `conclusions` keys name, and the
tables, curves and GIFs are generated into the spec's folder.
"""

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from driving.analysis.results import write_report
from driving.commands import CONFIG_PATH, set_torch_threads
from driving.commands.help import explained

log = logging.getLogger("results_report")
PROSE_KEYS = ("notes", "conclusions")


def load_spec(cfg: DictConfig, spec: Path) -> DictConfig:
    """The command's config with the spec's keys on top (its `${lane_env...}` resolve against
    it), each `notes` / `conclusions` that names a .md file replaced by that file's text."""
    if not spec.is_file():
        raise FileNotFoundError(f"results: spec {spec} does not exist (docs/results/<report>/spec.yaml)")
    base = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))  # open: a spec adds keys
    merged = OmegaConf.merge(base, OmegaConf.load(spec))
    merged.out = str(spec.parent)

    def fill(node) -> None:
        for key in list(node.keys()):
            value = node[key]
            if key in PROSE_KEYS and isinstance(value, str) and value.endswith(".md"):
                path = spec.parent / value
                if not path.is_file():
                    raise FileNotFoundError(f"{spec}: {key} names {value}, which is not beside it")
                node[key] = path.read_text()
            elif OmegaConf.is_dict(value):
                fill(value)

    fill(merged)
    return merged


def _plain(node):
    return None if node is None else OmegaConf.to_container(node, resolve=True)


@explained("results")
@hydra.main(config_path=CONFIG_PATH, config_name="results", version_base="1.3")
def main(cfg: DictConfig) -> None:
    set_torch_threads(cfg.get("num_threads"), "the results config")
    cfg = load_spec(cfg, Path(cfg.spec))
    rows = OmegaConf.to_container(cfg.rows, resolve=True)
    away = cfg.get("generalisation") or {}  # none: no generalisation tables
    path = write_report(Path(cfg.runs_root), Path(cfg.out), rows,
                        OmegaConf.to_container(cfg.protocol, resolve=True),
                        list(away.get("maps") or []), list(away.get("rows") or []),
                        bool(cfg.get("gifs", True)), str(cfg.title), str(cfg.get("notes") or ""),
                        away.get("episodes"), str(cfg.get("conclusions") or ""),
                        _plain(cfg.get("appearance")), _plain(cfg.get("ablations")),
                        _plain(cfg.get("grid")), bool(cfg.refresh_missing_metrics))
    log.info("wrote %s", path)
