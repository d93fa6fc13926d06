"""Linear rewards, reward transformations and the optimality check: oracles and page claims."""

import itertools

import numpy as np
import pytest

from companion.core.mdp import TabularMDP
from companion.core.planning import policy_evaluation, value_iteration
from companion.methods.rewards import (
    RewardSpec,
    add_constant,
    features_from_function,
    fit_linear_reward,
    is_policy_optimal,
    linear_reward,
    potential_shaping,
    reward_spec,
    scale_reward,
)
from companion.worlds.features import goal_distance, onehot_states, row_col_onehot
from companion.worlds.gridworld import GridWorld, source_gridworld


def random_mdp(seed, n_states=6, n_actions=3, k=2, n_terminal=1, gamma=0.9):
    rng = np.random.default_rng(seed)
    nxt = rng.integers(0, n_states, size=(n_states, n_actions, k))
    probs = rng.dirichlet(np.ones(k), size=(n_states, n_actions))
    term = list(range(n_states - n_terminal, n_states)) if n_terminal else None
    return TabularMDP(nxt, rng.normal(size=n_states), gamma, probs=probs, terminal=term)


def gts(world):
    return np.c_[world.goals, world.traps, ~world.terminal].astype(float)


# Worlds other than the page's: other shapes, trap places, slip, discount.
OTHER_WORLDS = [
    lambda: GridWorld((4, 6), traps=[(1, 3)]),
    lambda: GridWorld((5, 5), slip=0.2),
    lambda: GridWorld((6, 4), traps=[(2, 1), (3, 2)], gamma=0.9),
    lambda: GridWorld.from_map(["S...", ".#X.", "...G"], step_reward=-0.3),
]


# --------------------------------------------------------------------------- linear rewards
def test_linear_reward_known_answer():
    phi = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 3.0]])
    np.testing.assert_allclose(linear_reward(phi, [0.5, -1.0]), [0.5, -1.0, -2.0])


def test_source_reward_is_linear_in_goal_trap_step_features():
    world = source_gridworld()
    w, res = fit_linear_reward(gts(world), world.state_reward)
    np.testing.assert_allclose(w, [10.0, -10.0, -0.1], atol=1e-12)
    assert res < 1e-12
    # one-hot states express any reward; row + column indicators cannot single out two cells
    assert fit_linear_reward(onehot_states(world), world.state_reward)[1] < 1e-12
    assert fit_linear_reward(row_col_onehot(world), world.state_reward)[1] > 1.0


@pytest.mark.parametrize("make", [source_gridworld] + OTHER_WORLDS)
def test_fit_linear_reward_rank_is_that_of_exact_arithmetic(make):
    # Row and column indicators are dependent (both blocks sum to one). A change in the last
    # bits of phi must not turn that null direction into a real one: the residual is the
    # exact-arithmetic projection's, on every perturbation (the page's 6.068 on its grid).
    world = make()
    phi = row_col_onehot(world).astype(float)
    _, exact = fit_linear_reward(phi, world.state_reward)
    rng = np.random.default_rng(0)
    for _ in range(20):
        moved = phi * (1.0 + 1e-12 * rng.uniform(-1.0, 1.0, phi.shape))
        assert abs(fit_linear_reward(moved, world.state_reward)[1] - exact) < 1e-8
    # the cause: with no rank tolerance the noise direction is fitted, and the residual moves
    _, noisy = fit_linear_reward(phi * (1.0 + 1e-12 * rng.uniform(-1.0, 1.0, phi.shape)),
                                 world.state_reward, rank_tol=0.0)
    assert abs(noisy - exact) > 1e-3
    if make is source_gridworld:
        assert round(exact, 3) == 6.068


def test_features_from_function_vectorised_equals_per_state():
    world = source_gridworld()
    rows, cols = np.divmod(np.arange(world.n_states), world.n_cols)

    def per_state(s):
        r, c = divmod(s, world.n_cols)
        return [r == c, abs(r - 2) + abs(c - 2)]

    a = features_from_function(world, per_state)
    b = features_from_function(world.n_states,
                               lambda s: np.c_[rows == cols, np.abs(rows - 2) + np.abs(cols - 2)],
                               vectorized=True)
    np.testing.assert_array_equal(a, b)
    one = features_from_function(4, lambda s: s * 2.0, vectorized=True)
    assert one.shape == (4, 1) and one[:, 0].tolist() == [0.0, 2.0, 4.0, 6.0]


# --------------------------------------------------------------------------- transformations
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("factor", [0.01, 3.0, 250.0])
def test_positive_scaling_scales_q(seed, factor):
    mdp = random_mdp(seed)
    spec = scale_reward(mdp, factor)
    q = value_iteration(mdp.with_rewards(spec.reward), tol=1e-12, terminal_value=spec.terminal_value).q
    q0 = value_iteration(mdp, tol=1e-12).q
    np.testing.assert_allclose(q, factor * q0, atol=1e-8 * max(1.0, factor))
    assert is_policy_optimal(mdp, q0.argmax(axis=1), reward=spec)


def test_shaping_equals_expected_transition_term_dense():
    mdp = random_mdp(5, n_states=5, k=3)
    pot = np.random.default_rng(1).normal(size=5)
    p = mdp.to_dense()                                          # (S, A, S')
    f = np.einsum("sat,t->sa", p, mdp.gamma * pot) - pot[:, None]  # E[gamma Phi(s') - Phi(s)]
    np.testing.assert_allclose(potential_shaping(mdp, pot).reward, mdp.reward + f, atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_shaping_shifts_q_by_minus_potential(seed):
    mdp = random_mdp(seed, n_terminal=2)
    pot = np.random.default_rng(seed + 50).normal(scale=3.0, size=mdp.n_states)
    spec = potential_shaping(mdp, pot)
    q = value_iteration(mdp.with_rewards(spec.reward), tol=1e-12, terminal_value=spec.terminal_value).q
    q0 = value_iteration(mdp, tol=1e-12).q
    np.testing.assert_allclose(q, q0 - pot[:, None], atol=1e-8)


def test_constant_is_invariant_without_terminal_states():
    mdp = random_mdp(2, n_terminal=0)
    spec = add_constant(mdp, 4.0)
    q = value_iteration(mdp.with_rewards(spec.reward), tol=1e-12).q
    q0 = value_iteration(mdp, tol=1e-12).q
    np.testing.assert_allclose(q, q0 + 4.0 / (1 - mdp.gamma), atol=1e-8)


@pytest.mark.parametrize("make", OTHER_WORLDS)
def test_page_claims_on_other_worlds(make):
    """What the ambiguity page prints, re-run on other worlds."""
    world = make()
    expert = value_iteration(world, terminal_value="reward").policy
    assert is_policy_optimal(world, expert)                     # both terminal conventions agree
    rng = np.random.default_rng(7)
    keep = [
        reward_spec(world, np.zeros(world.n_states)),
        scale_reward(world, 0.05),
        scale_reward(world, 40.0),
        add_constant(world, 3.0, absorbing=True),
        add_constant(world, -30.0, absorbing=True),
        potential_shaping(world, -10 * goal_distance(world)[:, 0] * ~world.terminal),
        potential_shaping(world, rng.normal(scale=5.0, size=world.n_states)),
    ]
    for spec in keep:
        assert is_policy_optimal(world, expert, reward=spec), spec
    # breaking the conditions breaks the invariance: negative scale, a naive positive constant
    assert not is_policy_optimal(world, expert, reward=scale_reward(world, -1.0))
    assert not is_policy_optimal(world, expert, reward=add_constant(world, 2.0))
    # a small constant happens to be harmless; a potential paying at the trap is not
    assert is_policy_optimal(world, expert, reward=add_constant(world, 0.05))
    bait = potential_shaping(world, 20.0 * world.traps, adjust_terminal=False)
    assert not is_policy_optimal(world, expert, reward=bait)
    assert is_policy_optimal(world, expert, reward=potential_shaping(world, 20.0 * world.traps))


def test_zero_reward_makes_every_action_optimal():
    world = source_gridworld()
    check = is_policy_optimal(world, np.random.default_rng(0).integers(4, size=25),
                              reward=np.zeros(25))
    assert check.optimal and check.max_gap == 0.0
    assert np.all(check.n_optimal_actions == 4)


# --------------------------------------------------------------------------- is_policy_optimal
@pytest.mark.parametrize("seed", range(5))
def test_optimality_check_against_brute_force(seed):
    """Every deterministic policy of a tiny MDP: optimal iff its exact value is the best."""
    mdp = random_mdp(seed, n_states=4, n_actions=2, n_terminal=1)
    pols = list(itertools.product(range(2), repeat=4))
    values = np.array([policy_evaluation(mdp, np.array(p)) for p in pols])
    best = values.max(axis=0)
    live = ~mdp.terminal
    for p, v in zip(pols, values):
        truly = bool(np.all(v[live] >= best[live] - 1e-9))
        assert bool(is_policy_optimal(mdp, np.array(p), tol=1e-7)) == truly


def test_stochastic_policies():
    world = source_gridworld()
    check = is_policy_optimal(world, value_iteration(world).policy)
    q = check.q
    ties = (q.max(axis=1, keepdims=True) - q) <= 1e-6
    uniform_on_ties = ties / ties.sum(axis=1, keepdims=True)
    assert is_policy_optimal(world, uniform_on_ties)          # any mix of optimal actions
    noisy = 0.9 * uniform_on_ties + 0.1 / 4
    res = is_policy_optimal(world, noisy)
    assert not res and res.max_gap > 0.1
    # a gap of a deterministic policy is exactly the Q shortfall
    up = np.zeros(25, dtype=int)
    res = is_policy_optimal(world, up)
    live = world.nonterminal_states
    np.testing.assert_allclose(res.gaps[live], (q.max(axis=1) - q[:, 0])[live], atol=1e-9)


def test_states_restrict_the_check():
    world = source_gridworld()
    expert = value_iteration(world).policy
    bad = expert.copy()
    bad[12 - 5] = 1                                          # down into the trap from above it
    assert not is_policy_optimal(world, bad)
    assert is_policy_optimal(world, bad, states=[0, 5, 10])


# --------------------------------------------------------------------------- validation
def test_input_validation():
    world = source_gridworld()
    with pytest.raises(ValueError, match="w"):
        linear_reward(np.eye(3), [1.0, 2.0])
    with pytest.raises(ValueError, match="phi"):
        linear_reward(np.ones(3), [1.0])
    with pytest.raises(TypeError, match="fn"):
        features_from_function(3, 5)
    with pytest.raises(ValueError, match="fn output"):
        features_from_function(3, lambda s: np.ones((2, 2)), vectorized=True)
    with pytest.raises(ValueError, match="n_states"):
        features_from_function(0, lambda s: [s])
    with pytest.raises(ValueError, match="reward"):
        fit_linear_reward(np.eye(3), [1.0, 2.0])
    with pytest.raises(TypeError, match="factor"):
        scale_reward(world, "2")
    with pytest.raises(ValueError, match="constant"):
        add_constant(world, float("nan"))
    with pytest.raises(ValueError, match="potential"):
        potential_shaping(world, np.zeros(24))
    with pytest.raises(ValueError, match="reward"):
        is_policy_optimal(world, np.zeros(25, int), reward=np.zeros((25, 3)))
    with pytest.raises(ValueError, match="tol"):
        is_policy_optimal(world, np.zeros(25, int), tol=0.0)
    with pytest.raises(ValueError, match="states"):
        is_policy_optimal(world, np.zeros(25, int), states=[30])
    with pytest.raises(ValueError, match="policy"):
        is_policy_optimal(world, np.zeros(24, int))
    with pytest.raises(TypeError, match="mdp"):
        is_policy_optimal("world", np.zeros(25, int))
    spec = reward_spec(world)
    assert isinstance(spec, RewardSpec) and reward_spec(world, spec) is spec
