"""Benchmarks (speed and memory targets live here, never in timed tests); JSON out.

    duckdrive benchmark env          # env steps/s per backend, size, processes
    duckdrive benchmark agent        # TD3 updates/s, replay bytes/transition
    duckdrive benchmark autoencoder  # pretraining images/s, encode frames/s
    duckdrive benchmark train [autoencoder=AE.pt]  # whole-loop steps/s, sequential vs overlapped
    duckdrive benchmark sim2real [steps=200]       # step cost of each sim-to-real knob, one core
    duckdrive benchmark memory [phases=switch,cycles,reset]  # RSS across maps, 6 x 6 reset ms
    duckdrive benchmark env out=docs/benchmarks/env.json
    duckdrive benchmark agent num_threads=1 pixel_batches=64 vector_batches=64  # a quick look
    duckdrive benchmark agent parts=resolution   # the pixel recipe at 120x160, 60x80, 64x64

Every figure carries the /proc/loadavg read beside it: this machine is shared.
Not a Hydra command: `key=value` arguments go to the suite's run() as they are.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

from driving.files import write_text

SUITES = {
    "env": "driving.analysis.bench_env",
    "agent": "driving.analysis.bench_agent",
    "autoencoder": "driving.analysis.bench_autoencoder",
    "train": "driving.analysis.bench_train",
    "sim2real": "driving.analysis.bench_sim2real",
    "memory": "driving.analysis.bench_memory",
}


def _value(text: str) -> int | tuple[int, ...] | str:
    """A key=value argument's value: an int, a comma list of ints (batch sizes), or text."""
    if text.isdigit():
        return int(text)
    if "," in text and all(part.isdigit() for part in text.split(",")):
        return tuple(int(part) for part in text.split(","))
    return text


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if any(a in ("--help", "-h") for a in argv):
        print(__doc__)
        return 0
    if not argv or argv[0] not in SUITES:
        sys.exit(f"usage: {Path(sys.argv[0]).name} {{{'|'.join(SUITES)}}} [out=PATH]")
    suite = argv[0]
    opts = dict(a.split("=", 1) for a in argv[1:] if "=" in a)
    out = Path(opts.pop("out", f"outputs/benchmarks/{suite}.json"))
    # A suite imports torch or pybullet: only the one asked for is loaded.
    mod = importlib.import_module(SUITES[suite])
    kwargs = {k: _value(v) for k, v in opts.items()}
    result = mod.run(out, **kwargs) if suite == "agent" else mod.run(**kwargs)
    write_text(out, json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    print(f"wrote {out}", file=sys.stderr)
