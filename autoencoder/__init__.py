"""Frame autoencoder (seed 003, Table 2): frame shards, the model, pretraining.

    scripts/collect_frames.py       frames -> uint8 shards (autoencoder.data)
    scripts/pretrain_autoencoder.py shards -> checkpoints/best.pt (autoencoder.pretrain)
    scripts/train.py obs=encoded    the env's frames -> 480 floats (driving.envs.wrappers)
"""

from autoencoder.model import ConvAutoencoder, load_autoencoder

__all__ = ["ConvAutoencoder", "load_autoencoder"]
