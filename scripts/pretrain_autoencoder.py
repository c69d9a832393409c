"""Pretrain the frame autoencoder: python scripts/pretrain_autoencoder.py pretrain.data_dir=DIR.

Thin wrapper: the body is driving/commands/pretrain_autoencoder.py, also run as `duckdrive pretrain ...`.
"""

from driving.commands.pretrain_autoencoder import main

if __name__ == "__main__":
    main()
