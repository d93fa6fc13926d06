"""State visitation, occupancy and feature expectations: oracles that cannot be tuned."""

import numpy as np
import pytest

from companion.core.demos import collect_demonstrations
from companion.core.mdp import TabularMDP
from companion.core.occupancy import (
    absorbing_occupancy,
    empirical_feature_expectations,
    feature_expectations,
    state_action_occupancy,
    state_visitation,
    trajectory_states,
)
from companion.core.planning import value_iteration
from companion.worlds.gridworld import GridWorld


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


# ---------------------------------------------------------------------- mutation-testing kills
# (issue 21: each test below kills a mutant that the unit tests above let survive; see
# notes/mutants.md)


def test_absorbing_occupancy_needs_at_least_one_step_and_has_no_solve_to_point_to():
    world = GridWorld()
    expert = np.zeros(25, dtype=int)
    with pytest.raises(ValueError, match=r"^horizon must be >= 1, got 0$"):
        absorbing_occupancy(world, expert, horizon=0)
    # no infinite-horizon solve exists for it, so its cap's error offers none
    with pytest.raises(ValueError, match=r"^horizon must be <= 1_000_000 \(one sweep per time "
                                         r"step\), got 1_000_001$"):
        absorbing_occupancy(world, expert, horizon=10**6 + 1)


def two_episodes():
    """An episode that enters the terminal state 2 after two actions, and one cut after one."""
    from companion.core.demos import Trajectory
    ended = Trajectory([0, 1], [1, 0], [0.0, 0.0], 2, True)
    cut = Trajectory([1], [1], [0.0], 0, False)
    return [ended, cut]


def test_empirical_occupancy_by_hand():
    from companion.core.demos import Demonstrations
    from companion.core.occupancy import empirical_occupancy
    episodes = two_episodes()
    # (0, 1) at t = 0 and (1, 0) at t = 1 in the first, (1, 1) at t = 0 in the second; the
    # last state (2) is never left, so its row is zero
    expected = np.array([[0.0, 1.0], [0.5, 1.0], [0.0, 0.0]]) / 2
    rho = empirical_occupancy(episodes, 3, 2, gamma=0.5)
    assert rho.shape == (3, 2)
    np.testing.assert_array_equal(rho, expected)
    np.testing.assert_array_equal(
        empirical_occupancy(Demonstrations.from_trajectories(episodes), 3, 2, gamma=0.5), expected)
    # gamma = 1 is allowed (episodes are finite): plain counts per episode
    np.testing.assert_array_equal(empirical_occupancy(episodes, 3, 2, gamma=1.0),
                                  np.array([[0.0, 1.0], [1.0, 1.0], [0.0, 0.0]]) / 2)


def test_empirical_occupancy_counts_the_time_absorbed_after_a_terminal_state():
    from companion.core.occupancy import empirical_occupancy
    episodes = two_episodes()
    # H = 3: the first episode entered state 2 at step 2 and stays there for t = 2 (weight
    # 0.25), spread over the 2 actions; the cut episode absorbs nothing
    rho = empirical_occupancy(episodes, 3, 2, gamma=0.5, absorbing_horizon=3)
    np.testing.assert_array_equal(rho[:2], empirical_occupancy(episodes, 3, 2, gamma=0.5)[:2])
    np.testing.assert_array_equal(rho[2], [0.0625, 0.0625])
    # H = 4: t = 2 and t = 3 (0.25 + 0.125)
    rho = empirical_occupancy(episodes, 3, 2, gamma=0.5, absorbing_horizon=4)
    np.testing.assert_array_equal(rho[2], [0.09375, 0.09375])
    # every step counts once: the total is sum_{t<H} gamma^t for an episode that ended
    single = empirical_occupancy(episodes[:1], 3, 2, gamma=0.5, absorbing_horizon=4)
    assert single.sum() == 1.0 + 0.5 + 0.25 + 0.125
    # an episode that ended exactly at H absorbs nothing
    at_cap = empirical_occupancy(episodes[:1], 3, 2, gamma=0.5, absorbing_horizon=2)
    np.testing.assert_array_equal(at_cap, empirical_occupancy(episodes[:1], 3, 2, gamma=0.5))


def test_empirical_occupancy_matches_the_exact_absorbing_occupancy_of_a_sure_path():
    from companion.core.occupancy import empirical_occupancy
    world = GridWorld()
    expert = value_iteration(world).policy
    demos = collect_demonstrations(world, expert, 1, np.random.default_rng(0), max_steps=20)
    np.testing.assert_allclose(empirical_occupancy(demos, 25, 4, 0.9, absorbing_horizon=20),
                               absorbing_occupancy(world, expert, horizon=20, gamma=0.9),
                               rtol=1e-12, atol=1e-15)


def test_empirical_occupancy_of_empty_episodes_is_zero():
    from companion.core.demos import Trajectory
    from companion.core.occupancy import empirical_occupancy
    empty = Trajectory([], [], [], 1, False)
    np.testing.assert_array_equal(empirical_occupancy([empty], 2, 2, 0.9), np.zeros((2, 2)))


def test_empirical_occupancy_refuses_bad_input_with_a_clear_message():
    from companion.core.demos import Demonstrations, Trajectory
    from companion.core.occupancy import empirical_occupancy
    episodes = two_episodes()
    outside = r"^demos mention a state or action outside n_states=2, n_actions=2$"
    with pytest.raises(ValueError, match=outside):                        # final state 2
        empirical_occupancy([episodes[0]], 2, 2, 0.5)
    with pytest.raises(ValueError, match=outside):                        # a visited state 2
        empirical_occupancy([Trajectory([2], [0], [0.0], 0, False)], 2, 2, 0.5)
    with pytest.raises(ValueError, match=r"^demos mention a state or action outside n_states=3, "
                                         r"n_actions=1$"):                 # action 1
        empirical_occupancy(episodes, 3, 1, 0.5)
    with pytest.raises(ValueError, match=r"^demos must contain at least one trajectory \(a "
                                         r"Demonstrations set built from bare pairs has none\)$"):
        empirical_occupancy(Demonstrations.from_pairs([0, 1], [1, 0]), 3, 2, 0.5)
    with pytest.raises(ValueError, match=r"^demos must contain at least one trajectory"):
        empirical_occupancy([], 3, 2, 0.5)
    with pytest.raises(TypeError, match=r"^demos must be a Demonstrations set or a sequence of "
                                        r"Trajectory$"):
        empirical_occupancy([episodes[0], (0, 1)], 3, 2, 0.5)
    with pytest.raises(ValueError, match=r"^n_states must be >= 1, got 0$"):
        empirical_occupancy(episodes, 0, 2, 0.5)
    with pytest.raises(ValueError, match=r"^n_actions must be >= 1, got 0$"):
        empirical_occupancy(episodes, 3, 0, 0.5)
    with pytest.raises(ValueError, match=r"^gamma must be <= 1.0, got 1.5$"):
        empirical_occupancy(episodes, 3, 2, 1.5)
    with pytest.raises(ValueError, match=r"^absorbing_horizon must be >= 1, got 0$"):
        empirical_occupancy(episodes, 3, 2, 0.5, absorbing_horizon=0)
    with pytest.raises(ValueError, match=r"^absorbing_horizon=1 is shorter than an episode "
                                         r"\(2 steps\)$"):
        empirical_occupancy(episodes, 3, 2, 0.5, absorbing_horizon=1)


def textbook_occupancy(mdp, policies, horizon, gamma, start):
    """rho(s, a) = sum_{t<H} gamma^t Pr(s_t = s) [s live] pi_t(a|s), by a plain loop."""
    live = ~mdp.terminal
    d, rho = np.array(start, dtype=float), np.zeros((mdp.n_states, mdp.n_actions))
    for t in range(horizon):
        rho += gamma ** t * (d * live)[:, None] * policies[t]
        w = (d * live)[:, None, None] * policies[t][:, :, None] * mdp.probs
        d = np.bincount(mdp.next_states.ravel(), weights=w.ravel(), minlength=mdp.n_states)
    return rho


def test_state_action_occupancy_uses_its_gamma_start_and_time_varying_policy():
    mdp = random_mdp(9, n_terminal=2)                         # gamma 0.9, its own start
    rng = np.random.default_rng(9)
    pis = rng.dirichlet(np.ones(3), size=(8, 6))              # a different policy each step
    start = np.array([0.0, 0.0, 0.5, 0.5, 0.0, 0.0])
    for g in (0.5, 1.0):                                      # gamma = 1: finite horizons only
        np.testing.assert_allclose(
            state_action_occupancy(mdp, pis, horizon=8, gamma=g, start=start),
            textbook_occupancy(mdp, pis, 8, g, start), rtol=1e-13, atol=1e-15)
    # infinite horizon: the limit, with the same gamma and start, terminal rows zero
    pi = pis[0]
    rho = state_action_occupancy(mdp, pi, gamma=0.5, start=start)
    assert np.all(np.isfinite(rho)) and not rho[mdp.terminal].any()
    np.testing.assert_allclose(rho, textbook_occupancy(mdp, [pi] * 80, 80, 0.5, start),
                               rtol=1e-12, atol=1e-15)


def test_absorbing_occupancy_uses_its_gamma_and_time_varying_policy():
    import warnings
    mdp = random_mdp(10, n_terminal=2)
    pis = np.random.default_rng(10).dirichlet(np.ones(3), size=(6, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # no 0/0 on the live rows either
        for g in (0.5, 1.0):
            rho = absorbing_occupancy(mdp, pis, horizon=6, gamma=g)
            assert rho.sum() == pytest.approx(sum(g ** t for t in range(6)), abs=1e-12)
            live = ~mdp.terminal
            np.testing.assert_array_equal(
                rho[live], state_action_occupancy(mdp, pis, horizon=6, gamma=g)[live])


def test_trajectory_feature_counts_names_what_is_wrong():
    from companion.core.demos import Trajectory
    from companion.core.occupancy import trajectory_feature_counts
    tau = Trajectory([0, 1], [1, 1], [0.0, 1.0], 2, True)
    with pytest.raises(ValueError, match=r"^trajectories must not be empty$"):
        trajectory_feature_counts([], np.eye(3), 0.5)
    with pytest.raises(TypeError, match=r"^trajectories must be a sequence of Trajectory "
                                        r"objects$"):
        trajectory_feature_counts([tau, "tau"], np.eye(3), 0.5)
    with pytest.raises(ValueError, match=r"^phi must be 2-dimensional, got shape \(3,\)$"):
        trajectory_feature_counts([tau], np.ones(3), 0.5)
    with pytest.raises(ValueError, match=r"^n_states must be >= 1, got 0$"):
        trajectory_feature_counts([tau], np.eye(3), 0.5, n_states=0)


def test_time_varying_policies_are_checked_with_clear_messages():
    mdp = random_mdp(0)
    pis = np.full((5, 6, 3), 1 / 3)
    with pytest.raises(ValueError, match=r"^a time-varying policy must have shape \(H, 6, 3\), "
                                         r"got \(5, 6, 2\)$"):
        state_visitation(mdp, np.full((5, 6, 2), 0.5), horizon=5)
    with pytest.raises(ValueError, match=r"^a time-varying policy \(H, S, A\) needs a finite "
                                         r"horizon$"):
        state_visitation(mdp, pis)
    with pytest.raises(ValueError, match=r"^policy covers 5 steps, fewer than horizon=7$"):
        state_visitation(mdp, pis, horizon=7)
    with pytest.raises(ValueError, match=r"^policy must sum to one along axis 2"):
        state_visitation(mdp, np.full((5, 6, 3), 0.5), horizon=5)
    with pytest.raises(ValueError, match=r"^policy must contain only finite values$"):
        state_visitation(mdp, np.full((5, 6, 3), np.nan), horizon=5)
    with pytest.raises(ValueError, match=r"^per_step needs a finite horizon$"):
        state_visitation(mdp, pis[0], per_step=True)
    with pytest.raises(ValueError, match=r"use horizon=None \(the infinite-horizon solve, "
                                         r"gamma < 1\)$"):
        state_visitation(mdp, pis[0], horizon=10**6 + 1)


def test_feature_expectations_pass_horizon_gamma_and_start_on():
    mdp = random_mdp(11, n_terminal=1)
    pi = random_policy(11, 6, 3)
    phi = np.random.default_rng(11).normal(size=(6, 2))
    start = np.eye(6)[2]
    for horizon in (4, None):
        np.testing.assert_array_equal(
            feature_expectations(mdp, pi, phi, horizon=horizon, gamma=0.5, start=2),
            state_visitation(mdp.replace(start=start), pi, horizon=horizon, gamma=0.5) @ phi)
    assert not np.allclose(state_visitation(mdp, pi, horizon=4, start=2),
                           state_visitation(mdp, pi, horizon=4))
    with pytest.raises(ValueError, match=r"^phi must be 2-dimensional, got shape \(6,\)$"):
        feature_expectations(mdp, pi, np.ones(6))
    with pytest.raises(ValueError, match=r"^phi must have one row per state \(6\), got 5$"):
        feature_expectations(mdp, pi, np.ones((5, 2)))


def test_visitation_of_a_world_whose_last_state_is_never_entered():
    # state 1 is the start and leads to 0; nothing leads to 1
    mdp = TabularMDP([[0], [0]], [0.0, 0.0], 0.9, start=1)
    np.testing.assert_array_equal(state_visitation(mdp, [0, 0], horizon=2, gamma=1.0), [2.0, 1.0])


def test_trajectory_feature_counts_with_more_features_than_states():
    from companion.core.demos import Trajectory
    from companion.core.occupancy import trajectory_feature_counts
    tau = Trajectory([0, 1], [1, 1], [0.0, 1.0], 2, True)
    phi = np.arange(12.0).reshape(3, 4)                      # 3 states, 4 features
    np.testing.assert_array_equal(trajectory_feature_counts([tau], phi, 1.0),
                                  [phi.sum(axis=0)])          # gamma = 1: plain sums
    np.testing.assert_array_equal(trajectory_feature_counts([tau], phi, 0.5, include_start=False,
                                                            n_states=3),
                                  [phi[1] + 0.5 * phi[2]])
    with pytest.raises(ValueError, match=r"^phi must have one row per state of the trajectories' "
                                         r"MDP, got 2 rows, but a trajectory visits state 2"):
        trajectory_feature_counts([tau], phi[:2], 0.5)
    with pytest.raises(ValueError, match=r"^phi must have one row per state \(n_states=4\), got 3 "
                                         r"rows$"):
        trajectory_feature_counts([tau], phi, 0.5, n_states=4)


def test_empirical_occupancy_absorbs_into_a_terminal_state_that_is_not_the_last():
    from companion.core.demos import Trajectory
    from companion.core.occupancy import empirical_occupancy
    into_1 = Trajectory([0], [1], [0.0], 1, True)
    rho = empirical_occupancy([into_1], 3, 2, gamma=0.5, absorbing_horizon=3)
    np.testing.assert_array_equal(rho, [[0.0, 1.0], [0.375, 0.375], [0.0, 0.0]])


def test_a_horizon_of_zero_counts_the_start_only():
    mdp = random_mdp(12)
    np.testing.assert_array_equal(state_visitation(mdp, random_policy(12, 6, 3), horizon=0),
                                  mdp.start_dist)
