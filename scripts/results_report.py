"""The learning results report: python scripts/results_report.py runs_root=RUNS out=DIR.

Thin wrapper: the body is driving/commands/results_report.py, also run as `duckdrive results ...`.
"""

from driving.commands.results_report import main

if __name__ == "__main__":
    main()
