"""The command-line commands, one module each, named after its script in scripts/.

Each module's `main()` reads its arguments from sys.argv[1:]: `python scripts/<name>.py`
passes them as they are and `duckdrive <command>` (driving/cli.py) sets them, so the
two take the same Hydra overrides and flags. A module keeps its script's name because
Hydra names the job (and the run's `<job>.log`) after the task function's module.
"""

import driving.training.schema  # noqa: F401,E402  (registers the typed schema and the env defaults)

CONFIG_PATH = "pkg://duckdrive_conf"
"""conf/, as the package pyproject.toml maps it onto: the checkout's folder under an
editable install, the copy inside the wheel otherwise; the same path from any cwd."""


def set_torch_threads(num_threads, where: str) -> None:
    """torch.set_num_threads for an evaluation-side command (evaluate, results, render_video).

    One by default: a policy's forward pass is small, and beside a training on this 2-core
    machine two threads evaluated a DrQ pixel policy at 29-31 steps/s against 100-107 with
    one (load 3.3-4.6). null leaves torch's default (every core).
    """
    if num_threads is None:
        return
    if isinstance(num_threads, bool) or not isinstance(num_threads, int) or num_threads < 1:
        raise ValueError(f"{where}: num_threads must be a positive integer or null, got {num_threads!r}")
    import torch

    torch.set_num_threads(num_threads)


def apply_map(cfg) -> None:
    """The `map=` shorthand every command takes: it sets env.kwargs.map where it is given."""
    chosen = cfg.get("map")
    if chosen is not None:
        cfg.env.kwargs.map = str(chosen)
