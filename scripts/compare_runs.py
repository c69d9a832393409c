"""Markdown table and reward curves: python scripts/compare_runs.py 'runs=[multirun/DATE/TIME]' out=DIR.

Thin wrapper: the body is driving/commands/compare_runs.py, also run as `duckdrive compare ...`.
"""

from driving.commands.compare_runs import main

if __name__ == "__main__":
    main()
