"""Train goal navigation with vector envs: python scripts/train_nav.py +experiment=nav_td3."""

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from driving.nav_train import train


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    return train(cfg, HydraConfig.get().runtime.output_dir)["goal_rate"]


if __name__ == "__main__":
    main()
