"""`python -m driving COMMAND [OVERRIDES ...]`: the duckdrive command without its console script."""

import sys

from driving.cli import main

# Guarded: spawned workers (AsyncVectorEnv, joblib) re-import the main module.
if __name__ == "__main__":
    sys.exit(main())
