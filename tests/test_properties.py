"""Property-based tests of the core invariants, on small MDPs that Hypothesis generates.

Each property holds for every finite MDP, not just the book's worlds: the occupancy mass a
policy spreads, the Bellman fixed point value iteration returns, the invariance of the optimal
action values under potential-based shaping, and the checks at the door that refuse a malformed
model. The draws are derandomised (the same examples on every run and machine) and no example
database is written.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from companion.core.mdp import TabularMDP
from companion.core.occupancy import absorbing_occupancy, state_action_occupancy
from companion.core.planning import plan, q_values, value_iteration
from companion.methods.rewards import potential_shaping

PROPERTY = settings(max_examples=25, deadline=None, derandomize=True, database=None)


@st.composite
def mdps(draw, *, terminal=True):
    """A small MDP: 2-6 states, 1-3 actions, 1-3 successors with rational probabilities,
    rewards in [-5, 5], a discount in [0, 0.9] and, optionally, some terminal states (never
    all of them)."""
    n_states = draw(st.integers(2, 6))
    n_actions = draw(st.integers(1, 3))
    k = draw(st.integers(1, 3))
    shape = (n_states, n_actions, k)
    ints = st.integers(0, n_states - 1)
    nxt = np.array(draw(st.lists(ints, min_size=int(np.prod(shape)), max_size=int(np.prod(shape)))))
    weights = np.array(draw(st.lists(st.integers(1, 4), min_size=nxt.size, max_size=nxt.size)),
                       dtype=float).reshape(shape)
    probs = weights / weights.sum(axis=-1, keepdims=True)
    rewards = np.array(draw(st.lists(st.floats(-5, 5), min_size=n_states, max_size=n_states)))
    gamma = draw(st.floats(0.0, 0.9))
    term = []
    if terminal:
        term = sorted(draw(st.sets(st.integers(1, n_states - 1), max_size=n_states - 1)))
    return TabularMDP(nxt.reshape(shape), rewards, gamma, probs=probs, terminal=term, start=0)


@st.composite
def mdp_and_policy(draw, *, terminal=True):
    """An MDP and a stochastic policy (S, A) with rational entries."""
    mdp = draw(mdps(terminal=terminal))
    w = np.array(draw(st.lists(st.integers(1, 5), min_size=mdp.n_states * mdp.n_actions,
                               max_size=mdp.n_states * mdp.n_actions)), dtype=float)
    w = w.reshape(mdp.n_states, mdp.n_actions)
    return mdp, w / w.sum(axis=1, keepdims=True)


# ------------------------------------------------------------------------- occupancy mass

@PROPERTY
@given(mdp_and_policy(), st.integers(1, 30))
def test_absorbing_occupancy_spends_every_step_once(case, horizon):
    """With the time absorbed in terminal states counted, every policy's occupancy over H steps
    has the same mass, sum_{t<H} gamma^t (Kostrikov et al. 2019)."""
    mdp, pi = case
    rho = absorbing_occupancy(mdp, pi, horizon=horizon)
    expected = sum(mdp.gamma ** t for t in range(horizon))
    assert rho.min() >= 0.0
    assert rho.sum() == pytest.approx(expected, rel=1e-10, abs=1e-12)


@PROPERTY
@given(mdp_and_policy(terminal=False))
def test_discounted_occupancy_without_ends_has_mass_one_over_one_minus_gamma(case):
    """With no terminal state an action is taken at every step: mass 1 / (1 - gamma)."""
    mdp, pi = case
    rho = state_action_occupancy(mdp, pi)
    assert rho.sum() == pytest.approx(1.0 / (1.0 - mdp.gamma), rel=1e-8)


@PROPERTY
@given(mdp_and_policy(), st.integers(1, 30))
def test_occupancy_over_a_horizon_never_exceeds_the_steps_taken(case, horizon):
    """Episodes may end early, so the finite-horizon mass is at most sum_{t<H} gamma^t, and the
    terminal rows are empty (no action is taken there)."""
    mdp, pi = case
    rho = state_action_occupancy(mdp, pi, horizon=horizon)
    assert rho.sum() <= sum(mdp.gamma ** t for t in range(horizon)) + 1e-12
    assert np.all(rho[mdp.terminal] == 0.0)


# ------------------------------------------------------------------- Bellman fixed points

@PROPERTY
@given(mdps())
def test_value_iteration_returns_a_bellman_fixed_point(mdp):
    """V = max_a [r + gamma E V] on the live states, to within value iteration's own bound
    gamma / (1 - gamma) * tol on the values (so within (1 + gamma) times that on the backup)."""
    tol = 1e-10
    res = value_iteration(mdp, tol=tol)
    q = q_values(mdp, res.values)
    live = ~mdp.terminal
    bound = (1 + mdp.gamma) * mdp.gamma / (1 - mdp.gamma) * tol + 1e-12
    assert np.max(np.abs(res.values[live] - q[live].max(axis=1))) <= bound
    assert np.all(res.values[mdp.terminal] == 0.0)


# ------------------------------------------------------------------- shaping invariance

@PROPERTY
@given(mdps(), st.data())
def test_potential_shaping_moves_every_action_value_by_minus_the_potential(mdp, data):
    """Q'(s, a) = Q(s, a) - Phi(s) for any potential (Ng, Harada & Russell 1999), so the
    optimal actions are the same."""
    phi = np.array(data.draw(st.lists(st.floats(-10, 10), min_size=mdp.n_states,
                                      max_size=mdp.n_states)))
    spec = potential_shaping(mdp, phi)
    q_shaped = plan(mdp, spec.reward, terminal_value=spec.terminal_value, tol=1e-11).q
    q = value_iteration(mdp, tol=1e-11).q
    live = ~mdp.terminal
    np.testing.assert_allclose(q_shaped[live], (q - phi[:, None])[live], atol=1e-7)


# --------------------------------------------------------------------- checks at the door

@PROPERTY
@given(mdps(), st.floats(0.05, 0.5))
def test_probabilities_that_do_not_sum_to_one_are_refused(mdp, excess):
    probs = mdp.probs.copy()
    probs[0, 0, 0] += excess
    with pytest.raises(ValueError, match="probs"):
        TabularMDP(mdp.next_states, mdp.state_reward, mdp.gamma, probs=probs)


@PROPERTY
@given(mdps(), st.sampled_from([np.nan, np.inf, -np.inf]))
def test_a_reward_that_is_not_finite_is_refused(mdp, bad):
    rewards = mdp.state_reward.copy()
    rewards[-1] = bad
    with pytest.raises(ValueError, match="reward"):
        TabularMDP(mdp.next_states, rewards, mdp.gamma, probs=mdp.probs)


@PROPERTY
@given(mdps(), st.one_of(st.floats(1.0, 10.0), st.floats(-10.0, -1e-9),
                         st.sampled_from([np.nan, np.inf])))
def test_a_discount_outside_zero_one_is_refused(mdp, gamma):
    with pytest.raises(ValueError, match="gamma"):
        TabularMDP(mdp.next_states, mdp.state_reward, gamma, probs=mdp.probs)


@PROPERTY
@given(mdps(), st.integers(1, 5))
def test_a_successor_outside_the_states_is_refused(mdp, beyond):
    nxt = mdp.next_states.copy()
    nxt[0, 0, 0] = mdp.n_states - 1 + beyond
    with pytest.raises(ValueError, match="next_states"):
        TabularMDP(nxt, mdp.state_reward, mdp.gamma, probs=mdp.probs)
