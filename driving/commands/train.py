"""Train an agent on any env: `duckdrive train [map=town] [+recipe=encoded ...]`.

The same as `python scripts/train.py ...`; every field is typed in driving/training/schema.py.
"""

import hydra
from omegaconf import DictConfig

import driving.training.schema  # noqa: F401  (registers train_schema before Hydra composes)
from driving.commands import CONFIG_PATH, apply_map
from driving.commands.help import explained
from driving.training.workspace import Workspace


@explained("train")
@hydra.main(config_path=CONFIG_PATH, config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    apply_map(cfg)
    return Workspace(cfg).train()
