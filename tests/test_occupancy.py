"""State visitation, occupancy and feature expectations: oracles that cannot be tuned."""

import numpy as np
import pytest

from companion.core.demos import collect_demonstrations
from companion.worlds.gridworld import GridWorld
from companion.core.mdp import TabularMDP
from companion.core.occupancy import (absorbing_occupancy, empirical_feature_expectations,
                                 feature_expectations, state_action_occupancy, state_visitation,
                                 trajectory_states)
from companion.core.planning import value_iteration


def random_mdp(seed, n_states=6, n_actions=3, k=2, n_terminal=0, gamma=0.9):
    rng = np.random.default_rng(seed)
    nxt = rng.integers(0, n_states, size=(n_states, n_actions, k))
    probs = rng.dirichlet(np.ones(k), size=(n_states, n_actions))
    return TabularMDP(nxt, rng.normal(size=n_states), gamma, probs=probs,
                      terminal=list(range(n_states - n_terminal, n_states)) if n_terminal else None,
                      start=rng.dirichlet(np.ones(n_states)))


def random_policy(seed, s, a):
    return np.random.default_rng(seed).dirichlet(np.ones(a), size=s)


def dense_visitation(mdp, pi, horizon, gamma):
    """Reference: dense matrices, a plain loop over time."""
    p = mdp.to_dense()
    live = (~mdp.terminal).astype(float)
    p_pi = np.einsum("sa,sat->st", pi, p) * live[:, None]
    d, total = mdp.start_dist.copy(), mdp.start_dist.copy()
    for t in range(1, horizon + 1):
        d = d @ p_pi
        total += gamma ** t * d
    return total


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("gamma", [1.0, 0.9])
def test_mass_conserved_without_terminals(seed, gamma):
    mdp = random_mdp(seed)
    pi = random_policy(seed, mdp.n_states, mdp.n_actions)
    h = 15
    d = state_visitation(mdp, pi, horizon=h, gamma=gamma)
    expected = h + 1 if gamma == 1.0 else (1 - gamma ** (h + 1)) / (1 - gamma)
    assert d.sum() == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("seed", range(8))
def test_sparse_equals_dense_with_terminals(seed):
    mdp = random_mdp(seed, n_states=7, n_terminal=2)
    pi = random_policy(seed + 100, mdp.n_states, mdp.n_actions)
    for gamma in (1.0, 0.8):
        np.testing.assert_allclose(state_visitation(mdp, pi, horizon=12, gamma=gamma),
                                   dense_visitation(mdp, pi, 12, gamma), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_infinite_horizon_is_the_limit(seed):
    mdp = random_mdp(seed, n_terminal=1, gamma=0.7)
    pi = random_policy(seed, mdp.n_states, mdp.n_actions)
    np.testing.assert_allclose(state_visitation(mdp, pi),
                               state_visitation(mdp, pi, horizon=200), atol=1e-10)


def test_time_varying_policy_matches_stationary_when_constant():
    mdp = random_mdp(3)
    pi = random_policy(3, mdp.n_states, mdp.n_actions)
    stacked = np.broadcast_to(pi, (10, *pi.shape))
    np.testing.assert_allclose(state_visitation(mdp, stacked, horizon=10),
                               state_visitation(mdp, pi, horizon=10), atol=1e-14)


def test_per_step_rows_are_distributions_without_terminals():
    mdp = random_mdp(4)
    pi = random_policy(4, mdp.n_states, mdp.n_actions)
    total, steps = state_visitation(mdp, pi, horizon=6, gamma=1.0, per_step=True)
    assert steps.shape == (7, mdp.n_states)
    np.testing.assert_allclose(steps.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(steps.sum(axis=0), total, atol=1e-12)


def test_occupancy_marginal_and_value_identity():
    # sum_a rho(s, a) r(s, a) is the policy's discounted return: the occupancy "is" the value.
    mdp = random_mdp(5, n_terminal=1, gamma=0.9)
    pi = random_policy(5, mdp.n_states, mdp.n_actions)
    rho = state_action_occupancy(mdp, pi, horizon=40, gamma=0.9)
    assert np.all(rho[mdp.terminal] == 0)
    from companion.core.evaluation import evaluate_policy
    ev = evaluate_policy(mdp, pi, starts=np.arange(mdp.n_states), max_steps=40)
    assert np.sum(rho * mdp.reward) == pytest.approx(mdp.start_dist @ ev.returns, abs=1e-10)


def test_gridworld_expert_visitation_counts_the_path():
    world = GridWorld()
    expert = value_iteration(world).policy
    d = state_visitation(world, expert, horizon=50, gamma=1.0)
    # Down the left column, along the bottom row, into the goal: 9 cells, once each.
    assert d.sum() == pytest.approx(9.0)
    assert d[world.to_state(4, 4)] == pytest.approx(1.0)
    assert d[world.to_state(0, 4)] == 0.0


def test_empirical_matches_exact_on_average():
    world = GridWorld(slip=0.2)
    expert = value_iteration(world).policy
    phi = np.eye(world.n_states)
    demos = collect_demonstrations(world, expert, 4000, rng=7, max_steps=30)
    est = empirical_feature_expectations(demos.trajectories, phi, world.gamma)
    exact = feature_expectations(world, expert, phi, horizon=30)
    assert np.max(np.abs(est - exact)) < 0.05
    assert trajectory_states(demos.trajectories[0])[-1] == demos.trajectories[0].final_state


def test_mixture_feature_expectations_are_linear():
    mdp = random_mdp(6, n_terminal=1)
    phi = np.random.default_rng(0).normal(size=(mdp.n_states, 3))
    pa, pb = random_policy(1, 6, 3), random_policy(2, 6, 3)
    mix = 0.3 * feature_expectations(mdp, pa, phi) + 0.7 * feature_expectations(mdp, pb, phi)
    # Mixing per episode is linear in mu; mixing per state (0.3 pa + 0.7 pb) is not, in general.
    per_state = feature_expectations(mdp, 0.3 * pa + 0.7 * pb, phi)
    assert mix.shape == (3,)
    assert not np.allclose(mix, per_state)


def test_bad_input():
    mdp = random_mdp(0)
    pi = random_policy(0, 6, 3)
    with pytest.raises(ValueError, match="gamma"):
        state_visitation(mdp, pi, gamma=1.0)              # infinite horizon needs gamma < 1
    with pytest.raises(ValueError, match="horizon"):
        state_visitation(mdp, pi, horizon=-1)
    with pytest.raises(ValueError, match="policy"):
        state_visitation(mdp, np.ones((6, 3)), horizon=3)  # rows do not sum to one
    with pytest.raises(ValueError, match="horizon"):
        state_visitation(mdp, np.broadcast_to(pi, (4, 6, 3)))
    with pytest.raises(ValueError, match="policy"):
        state_visitation(mdp, np.broadcast_to(pi, (2, 6, 3)), horizon=5)
    with pytest.raises(ValueError, match="phi"):
        feature_expectations(mdp, pi, np.ones((5, 2)))
    with pytest.raises(ValueError, match="trajectories"):
        empirical_feature_expectations([], np.ones((6, 2)), 0.9)
    with pytest.raises(TypeError, match="mdp"):
        state_visitation("mdp", pi)


# ---------------------------------------------------------------------- the fast forward pass


def textbook_visitation(mdp, policies, horizon, gamma):
    """The forward pass as first written: weights built per step, one bincount each."""
    d = mdp.start_dist.copy()
    total = d.copy()
    disc = 1.0
    for t in range(horizon):
        w = (d * ~mdp.terminal)[:, None, None] * policies[t][:, :, None] * mdp.probs
        d = np.bincount(mdp.next_states.ravel(), weights=w.ravel(), minlength=mdp.n_states)
        disc *= gamma
        total += disc * d
    return total


@pytest.mark.parametrize("seed, k, n_terminal", [(0, 1, 0), (1, 3, 2), (2, 2, 1), (3, 1, 3)])
def test_forward_pass_is_bitwise_the_textbook_formula(seed, k, n_terminal):
    from companion.core.soft import soft_value_iteration
    mdp = random_mdp(seed, n_states=40, n_actions=4, k=k, n_terminal=n_terminal)
    rng = np.random.default_rng(seed)
    soft = soft_value_iteration(mdp, rng.normal(size=40), horizon=20, gamma=1.0)
    assert not soft.policy.flags.c_contiguous                   # the action-major view
    for pis, g in [(soft.policy, 1.0), (np.ascontiguousarray(soft.policy), 0.9),
                   (rng.dirichlet(np.ones(4), size=(20, 40)), 0.95)]:
        np.testing.assert_array_equal(state_visitation(mdp, pis, horizon=20, gamma=g),
                                      textbook_visitation(mdp, pis, 20, g))
    pi = random_policy(seed, 40, 4)
    np.testing.assert_array_equal(state_visitation(mdp, pi, horizon=20, gamma=0.9),
                                  textbook_visitation(mdp, [pi] * 20, 20, 0.9))


def test_blocks_and_streaming_give_the_same_bits(monkeypatch):
    """Occupancy terms are formed in time blocks, and visitation without per-step rows is
    streamed; neither may change a bit, whatever the block size."""
    import companion.core.occupancy as occ
    rng = np.random.default_rng(8)
    world = GridWorld(slip=0.2)
    pis = rng.dirichlet(np.ones(world.n_actions), size=(12, world.n_states))
    one = rng.dirichlet(np.ones(world.n_actions), size=world.n_states)
    ref = [state_action_occupancy(world, p, horizon=12, gamma=0.9) for p in (pis, one)]
    ref_abs = absorbing_occupancy(world, one, horizon=12, gamma=0.9)
    for entries in (1, 250, 1000):                    # blocks of 1, 2 and 10 steps
        monkeypatch.setattr(occ, "_BLOCK_ENTRIES", entries)
        for p, r in zip((pis, one), ref):
            assert np.array_equal(state_action_occupancy(world, p, horizon=12, gamma=0.9), r)
        assert np.array_equal(absorbing_occupancy(world, one, horizon=12, gamma=0.9), ref_abs)
    total, steps = state_visitation(world, pis, horizon=11, gamma=0.9, per_step=True)
    assert np.array_equal(state_visitation(world, pis, horizon=11, gamma=0.9), total)
    assert steps.shape == (12, world.n_states)


# ---------------------------------------------------------------------- trajectories as input


@pytest.mark.parametrize("fields, exc, argname", [
    (dict(states=[0.9, 1]), TypeError, "states must hold integer indices"),   # not state 0
    (dict(actions=[1.5, 1]), TypeError, "actions must hold integer indices"),
    (dict(final_state=2.5), TypeError, "final_state must hold integer indices"),
    (dict(states=[-1, 1]), ValueError, "states must hold non-negative indices"),
    (dict(rewards=[0.0]), ValueError, "actions and rewards must have the same length"),
    (dict(terminated="yes"), TypeError, "terminated must be a bool"),
])
def test_a_trajectory_refuses_non_integral_and_inconsistent_fields(fields, exc, argname):
    from companion.core.demos import Trajectory
    args = dict(states=[0, 1], actions=[1, 1], rewards=[0.0, 1.0], final_state=2, terminated=True)
    args.update(fields)
    with pytest.raises(exc, match=argname):
        Trajectory(**args)


def test_a_trajectory_converts_whole_numbers_and_lists():
    from companion.core.demos import Trajectory
    tau = Trajectory([0.0, 1.0], [1, 1], [0, 1], np.int64(2), np.True_)
    assert tau.states.dtype == np.int64 and tau.states.tolist() == [0, 1]
    assert tau.rewards.dtype == float and tau.final_state == 2 and tau.terminated is True


def test_check_demonstrations_refuses_a_step_from_a_terminal_state():
    from companion.core.demos import Demonstrations, Trajectory, check_demonstrations
    world = GridWorld((3, 3), traps=[])                 # goal 8, terminal
    fine = Trajectory(np.array([6, 7]), np.array([3, 3]), np.zeros(2), 8, True)
    # the move 8 -> right -> 8 exists in the table (terminal cells keep their moves), but no
    # action follows the end of an episode
    past_the_end = Trajectory(np.array([5, 8]), np.array([1, 3]), np.zeros(2), 8, True)
    demos = Demonstrations.from_trajectories([fine, past_the_end])
    with pytest.raises(ValueError, match=r"demos.trajectories\[1\] must not act in a terminal "
                                         r"state .* got action 3 in terminal state 8 at step 1"):
        check_demonstrations(demos, world)
    ok = Demonstrations.from_trajectories([fine])
    assert check_demonstrations(ok, world) is ok


# ---------------------------------------------------------------------- features against states


def test_a_state_beyond_phi_is_a_clear_error():
    from companion.core.demos import Trajectory
    tau = Trajectory(np.array([0, 30]), np.array([1, 1]), np.zeros(2), 31, False)
    with pytest.raises(ValueError, match="phi must have one row per state .* got 25 rows, but a "
                                         "trajectory visits state 31"):
        empirical_feature_expectations([tau], np.eye(25), 0.9)


def test_n_states_checks_phi_against_the_world():
    small = GridWorld((3, 3))
    demos = collect_demonstrations(small, value_iteration(small).policy, 3, rng=0)
    # a 5 x 5 world's features index a 3 x 3 world's states without error: only n_states tells
    mu = empirical_feature_expectations(demos.trajectories, np.eye(25), 0.9)
    assert mu.shape == (25,)
    with pytest.raises(ValueError, match=r"phi must have one row per state \(n_states=9\), got 25"):
        empirical_feature_expectations(demos.trajectories, np.eye(25), 0.9, n_states=9)
    np.testing.assert_array_equal(
        empirical_feature_expectations(demos.trajectories, np.eye(9), 0.9, n_states=9), mu[:9])


# ---------------------------------------------------------------------- long horizons


@pytest.mark.parametrize("call", [
    lambda w, pi: state_visitation(w, pi, horizon=10**9),
    lambda w, pi: state_action_occupancy(w, pi, horizon=10**9),
    lambda w, pi: absorbing_occupancy(w, pi, horizon=10**9),
])
def test_a_horizon_beyond_the_cap_is_refused_at_once(call):
    from companion.core.occupancy import MAX_HORIZON
    world = GridWorld()
    with pytest.raises(ValueError, match=f"horizon must be <= {MAX_HORIZON:_}.* got 1_000_000_000"):
        call(world, np.zeros(25, dtype=int))


def test_the_cap_points_to_the_infinite_horizon_solve():
    with pytest.raises(ValueError, match=r"use horizon=None"):
        state_visitation(GridWorld(), np.zeros(25, dtype=int), horizon=10**6 + 1)


@pytest.mark.parametrize("slip", [0.0, 0.2])
def test_the_pass_stops_once_every_episode_has_ended_with_the_same_bits(slip):
    world = GridWorld(slip=slip)
    expert = value_iteration(world).policy
    total, steps = state_visitation(world, expert, horizon=3000, gamma=1.0, per_step=True)
    # the full pass, step by step, for comparison (with slip the mass left underflows to an
    # exact zero within a few thousand steps)
    assert np.array_equal(total, textbook_visitation(world, [np.eye(4)[expert]] * 3000, 3000, 1.0))
    assert steps.shape == (3001, 25) and not steps[-1].any()
    if slip == 0.0:                                     # every episode ends within 8 steps,
        assert not steps[9:].any()                      # so a horizon of 10**6 costs nothing
        assert np.array_equal(state_visitation(world, expert, horizon=10**6, gamma=1.0), total)
