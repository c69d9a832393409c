"""Evaluate a trained run or a scripted policy: python scripts/evaluate.py run=RUN episodes=20.

Thin wrapper: the body is driving/commands/evaluate.py, also run as `duckdrive evaluate ...`.
"""

from driving.commands.evaluate import main

if __name__ == "__main__":
    main()
