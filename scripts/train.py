"""Train an agent on any env: python scripts/train.py algo=td3 obs=pixels reward=lane."""

import hydra
from omegaconf import DictConfig

import driving.training.schema  # noqa: F401  (registers the typed config before composing)
from driving.training.workspace import Workspace


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    return Workspace(cfg).train()


if __name__ == "__main__":
    main()
