import numpy as np
import pytest
import torch

from driving.training.replay import ReplayBuffer


def frame(t: int, shape=(4, 5, 3)) -> np.ndarray:
    """An image whose every pixel says which frame it is."""
    return np.full(shape, t % 256, dtype=np.uint8)


def fill(buffer: ReplayBuffer, episodes: list[tuple[int, str]], start: int = 0) -> int:
    """Episodes of (length, how it ends); frame t has value t, action and reward t."""
    t = start
    for length, end in episodes:
        buffer.start_episode(frame(t))
        for k in range(length):
            last = k == length - 1
            buffer.add(np.full(2, t, np.float32), float(t), frame(t + 1),
                       terminated=last and end == "terminated", truncated=last and end == "truncated")
            t += 1
        t += 1  # the final frame took a slot of its own
    return t


def test_episode_boundaries_keep_the_final_observation():
    buffer = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=100)
    fill(buffer, [(3, "terminated"), (4, "truncated")])
    # 3 + 4 transitions; 3 + 1 + 4 + 1 = 9 frames, each stored once.
    assert len(buffer) == 7
    assert buffer.obs.dtype == np.uint8
    batch = buffer.sample(500)
    t = batch.action[:, 0].astype(int)
    # The next observation is always the frame that followed, the true final one included.
    assert np.all(batch.next_obs[:, 0, 0, 0] == t + 1)
    assert np.all(batch.obs[:, 0, 0, 0] == t)
    # No transition starts at a final frame (3 and 8).
    assert set(t) == {0, 1, 2, 4, 5, 6, 7}
    # terminated only where the episode terminated, not where it was truncated.
    assert set(t[batch.terminated == 1]) == {2}
    assert np.all(batch.reward == t)


def test_wrap_around_overwrites_oldest_and_keeps_pairs_right():
    buffer = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=7)
    fill(buffer, [(4, "truncated"), (5, "terminated"), (3, "truncated")])
    # 15 frames through 7 slots: only the last 7 are left, 8..14. Frame 10 is the final
    # one of episode 2 (terminated at transition 9), 14 that of episode 3.
    batch = buffer.sample(500)
    t = batch.action[:, 0].astype(int)
    assert set(t) == {8, 9, 11, 12, 13}
    assert len(buffer) == 5
    assert np.all(batch.next_obs[:, 0, 0, 0] == t + 1)
    assert np.all(batch.obs[:, 0, 0, 0] == t)
    assert set(t[batch.terminated == 1]) == {9}


def test_wrap_around_counts():
    buffer = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=7)
    fill(buffer, [(20, "truncated")])
    # 21 frames through 7 slots: frames 14..20 left, 6 transitions (the last frame starts none).
    assert len(buffer) == 6
    t = buffer.sample(300).action[:, 0].astype(int)
    assert set(t) == {14, 15, 16, 17, 18, 19}


def test_add_before_start_episode_is_an_error():
    buffer = ReplayBuffer((3,), np.float32, 1, capacity=10)
    with pytest.raises(RuntimeError, match="start_episode"):
        buffer.add(np.zeros(1), 0.0, np.zeros(3), False, False)
    buffer.start_episode(np.zeros(3))
    buffer.add(np.zeros(1), 0.0, np.zeros(3), True, False)
    with pytest.raises(RuntimeError, match="start_episode"):
        buffer.add(np.zeros(1), 0.0, np.zeros(3), False, False)


def test_vectors_are_float32():
    buffer = ReplayBuffer((480,), np.float64, 2, capacity=10)
    assert buffer.obs.dtype == np.float32
    assert ReplayBuffer.bytes_per_slot((480,), np.float32, 2) == 480 * 4 + 8 + 9


def test_refuses_a_size_that_will_not_fit():
    with pytest.raises(MemoryError, match="replay.capacity"):
        ReplayBuffer((120, 160, 3), np.uint8, 2, capacity=10**9)


def test_paper_sizes_fit():
    small = ReplayBuffer.bytes_needed((120, 160, 3), np.uint8, 2, 10_000)
    large = ReplayBuffer.bytes_needed((120, 160, 3), np.uint8, 2, 100_000)
    assert small < 0.6e9
    assert large < 6.5e9


def test_state_dict_round_trip():
    buffer = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=9, seed=3)
    fill(buffer, [(6, "truncated"), (2, "terminated")])
    state = buffer.state_dict()
    assert all(isinstance(state[k], torch.Tensor) for k in ("obs", "action", "valid"))
    other = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=9, seed=99)
    other.load_state_dict(state)
    assert len(other) == len(buffer)
    a, b = buffer.sample(32), other.sample(32)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=10).load_state_dict(state)
