"""Tests for companion.envs: the Gymnasium-style reset/step wrapper."""

import numpy as np
import pytest

from companion.envs import TabularEnv
from companion.worlds.gridworld import GridWorld
from companion.mdp import TabularMDP
from companion.planning import value_iteration

UP, DOWN, LEFT, RIGHT = range(4)


def test_docstring_example():
    env = TabularEnv(GridWorld(), max_steps=50)
    assert (env.n_observations, env.n_actions) == (25, 4)
    obs, info = env.reset(seed=0)
    assert obs == 0 and info == {}
    obs, reward, terminated, truncated, info = env.step(DOWN)
    assert (obs, reward, terminated, truncated, info) == (5, -0.1, False, False, {})
    assert isinstance(reward, float)


def test_expert_episode_terminates_at_the_goal():
    world = GridWorld()
    expert = value_iteration(world).policy
    env = TabularEnv(world)
    obs, _ = env.reset(seed=0)
    rewards, steps, terminated = [], 0, False
    while not terminated:
        obs, reward, terminated, truncated, _ = env.step(int(expert[obs]))
        rewards.append(reward)
        steps += 1
        assert not truncated
    assert steps == 8 and obs == 24
    assert rewards == pytest.approx([-0.1] * 7 + [10.0])


def test_step_after_termination_raises_until_reset():
    env = TabularEnv(GridWorld.from_map(["SG"]))
    env.reset()
    _, reward, terminated, truncated, _ = env.step(RIGHT)
    assert terminated and not truncated and reward == 10.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(RIGHT)
    obs, _ = env.reset()
    assert obs == 0
    assert env.step(LEFT)[0] == 0                       # bumping: a fresh episode runs


def test_trap_terminates():
    env = TabularEnv(GridWorld.from_map(["SX", ".G"]))
    env.reset()
    obs, reward, terminated, truncated, _ = env.step(RIGHT)
    assert (obs, reward, terminated, truncated) == (1, -10.0, True, False)


def test_step_before_reset_raises():
    env = TabularEnv(GridWorld())
    with pytest.raises(RuntimeError, match="reset"):
        env.step(DOWN)


def test_truncation_at_max_steps():
    env = TabularEnv(GridWorld(), max_steps=3)
    env.reset(seed=1)
    flags = [env.step(UP)[2:4] for _ in range(3)]      # bump against the top border
    assert flags == [(False, False), (False, False), (False, True)]
    env.reset()
    flags = [env.step(UP)[3] for _ in range(3)]
    assert flags == [False, False, True]                # reset restarts the step count


def test_termination_on_last_allowed_step_is_not_truncation():
    world = GridWorld()
    expert = value_iteration(world).policy
    env = TabularEnv(world, max_steps=8)
    obs, _ = env.reset()
    for _ in range(8):
        obs, _, terminated, truncated, _ = env.step(int(expert[obs]))
    assert terminated and not truncated


def test_reproducible_with_seed():
    world = GridWorld(slip=0.4)
    actions = np.random.default_rng(0).integers(0, 4, 40)

    def run(seed):
        env = TabularEnv(world)
        obs, _ = env.reset(seed=seed)
        seen = [obs]
        for a in actions:
            obs, _, terminated, _, _ = env.step(int(a))
            seen.append(obs)
            if terminated:
                obs, _ = env.reset()
                seen.append(obs)
        return seen

    assert run(123) == run(123)
    runs = {tuple(run(seed)) for seed in range(5)}
    assert len(runs) > 1                                # slip makes seeds matter


def test_reset_reseeds():
    env = TabularEnv(GridWorld(slip=0.5))
    env.reset(seed=9)
    first = [env.step(RIGHT)[0] for _ in range(3)]
    env.reset(seed=9)
    assert [env.step(RIGHT)[0] for _ in range(3)] == first


def test_random_start_distribution():
    mdp = TabularMDP([[0], [1], [2]], rewards=[0.0, 1.0, 2.0], gamma=0.9,
                     start=[0.25, 0.75, 0.0])
    env = TabularEnv(mdp)
    env.reset(seed=0)
    starts = [env.reset()[0] for _ in range(2000)]
    assert set(starts) == {0, 1}
    assert abs(np.mean(np.array(starts) == 1) - 0.75) < 0.04


def test_state_action_rewards():
    mdp = TabularMDP([[0, 1], [1, 1]], rewards=np.array([[0.5, 2.0], [0.0, 0.0]]), gamma=0.9,
                     terminal=[1])
    env = TabularEnv(mdp)
    env.reset()
    assert env.step(0)[:3] == (0, 0.5, False)
    assert env.step(1)[:3] == (1, 2.0, True)


@pytest.mark.parametrize("action, exc", [(4, ValueError), (-1, ValueError), (1.0, TypeError)])
def test_bad_action(action, exc):
    env = TabularEnv(GridWorld())
    env.reset()
    with pytest.raises(exc, match="action"):
        env.step(action)


@pytest.mark.parametrize("args, kwargs, exc, argname", [
    (("world",), {}, TypeError, "mdp"),
    ((GridWorld(),), dict(max_steps=0), ValueError, "max_steps"),
    ((GridWorld(),), dict(max_steps=2.0), TypeError, "max_steps"),
])
def test_constructor_errors(args, kwargs, exc, argname):
    with pytest.raises(exc, match=argname):
        TabularEnv(*args, **kwargs)


def test_render():
    env = TabularEnv(GridWorld())
    env.reset()
    assert env.render() == GridWorld().render()
    plain = TabularEnv(TabularMDP([[0]], [0.0], 0.5))
    plain.reset()
    assert plain.render() == "state 0"
