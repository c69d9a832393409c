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

from driving.files import atomic_write

log = logging.getLogger(__name__)


class H264File:
    """An imageio writer of browser-playable H.264 (yuv420p, even sides kept as they are) into a
    hidden part file beside `path`, renamed to `path` on close: a killed run leaves no torn
    mp4 under a video's name."""

    def __init__(self, path: str | os.PathLike, fps: int):
        import imageio.v2 as imageio

        self.path = Path(path)
        self.part = self.path.with_name(f".{self.path.stem}.part{self.path.suffix}")
        self._writer = imageio.get_writer(self.part, fps=int(fps), codec="libx264",
                                          macro_block_size=2, pixelformat="yuv420p")

    def append_data(self, frame: np.ndarray) -> None:
        self._writer.append_data(frame)

    def close(self, discard: bool = False) -> None:
        self._writer.close()
        if discard:
            self.part.unlink(missing_ok=True)
        elif self.part.exists():  # imageio makes the file at the first frame: none, no video
            os.replace(self.part, self.path)


def h264_writer(path: str | os.PathLike, fps: int) -> H264File:
    """An H.264 mp4 writer (H264File) for `path`."""
    return H264File(path, fps)


def overlay(frame: np.ndarray, info: dict, reward: float, total: float) -> np.ndarray:
    """The env's frame with a text panel below it: speed, lane pose, reward and its terms."""
    import cv2

    lines = [f"step {info['step']:4d}  v {info['v']:+.2f} m/s  omega {info['omega']:+.2f} rad/s"]
    if "lane_dist" in info:
        lines.append(f"lane dist {info['lane_dist']:+.3f} m  angle {np.degrees(info['lane_angle']):+.0f} deg"
                     f"  progress {info['lane_progress_total']:.2f} m")
    elif "goal_distance" in info:
        lines.append(f"goal {info['goal_distance']:.2f} m at {np.degrees(info['goal_angle']):+.0f} deg")
    lines.append(f"reward {reward:+.2f}  return {total:+.1f}")
    terms = info.get("reward_terms") or {}
    lines.append("  ".join(f"{k} {v:+.2f}" for k, v in terms.items()))
    panel = np.zeros((18 * len(lines) + 8, frame.shape[1], 3), np.uint8)
    for k, text in enumerate(lines):
        cv2.putText(panel, text, (6, 18 * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.42,
                    (235, 235, 235), 1, cv2.LINE_AA)
    out = np.concatenate([frame, panel], axis=0)
    h, w = out.shape[:2]
    return np.ascontiguousarray(out[: h - h % 2, : w - w % 2])


class EpisodeVideo:
    """One overlaid mp4 per episode (episode_00.mp4, ...) and a short GIF of the first.

    `begin(k)` is a rollout.evaluate `on_episode` callback; call `close()` at the end.
    """

    def __init__(self, out: str | os.PathLike, fps: int = 30, gif_frames: int = 0,
                 gif_scale: float = 0.4, gif_every: int = 2, gif_name: str = "episode_00.gif"):
        self.out, self.fps = Path(out), int(fps)
        self.gif_frames, self.gif_scale, self.gif_every = int(gif_frames), float(gif_scale), int(gif_every)
        self.gif_path = self.out / gif_name
        self.writer, self.gif = None, []

    def begin(self, k: int):
        import cv2

        self.close()
        self.out.mkdir(parents=True, exist_ok=True)
        self.writer = h264_writer(self.out / f"episode_{k:02d}.mp4", self.fps)

        def on_step(env, info, reward, total):
            frame = overlay(env.render(), info, reward, total)
            self.writer.append_data(frame)
            if k == 0 and len(self.gif) < self.gif_frames and info["step"] % self.gif_every == 0:
                s = self.gif_scale
                self.gif.append(cv2.resize(frame, None, fx=s, fy=s, interpolation=cv2.INTER_AREA))

        return on_step, None

    def close(self, discard: bool = False) -> None:
        """Finish the episode's mp4 (and, after the first episode, the GIF); discard: an episode
        that failed part-way leaves neither (what was written is no video of an episode)."""
        import imageio.v2 as imageio

        if self.writer is not None:
            self.writer.close(discard=discard)
            self.writer = None
        if discard:
            self.gif = []  # frames of the episode in progress only: begin(1) wrote episode 0's
        if self.gif:
            frames, duration = self.gif, 1000 * self.gif_every / self.fps
            # atomic: a torn GIF would be newer than its checkpoint and kept by the report's cache
            atomic_write(self.gif_path, lambda f: imageio.mimsave(f, frames, format="GIF",
                                                                  duration=duration, loop=0))
            self.gif = []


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
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._path = self.out_dir / f"{name}.mp4"
        self._writer = h264_writer(self._path, self.fps)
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
            self._writer.close(discard=discard)
        self._writer = None
