"""Tests for companion.core.planning: value iteration, greedy policies, exact policy evaluation."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from companion.core.evaluation import evaluate_policy
from companion.core.mdp import TabularMDP
from companion.core.planning import (
    PolicyIterationResult,
    ValueIterationResult,
    greedy_policy,
    plan,
    policy_evaluation,
    policy_iteration,
    q_values,
    terminal_values,
    value_iteration,
)
from companion.worlds.gridworld import GridWorld, source_gridworld

# The source chapter's expert, printed 1-based (1 up, 2 down, 3 left, 4 right).
SOURCE_POLICY_1BASED = np.array([[2, 2, 2, 2, 2],
                                 [2, 2, 4, 2, 2],
                                 [2, 2, 2, 2, 2],
                                 [2, 2, 2, 2, 2],
                                 [4, 4, 4, 4, 2]])

# From the start the expert goes down 4 times and right 4 times: 7 step rewards, then the goal.
START_RETURN = sum(0.95 ** t * -0.1 for t in range(7)) + 0.95 ** 7 * 10


# ---------------------------------------------------------------------- the source world


@pytest.mark.parametrize("terminal_value", ["reward", 0, 0.0])
def test_source_expert_policy(terminal_value):
    world = GridWorld()
    res = value_iteration(world, terminal_value=terminal_value, tol=1e-8)
    assert isinstance(res, ValueIterationResult)
    assert res.converged
    np.testing.assert_array_equal(world.as_grid(res.policy) + 1, SOURCE_POLICY_1BASED)
    assert res.policy.shape == (25,)


def test_source_gridworld_function_gives_same_expert():
    res = value_iteration(source_gridworld(), terminal_value="reward")
    np.testing.assert_array_equal(res.policy.reshape(5, 5) + 1, SOURCE_POLICY_1BASED)


def test_source_start_values_by_hand():
    world = GridWorld()
    v0 = value_iteration(world, terminal_value=0, tol=1e-12).values
    assert v0[0] == pytest.approx(START_RETURN, abs=1e-9)
    assert v0[24] == 0.0 and v0[12] == 0.0
    # the source convention adds the goal's own reward, discounted once more
    vr = value_iteration(world, terminal_value="reward", tol=1e-12).values
    assert vr[0] == pytest.approx(START_RETURN + 0.95 ** 8 * 10, abs=1e-9)
    assert vr[24] == 10.0 and vr[12] == -10.0
    # one step from the goal: enter it (+10) and, under the source convention, stand in it
    assert vr[19] == pytest.approx(10 + 0.95 * 10, abs=1e-9)


def test_source_expert_evaluation():
    world = GridWorld()
    expert = value_iteration(world, terminal_value="reward", tol=1e-8).policy
    ev = evaluate_policy(world, expert)
    assert ev.starts.size == 23
    np.testing.assert_array_equal(ev.starts, np.setdiff1d(np.arange(25), [12, 24]))
    assert ev.success_rate == 1.0
    np.testing.assert_array_equal(ev.success, np.ones(23))
    assert ev.mean_return == pytest.approx(8.245594203, abs=1e-8)
    assert ev.returns[0] == pytest.approx(START_RETURN, abs=1e-12)


def test_value_iteration_hits_max_iter():
    with pytest.warns(ConvergenceWarning, match="value_iteration stopped at max_iter=1"):
        res = value_iteration(GridWorld(), max_iter=1)
    assert res.n_iter == 1 and not res.converged
    # after one sweep from zero, every non-terminal value is the best immediate reward
    assert res.values[19] == 10.0 and res.values[0] == -0.1


def test_initial_values_do_not_change_the_fixed_point():
    world = GridWorld(slip=0.1)
    a = value_iteration(world, tol=1e-12)
    b = value_iteration(world, tol=1e-12, initial_values=np.full(25, 50.0))
    np.testing.assert_allclose(a.values, b.values, atol=1e-9)
    np.testing.assert_array_equal(a.policy, b.policy)


# ---------------------------------------------------------------------- several worlds

WORLDS = {
    "source": lambda: GridWorld(),
    "slip": lambda: GridWorld(slip=0.2),
    "walls": lambda: GridWorld.from_map(["S..#.",
                                         ".#...",
                                         ".#X#.",
                                         "...#.",
                                         "#...G"]),
    "walls+slip": lambda: GridWorld.from_map(["S..#.",
                                              ".#...",
                                              ".#X#.",
                                              "...#.",
                                              "#...G"], slip=0.3, gamma=0.9),
    "two goals": lambda: GridWorld((4, 6), goals=[(0, 5), (3, 0)], traps=[(1, 2), (2, 3)],
                                   slip=0.1),
}


@pytest.mark.parametrize("name", sorted(WORLDS))
@pytest.mark.parametrize("terminal_value", [0.0, "reward"])
def test_policy_evaluation_of_vi_policy_equals_vi_values(name, terminal_value):
    world = WORLDS[name]()
    res = value_iteration(world, terminal_value=terminal_value, tol=1e-10)
    assert res.converged
    v = policy_evaluation(world, res.policy, terminal_value=terminal_value)
    assert v.shape == (world.n_states,)
    np.testing.assert_allclose(v, res.values, atol=1e-6)


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_bellman_residual_is_tiny(name):
    world = WORLDS[name]()
    res = value_iteration(world, tol=1e-10)
    q = q_values(world, res.values)
    np.testing.assert_allclose(q, res.q, atol=1e-12)
    residual = np.abs(q.max(axis=1) - res.values)[~world.terminal]
    assert residual.max() < 1e-9
    # the greedy policy attains the maximum of q
    np.testing.assert_allclose(q[np.arange(world.n_states), res.policy], q.max(axis=1))


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_optimal_values_dominate_other_policies(name):
    world = WORLDS[name]()
    v_star = value_iteration(world, tol=1e-10).values
    rng = np.random.default_rng(3)
    for _ in range(5):
        policy = rng.integers(0, 4, world.n_states)
        v = policy_evaluation(world, policy)
        assert np.all(v <= v_star + 1e-8)


def test_long_horizon_evaluate_policy_matches_policy_evaluation():
    world = GridWorld(slip=0.2)
    policy = value_iteration(world).policy
    v = policy_evaluation(world, policy)
    ev = evaluate_policy(world, policy, max_steps=800)
    np.testing.assert_allclose(ev.returns, v[ev.starts], atol=1e-9)


# ---------------------------------------------------------------------- brute force


def random_mdp(seed):
    """A small random MDP with K successors per pair (duplicates allowed)."""
    rng = np.random.default_rng(seed)
    S = int(rng.integers(2, 8))
    A = int(rng.integers(2, 4))
    K = int(rng.integers(2, 4))
    next_states = rng.integers(0, S, size=(S, A, K))
    probs = rng.dirichlet(np.ones(K), size=(S, A))
    if rng.random() < 0.5:
        rewards = rng.normal(size=S)
    else:
        rewards = rng.normal(size=(S, A))
    terminal = np.flatnonzero(rng.random(S) < 0.3)
    gamma = float(rng.uniform(0.3, 0.95))
    return TabularMDP(next_states, rewards, gamma, probs=probs, terminal=terminal)


def dense_reward(mdp, P):
    if mdp.state_reward is not None:
        return P @ mdp.state_reward                 # reward on entering the successor
    return mdp.reward


def dense_value_iteration(mdp, fixed, tol=1e-13):
    P = mdp.to_dense()
    R = dense_reward(mdp, P)
    v = np.zeros(mdp.n_states)
    for _ in range(100_000):
        q = R + mdp.gamma * np.einsum("sat,t->sa", P, v)
        v_new = np.where(mdp.terminal, fixed, q.max(axis=1))
        if np.max(np.abs(v_new - v)) < tol:
            return v_new
        v = v_new
    raise AssertionError("dense value iteration did not converge")


def dense_policy_evaluation(mdp, pi, fixed):
    P = mdp.to_dense()
    R = dense_reward(mdp, P)
    P_pi = np.einsum("sa,sat->st", pi, P)
    P_pi[mdp.terminal] = 0.0
    r_pi = np.where(mdp.terminal, fixed, np.sum(pi * R, axis=1))
    return np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * P_pi, r_pi)


SEEDS = range(25)


@pytest.mark.parametrize("seed", SEEDS)
def test_value_iteration_matches_dense_brute_force(seed):
    mdp = random_mdp(seed)
    fixed = np.where(mdp.terminal, 1.5, 0.0)
    res = value_iteration(mdp, tol=1e-13, terminal_value=1.5)
    assert res.converged
    np.testing.assert_allclose(res.values, dense_value_iteration(mdp, fixed), atol=1e-8)


@pytest.mark.parametrize("seed", SEEDS)
def test_policy_evaluation_matches_dense_solve(seed):
    mdp = random_mdp(seed)
    rng = np.random.default_rng(1000 + seed)
    fixed = rng.normal(size=mdp.n_states)
    # deterministic policy
    acts = rng.integers(0, mdp.n_actions, mdp.n_states)
    pi_det = np.eye(mdp.n_actions)[acts]
    np.testing.assert_allclose(policy_evaluation(mdp, acts, terminal_value=fixed),
                               dense_policy_evaluation(mdp, pi_det, np.where(mdp.terminal, fixed, 0)),
                               atol=1e-8)
    # stochastic policy
    pi = rng.dirichlet(np.ones(mdp.n_actions), size=mdp.n_states)
    np.testing.assert_allclose(policy_evaluation(mdp, pi, terminal_value=fixed),
                               dense_policy_evaluation(mdp, pi, np.where(mdp.terminal, fixed, 0)),
                               atol=1e-8)


@pytest.mark.parametrize("seed", SEEDS)
def test_dense_transition_array_matches_successor_tables(seed):
    mdp = random_mdp(seed)
    P = mdp.to_dense()
    np.testing.assert_allclose(P.sum(axis=-1), 1.0, atol=1e-12)
    for s in range(mdp.n_states):
        for a in range(mdp.n_actions):
            np.testing.assert_allclose(P[s, a], mdp.successor_distribution(s, a))
    np.testing.assert_allclose(dense_reward(mdp, P), mdp.reward, atol=1e-12)


def test_policy_evaluation_of_a_two_state_chain_by_hand():
    # state 0 loops on itself with reward -1 (action 0) or moves to terminal 1 with reward 0
    mdp = TabularMDP([[0, 1], [1, 1]], rewards=np.array([[-1.0, 0.0], [0.0, 0.0]]), gamma=0.5,
                     terminal=[1])
    # looping forever: -1 / (1 - 0.5) = -2
    np.testing.assert_allclose(policy_evaluation(mdp, [0, 0]), [-2.0, 0.0])
    np.testing.assert_allclose(policy_evaluation(mdp, [1, 0]), [0.0, 0.0])
    # half-half: V = 0.5 * (-1 + 0.5 V) + 0.5 * 0  =>  V = -0.5 / 0.75
    np.testing.assert_allclose(policy_evaluation(mdp, [[0.5, 0.5], [1.0, 0.0]]),
                               [-0.5 / 0.75, 0.0])
    np.testing.assert_allclose(policy_evaluation(mdp, [0, 0], terminal_value=4.0), [-2.0, 4.0])


def test_single_state_mdp():
    mdp = TabularMDP([[0]], [1.0], 0.5)
    np.testing.assert_allclose(policy_evaluation(mdp, [0]), [2.0])
    np.testing.assert_allclose(value_iteration(mdp, tol=1e-12).values, [2.0], atol=1e-11)


# ---------------------------------------------------------------------- small functions


def test_greedy_policy_ties_go_to_lowest_index():
    np.testing.assert_array_equal(greedy_policy([[1.0, 1.0, 0.0], [0.0, 2.0, 2.0]]), [0, 1])
    with pytest.raises(ValueError, match="q"):
        greedy_policy([1.0, 2.0])


def test_terminal_values():
    world = GridWorld()
    tv = terminal_values(world, "reward")
    expected = np.zeros(25)
    expected[24], expected[12] = 10.0, -10.0
    np.testing.assert_array_equal(tv, expected)
    expected = np.zeros(25)
    expected[[12, 24]] = 3.0
    np.testing.assert_array_equal(terminal_values(world, 3.0), expected)
    np.testing.assert_array_equal(terminal_values(world, np.arange(25.0)),
                                  np.where(world.terminal, np.arange(25.0), 0.0))


def test_q_values_replaces_terminal_entries():
    world = GridWorld()
    v = np.full(25, 100.0)
    q = q_values(world, v, terminal_value=0.0)
    assert q[19, 1] == 10.0                         # into the goal: terminal value 0, not 100
    assert q[0, 1] == pytest.approx(-0.1 + 0.95 * 100)


@pytest.mark.parametrize("call, exc, argname", [
    (lambda w: terminal_values(w, "goal"), ValueError, "terminal_value"),
    (lambda w: terminal_values(w, np.zeros(3)), ValueError, "terminal_value"),
    (lambda w: terminal_values(w, np.inf), ValueError, "terminal_value"),
    (lambda w: value_iteration(w, tol=0.0), ValueError, "tol"),
    (lambda w: value_iteration(w, max_iter=0), ValueError, "max_iter"),
    (lambda w: value_iteration(w, max_iter=2.5), TypeError, "max_iter"),
    (lambda w: value_iteration(w, initial_values=np.zeros(3)), ValueError, "initial_values"),
    (lambda w: value_iteration("world"), TypeError, "mdp"),
    (lambda w: policy_evaluation(w, np.zeros(3, int)), ValueError, "policy"),
    (lambda w: policy_evaluation(object(), [0]), TypeError, "mdp"),
    (lambda w: q_values(w, np.zeros(3)), ValueError, "values"),
])
def test_planning_errors(call, exc, argname):
    with pytest.raises(exc, match=argname):
        call(GridWorld())


def test_reward_terminal_value_needs_state_rewards():
    mdp = TabularMDP([[0, 1], [1, 1]], rewards=np.zeros((2, 2)), gamma=0.5, terminal=[1])
    with pytest.raises(ValueError, match="terminal_value"):
        value_iteration(mdp, terminal_value="reward")


def test_value_iteration_warns_when_gamma_is_too_close_to_one():
    # No terminal state: the values grow like sum_t gamma^t and a sweep changes them by ~1.
    loop = TabularMDP([[1, 0], [0, 1]], rewards=[1.0, 0.0], gamma=0.999999)
    with pytest.warns(ConvergenceWarning, match=r"gamma=0\.999999"):
        res = value_iteration(loop, max_iter=200)
    assert not res.converged and res.n_iter == 200
    with warnings.catch_warnings():
        warnings.simplefilter("error")                     # a converged solve is silent
        assert value_iteration(GridWorld()).converged


# ---------------------------------------------------------------------- plan


def test_plan_on_a_state_reward_is_value_iteration_on_the_replaced_mdp():
    world = GridWorld()
    learned = np.linspace(-1.0, 1.0, 25)
    res = plan(world, learned, tol=1e-10)
    ref = value_iteration(world.with_rewards(learned), tol=1e-10, terminal_value=0.0)
    np.testing.assert_array_equal(res.values, ref.values)
    np.testing.assert_array_equal(res.policy, ref.policy)
    np.testing.assert_array_equal(world.state_reward, GridWorld().state_reward)   # untouched


def test_plan_on_a_state_action_reward_with_terminal_values_and_gamma():
    world = GridWorld()
    r = np.random.default_rng(0).normal(size=(25, 4))
    v_term = np.where(world.terminal, r.mean(axis=1) / (1 - 0.9), 0.0)
    res = plan(world, r, terminal_value=v_term, gamma=0.9)
    ref = value_iteration(TabularMDP(world.next_states, r, 0.9, terminal=world.terminal),
                          terminal_value=v_term)
    np.testing.assert_array_equal(res.q, ref.q)
    np.testing.assert_array_equal(res.policy, ref.policy)
    assert res.values[24] == v_term[24]


def test_plan_terminal_value_reward_uses_the_new_reward():
    world = GridWorld()
    res = plan(world, 2 * world.state_reward, terminal_value="reward")
    assert res.values[24] == 20.0 and res.values[12] == -20.0


@pytest.mark.parametrize("kwargs, exc, argname", [
    (dict(reward=np.zeros(24)), ValueError, "rewards"),
    (dict(reward=np.zeros((25, 3))), ValueError, "rewards"),
    (dict(reward=np.full(25, np.nan)), ValueError, "rewards"),
    (dict(reward=np.zeros(25), gamma=1.0), ValueError, "gamma"),
    (dict(reward=np.zeros(25), tol=-1.0), ValueError, "tol"),
    (dict(reward=np.zeros(25), terminal_value="goal"), ValueError, "terminal_value"),
])
def test_plan_errors(kwargs, exc, argname):
    with pytest.raises(exc, match=argname):
        plan(GridWorld(), **kwargs)
    with pytest.raises(TypeError, match="mdp"):
        plan("world", np.zeros(25))


# ---------------------------------------------------------------------- policy iteration


@pytest.mark.parametrize("kwargs, terminal_value", [
    (dict(), 0.0), (dict(), "reward"), (dict(slip=0.2), 0.0), (dict(slip=0.1, gamma=0.99), "reward"),
])
def test_policy_iteration_agrees_with_value_iteration_on_the_gridworld(kwargs, terminal_value):
    world = GridWorld(**kwargs)
    pi = policy_iteration(world, terminal_value=terminal_value)
    vi = value_iteration(world, terminal_value=terminal_value, tol=1e-12)
    assert isinstance(pi, PolicyIterationResult) and pi.converged and pi.n_iter < 20
    np.testing.assert_allclose(pi.values, vi.values, atol=1e-9)
    np.testing.assert_array_equal(pi.policy, vi.policy)
    np.testing.assert_allclose(pi.values, policy_evaluation(world, pi.policy,
                                                            terminal_value=terminal_value), atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_policy_iteration_matches_dense_value_iteration_on_random_mdps(seed):
    mdp = random_mdp(seed)
    fixed = np.where(mdp.terminal, 1.5, 0.0)
    res = policy_iteration(mdp, terminal_value=1.5)
    assert res.converged
    np.testing.assert_allclose(res.values, dense_value_iteration(mdp, fixed), atol=1e-8)
    # the returned policy is optimal: its exact value is the optimal value
    np.testing.assert_allclose(policy_evaluation(mdp, res.policy, terminal_value=1.5),
                               res.values, atol=1e-8)


def test_policy_iteration_from_a_given_policy_and_at_its_cap():
    world = GridWorld(slip=0.1)
    stay_up = np.zeros(25, dtype=int)
    res = policy_iteration(world, initial_policy=stay_up)
    np.testing.assert_array_equal(res.policy, value_iteration(world, tol=1e-12).policy)
    with pytest.warns(ConvergenceWarning, match="policy_iteration stopped at max_iter=1"):
        capped = policy_iteration(world, initial_policy=stay_up, max_iter=1)
    assert capped.n_iter == 1 and not capped.converged
    np.testing.assert_allclose(capped.values, policy_evaluation(world, stay_up), atol=1e-12)


@pytest.mark.parametrize("kwargs, exc, argname", [
    (dict(max_iter=0), ValueError, "max_iter"),
    (dict(initial_policy=np.zeros(3, int)), ValueError, "initial_policy"),
    (dict(initial_policy=np.full(25, 4)), ValueError, "initial_policy"),
    (dict(initial_policy=np.full(25, 0.5)), TypeError, "initial_policy"),
    (dict(terminal_value="goal"), ValueError, "terminal_value"),
])
def test_policy_iteration_errors(kwargs, exc, argname):
    with pytest.raises(exc, match=argname):
        policy_iteration(GridWorld(), **kwargs)
    with pytest.raises(TypeError, match="mdp"):
        policy_iteration(None)


# ---------------------------------------------------------------------- the fast sweep


def reference_value_iteration(mdp, fixed, tol=1e-8, max_iter=10_000):
    """The textbook sweep on the (S, A, K) table: ``q.max(axis=1)`` and an ``np.sum`` over K."""
    v = np.zeros(mdp.n_states)
    for n_iter in range(1, max_iter + 1):  # noqa: B007  (n_iter is returned after the loop)
        q = mdp.reward + mdp.gamma * np.sum(mdp.probs * v[mdp.next_states], axis=-1)
        v_new = np.where(mdp.terminal, fixed, q.max(axis=1))
        delta = np.max(np.abs(v_new - v))
        v = v_new
        if delta < tol:
            break
    return v, n_iter


def sized_mdp(seed, n_states, n_actions, n_succ, deterministic=False):
    rng = np.random.default_rng(seed)
    nxt = rng.integers(0, n_states, size=(n_states, n_actions, n_succ))
    probs = (np.ones((n_states, n_actions, 1)) if deterministic
             else rng.dirichlet(np.ones(n_succ), size=(n_states, n_actions)))
    return TabularMDP(nxt, rng.normal(size=n_states), float(rng.uniform(0.5, 0.97)), probs=probs,
                      terminal=np.flatnonzero(rng.random(n_states) < 0.05))


@pytest.mark.parametrize("seed, shape, det", [
    (0, (200, 4, 1), True), (1, (300, 4, 3), False), (2, (150, 2, 5), False),
    (3, (100, 9, 2), False), (4, (120, 3, 7), False), (5, (80, 4, 1), False),
])
def test_sweep_is_bitwise_the_textbook_formula(seed, shape, det):
    mdp = sized_mdp(seed, *shape, deterministic=det)
    fixed = terminal_values(mdp, 0.7)
    v_ref, n_ref = reference_value_iteration(mdp, fixed)
    res = value_iteration(mdp, terminal_value=0.7)
    assert res.n_iter == n_ref
    np.testing.assert_array_equal(res.values, v_ref)       # same operations, same bits
    np.testing.assert_array_equal(mdp.expect(v_ref),
                                  np.sum(mdp.probs * v_ref[mdp.next_states], axis=-1))


@pytest.mark.parametrize("seed", range(3))
def test_sweep_with_many_successors_agrees_to_1e_12(seed):
    # From 8 successors on, numpy's sum is pairwise and the sweep adds in order: other bits.
    mdp = sized_mdp(seed, 150, 3, 9)
    fixed = terminal_values(mdp, 0.0)
    v_ref, n_ref = reference_value_iteration(mdp, fixed, tol=1e-10)
    res = value_iteration(mdp, tol=1e-10)
    assert abs(res.n_iter - n_ref) <= 1
    np.testing.assert_allclose(res.values, v_ref, rtol=0, atol=1e-12)


def test_sweep_on_the_books_gridworld_is_bitwise_the_textbook_formula():
    for world, tv in [(GridWorld(), "reward"), (GridWorld(slip=0.2), 0.0),
                      (GridWorld((30, 30), goals=[(29, 29)], traps=[(10, 10)]), 0.0)]:
        v_ref, n_ref = reference_value_iteration(world, terminal_values(world, tv))
        res = value_iteration(world, terminal_value=tv)
        assert res.n_iter == n_ref
        np.testing.assert_array_equal(res.values, v_ref)


def test_greedy_policy_counts_values_a_rounding_apart_as_tied():
    # exact ties come out of a computation a few ulps apart, either way round
    q = np.array([[5.0, 5.0 + 4e-15, 1.0], [2.0 - 1e-15, 2.0, 0.0], [1.0, 1.0 + 1e-6, 0.0]])
    assert greedy_policy(q).tolist() == [0, 0, 1]
    assert greedy_policy(q, tie_tol=0.0).tolist() == [1, 1, 1]     # a plain argmax
    with pytest.raises(ValueError, match="tie_tol"):
        greedy_policy(q, tie_tol=-1.0)


@pytest.mark.parametrize("seed", range(4))
def test_the_experts_policy_does_not_move_when_the_rewards_move_in_their_last_bits(seed):
    # The gridworld's expert has tied actions on its diagonal; a 1e-12 relative change of
    # the rewards (what another CPU's summation order does) must not change the plan.
    rng = np.random.default_rng(seed)
    world = GridWorld()
    base = value_iteration(world, terminal_value="reward").policy
    r = world.state_reward * (1.0 + 1e-12 * rng.uniform(-1, 1, world.n_states))
    moved = value_iteration(world.with_rewards(r), terminal_value="reward").policy
    np.testing.assert_array_equal(moved, base)
    q = value_iteration(world, terminal_value="reward").q
    np.testing.assert_array_equal(greedy_policy(q * (1.0 + 1e-12 * rng.uniform(-1, 1, q.shape))),
                                  greedy_policy(q))


# ---------------------------------------------------------------------- mutation-testing kills
# (issue 21: each test below kills a mutant that the unit tests above let survive; see
# notes/mutants.md)


def test_q_values_uses_the_terminal_value_it_is_given():
    world = GridWorld()
    q = q_values(world, np.zeros(25), terminal_value=3.0)
    assert q[19, 1] == 10.0 + 0.95 * 3.0                     # into the goal, worth 3 there
    q = q_values(world, np.zeros(25), terminal_value="reward")
    assert q[19, 1] == 10.0 + 0.95 * 10.0
    with pytest.raises(ValueError, match=r"^values must have shape \(25,\)"):
        q_values(world, np.zeros(3))


def test_plan_passes_max_iter_and_initial_values_on():
    world = GridWorld()
    learned = np.linspace(-1.0, 1.0, 25)
    with pytest.warns(ConvergenceWarning, match="value_iteration stopped at max_iter=2 "):
        capped = plan(world, learned, max_iter=2)
    assert capped.n_iter == 2 and not capped.converged
    full = plan(world, learned)
    # started at its own fixed point, the first sweep already moves less than tol
    again = plan(world, learned, initial_values=full.values)
    assert again.n_iter == 1 and full.n_iter > 1
    np.testing.assert_array_equal(again.policy, full.policy)


def one_step_mdp(r0, r1, gamma=0.9):
    """State 0 with two actions, both into the terminal state 1; r(0, a) = (r0, r1)."""
    rewards = np.array([[r0, r1], [0.0, 0.0]])
    return TabularMDP([[1, 1], [1, 1]], rewards, gamma, terminal=[1])


def test_policy_iteration_starts_from_the_greedy_policy_of_its_terminal_value():
    # entering the terminal state costs 1 but is worth 100 there: with the terminal value the
    # immediate greedy policy already goes (one evaluation); without it, it would stay
    stay_or_go = TabularMDP([[0, 1], [1, 1]], rewards=[0.0, -1.0], gamma=0.9, terminal=[1])
    res = policy_iteration(stay_or_go, terminal_value=100.0)
    assert res.policy[0] == 1 and res.n_iter == 1 and res.converged


def test_policy_iteration_changes_an_action_only_beyond_the_relative_slack(monkeypatch):
    from companion.core import checks
    monkeypatch.delenv(checks.PERTURB_ENV, raising=False)      # exact rewards below
    # values of size 1000: a gain of 1e-8 is within TIE_TOL * 1000 = 1e-6, so no change
    res = policy_iteration(one_step_mdp(1000.0 + 1e-8, 1000.0), initial_policy=[1, 0])
    assert res.converged and res.n_iter == 1 and res.policy[0] == 0      # tie: first action
    # values below 1: the slack is TIE_TOL itself; a gain of 1.5e-9 is a change
    res = policy_iteration(one_step_mdp(1.5e-9, 0.0), initial_policy=[1, 0])
    assert res.converged and res.n_iter == 2
    # a gain of exactly the slack is not a change (the comparison is strict)
    res = policy_iteration(one_step_mdp(1e-9, 0.0), initial_policy=[1, 0])
    assert res.converged and res.n_iter == 1


def test_policy_iteration_results_at_its_cap():
    world = GridWorld(slip=0.1)
    stay_up = np.zeros(25, dtype=int)
    with pytest.warns(ConvergenceWarning, match=r"^policy_iteration stopped at max_iter=1 without "
                                                r"converging: the policy still changed$"):
        capped = policy_iteration(world, initial_policy=stay_up, max_iter=1)
    assert capped.converged is False
    np.testing.assert_array_equal(capped.q, q_values(world, capped.values))
    np.testing.assert_array_equal(capped.policy, greedy_policy(capped.q))


def test_policy_iteration_names_its_arguments_in_errors():
    with pytest.raises(ValueError, match=r"^max_iter must be >= 1, got 0$"):
        policy_iteration(GridWorld(), max_iter=0)
    with pytest.raises(ValueError, match=r"^initial_policy must be 1-dimensional"):
        policy_iteration(GridWorld(), initial_policy=np.zeros((25, 1), int))
    with pytest.raises(ValueError, match=r"^initial_policy must hold indices in \[0, 4\)"):
        policy_iteration(GridWorld(), initial_policy=np.full(25, 4))


def test_greedy_policy_counts_ties_relative_to_the_largest_value():
    # values near 1000: 1e-7 apart is within TIE_TOL * 1000 = 1e-6, a tie (first action)
    assert greedy_policy([[1000.0 - 1e-7, 1000.0]]).tolist() == [0]
    # values below 1: the slack is TIE_TOL itself, so 1.5e-9 apart is not a tie
    assert greedy_policy([[1.0 - 1.5e-9, 1.0]]).tolist() == [1]
    assert greedy_policy(np.zeros((0, 3))).shape == (0,)       # no states, no policy
    with pytest.raises(ValueError, match=r"^tie_tol must be >= 0.0, got -1.0$"):
        greedy_policy([[0.0]], tie_tol=-1.0)
    with pytest.raises(ValueError, match=r"^q must be 2-dimensional, got shape \(2,\)$"):
        greedy_policy([0.0, 1.0])


def test_planning_errors_say_which_argument_and_what():
    world = GridWorld()
    with pytest.raises(ValueError, match=r"^terminal_value must be finite, got inf$"):
        terminal_values(world, np.inf)
    with pytest.raises(ValueError, match=r"^terminal_value must have shape \(25,\), got \(3,\)$"):
        terminal_values(world, np.zeros(3))
    plain = TabularMDP([[0, 1], [1, 1]], rewards=np.zeros((2, 2)), gamma=0.5, terminal=[1])
    with pytest.raises(ValueError, match=r"^terminal_value='reward' needs an MDP built from state "
                                         r"rewards of shape \(S,\)$"):
        terminal_values(plain, "reward")
    with pytest.raises(ValueError, match=r"^tol must be > 0.0, got 0.0$"):
        value_iteration(world, tol=0.0)
    with pytest.raises(ValueError, match=r"^max_iter must be >= 1, got 0$"):
        value_iteration(world, max_iter=0)
    with pytest.raises(ValueError, match=r"^initial_values must have shape \(25,\), got \(3,\)$"):
        value_iteration(world, initial_values=np.zeros(3))


def test_value_iteration_at_its_cap_reports_false():
    with pytest.warns(ConvergenceWarning):
        res = value_iteration(GridWorld(), max_iter=1)
    assert res.converged is False and res.n_iter == 1


def test_terminal_values_default_to_zero():
    world = GridWorld()
    np.testing.assert_array_equal(terminal_values(world), np.zeros(25))
