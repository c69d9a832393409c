"""Train an agent on any env: python scripts/train.py algo=td3 obs=pixels reward=lane.

Thin wrapper: the body is driving/commands/train.py, also run as `duckdrive train ...`.
"""

from driving.commands.train import main

if __name__ == "__main__":
    main()
