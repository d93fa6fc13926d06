"""Tests for companion.core.evaluation: exact finite-horizon evaluation and action accuracy."""

import numpy as np
import pytest

from companion.core.demos import collect_demonstrations, rollout
from companion.core.evaluation import PolicyEvaluation, action_accuracy, evaluate_policy
from companion.core.mdp import TabularMDP
from companion.core.planning import value_iteration
from companion.worlds.gridworld import GridWorld

LEFT, RIGHT = 0, 1


def chain():
    """States 0 - 1 - 2 in a row; action 0 moves left (bumping at 0), action 1 right.

    State 2 is the terminal goal. Entering-state rewards: [-1, -1, 5]; gamma = 0.9.
    """
    return TabularMDP([[0, 1], [0, 2], [1, 2]], rewards=[-1.0, -1.0, 5.0], gamma=0.9,
                      terminal=[2], goals=[2])


def test_chain_always_right_by_hand():
    ev = evaluate_policy(chain(), [RIGHT, RIGHT, RIGHT])
    assert isinstance(ev, PolicyEvaluation)
    np.testing.assert_array_equal(ev.starts, [0, 1])          # non-terminal states
    # from 0: enter 1 (-1), then the goal (+5):  -1 + 0.9 * 5 = 3.5;  from 1: 5
    np.testing.assert_allclose(ev.returns, [3.5, 5.0])
    np.testing.assert_allclose(ev.success, [1.0, 1.0])
    assert ev.mean_return == pytest.approx(4.25)
    assert ev.success_rate == 1.0


def test_chain_step_cap_by_hand():
    ev = evaluate_policy(chain(), [RIGHT, RIGHT, RIGHT], max_steps=1)
    # one step: from 0 only reach state 1 (-1, no success); from 1 the goal
    np.testing.assert_allclose(ev.returns, [-1.0, 5.0])
    np.testing.assert_allclose(ev.success, [0.0, 1.0])
    ev0 = evaluate_policy(chain(), [RIGHT, RIGHT, RIGHT], max_steps=0)
    np.testing.assert_allclose(ev0.returns, [0.0, 0.0])
    np.testing.assert_allclose(ev0.success, [0.0, 0.0])


def test_chain_stochastic_policy_by_hand():
    # right with probability 0.5 everywhere, two steps.
    # From 1: step 1 goal (+5) w.p. 0.5 else state 0 (-1); step 2 from 0 always -1.
    #   return = 0.5*5 + 0.5*(-1) + 0.9 * 0.5 * (-1) = 1.55; success = 0.5
    # From 0: step 1 always -1 (to 0 or 1); step 2 from 1: 0.5*5 + 0.5*(-1) = 2, from 0: -1.
    #   return = -1 + 0.9 * (0.5*2 + 0.5*(-1)) = -0.55; success = 0.25
    pi = np.full((3, 2), 0.5)
    ev = evaluate_policy(chain(), pi, max_steps=2)
    np.testing.assert_allclose(ev.returns, [-0.55, 1.55])
    np.testing.assert_allclose(ev.success, [0.25, 0.5])


def test_an_action_per_state_is_evaluated_exactly_under_the_robustness_check(monkeypatch):
    # An action per state is a 0/1 policy: the robustness check (which moves every float
    # array that enters the package in its last bits) has nothing to move, so a sure success
    # stays exactly 1 and a return moves only with the rewards. (It used to pass the policy on
    # as an (S, A) float matrix, which the check moved: success 1 - 1e-13, and every
    # "success == 1" decided by rounding.)
    world = GridWorld()
    policy = value_iteration(world).policy
    plain = evaluate_policy(world, policy)
    monkeypatch.setenv("COMPANION_PERTURB", "1e-12")
    moved = evaluate_policy(world, policy)
    assert plain.success_rate == 1.0 and moved.success_rate == 1.0
    np.testing.assert_array_equal(moved.success, plain.success)
    np.testing.assert_allclose(moved.returns, plain.returns, rtol=1e-10)


def test_looping_policy_never_succeeds():
    max_steps = 50
    ev = evaluate_policy(chain(), [LEFT, LEFT, LEFT], max_steps=max_steps)
    # every step costs -1 forever: the return is a geometric sum over the cap
    geometric = -sum(0.9 ** t for t in range(max_steps))
    np.testing.assert_allclose(ev.returns, [geometric, geometric])
    assert geometric == pytest.approx(-(1 - 0.9 ** 50) / (1 - 0.9))
    np.testing.assert_array_equal(ev.success, [0.0, 0.0])
    assert ev.success_rate == 0.0


def test_looping_policy_on_gridworld():
    world = GridWorld()
    ev = evaluate_policy(world, np.zeros(25, dtype=int), starts=[0], max_steps=50)
    assert ev.success[0] == 0.0
    assert ev.returns[0] == pytest.approx(-0.1 * (1 - 0.95 ** 50) / (1 - 0.95))


def test_trap_is_not_success():
    world = GridWorld()
    down = np.full(25, 1)
    ev = evaluate_policy(world, down, starts=[2, 0])
    # from 2 the agent walks into the trap (-0.1 then -10); from 0 it bumps at the bottom
    assert ev.success[0] == 0.0
    assert ev.returns[0] == pytest.approx(-0.1 + 0.95 * -10)
    assert ev.success[1] == 0.0


def test_starts_in_terminal_states():
    ev = evaluate_policy(chain(), [RIGHT, RIGHT, RIGHT], starts=[2])
    np.testing.assert_array_equal(ev.success, [1.0])
    np.testing.assert_array_equal(ev.returns, [0.0])


def test_default_starts_exclude_walls():
    world = GridWorld.from_map(["S#.", "...", "X#G"])
    policy = value_iteration(world).policy
    ev = evaluate_policy(world, policy)
    np.testing.assert_array_equal(ev.starts, [0, 2, 3, 4, 5])
    np.testing.assert_array_equal(ev.success, np.ones(5))


def test_deterministic_evaluation_equals_single_rollouts():
    world = GridWorld.from_map(["S...",
                                ".#X.",
                                "....",
                                "X..G"])
    policy = value_iteration(world).policy
    ev = evaluate_policy(world, policy, max_steps=30)
    for s, ret, succ in zip(ev.starts, ev.returns, ev.success):
        traj = rollout(world, policy, start=s, max_steps=30)
        assert ret == pytest.approx(traj.discounted_return(world.gamma), abs=1e-12)
        assert succ == float(world.goals[traj.final_state])


def _monte_carlo(mdp, policy, start, n, seed, max_steps=50, epsilon=0.0):
    demos = collect_demonstrations(mdp, policy, n, rng=seed, start=start, epsilon=epsilon,
                                   max_steps=max_steps)
    returns = np.array([t.discounted_return(mdp.gamma) for t in demos.trajectories])
    success = np.array([mdp.goals[t.final_state] for t in demos.trajectories], dtype=float)
    return returns, success


def _assert_within_three_se(sample, exact):
    se = sample.std(ddof=1) / np.sqrt(sample.size)
    assert abs(sample.mean() - exact) < 3 * se, (sample.mean(), exact, se)


def _assert_rate_within_three_se(hits, p_exact):
    se = np.sqrt(p_exact * (1 - p_exact) / hits.size)
    assert abs(hits.mean() - p_exact) < 3 * se + 1 / hits.size, (hits.mean(), p_exact, se)


def test_slippery_world_matches_monte_carlo():
    # The no-slip expert walks next to the trap (right from (1, 2), down past (2, 1)), so in a
    # slippery world it falls in with a visible probability.
    expert = value_iteration(GridWorld()).policy
    world = GridWorld(slip=0.3)
    starts = [0, 6, 7]
    ev = evaluate_policy(world, expert, starts=starts)
    assert np.all(ev.success < 0.95) and np.all(ev.success > 0.5)
    for i, start in enumerate(starts):
        returns, success = _monte_carlo(world, expert, start, 2000, seed=11 + i)
        _assert_within_three_se(returns, ev.returns[i])
        _assert_rate_within_three_se(success, ev.success[i])


def test_epsilon_greedy_rollouts_match_mixture_policy():
    world = GridWorld()
    expert = value_iteration(world).policy
    eps = 0.3
    mixture = (1 - eps) * np.eye(4)[expert] + eps / 4
    ev = evaluate_policy(world, mixture, starts=[0])
    returns, success = _monte_carlo(world, expert, 0, 2000, seed=5, epsilon=eps)
    _assert_within_three_se(returns, ev.returns[0])
    _assert_rate_within_three_se(success, ev.success[0])


@pytest.mark.parametrize("kwargs, exc, argname", [
    (dict(max_steps=-1), ValueError, "max_steps"),
    (dict(max_steps=1.5), TypeError, "max_steps"),
    (dict(starts=[3]), ValueError, "starts"),
    (dict(starts=[]), ValueError, "starts"),
    (dict(starts=[[0, 1]]), ValueError, "starts"),
    (dict(policy=[1, 1]), ValueError, "policy"),
    (dict(policy=[[0.5, 0.6], [1, 0], [1, 0]]), ValueError, "policy"),
])
def test_evaluate_policy_errors(kwargs, exc, argname):
    kwargs = {"policy": [1, 1, 1], **kwargs}
    policy = kwargs.pop("policy")
    with pytest.raises(exc, match=argname):
        evaluate_policy(chain(), policy, **kwargs)


def test_evaluate_policy_rejects_non_mdp():
    with pytest.raises(TypeError, match="mdp"):
        evaluate_policy({"n_states": 3}, [0, 0, 0])


# ---------------------------------------------------------------------- action accuracy


@pytest.mark.parametrize("policy, states, actions, expected", [
    ([1, 0, 3], [0, 1, 2, 2], [1, 0, 3, 2], 0.75),
    ([1, 0, 3], [0], [1], 1.0),
    ([1, 0, 3], [0], [2], 0.0),
    ([2, 2, 2, 2], [0, 1, 2, 3, 3], [2, 2, 0, 0, 0], 0.4),
])
def test_action_accuracy_known_values(policy, states, actions, expected):
    assert action_accuracy(policy, states, actions) == pytest.approx(expected)


@pytest.mark.parametrize("policy, states, actions, exc, argname", [
    ([1, 0, 3], [0, 3], [1, 0], ValueError, "states"),          # state out of range
    ([1, 0, 3], [], [], ValueError, "states"),                  # nothing to score
    ([1, 0, 3], [0, 1], [1], ValueError, "actions"),            # length mismatch
    ([[1, 0, 3]], [0], [1], ValueError, "policy"),              # not one action per state
    ([1.5, 0, 3], [0], [1], TypeError, "policy"),
])
def test_action_accuracy_errors(policy, states, actions, exc, argname):
    with pytest.raises(exc, match=argname):
        action_accuracy(policy, states, actions)


@pytest.mark.parametrize("actions, kwargs", [
    ([7, -3], {}),                      # a negative action used to index from the end
    ([0, -1], {}),
    ([7, 0], {"n_actions": 4}),         # beyond the MDP's actions
])
def test_action_accuracy_rejects_out_of_range_actions(actions, kwargs):
    with pytest.raises(ValueError, match="actions"):
        action_accuracy([1, 0, 3], [0, 1], actions, **kwargs)


def test_action_accuracy_of_a_stochastic_policy_is_its_mean_probability_of_the_label():
    pi = np.array([[0.9, 0.1], [0.25, 0.75]])
    assert action_accuracy(pi, [0, 1, 1], [0, 1, 0]) == pytest.approx((0.9 + 0.75 + 0.25) / 3)
    # a one-hot matrix scores as the deterministic policy it encodes
    assert action_accuracy(np.eye(2)[[1, 0]], [0, 1], [1, 1]) == action_accuracy([1, 0], [0, 1], [1, 1])
    with pytest.raises(ValueError, match="policy"):
        action_accuracy([[0.5, 0.6]], [0], [0])


def test_backward_sweeps_match_the_sparse_product_bit_for_bit():
    # evaluate_policy's fused recursion must give exactly what p_pi @ x gives, slip included.
    from companion.core.evaluation import _backward_sweeps
    rng = np.random.default_rng(7)
    for slip in (0.0, 0.2):
        world = GridWorld(slip=slip)
        for pi in (rng.dirichlet(np.ones(4), size=world.n_states),
                   np.eye(4)[rng.integers(0, 4, world.n_states)]):
            p_pi = world.policy_matrix(pi)
            r_pi = rng.normal(size=world.n_states)
            goal = world.goals.astype(float)
            ret, succ = np.zeros(world.n_states), goal.copy()
            for _ in range(30):
                ret = r_pi + 0.9 * (p_pi @ ret)
                succ = goal + (1.0 - goal) * (p_pi @ succ)
            fast_ret, fast_succ = _backward_sweeps(p_pi, r_pi, goal, 0.9, 30)
            assert fast_ret.tobytes() == ret.tobytes()
            assert fast_succ.tobytes() == succ.tobytes()


# ---------------------------------------------------------------------- bad inputs of a new user


def test_an_all_terminal_mdp_says_there_is_no_state_to_start_from():
    world = GridWorld((3, 3), traps=[])
    ended = world.replace(terminal=np.ones(9, dtype=bool))
    with pytest.raises(ValueError, match="mdp must have a non-terminal state to start from when "
                                         "starts is omitted, got an MDP whose 9 states are all "
                                         "terminal"):
        evaluate_policy(ended, np.zeros(9, dtype=int))
    # with starts given there is something to evaluate: a start in a goal has succeeded
    assert evaluate_policy(ended, np.zeros(9, dtype=int), starts=[8]).success.tolist() == [1.0]


def test_a_step_cap_beyond_the_limit_is_refused_at_once():
    from companion.core.evaluation import episode_outcomes
    from companion.core.occupancy import MAX_HORIZON
    world = GridWorld()
    with pytest.raises(ValueError, match=f"max_steps must be <= {MAX_HORIZON:_}.* got "
                                         "1_000_000_000; .*companion.core.planning.policy_evaluation"):
        evaluate_policy(world, np.zeros(25, dtype=int), max_steps=10**9)
    with pytest.raises(ValueError, match="max_steps must be <= "):
        episode_outcomes(world, np.zeros(25, dtype=int), max_steps=10**9)


@pytest.mark.parametrize("slip", [0.0, 0.2])
def test_the_sweeps_stop_at_a_fixed_point_with_the_same_bits(slip):
    # from every start the expert ends its episode and a clone stuck against the top border
    # converges in floating point: after that no sweep changes a bit, and the loop stops
    from companion.core.evaluation import _backward_sweeps
    world = GridWorld(slip=slip)
    for pi, g in ((value_iteration(world).policy, 0.95), (np.zeros(25, dtype=int), 0.95),
                  (np.zeros(25, dtype=int), 1.0)):
        p_pi = world.policy_matrix(pi)
        r_pi = np.where(~world.terminal, world.reward[np.arange(25), pi], 0.0)
        goal = world.goals.astype(float)
        ret, succ = np.zeros(25), goal.copy()
        for _ in range(2000):
            ret = r_pi + g * (p_pi @ ret)
            succ = goal + (1.0 - goal) * (p_pi @ succ)
        fast_ret, fast_succ = _backward_sweeps(p_pi, r_pi, goal, g, 2000)
        assert fast_ret.tobytes() == ret.tobytes()
        assert fast_succ.tobytes() == succ.tobytes()
    # a long cap on an expert that ends every episode costs a few sweeps
    expert = value_iteration(world).policy
    long = evaluate_policy(world, expert, max_steps=10**6)
    short = evaluate_policy(world, expert, max_steps=2000)
    assert long.returns.tobytes() == short.returns.tobytes()
