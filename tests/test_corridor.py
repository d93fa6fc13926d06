"""Tests of the tightrope world: geometry, costs, known answers and a dense brute force."""

import numpy as np
import pytest

from companion.core.mdp import TabularMDP
from companion.methods.compounding import expected_cost
from companion.worlds.corridor import FORWARD, LEFT, RIGHT, Corridor


def dense_finite_horizon_cost(mdp, policy, horizon, start_dist):
    """Brute force: explicit state distributions with the dense (S, A, S) array."""
    P = mdp.to_dense()
    cost = 0.0 - mdp.reward
    d = start_dist.copy()
    total = 0.0
    for _ in range(horizon):
        total += np.sum(d[:, None] * policy * cost)
        d = np.einsum("s,sa,sat->t", d, policy, P)
    return total


# --------------------------------------------------------------------------- geometry
def test_sizes_and_state_numbering():
    c = Corridor(length=4, width=2)
    assert (c.n_states, c.n_actions, c.n_lateral) == (20, 3, 5)
    assert isinstance(c, TabularMDP) and c.is_deterministic
    for pos in range(4):
        for off in range(-2, 3):
            s = c.to_state(pos, off)
            assert (c.position[s], c.offset[s]) == (pos, off)
    assert c.rope_states.tolist() == [2, 7, 12, 17]
    assert c.ground_states.size == 16
    assert not c.terminal.any() and not c.goals.any()


def test_transitions_by_hand():
    c = Corridor(length=3, width=1)
    # From the rope at position 2: every action wraps around to position 0.
    s = c.to_state(2, 0)
    assert c.next_states[s, :, 0].tolist() == [c.to_state(0, 0), c.to_state(0, -1), c.to_state(0, 1)]
    # The far edge holds: stepping away from the rope stays on the outer ground cell.
    left = c.to_state(1, -1)
    assert c.next_states[left, LEFT, 0] == c.to_state(2, -1)
    assert c.next_states[left, RIGHT, 0] == c.to_state(2, 0)
    assert c.next_states[left, FORWARD, 0] == c.to_state(2, -1)


def test_costs_are_one_exactly_when_the_move_ends_off_the_rope():
    c = Corridor(length=5, width=2)
    ends_off = ~c.on_rope[c.next_states[:, :, 0]]
    assert np.array_equal(c.cost, ends_off.astype(float))
    assert set(np.unique(c.cost).tolist()) == {0.0, 1.0}
    assert np.array_equal(c.reward, -c.cost)


def test_start_is_uniform_on_the_rope_by_default():
    c = Corridor(length=6)
    assert np.allclose(c.start_dist[c.rope_states], 1 / 6)
    assert c.start_dist[c.ground_states].sum() == 0.0
    assert Corridor(length=6, start=4).start_state == c.to_state(4, 0)


def test_with_start_indices_and_distribution():
    c = Corridor(length=3)
    g = c.with_start(c.ground_states)
    assert np.allclose(g.start_dist[c.ground_states], 1 / 6)
    assert np.allclose(c.start_dist[c.rope_states], 1 / 3)       # the original is untouched
    dist = np.zeros(c.n_states)
    dist[0] = 1.0
    assert c.with_start(dist).start_state == 0
    assert c.with_start(2).start_state == c.to_state(2, 0)


def test_features():
    c = Corridor(length=2, width=2)
    lat = c.lateral_features()
    assert lat.shape == (10, 4)
    assert np.all(lat[c.rope_states] == 0)                        # the rope is the reference
    assert np.array_equal(lat[c.ground_states].sum(axis=1), np.ones(8))
    assert lat[c.to_state(1, -2)].tolist() == [1, 0, 0, 0]
    assert lat[c.to_state(1, 2)].tolist() == [0, 0, 0, 1]
    contact = c.contact_features()
    assert contact.shape == (10, 1)
    assert np.array_equal(contact[:, 0], (~c.on_rope).astype(float))


# --------------------------------------------------------------------------- known answers
@pytest.mark.parametrize("length,width", [(1, 1), (4, 1), (7, 3)])
def test_expert_costs_nothing_and_always_erring_costs_T(length, width):
    c = Corridor(length=length, width=width)
    expert = c.expert_policy()
    horizons = [0, 1, 2, 9, 50]
    assert expected_cost(c, expert, horizons).tolist() == [0.0] * 5
    # Every action except the expert's, with equal probability: an error at every step.
    wrong = np.ones((c.n_states, 3))
    wrong[np.arange(c.n_states), expert] = 0.0
    wrong /= 2.0
    assert np.allclose(expected_cost(c, wrong, horizons), horizons)


def test_expert_recovers_from_any_ground_cell():
    c = Corridor(length=3, width=3)
    expert = c.expert_policy()
    for off in range(-3, 4):
        s = c.to_state(0, off)
        # From offset k the expert needs |k| steps; the first |k| - 1 of them end off the rope.
        want = max(abs(off) - 1, 0)
        assert expected_cost(c, expert, [10], start=s)[0] == want


def test_slip_without_recovery_matches_closed_form():
    """Slip with probability e per step, never recover: gap = sum_t (1 - (1 - e)^t)."""
    c = Corridor(length=3)
    e = 0.01
    pi = np.zeros((c.n_states, 3))
    pi[:, FORWARD] = 1.0
    pi[c.rope_states] = [1 - e, e / 2, e / 2]
    T = np.array([1, 2, 5, 30, 200])
    closed = T - (1 - e) * (1 - (1 - e) ** T) / e
    assert np.allclose(expected_cost(c, pi, T), closed, rtol=1e-12)


def test_slip_and_recovery_matches_two_state_chain():
    """Fall with probability e, climb back with probability r: a two-state Markov chain."""
    c = Corridor(length=2)
    e, r = 0.05, 0.3
    pi = np.zeros((c.n_states, 3))
    pi[c.rope_states] = [1 - e, e / 2, e / 2]
    left, right = c.offset < 0, c.offset > 0
    pi[left] = [1 - r, 0.0, r]
    pi[right] = [1 - r, r, 0.0]
    M = np.array([[1 - e, e], [r, 1 - r]])          # rope -> {rope, ground}
    d, total = np.array([1.0, 0.0]), 0.0
    for _ in range(25):
        d = d @ M
        total += d[1]                                # cost of a step = ends on the ground
    assert np.isclose(expected_cost(c, pi, [25])[0], total, rtol=1e-12)


def test_exact_against_dense_brute_force():
    rng = np.random.default_rng(7)
    c = Corridor(length=5, width=2, start=None)
    for _ in range(3):
        pi = rng.dirichlet(np.ones(3), size=c.n_states)
        for T in (1, 4, 13):
            assert np.isclose(expected_cost(c, pi, [T])[0],
                              dense_finite_horizon_cost(c, pi, T, c.start_dist), rtol=1e-12)


def test_cost_does_not_depend_on_position():
    """The state carries no clock: the rope looks the same from every position."""
    c = Corridor(length=6)
    pi = np.random.default_rng(0).dirichlet(np.ones(3), size=3)
    pi = np.tile(pi, (6, 1))                         # the same behaviour at every position
    costs = [expected_cost(c, pi, [17], start=c.to_state(p, 0))[0] for p in range(6)]
    assert np.allclose(costs, costs[0])


# --------------------------------------------------------------------------- validation
def test_validation_names_the_argument():
    with pytest.raises(ValueError, match="length"):
        Corridor(length=0)
    with pytest.raises(TypeError, match="length"):
        Corridor(length=2.5)
    with pytest.raises(ValueError, match="width"):
        Corridor(width=0)
    with pytest.raises(ValueError, match="gamma"):
        Corridor(gamma=1.0)
    with pytest.raises(ValueError, match="start"):
        Corridor(length=3, start=3)
    with pytest.raises(ValueError, match="start"):
        Corridor(length=2, start=np.ones(6))
    c = Corridor(length=3)
    with pytest.raises(ValueError, match="offset"):
        c.to_state(0, 2)
    with pytest.raises(ValueError, match="position"):
        c.to_state(3, 0)
    with pytest.raises(ValueError, match="start"):
        c.with_start(np.array([0, 99]))
