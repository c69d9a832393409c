"""Collect camera frames for autoencoder pretraining (seed 003, section 3.3.2).

    duckdrive collect collect.out_dir=DATA/frames
    duckdrive collect collect.out_dir=DATA/frames \
        'collect.maps=[large_loop,loop,town,zigzag]' collect.controller_fraction=0.2

What is collected and how a resumed collection ends byte-identical: driving/training/collect.py.
"""

import hydra
from omegaconf import DictConfig

from driving.commands import CONFIG_PATH
from driving.commands.help import explained
from driving.training.collect import collect


@explained("collect")
@hydra.main(config_path=CONFIG_PATH, config_name="collect", version_base="1.3")
def main(cfg: DictConfig) -> None:
    collect(cfg)
