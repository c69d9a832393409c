"""What every benchmark figure carries beside it: this machine is shared and noisy."""

from __future__ import annotations

from driving.files import loadavg

__all__ = ["loadavg"]
