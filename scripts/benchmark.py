"""Benchmarks, JSON out: python scripts/benchmark.py env|agent|autoencoder|train|sim2real [out=PATH].

Thin wrapper: the body is driving/commands/benchmark.py, also run as `duckdrive benchmark ...`.
"""

from driving.commands.benchmark import main

if __name__ == "__main__":
    main()
