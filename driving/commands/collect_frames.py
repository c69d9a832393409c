"""Collect camera frames for autoencoder pretraining (seed 003, section 3.3.2).

    duckdrive collect collect.out_dir=/work/data/frames
    duckdrive collect collect.out_dir=/work/data/frames \
        'collect.maps=[large_loop,loop,town,zigzag]' collect.controller_fraction=0.2

Random actions (or, for a fraction of segments, the scripted lane-following
controller), a teleport to a random drivable pose every `teleport_every` steps,
shards of uint8 frames with map, pose and lane pose per frame. Shard k is drawn
from its own generator (seed, k) and every env is reset at its start, so an
interrupted collection that is run again resumes at the first missing shard and
ends with the same files as one that never stopped.
"""

import hydra
from omegaconf import DictConfig

from driving.commands import CONFIG_PATH
from driving.training.collect import collect


@hydra.main(config_path=CONFIG_PATH, config_name="collect", version_base="1.3")
def main(cfg: DictConfig) -> None:
    collect(cfg)
