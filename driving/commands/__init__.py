"""The command-line commands, one module each, named after its script in scripts/.

Each module's `main()` reads its arguments from sys.argv[1:]: `python scripts/<name>.py`
passes them as they are and `duckdrive <command>` (driving/cli.py) sets them, so the
two take the same Hydra overrides and flags. A module keeps its script's name because
Hydra names the job (and the run's `<job>.log`) after the task function's module.
"""

CONFIG_PATH = "pkg://duckdrive_conf"
"""conf/, as the package pyproject.toml maps it onto: the checkout's folder under an
editable install, the copy inside the wheel otherwise; the same path from any cwd."""
