"""Benchmarks (speed and memory targets live here, never in timed tests); JSON out.

    python scripts/benchmark.py env          # env steps/s per backend, size, processes
    python scripts/benchmark.py agent        # TD3 updates/s, replay bytes/transition
    python scripts/benchmark.py autoencoder  # pretraining images/s, encode frames/s
    python scripts/benchmark.py train [autoencoder=AE.pt]  # whole-loop steps/s, sequential vs overlapped
    python scripts/benchmark.py env out=docs/benchmarks/env.json

Every figure carries the /proc/loadavg read beside it: this machine is shared.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

SUITES = {
    "env": "driving.analysis.bench_env",
    "agent": "driving.analysis.bench_agent",
    "autoencoder": "driving.analysis.bench_autoencoder",
    "train": "driving.analysis.bench_train",
}


def main(argv: list[str]) -> None:
    if not argv or argv[0] not in SUITES:
        sys.exit(f"usage: benchmark.py {{{'|'.join(SUITES)}}} [out=PATH]")
    suite = argv[0]
    opts = dict(a.split("=", 1) for a in argv[1:] if "=" in a)
    out = Path(opts.pop("out", f"outputs/benchmarks/{suite}.json"))
    import importlib

    from driving.files import write_text

    mod = importlib.import_module(SUITES[suite])
    result = mod.run(out) if suite == "agent" else mod.run(**{k: int(v) if v.isdigit() else v for k, v in opts.items()})
    write_text(out, json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
