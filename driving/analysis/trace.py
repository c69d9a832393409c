"""A per-step trace of an episode as a PNG: lateral error, heading error, v and omega against
time. What a video shows at a glance, as numbers: chatter in omega, a drift to the white line."""

from __future__ import annotations

import math
import os
from pathlib import Path

FIELDS = (("lane_dist", "lateral error (m)", 1.0), ("lane_angle", "heading error (deg)", 180 / math.pi),
          ("v", "v (m/s)", 1.0), ("omega", "omega (rad/s)", 1.0))


class EpisodeTrace:
    """Records the lane world's info each step (`on_step`) and plots it (`save`)."""

    def __init__(self) -> None:
        self.rows: list[tuple[float, ...]] = []

    def on_step(self, env, info: dict, reward: float, total: float) -> None:
        if "lane_dist" in info:
            self.rows.append((info["step"] * float(info["dt"]),
                              *(float(info[k]) * scale for k, _, scale in FIELDS)))

    def save(self, path: str | os.PathLike, title: str = "") -> Path | None:
        if not self.rows:
            return None
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        columns = list(zip(*self.rows, strict=True))
        fig, axes = plt.subplots(len(FIELDS), 1, figsize=(8, 7), sharex=True)
        for ax, (_, name, _), values in zip(axes, FIELDS, columns[1:], strict=True):
            ax.plot(columns[0], values, lw=0.8)
            ax.set_ylabel(name, fontsize=8)
            ax.ticklabel_format(axis="y", useOffset=False)
            ax.grid(alpha=0.3)
        axes[-1].set_xlabel("time (s)")
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        path = Path(path)
        tmp = path.with_suffix(".tmp.png")
        fig.savefig(tmp, dpi=90)
        plt.close(fig)
        os.replace(tmp, path)
        return path
