"""Pretrain the frame autoencoder: `duckdrive pretrain pretrain.data_dir=DIR`.

Writes into the Hydra run folder: train.jsonl / eval.jsonl (loss per epoch),
recon/epoch_001.png, epoch_002.png, ... (validation frames over their reconstructions) and
checkpoints/best.pt (for `duckdrive train obs=encoded obs.checkpoint=...`).
"""

import json
import logging

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from autoencoder.pretrain import pretrain
from driving.commands import CONFIG_PATH
from driving.commands.help import explained

log = logging.getLogger("pretrain")


@explained("pretrain")
@hydra.main(config_path=CONFIG_PATH, config_name="pretrain", version_base="1.3")
def main(cfg: DictConfig) -> float:
    result = pretrain(cfg, HydraConfig.get().runtime.output_dir)
    log.info("result %s", json.dumps({k: v for k, v in result.items() if k != "history"}))
    return result["best_val_loss"]
