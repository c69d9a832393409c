"""`duckdrive COMMAND [OVERRIDES ...]`, also `python -m driving COMMAND ...`: every script as one command.

    duckdrive train algo=td3 obs=pixels reward=lane
    duckdrive drive env.kwargs.map=town steps=600
    duckdrive evaluate run=RUN episodes=20 --cfg job

A command takes exactly the overrides and Hydra flags (--help, --cfg job, --info
defaults, --multirun) of its script in scripts/: both run the same
driving.commands module, which reads them from sys.argv. Configs come from
pkg://duckdrive_conf, so a command finds them from any folder, in a checkout or
from an installed wheel.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

COMMANDS: dict[str, tuple[str, str]] = {
    "train": ("train", "train an agent (conf/train.yaml)"),
    "evaluate": ("evaluate", "evaluate a run or a scripted policy on seeded starts"),
    "render": ("render_video", "evaluation videos: camera, top-down map, overlay"),
    "collect": ("collect_frames", "camera frames for autoencoder pretraining"),
    "pretrain": ("pretrain_autoencoder", "pretrain the frame autoencoder"),
    "compare": ("compare_runs", "Markdown table and curves of run or sweep folders"),
    "drive": ("drive", "drive with the scripted PD controller: mp4, camera PNG"),
    "benchmark": ("benchmark", "speed benchmarks: env | agent | autoencoder | train"),
    "results": ("results_report", "the learning results report of seeded runs"),
    "maps": ("maps", "maps: list | show (top-down PNG) | generate (seeded train/test YAMLs)"),
}
"""command -> (its module in driving.commands, which is its script's name; what it does)."""


def usage() -> str:
    width = max(map(len, COMMANDS))
    lines = [f"  {name:<{width}}  {what}  (scripts/{module}.py)"
             for name, (module, what) in COMMANDS.items()]
    return ("usage: duckdrive COMMAND [OVERRIDES ...]   (COMMAND --help: what it does, its key "
            "options)\n       duckdrive --version\n\n"
            "commands:\n" + "\n".join(lines))


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; the exit status (Hydra exits by itself on a config error)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("--version", "-V"):
        from importlib.metadata import PackageNotFoundError, version

        try:
            print(f"duckdrive {version('duckdrive')}")
        except PackageNotFoundError:  # a checkout on sys.path, not installed
            print("duckdrive (not installed: run `make install`)")
        return 0
    if not args or args[0] in ("-h", "--help", "help"):
        print(usage(), file=sys.stdout if args else sys.stderr)
        return 0 if args else 2
    name, overrides = args[0], args[1:]
    if name not in COMMANDS:
        print(f"duckdrive: unknown command {name!r}\n\n{usage()}", file=sys.stderr)
        return 2
    command = importlib.import_module(f"driving.commands.{COMMANDS[name][0]}")
    # Hydra parses sys.argv itself: hand it the overrides as the script would get them.
    saved, sys.argv = sys.argv, [f"duckdrive {name}", *overrides]
    try:
        command.main()
    finally:
        sys.argv = saved
    return 0
