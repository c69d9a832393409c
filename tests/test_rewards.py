"""Reward terms on hand-worked numbers, and the reward configs through Hydra.

Pure Python: no env, no pybullet. Every expected value below is worked out by
hand in the comment or the literal beside it.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf

from rewards import (
    Outcome,
    Reward,
    RewardTerm,
    StepState,
    TerminalOverride,
    TileVisits,
    WeightedSum,
    epuck_reward,
    goal_reward,
    lane_reward,
    progress_reward,
    range_to_reading,
    tile_penalty_reward,
)
from rewards.epuck import action_magnitude
from rewards.lane import LaneDeviation, LaneSpeed, Proximity

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"
REWARD_CONFIGS = sorted(p.stem for p in (CONF_DIR / "reward").glob("*.yaml"))


def lane_state(**kw) -> StepState:
    kw.setdefault("on_lane", True)
    return StepState(**kw)


def check_breakdown(total: float, terms: dict[str, float]) -> None:
    assert math.isclose(sum(terms.values()), total, abs_tol=1e-9)


# --------------------------------------------------------------------------- base


class Constant:
    def __init__(self, value: float) -> None:
        self.value = value
        self.calls = 0

    def reset(self) -> None:
        self.calls = 0

    def __call__(self, state: StepState) -> float:
        self.calls += 1
        return self.value


def test_weighted_sum_weights_each_term_and_calls_zero_weighted_ones():
    a, b = Constant(2.0), Constant(-3.0)
    reward = WeightedSum({"a": a, "b": b}, {"a": 0.5, "b": 0.0})
    total, terms = reward.compute(StepState())
    assert terms == {"a": 1.0, "b": 0.0}
    assert total == 1.0
    assert reward(StepState()) == 1.0
    assert b.calls == 2  # a zero weight never skips a stateful term
    reward.reset()
    assert a.calls == b.calls == 0
    assert isinstance(a, RewardTerm) and isinstance(reward, Reward)


def test_weighted_sum_rejects_mismatched_weights():
    with pytest.raises(ValueError, match="same keys"):
        WeightedSum({"a": Constant(1.0)}, {"b": 1.0})


def test_outcome_rejects_non_boolean_flag():
    with pytest.raises(ValueError, match="boolean StepState field"):
        Outcome("x", "lane_dist", -1.0)


def test_terminal_override_first_outcome_wins_and_dense_still_advances():
    dense_term = Constant(5.0)
    reward = TerminalOverride(
        WeightedSum({"dense": dense_term}, {"dense": 1.0}),
        [Outcome("goal", "reached_goal", 100.0), Outcome("crash", "collided", -100.0)],
    )
    assert reward.compute(StepState()) == (5.0, {"dense": 5.0, "goal": 0.0, "crash": 0.0})
    total, terms = reward.compute(StepState(reached_goal=True, collided=True))
    assert total == 100.0
    assert terms == {"dense": 0.0, "goal": 100.0, "crash": 0.0}
    assert dense_term.calls == 2


# --------------------------------------------------------------------------- lane


def test_lane_reward_hand_worked():
    # 1 * 0.5 - 10 * |-0.03| + 40 * (-0.1) = 0.5 - 0.3 - 4.0 = -3.8
    reward = lane_reward()
    total, terms = reward.compute(
        lane_state(lane_speed=0.5, lane_dist=-0.03, proximity_penalty=-0.1)
    )
    assert total == pytest.approx(-3.8)
    assert terms == pytest.approx(
        {"lane_speed": 0.5, "lane_dist": -0.3, "proximity": -4.0, "collision": 0.0, "off_road": 0.0}
    )
    check_breakdown(total, terms)


def test_lane_sign_conventions():
    # Positive beta and gamma are penalties; driving against the lane costs.
    assert LaneDeviation()(lane_state(lane_dist=0.05)) == -0.05
    assert LaneDeviation()(lane_state(lane_dist=-0.05)) == -0.05
    assert LaneSpeed()(lane_state(lane_speed=-0.2)) == -0.2
    assert Proximity()(lane_state(proximity_penalty=-0.25)) == -0.25
    reward = lane_reward(alpha=2.0, beta=5.0, gamma=10.0)
    # 2 * (-0.2) - 5 * 0.1 + 10 * 0 = -0.9
    assert reward(lane_state(lane_speed=-0.2, lane_dist=0.1)) == pytest.approx(-0.9)


def test_lane_matches_gym_duckietown_formula_with_measured_speed():
    # gym-duckietown: +1.0 * speed * dot_dir + -10 * |dist| + 40 * col_penalty,
    # the paper's (alpha, beta, gamma) = (1, -10, 40) as coefficients; ours has
    # beta = 10 and the measured v.d in place of speed * dot_dir.
    reward = lane_reward()
    for v_d, dist, col in [(0.3, 0.02, 0.0), (0.1, -0.08, -0.05), (-0.2, 0.15, -0.3)]:
        expected = +1.0 * v_d + -10 * abs(dist) + 40 * col
        got = reward(lane_state(lane_speed=v_d, lane_dist=dist, proximity_penalty=col))
        assert got == pytest.approx(expected)


def test_lane_off_lane_keeps_only_proximity():
    # gym-duckietown's NotInLane branch: 40 * col_penalty.
    state = StepState(on_lane=False, lane_speed=0.4, lane_dist=0.3, proximity_penalty=-0.1)
    assert lane_reward()(state) == pytest.approx(-4.0)


def test_lane_terminal_values_replace_dense_and_do_not_stack():
    reward = lane_reward(off_road_value=-500.0, collision_value=-700.0)
    dense = lane_state(lane_speed=0.5, lane_dist=0.01, proximity_penalty=-0.1)
    total, terms = reward.compute(StepState(**{**dense.as_dict(), "off_road": True}))
    assert total == -500.0
    assert terms == {
        "lane_speed": 0.0,
        "lane_dist": 0.0,
        "proximity": 0.0,
        "collision": 0.0,
        "off_road": -500.0,
    }
    total, terms = reward.compute(StepState(collided=True))
    assert (total, terms["collision"], terms["off_road"]) == (-700.0, -700.0, 0.0)
    # Both at once: the collision value alone.
    total, terms = reward.compute(StepState(collided=True, off_road=True))
    assert total == -700.0
    check_breakdown(total, terms)


def test_lane_default_terminal_is_gym_duckietown_minus_1000():
    assert lane_reward()(StepState(off_road=True)) == -1000.0
    assert lane_reward()(StepState(collided=True)) == -1000.0


# --------------------------------------------------------------------------- tile penalty


def tile_step(tile, new_tile: bool = False, **kw) -> StepState:
    return StepState(tile=tile, new_tile=new_tile, **kw)


# Start on (0, 0) for three steps, one step into (1, 0) and one more there,
# back to (0, 0) for two steps.
TILE_WALK = [
    tile_step((0, 0)),
    tile_step((0, 0)),
    tile_step((0, 0)),
    tile_step((1, 0), new_tile=True),
    tile_step((1, 0)),
    tile_step((0, 0), new_tile=True),
    tile_step((0, 0)),
]


def test_tile_every_step_penalty_grows_with_time_on_tile():
    term = TileVisits(R=500.0, mode="every_step")
    # Start tile: visited at reset, so no R; N = steps already spent there.
    # (0,0): 0, -1, -2;  (1,0) new: +500, then -1;  (0,0) again: 3 and 4 steps before.
    assert [term(s) for s in TILE_WALK] == [0.0, -1.0, -2.0, 500.0, -1.0, -3.0, -4.0]
    assert term.tile_steps == {(0, 0): 5, (1, 0): 2}
    assert term.tile_entries == {(0, 0): 2, (1, 0): 1}


def test_tile_on_entry_penalty_counts_entries():
    term = TileVisits(R=500.0, mode="on_entry")
    # Only entries pay: (1,0) first entry +500; (0,0) re-entry with one earlier
    # entry (the start) -1; then (1,0) re-entry -1 and (0,0) again -2.
    walk = [*TILE_WALK, tile_step((1, 0), new_tile=True), tile_step((0, 0), new_tile=True)]
    assert [term(s) for s in walk] == [0.0, 0.0, 0.0, 500.0, 0.0, -1.0, 0.0, -1.0, -2.0]


def test_tile_bookkeeping_resets_between_episodes():
    term = TileVisits(R=500.0)
    for s in TILE_WALK:
        term(s)
    term.reset()
    assert term.tile_entries == {} and term.tile_steps == {}
    # Episode 2 starts on (1, 0): no R even though it was new to this episode;
    # (0, 0) was visited last episode but is new again now.
    assert term(tile_step((1, 0))) == 0.0
    assert term(tile_step((0, 0), new_tile=True)) == 500.0
    assert term(tile_step((0, 0))) == -1.0


def test_tile_first_step_crossing_pays_r():
    # The first step already entered another tile: a genuine entry.
    term = TileVisits(R=500.0)
    assert term(tile_step((2, 3), new_tile=True, prev_tile=(3, 3))) == 500.0
    assert term(tile_step((2, 3))) == -1.0
    # and the tile it left is the start tile: coming back to it is a revisit, never R
    assert term(tile_step((3, 3), new_tile=True)) == -0.0
    assert term.tile_entries == {(3, 3): 2, (2, 3): 1}


def test_tile_off_map_pays_nothing_and_return_is_an_entry():
    term = TileVisits(R=500.0, mode="on_entry")
    assert term(tile_step((0, 0))) == 0.0
    assert term(tile_step(None)) == 0.0
    assert term(tile_step((0, 0), new_tile=True)) == -1.0


def test_tile_mode_is_checked():
    with pytest.raises(ValueError, match="every_step"):
        TileVisits(mode="per_tile")


def test_tile_penalty_reward_is_lane_plus_delta_t():
    reward = tile_penalty_reward()  # the paper's 1, 0.2, (-)10, 40, 500
    reward.reset()
    start = tile_step((0, 0), on_lane=True, lane_speed=0.3, lane_dist=0.02)
    # 1 * 0.3 - 10 * 0.02 + 0.2 * 0 = 0.1
    total, terms = reward.compute(start)
    assert total == pytest.approx(0.1)
    assert terms["tile"] == 0.0
    # Second step on the start tile: 0.1 + 0.2 * (-1) = -0.1
    assert reward(start) == pytest.approx(-0.1)
    # New tile: 0.1 + 0.2 * 500 = 100.1
    total, terms = reward.compute(
        tile_step((1, 0), new_tile=True, on_lane=True, lane_speed=0.3, lane_dist=0.02)
    )
    assert total == pytest.approx(100.1)
    assert terms["tile"] == pytest.approx(100.0)
    check_breakdown(total, terms)
    # Off the road on a fresh tile: the terminal value alone, and the tile is
    # still booked (state advances exactly once per step).
    total, terms = reward.compute(tile_step((2, 0), new_tile=True, off_road=True))
    assert total == -1000.0 and terms["tile"] == 0.0
    assert reward.dense.terms["tile"].tile_entries[(2, 0)] == 1


# --------------------------------------------------------------------------- progress


def test_progress_reward_hand_worked():
    reward = progress_reward(progress_weight=30.0)
    # 1 * 0.3 - 10 * 0 + 30 * 0.01 = 0.6
    total, terms = reward.compute(lane_state(lane_speed=0.3, progress=0.01))
    assert total == pytest.approx(0.6)
    assert terms["progress"] == pytest.approx(0.3)
    # Spinning in place: no progress, no speed along the lane.
    assert reward(lane_state(omega=3.0)) == 0.0
    # Backwards along the lane costs.
    assert reward(lane_state(progress=-0.02)) == pytest.approx(-0.6)


def test_progress_in_the_start_direction_pays_nothing_for_circles():
    """progress_direction=start reads StepState.directed_progress, which the lane env computes
    only when the reward needs it: on a circle the heading-following progress adds up to metres
    of lane, the directed one to almost nothing; driving straight both agree."""
    import gymnasium as gym
    import numpy as np

    import driving.envs  # noqa: F401

    with pytest.raises(ValueError, match="reward.progress_direction: 'back'"):
        progress_reward(progress_direction="back")
    assert progress_reward().needs == frozenset()
    directed = dict(alpha=0.0, beta=0.0, gamma=0.0, progress_weight=1.0, terminal="add",
                    off_road_value=0.0, collision_value=0.0)
    assert progress_reward(**directed, progress_direction="start").needs == {"directed_progress"}
    earned = {}
    for direction in ("heading", "start"):
        env = gym.make("duckdrive/LaneFollowing-v0", map="large_loop", max_episode_steps=300,
                       reward=progress_reward(**directed, progress_direction=direction))
        g = env.unwrapped.geometry
        (px, py), (tx, ty) = g.points[(4, 1)][0, 16], g.tangents[(4, 1)][0, 16]  # a straight tile
        for name, action in (("circle", [0.25, 0.5]), ("straight", [0.5, 0.5])):
            env.reset(seed=0, options={"pose": (float(px), float(py), math.atan2(ty, tx))})
            total = 0.0
            for _ in range(300 if name == "circle" else 60):
                _, r, term, trunc, info = env.step(np.array(action, np.float32))
                total += r
                assert not term
            earned[direction, name] = total
            if direction == "heading":  # the default reward asks for no directed lookup
                assert env.unwrapped._last.directed_progress == 0.0
        env.close()
    assert earned["heading", "circle"] > 2.0  # about 1.5 circles of 0.15 m radius
    assert abs(earned["start", "circle"]) < 0.2 * earned["heading", "circle"]
    assert earned["start", "straight"] == pytest.approx(earned["heading", "straight"], rel=1e-6)
    assert earned["start", "straight"] > 0.5


# --------------------------------------------------------------------------- goal (seed 000)


def test_goal_video_variant():
    reward = goal_reward()
    # v - |omega| = 0.3 - 0.5 = -0.2
    total, terms = reward.compute(StepState(v=0.3, omega=-0.5, ranges=(0.2,)))
    assert total == pytest.approx(-0.2)
    assert terms == pytest.approx(
        {"linear": 0.3, "angular": -0.5, "obstacle": 0.0, "goal": 0.0, "collision": 0.0}
    )


def test_goal_terminals_goal_first():
    reward = goal_reward()
    assert reward(StepState(v=0.3, reached_goal=True)) == 100.0
    assert reward(StepState(v=0.3, collided=True)) == -100.0
    assert reward(StepState(reached_goal=True, collided=True)) == 100.0


def test_goal_published_variant_uses_commanded_velocities_and_r3():
    reward = goal_reward(
        linear_weight=0.5, angular_weight=0.5, obstacle_weight=0.5, velocity_source="action"
    )
    state = StepState(v=0.1, omega=0.0, action=(0.6, -0.4), ranges=(2.0, 0.7, 1.5))
    # v = (0.6 + 1) / 2 = 0.8 (seed 000's mapping); 0.8/2 - 0.4/2 - (1 - 0.7)/2 = 0.05
    total, terms = reward.compute(state)
    assert total == pytest.approx(0.05)
    assert terms["obstacle"] == pytest.approx(-0.15)
    # Nothing within 1 m: r3 = 0.  No sensors at all: r3 = 0.
    assert reward(StepState(action=(0.6, -0.4), ranges=(1.2, 3.0))) == pytest.approx(0.2)
    assert reward(StepState(action=(0.6, -0.4))) == pytest.approx(0.2)
    # Full reverse command a0 = -1 is standing still: v = 0.
    assert reward(StepState(action=(-1.0, 0.0))) == pytest.approx(0.0)


def test_goal_action_source_needs_two_actions():
    with pytest.raises(ValueError, match="velocity_source"):
        goal_reward(velocity_source="wheels")
    with pytest.raises(ValueError, match="2-d"):
        goal_reward(velocity_source="action")(StepState(action=()))


# --------------------------------------------------------------------------- e-puck (seed 001)


def test_range_to_reading_conversion():
    assert range_to_reading(0.0, 1.0) == 4095.0
    assert range_to_reading(1.0, 1.0) == 0.0
    assert range_to_reading(0.5, 2.0) == pytest.approx(4095 * 0.75)  # 3071.25
    assert range_to_reading(5.0, 2.0) == 0.0  # beyond range: nothing seen
    assert range_to_reading(-0.1, 2.0) == 4095.0
    assert range_to_reading(0.5, 1.0, exponent=2.0) == pytest.approx(4095 * 0.25)
    assert range_to_reading(0.5, 1.0, max_reading=1000.0) == pytest.approx(500.0)
    # The documented thresholds: 500 at 0.878 and 100 at 0.976 of max_range.
    assert range_to_reading(0.877, 1.0) > 500 > range_to_reading(0.879, 1.0)
    assert range_to_reading(0.975, 1.0) > 100 > range_to_reading(0.977, 1.0)
    with pytest.raises(ValueError):
        range_to_reading(0.5, 0.0)


def test_action_magnitude_norms():
    assert action_magnitude((1.0, -0.8)) == pytest.approx(1.8)
    assert action_magnitude((1.0, -0.8), "l2") == pytest.approx(math.sqrt(1.64))
    assert action_magnitude((1.0, -0.8), "max") == 1.0
    assert action_magnitude(()) == 0.0
    with pytest.raises(ValueError):
        action_magnitude((1.0,), "l3")


def run(reward, states):
    return [reward.compute(s)[1] for s in states]


def test_epuck_target_timeout_and_time():
    reward = epuck_reward()
    # Within 0.1 of the target at step 600: +10 - 600/6000 = 9.9
    total, terms = reward.compute(StepState(step=600, goal_distance=0.05, prev_goal_distance=0.2))
    assert total == pytest.approx(9.9)
    assert terms["target"] == 10.0 and terms["time"] == pytest.approx(-0.1)
    check_breakdown(total, terms)
    # The 6000th step (where a 6000-step TimeLimit truncates): -10 - 6000/6000
    total, terms = reward.compute(StepState(step=6000, goal_distance=3.0, prev_goal_distance=3.0))
    assert terms["timeout"] == -10.0
    assert total == pytest.approx(-10.0 - 1.0)
    # One step earlier the row is silent.
    assert reward.compute(StepState(step=5999, goal_distance=3.0))[1]["timeout"] == 0.0


def test_epuck_spin_window():
    reward = epuck_reward(time_penalty=0.0)
    spin = StepState(action=(1.0, -0.8), goal_distance=1.0, prev_goal_distance=1.0)  # L1 1.8
    calm = StepState(action=(0.5, 0.2), goal_distance=1.0, prev_goal_distance=1.0)  # L1 0.7
    values = [t["spin"] for t in run(reward, [spin] * 12 + [calm] + [spin] * 11)]
    # Steps 1..10 in a row: nothing; 11th and 12th: -1; calm resets; 11 more: -1 on the last.
    assert values == [0.0] * 10 + [-1.0, -1.0] + [0.0] + [0.0] * 10 + [-1.0]


def test_epuck_receding_window():
    reward = epuck_reward(time_penalty=0.0)
    growing = [
        StepState(goal_distance=1.0 + 0.1 * (k + 1), prev_goal_distance=1.0 + 0.1 * k)
        for k in range(11)
    ]
    still = StepState(goal_distance=2.1, prev_goal_distance=2.1)  # not growing: resets the count
    values = [t["receding"] for t in run(reward, [*growing, still, *growing])]
    assert values == [0.0] * 10 + [-1.0] + [0.0] + [0.0] * 10 + [-1.0]


def test_epuck_sensor_ladder():
    # max_range 1: range 0.95 reads 204.75 (> 100 only); 0.5 reads 2047.5 (> 500).
    far = StepState(ranges=(3.0, 0.95), max_range=1.0)
    near = StepState(ranges=(0.5, 3.0), max_range=1.0)
    reward = epuck_reward(time_penalty=0.0)
    terms = run(reward, [far] * 11)
    assert [t["sensor_far"] for t in terms] == [0.0] * 10 + [-0.5]
    assert all(t["sensor_near"] == 0.0 for t in terms)

    reward.reset()
    terms = run(reward, [near] * 11)
    # Both streaks reach 11; the near row outranks the far one.
    assert (terms[-1]["sensor_near"], terms[-1]["sensor_far"]) == (-1.0, 0.0)
    assert all(t["sensor_near"] == 0.0 for t in terms[:-1])

    reward.reset()
    # 5 far then 6 near steps: > 100 held for 11 steps, > 500 only for 6.
    terms = run(reward, [far] * 5 + [near] * 6)
    assert (terms[-1]["sensor_near"], terms[-1]["sensor_far"]) == (0.0, -0.5)


def test_epuck_sensor_exponent_moves_thresholds():
    # exponent 4: range 0.5 reads 4095 / 16 = 255.9: "far", not "near".
    reward = epuck_reward(time_penalty=0.0, reading_exponent=4.0, window=0)
    terms = reward.compute(StepState(ranges=(0.5,), max_range=1.0))[1]
    assert (terms["sensor_near"], terms["sensor_far"]) == (0.0, -0.5)


def test_epuck_reset_clears_windows():
    reward = epuck_reward(time_penalty=0.0)
    spin = StepState(action=(1.0, 1.0))
    run(reward, [spin] * 10)
    reward.reset()
    assert reward.compute(spin)[1]["spin"] == 0.0  # count restarted at 1


def test_epuck_optional_collision_row():
    crash = StepState(collided=True, goal_distance=3.0, prev_goal_distance=3.0)
    assert epuck_reward(time_penalty=0.0)(crash) == 0.0
    assert epuck_reward(time_penalty=0.0, collision_penalty=5.0)(crash) == -5.0


# --------------------------------------------------------------------------- configs


@pytest.mark.parametrize("name", REWARD_CONFIGS)
def test_reward_config_instantiates(name):
    reward = instantiate(OmegaConf.load(CONF_DIR / "reward" / f"{name}.yaml"))
    assert isinstance(reward, Reward)
    reward.reset()
    state = StepState(
        step=1, on_lane=True, lane_speed=0.2, tile=(0, 0), action=(0.5, 0.1), ranges=(0.5,)
    )
    first = reward.compute(state)
    second = reward.compute(StepState(step=2, collided=True, action=(0.5, 0.1)))
    assert set(first[1]) == set(second[1])  # same keys on every step
    for total, terms in (first, second):
        check_breakdown(total, terms)


def test_reward_configs_cover_the_issue():
    assert {"lane", "tile_penalty", "goal", "epuck", "progress"} <= set(REWARD_CONFIGS)


@pytest.fixture
def primary_conf(tmp_path: Path) -> Path:
    """A primary config whose defaults pick the reward group, like train.yaml."""
    shutil.copytree(CONF_DIR / "reward", tmp_path / "reward")
    (tmp_path / "config.yaml").write_text("defaults:\n  - reward: lane\n  - _self_\n")
    return tmp_path


def test_hydra_overrides_select_and_tune_the_reward(primary_conf: Path):
    with initialize_config_dir(config_dir=str(primary_conf), version_base="1.3"):
        cfg = compose("config", overrides=["reward=tile_penalty", "reward.delta=0.5"])
        assert cfg.reward.delta == 0.5 and cfg.reward.R == 500.0
        reward = instantiate(cfg.reward)
        reward.reset()
        # A first step into a fresh tile: 0.5 * 500 = 250.
        assert reward(StepState(tile=(0, 0), new_tile=True)) == pytest.approx(250.0)

        cfg = compose("config", overrides=["reward.beta=5"])
        assert cfg.reward._target_ == "rewards.lane.lane_reward"
        assert instantiate(cfg.reward)(lane_state(lane_dist=0.1)) == pytest.approx(-0.5)

        cfg = compose("config", overrides=["reward=tile_penalty", "reward.mode=on_entry"])
        assert instantiate(cfg.reward).dense.terms["tile"].mode == "on_entry"


def test_hydra_compose_against_repo_conf():
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose(config_name=None, overrides=["+reward=tile_penalty", "reward.delta=0.5"])
        assert cfg.reward.delta == 0.5
        assert isinstance(instantiate(cfg.reward), Reward)
