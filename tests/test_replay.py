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


# -- n-step returns ----------------------------------------------------------------------
def n_step_targets(episodes: list[tuple[int, str]], n: int, gamma: float) -> dict[int, tuple]:
    """By hand: for each transition t, (return, t of the bootstrap frame, terminated, gamma^k)."""
    out, t = {}, 0
    for length, end in episodes:
        first = t
        for k in range(length):
            s = first + k
            ret, disc, last = 0.0, 1.0, s
            for j in range(n):
                if s + j >= first + length:
                    break
                ret += disc * (s + j)  # reward of transition s + j is s + j
                disc *= gamma
                last = s + j
                if end == "terminated" and s + j == first + length - 1:
                    break
            term = end == "terminated" and last == first + length - 1
            out[s] = (ret, last + 1, term, disc)
        t = first + length + 1
    return out


@pytest.mark.parametrize("n", [2, 3, 5])
def test_n_step_returns_stop_at_episode_ends(n):
    episodes = [(4, "terminated"), (2, "truncated"), (6, "terminated"), (3, "truncated")]
    gamma = 0.9
    buffer = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=100, n_step=n, discount=gamma)
    fill(buffer, episodes)
    want = n_step_targets(episodes, n, gamma)
    batch = buffer.sample(2000)
    for t, ret, nxt, term, disc in zip(batch.action[:, 0].astype(int), batch.reward,
                                       batch.next_obs[:, 0, 0, 0], batch.terminated, batch.discount,
                                       strict=True):
        w = want[t]
        assert ret == pytest.approx(w[0], rel=1e-6), t
        assert nxt == w[1] and bool(term) == w[2], t
        assert disc == pytest.approx(w[3], rel=1e-6), t
    assert set(batch.action[:, 0].astype(int)) == set(want)


def test_n_step_stops_at_the_newest_frame_of_an_open_episode():
    buffer = ReplayBuffer((4, 5, 3), np.uint8, 2, capacity=100, n_step=3, discount=0.5)
    buffer.start_episode(frame(0))
    buffer.add(np.zeros(2, np.float32), 1.0, frame(1), terminated=False, truncated=False)
    buffer.add(np.ones(2, np.float32), 2.0, frame(2), terminated=False, truncated=False)
    batch = buffer.sample(200)
    first = batch.action[:, 0] == 0
    assert np.allclose(batch.reward[first], 1.0 + 0.5 * 2.0)  # two transitions exist, not three
    assert np.all(batch.next_obs[first][:, 0, 0, 0] == 2) and np.allclose(batch.discount[first], 0.25)
    assert np.allclose(batch.reward[~first], 2.0) and np.allclose(batch.discount[~first], 0.5)


def test_one_step_batches_carry_no_discount_and_agents_use_the_given_one():
    from driving.agents.td3 import TD3Agent

    buffer = ReplayBuffer((3,), np.float32, 2, capacity=50)
    fill_vectors = [(np.zeros(3, np.float32), 1.0)] * 5
    buffer.start_episode(np.zeros(3, np.float32))
    for obs, r in fill_vectors:
        buffer.add(np.zeros(2, np.float32), r, obs, terminated=False, truncated=False)
    assert buffer.sample(4).discount is None
    torch.manual_seed(0)
    agent = TD3Agent(obs_shape=(3,), obs_kind="vector", action_low=[-1, -1], action_high=[1, 1])
    reward, next_obs = torch.ones(4, 1), torch.zeros(4, 3)
    terminated = torch.zeros(4, 1)
    q_default = agent.target_q(reward, next_obs, terminated)
    q_zero = agent.target_q(reward, next_obs, terminated, torch.zeros(4, 1))
    assert torch.allclose(q_zero, reward)  # gamma^k = 0: nothing bootstrapped
    assert not torch.allclose(q_default, q_zero)
