"""Tests for companion.core.soft beyond those in test_maxent.py: convergence and the fast backup."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from companion.core.mdp import TabularMDP
from companion.core.soft import soft_value_iteration


def loop():
    """Two states swapped by action 0, kept by action 1; no terminal state."""
    return TabularMDP([[1, 0], [0, 1]], rewards=[1.0, 0.0], gamma=0.999999)


def test_soft_value_iteration_warns_at_the_iteration_cap():
    with pytest.warns(ConvergenceWarning, match=r"soft_value_iteration stopped at max_iter=50"):
        res = soft_value_iteration(loop(), [1.0, 0.0], max_iter=50)
    assert not res.converged and res.n_iter == 50


def test_soft_value_iteration_is_silent_when_it_converges_or_has_a_horizon():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert soft_value_iteration(loop().replace(gamma=0.5), [1.0, 0.0]).converged
        assert soft_value_iteration(loop(), [1.0, 0.0], horizon=5, gamma=1.0).converged


# ---------------------------------------------------------------------- the fast backup


def reference_soft(mdp, reward, horizon, gamma, temperature, tol=1e-10, max_iter=10_000):
    """The textbook (S, A) soft backup: ``max(axis=1)``, ``sum(axis=1)`` over actions."""
    r = np.asarray(reward, dtype=float)
    r_sa, fixed = (r[:, None], r) if r.ndim == 1 else (r, np.zeros(mdp.n_states))
    fixed = np.where(mdp.terminal, fixed, 0.0)
    term = mdp.terminal

    def backup(v_next):
        q = gamma * np.sum(mdp.probs * v_next[mdp.next_states], axis=-1) + r_sa
        top = q.max(axis=1)
        z = np.exp((q - top[:, None]) / temperature) if temperature != 1.0 else np.exp(q - top[:, None])
        total = z.sum(axis=1)
        pi = z / total[:, None]
        v = top + temperature * np.log(total)
        v[term] = fixed[term]
        pi[term] = 1.0 / mdp.n_actions
        return q, v, pi

    if horizon is not None:
        values = np.empty((horizon + 1, mdp.n_states))
        policy = np.empty((horizon, mdp.n_states, mdp.n_actions))
        values[horizon] = np.where(term, fixed, r if r.ndim == 1 else 0.0)
        q = None
        for t in range(horizon - 1, -1, -1):
            q, values[t], policy[t] = backup(values[t + 1])
        return values, q, policy
    v = r.copy() if r.ndim == 1 else fixed.copy()
    v[term] = fixed[term]
    for _ in range(max_iter):
        _, v_new, _ = backup(v)
        delta = np.max(np.abs(v_new - v))
        v = v_new
        if delta < tol:
            break
    q, v, pi = backup(v)
    return v, q, pi


def random_mdp(seed, n_states=60, n_actions=4, n_succ=3):
    rng = np.random.default_rng(seed)
    nxt = rng.integers(0, n_states, size=(n_states, n_actions, n_succ))
    probs = rng.dirichlet(np.ones(n_succ), size=(n_states, n_actions))
    return TabularMDP(nxt, np.zeros(n_states), 0.9, probs=probs,
                      terminal=np.flatnonzero(rng.random(n_states) < 0.1)), rng


@pytest.mark.parametrize("seed, shape, horizon, temperature, sa", [
    (0, (60, 4, 3), 12, 1.0, False), (1, (60, 4, 3), None, 1.0, False),
    (2, (50, 3, 1), 9, 0.5, False), (3, (40, 5, 2), None, 2.0, True),
    (4, (70, 4, 1), 15, 1.0, True), (5, (30, 2, 4), 0, 1.0, False),
])
def test_soft_backup_is_bitwise_the_textbook_formula(seed, shape, horizon, temperature, sa):
    mdp, rng = random_mdp(seed, *shape)
    reward = rng.normal(size=shape[:2] if sa else shape[0])
    gamma = 1.0 if horizon is not None else 0.9
    res = soft_value_iteration(mdp, reward, horizon=horizon, gamma=gamma, temperature=temperature)
    values, q, policy = reference_soft(mdp, reward, horizon, gamma, temperature)
    np.testing.assert_array_equal(res.values, values)
    np.testing.assert_array_equal(res.policy, policy)
    if horizon != 0:
        np.testing.assert_array_equal(res.q, q)
    assert res.policy.shape == policy.shape and res.q.shape == shape[:2]


def test_soft_backup_on_a_deterministic_grid_is_bitwise_the_textbook_formula():
    from companion.worlds import GridWorld
    world = GridWorld((12, 12), goals=[(11, 11)], traps=[(5, 5)])
    r = np.linspace(-1.0, 1.0, world.n_states)
    res = soft_value_iteration(world, r, horizon=24, gamma=1.0)
    values, _, policy = reference_soft(world, r, 24, 1.0, 1.0)
    np.testing.assert_array_equal(res.values, values)
    np.testing.assert_array_equal(res.policy, policy)
