"""Observation wrappers.

EncodeObservation runs each camera frame through a frozen pretrained encoder
(autoencoder.model.ConvAutoencoder, seed 003 section 3.3.2), so the agent sees
480 floats instead of a 120 x 160 x 3 image: the replay stores 480 floats a
frame and the agents build their MLP (400 -> 300) networks for a 1-D space.
UndistortObservation rectifies the frames of a lane env with a distorting camera.lens.
StackFrames gives the agent the last k camera frames (obs.frame_stack).
"""

from __future__ import annotations

import os
from collections import deque

import cv2
import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from autoencoder.model import load_autoencoder, to_input


def camera_space(env: gym.Env, who: str) -> spaces.Box:
    """The env's observation space, which must be HxWxC uint8 camera frames for `who`."""
    space = env.observation_space
    if not (isinstance(space, spaces.Box) and space.dtype == np.uint8 and len(space.shape) == 3):
        raise ValueError(f"{who} needs HxWxC uint8 camera frames, but the env's "
                         f"observation space is {space}")
    return space


class EncodeObservation(gym.ObservationWrapper):
    """uint8 HxWx3 frames -> float32 embeddings (embedding_dim,) by a frozen encoder."""

    def __init__(self, env: gym.Env, checkpoint: str | os.PathLike, device: str = "cpu",
                 bf16: bool = False, embedding_dim: int | None = None):
        super().__init__(env)
        space = camera_space(env, "EncodeObservation")
        if checkpoint is None or str(checkpoint) in ("", "???"):
            raise ValueError("obs=encoded needs obs.checkpoint=/path/to/best.pt (written by "
                             "scripts/pretrain_autoencoder.py)")
        self.checkpoint = str(checkpoint)
        self.device = torch.device(device)
        self.bf16 = bool(bf16)
        self.model = load_autoencoder(checkpoint, self.device, input_shape=space.shape)
        self.embedding_dim = self.model.embedding_dim
        if embedding_dim is not None and int(embedding_dim) != self.embedding_dim:
            raise ValueError(f"autoencoder checkpoint {checkpoint} encodes {space.shape[0]} x "
                             f"{space.shape[1]} frames into {self.embedding_dim} floats, but "
                             f"{int(embedding_dim)} were asked for")
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.embedding_dim,), np.float32)
        # BatchNorm folded into the convs: the encoder is frozen, so this never goes stale.
        self.fused = self.model.inference_encoder().to(self.device)

    @torch.inference_mode()
    def observation(self, observation: np.ndarray) -> np.ndarray:
        frame = torch.from_numpy(np.ascontiguousarray(observation))[None].to(self.device)
        with torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.bf16):
            code = self.fused(to_input(frame, channels_last=True))
        return code.float().cpu().numpy()[0]


class StackFrames(gym.Wrapper):
    """The last k camera frames side by side in the channels: HxWx(3k) uint8, newest last.
    At an episode's start the first frame fills every slot. The pixel CNN takes the 3k
    channels as they come (DrQ-v2 and the Atari agents stack 3-4 frames, so that one
    observation carries motion). The replay stores each stack's newest frame once and rebuilds
    the stacks when it samples (replay.py): one frame of memory per step, not k."""

    def __init__(self, env: gym.Env, k: int):
        super().__init__(env)
        space = camera_space(env, "obs.frame_stack")
        if int(k) < 1:
            raise ValueError(f"obs.frame_stack must be >= 1, got {k}")
        self.k = int(k)
        h, w, c = space.shape
        self.observation_space = spaces.Box(0, 255, (h, w, c * self.k), np.uint8)
        self._frames: deque[np.ndarray] = deque(maxlen=self.k)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._frames.extend([obs] * self.k)
        return self._stack(), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._frames.append(obs)
        return self._stack(), reward, terminated, truncated, info

    def _stack(self) -> np.ndarray:
        return np.concatenate(self._frames, axis=-1)


class UndistortObservation(gym.ObservationWrapper):
    """Distorted camera frames -> pinhole frames of the same size and K (what a real Duckiebot's
    rectification does), for a lane env with a distorting `camera.lens`. Corners the lens
    does not see come out as the nearest edge pixel."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        lens = getattr(env.unwrapped, "lens", None)
        if lens is None:
            raise ValueError("UndistortObservation needs an env with a distorting camera.lens "
                             "(camera.lens.model radtan or equidistant); this one is a pinhole")
        self.map_x, self.map_y = lens.undistort_maps()

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return cv2.remap(observation, self.map_x, self.map_y, cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
