"""With every sim-to-real knob off, the lane env draws the frames it drew before them.

tests/data/lane_frames_reference.npz was recorded at 9053850 (before the knobs existed):
duckdrive/LaneFollowing-v0, map=large_loop, reset(seed=0), then 10 steps of wheels
(0.4, 0.5), for both render backends, on the ground baked into one texture per map
(render.ground=baked). The default ground (render.ground=tiles: shared per-tile textures,
whose memory stays flat across maps) repeats one grain pattern per tile, so its frames differ
by a couple of levels: checked here too, within a bound.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import driving.envs  # noqa: F401

REFERENCE = Path(__file__).parent / "data" / "lane_frames_reference.npz"


@pytest.mark.parametrize("backend", ["egl", "tiny"])
def test_with_every_knob_off_the_frames_equal_the_recorded_ones(backend):
    ref = np.load(REFERENCE)
    frames = {}
    for ground in ("baked", "tiles"):
        e = gym.make("duckdrive/LaneFollowing-v0", map="large_loop",
                     render={"backend": backend, "ground": ground}, wheel_low=0.0, wheel_high=1.0)
        obs, _ = e.reset(seed=0)
        for _ in range(10):
            last, *_ = e.step(np.array([0.4, 0.5], np.float32))
        e.close()
        frames[ground] = obs, last
    obs, last = frames["baked"]
    assert np.array_equal(obs, ref[f"{backend}_reset"])
    assert np.array_equal(last, ref[f"{backend}_step10"])
    tiles = frames["tiles"][0].astype(int)
    assert np.abs(tiles - ref[f"{backend}_reset"]).mean() < 4.0  # the same road, another grain
