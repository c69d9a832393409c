"""Collect camera frames for autoencoder pretraining: python scripts/collect_frames.py collect.out_dir=DIR.

Thin wrapper: the body is driving/commands/collect_frames.py, also run as `duckdrive collect ...`.
"""

from driving.commands.collect_frames import collect, main

__all__ = ["collect", "main"]  # tests/test_autoencoder.py calls collect through this script

if __name__ == "__main__":
    main()
