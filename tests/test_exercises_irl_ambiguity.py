"""The exercises of book/irl_ambiguity.ipynb, re-checked on other worlds, seeds and horizons."""

import numpy as np
import pytest

from companion.core.planning import value_iteration
from companion.methods.rewards import (
    RewardSpec,
    add_constant,
    is_policy_optimal,
    potential_shaping,
    reward_spec,
    scale_reward,
)
from companion.studies.irl_ambiguity import constant_window, exit_constant, fixed_length_q, loiter_constant
from companion.worlds.gridworld import GridWorld, source_gridworld


def _expert(world):
    return value_iteration(world, terminal_value="reward").policy


@pytest.mark.parametrize("step, gamma", [(-1.0, 0.95), (-0.5, 0.9), (-0.2, 0.9)])
def test_window_ends_have_the_closed_forms(step, gamma):
    # ex-irl_ambiguity-2 and -3: loitering sets the upper end, the five-move cells next to the
    # trap the lower one; the width does not depend on the step cost.
    world = GridWorld(step_reward=step, gamma=gamma)
    window = constant_window(world, _expert(world), tol=1e-8)
    assert window.upper == pytest.approx(loiter_constant(10.0, step, gamma), abs=1e-6)
    assert window.lower == pytest.approx(exit_constant(10.0, -10.0, step, gamma, 5), abs=1e-6)
    width_at_01 = loiter_constant(10.0, -0.1, gamma) - exit_constant(10.0, -10.0, -0.1, gamma, 5)
    assert window.upper - window.lower == pytest.approx(width_at_01, abs=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rewards_explaining_the_expert_form_a_cone(seed):
    # ex-irl_ambiguity-4 on other random potentials and coefficients.
    world = source_gridworld()
    expert = _expert(world)
    rng = np.random.default_rng(seed)
    members = [reward_spec(world), scale_reward(world, 3.0),
               potential_shaping(world, rng.normal(scale=5.0, size=world.n_states)),
               add_constant(world, 2.0, absorbing=True)]
    assert all(is_policy_optimal(world, expert, reward=m).optimal for m in members)
    for _ in range(5):
        coef = rng.exponential(size=len(members))
        combo = RewardSpec(sum(a * m.reward for a, m in zip(coef, members)),
                           sum(a * m.terminal_value for a, m in zip(coef, members)))
        assert is_policy_optimal(world, expert, reward=combo).optimal


@pytest.mark.parametrize("horizon", [12, 30])
def test_equal_lengths_make_every_constant_harmless(horizon):
    # ex-irl_ambiguity-5 on other horizons: padded, nothing changes; unpadded, constants far
    # outside the window change the optimal actions.
    world = source_gridworld()
    live = ~world.terminal

    def sets(q):
        return (q.max(axis=2, keepdims=True) - q <= 1e-9)[:, live]

    for pad in (True, False):
        base = sets(fixed_length_q(world, 0.0, horizon, pad=pad))
        for c in (-15.0, -7.0, 2.0, 8.0):
            same = np.array_equal(sets(fixed_length_q(world, c, horizon, pad=pad)), base)
            assert same == pad


def test_fixed_length_shift_depends_on_time_only():
    world = source_gridworld()
    q0, q1 = fixed_length_q(world, 0.0, 15), fixed_length_q(world, 1.5, 15)
    live = ~world.terminal
    diff = (q1 - q0)[:, live]
    t = np.arange(15)
    expected = 1.5 * (1 - world.gamma ** (15 - t)) / (1 - world.gamma)
    assert np.allclose(diff, expected[:, None, None])


def test_argument_checks():
    world = source_gridworld()
    expert = _expert(world)
    with pytest.raises(ValueError, match="high"):
        constant_window(world, expert, high=0.5)          # still inside the window
    with pytest.raises(ValueError, match="low"):
        constant_window(world, expert, low=1.0)
    with pytest.raises(ValueError, match="c = 0"):
        constant_window(world, np.zeros(world.n_states, dtype=int))
    with pytest.raises(ValueError, match="gamma"):
        loiter_constant(10.0, -0.1, 1.0)
    with pytest.raises(ValueError, match="goal_moves"):
        exit_constant(10.0, -10.0, -0.1, 0.95, 1)
    with pytest.raises(TypeError, match="goal_moves"):
        exit_constant(10.0, -10.0, -0.1, 0.95, 2.5)
    with pytest.raises(ValueError, match="horizon"):
        fixed_length_q(world, 1.0, 0)
    with pytest.raises(TypeError, match="pad"):
        fixed_length_q(world, 1.0, 5, pad="yes")
    with pytest.raises(TypeError, match="constant"):
        fixed_length_q(world, "1", 5)
