"""What every benchmark figure carries beside it: this machine is shared and noisy."""

from __future__ import annotations


def loadavg() -> str:
    """/proc/loadavg as the kernel writes it ("n/a" where there is none)."""
    try:
        with open("/proc/loadavg") as f:
            return f.read().strip()
    except OSError:
        return "n/a"
