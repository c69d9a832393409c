"""Short H.264 clips of evaluation episodes (env built with render_mode="rgb_array").

Frames stream to the encoder as they come, so a clip costs one frame of memory.
`macro_block_size=2` keeps 160 x 120 (and any even size) as it is: ffmpeg's
yuv420p needs even sides, and imageio would otherwise resize to multiples of 16.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np
from gymnasium.error import DependencyNotInstalled

log = logging.getLogger(__name__)


class VideoRecorder:
    def __init__(self, out_dir: str | os.PathLike | None, fps: int = 30, max_frames: int = 1000):
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.fps, self.max_frames = fps, max_frames
        self._writer = None
        self._path: Path | None = None
        self._frames = 0
        self._broken = False

    @property
    def enabled(self) -> bool:
        return self.out_dir is not None and not self._broken

    def init(self, env, name: str, enabled: bool = True) -> None:
        """Start a clip `name`.mp4 with the env's current frame."""
        self._close_writer()
        if not (enabled and self.enabled):
            return
        import imageio.v2 as imageio

        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._path = self.out_dir / f"{name}.mp4"
        self._writer = imageio.get_writer(self._path, fps=self.fps, codec="libx264",
                                          macro_block_size=2, pixelformat="yuv420p")
        self._frames = 0
        self.record(env)

    def record(self, env) -> None:
        if self._writer is None or self._frames >= self.max_frames:
            return
        try:
            frame = env.render()
        except (DependencyNotInstalled, ImportError, NotImplementedError) as err:
            # gymnasium's classic-control envs need pygame to draw; say so once and stop.
            log.warning("video: the env cannot render (%s: %s); videos are off for this run",
                        type(err).__name__, err)
            self._broken = True
            self._close_writer(discard=True)
            return
        if frame is None:
            log.warning("video: env.render() returned None (was the env built with "
                        "render_mode='rgb_array'?); videos are off for this run")
            self._broken = True
            self._close_writer(discard=True)
            return
        self._writer.append_data(np.ascontiguousarray(frame, dtype=np.uint8))
        self._frames += 1

    def save(self) -> Path | None:
        """Finish the clip; return its path (None when nothing was recorded)."""
        path = self._path if self._writer is not None and self._frames else None
        self._close_writer(discard=path is None)
        return path

    def _close_writer(self, discard: bool = False) -> None:
        if self._writer is not None:
            self._writer.close()
            if discard and self._path is not None and self._path.exists():
                self._path.unlink()
        self._writer = None
