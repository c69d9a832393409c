import logging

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


def stacked_episodes(episodes: list[int], k: int, c: int = 3):
    """What StackFrames gives for episodes of these lengths: frame t's pixels say t (t counts
    every frame, finals included); stack[t] is frame t's observation (HxWx(c*k), oldest first,
    the episode's first frame repeated before it starts). Yields ("start", obs) and
    ("step", t, next_obs, terminated, last): even-length episodes terminate, odd ones truncate."""
    t, truth = 0, {}
    steps = []
    for length in episodes:
        frames = [frame(t, (4, 5, c))] * k
        truth[t] = np.concatenate(frames, axis=-1)
        steps.append(("start", truth[t]))
        for i in range(length):
            frames = [*frames[1:], frame(t + 1, (4, 5, c))]
            truth[t + 1] = np.concatenate(frames, axis=-1)
            last = i == length - 1
            steps.append(("step", t, truth[t + 1], last and length % 2 == 0, last))
            t += 1
        t += 1
    return steps, truth


def fill_stacked(buffer: ReplayBuffer, steps) -> None:
    for step in steps:
        if step[0] == "start":
            buffer.start_episode(step[1])
        else:
            _, t, next_obs, terminated, last = step
            buffer.add(np.full(2, t, np.float32), float(t), next_obs, terminated=terminated,
                       truncated=last and not terminated)


@pytest.mark.parametrize("n_step", [1, 3])
@pytest.mark.parametrize("capacity", [200, 23])
def test_frame_stacks_are_stored_once_and_rebuilt_exactly(n_step, capacity):
    k, gamma = 3, 0.5
    episodes = [1, 2, 5, 4, 7, 3, 6, 2, 9]
    steps, truth = stacked_episodes(episodes, k)
    lean = ReplayBuffer((4, 5, 3 * k), np.uint8, 2, capacity=capacity, n_step=n_step,
                        discount=gamma, frame_stack=k)
    fill_stacked(lean, steps)
    assert lean.obs.shape == (capacity, 4, 5, 3)  # one frame per slot, not k
    assert len(lean) == int(lean.valid.sum())
    batch = lean.sample(2000)
    assert batch.obs.shape == (2000, 4, 5, 3 * k)
    t = batch.action[:, 0].astype(int)
    for i in range(len(t)):
        np.testing.assert_array_equal(batch.obs[i], truth[t[i]])
        ahead = 1 if batch.discount is None else round(np.log(batch.discount[i]) / np.log(gamma))
        np.testing.assert_array_equal(batch.next_obs[i], truth[t[i] + ahead])
    if capacity == 200:  # nothing overwritten: every transition is there
        assert len(lean) == sum(episodes) and set(t) == {s[1] for s in steps if s[0] == "step"}
    else:  # the oldest stacks whose frames were overwritten are never drawn
        oldest = max(truth) + 1 - capacity  # the first frame still stored
        stored = {s[1] for s in steps if s[0] == "step"}
        assert all(tt >= oldest for tt in t) and set(t) < stored


def test_a_stacked_buffer_saves_and_loads_its_positions():
    k = 2
    steps, truth = stacked_episodes([3, 4, 5], k)
    buffer = ReplayBuffer((4, 5, 6), np.uint8, 2, capacity=9, seed=1, frame_stack=k)
    fill_stacked(buffer, steps)
    other = ReplayBuffer((4, 5, 6), np.uint8, 2, capacity=9, seed=5, frame_stack=k)
    other.load_state_dict(buffer.state_dict())
    a, b = buffer.sample(50), other.sample(50)
    np.testing.assert_array_equal(a.obs, b.obs)
    np.testing.assert_array_equal(a.next_obs, b.next_obs)
    with pytest.raises(ValueError, match="frame stacks of 2, this one 1"):
        ReplayBuffer((4, 5, 6), np.uint8, 2, capacity=9).load_state_dict(buffer.state_dict())


def test_frame_stack_memory_and_shapes():
    assert ReplayBuffer.bytes_per_slot((120, 160, 9), np.uint8, 2, frame_stack=3) == \
        ReplayBuffer.bytes_per_slot((120, 160, 3), np.uint8, 2) + 4
    with pytest.raises(ValueError, match=r"HxWx\(c\*3\)"):
        ReplayBuffer((120, 160, 4), np.uint8, 2, capacity=4, frame_stack=3)


def test_the_replay_log_names_what_a_slot_holds(caplog):
    """A stack's slot holds one frame: the log says (120, 160, 3), not the observation's 9."""
    with caplog.at_level(logging.INFO, logger="driving.training.replay"):
        ReplayBuffer((12, 16, 9), np.uint8, 2, capacity=4, frame_stack=3)
        ReplayBuffer((3,), np.float32, 2, capacity=4)
    stacked, plain = (r.getMessage() for r in caplog.records)
    assert stacked.startswith("replay: 4 slots of (12, 16, 3) uint8 (stacks of 3 rebuilt when sampled)")
    assert plain.startswith("replay: 4 slots of (3,) float32 need")


def test_a_fresh_buffer_round_trips_its_state():
    fresh = ReplayBuffer((3,), np.float32, 2, 10)
    other = ReplayBuffer((3,), np.float32, 2, 10)
    other.load_state_dict(fresh.state_dict())  # head -1, nothing filled: not "does not fit"
    assert len(other) == 0
