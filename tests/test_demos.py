"""Tests for companion.core.demos: rollouts, random streams and demonstration sets."""

import numpy as np
import pytest
from scipy import stats

from companion.core.demos import (
    Demonstrations,
    Trajectory,
    collect_demonstrations,
    make_actor,
    rollout,
)
from companion.core.mdp import TabularMDP
from companion.core.planning import value_iteration
from companion.worlds.gridworld import GridWorld

UP, DOWN, LEFT, RIGHT = range(4)


def self_loop(n_actions):
    """One non-terminal state that every action leaves unchanged (episodes never end)."""
    return TabularMDP(np.zeros((1, n_actions), dtype=int), rewards=[0.0], gamma=0.9)


class FakeRRandom:
    """Duck-typed stream: ``random()`` replays a list, ``integers(n)`` cycles 0, 1, 2, ..."""

    def __init__(self, uniforms):
        self.uniforms = list(uniforms)
        self.n_random = 0
        self.n_integers = 0

    def random(self):
        u = self.uniforms[self.n_random % len(self.uniforms)]
        self.n_random += 1
        return u

    def integers(self, n):
        k = self.n_integers % n
        self.n_integers += 1
        return k


# ---------------------------------------------------------------------- rollouts


def test_expert_reaches_goal_in_eight_steps(world, expert):
    traj = rollout(world, expert, rng=0)
    assert isinstance(traj, Trajectory)
    assert len(traj) == 8
    np.testing.assert_array_equal(traj.states, [0, 5, 10, 15, 20, 21, 22, 23])
    np.testing.assert_array_equal(traj.actions, [DOWN] * 4 + [RIGHT] * 4)
    np.testing.assert_allclose(traj.rewards, [-0.1] * 7 + [10.0])
    assert traj.final_state == 24 and traj.terminated
    expected = sum(0.95 ** t * -0.1 for t in range(7)) + 0.95 ** 7 * 10
    assert traj.discounted_return(0.95) == pytest.approx(expected, abs=1e-12)


def test_step_cap(world, expert):
    traj = rollout(world, expert, rng=0, max_steps=3)
    assert len(traj) == 3
    assert not traj.terminated
    assert traj.final_state == 15
    # a cap equal to the episode length still terminates
    traj8 = rollout(world, expert, rng=0, max_steps=8)
    assert len(traj8) == 8 and traj8.terminated
    traj0 = rollout(world, expert, rng=0, max_steps=0)
    assert len(traj0) == 0 and traj0.final_state == 0 and not traj0.terminated


@pytest.mark.parametrize("start", [12, 24])
def test_start_in_terminal_state_gives_empty_trajectory(world, expert, start):
    traj = rollout(world, expert, rng=0, start=start)
    assert len(traj) == 0
    assert traj.states.dtype == np.int64 and traj.actions.dtype == np.int64
    assert traj.final_state == start and traj.terminated
    assert traj.discounted_return(0.95) == 0.0


def test_explicit_start(world, expert):
    traj = rollout(world, expert, rng=0, start=world.to_state(4, 2))
    np.testing.assert_array_equal(traj.states, [22, 23])
    assert traj.final_state == 24


def test_trap_episode_ends_in_trap(world):
    policy = np.full(25, DOWN)
    traj = rollout(world, policy, start=2)       # 2 -> 7 -> 12 (trap)
    np.testing.assert_array_equal(traj.states, [2, 7])
    np.testing.assert_allclose(traj.rewards, [-0.1, -10.0])
    assert traj.final_state == 12 and traj.terminated


def test_epsilon_one_draws_uniform_actions():
    mdp = self_loop(4)
    n = 8000
    traj = rollout(mdp, np.zeros(1, dtype=int), rng=12345, epsilon=1.0, max_steps=n)
    assert len(traj) == n
    counts = np.bincount(traj.actions, minlength=4)
    chi2 = np.sum((counts - n / 4) ** 2 / (n / 4))
    # 3 degrees of freedom: the 99.9% quantile is 16.27
    assert chi2 < stats.chi2.ppf(0.999, df=3)
    assert counts.min() > 0.2 * n                # the policy's action 0 does not dominate


def test_epsilon_zero_follows_policy_exactly():
    mdp = self_loop(4)
    traj = rollout(mdp, np.array([2]), rng=0, epsilon=0.0, max_steps=100)
    assert np.all(traj.actions == 2)


def test_epsilon_greedy_action_frequencies():
    mdp = self_loop(4)
    n = 20_000
    traj = rollout(mdp, np.array([3]), rng=7, epsilon=0.4, max_steps=n)
    # P(action 3) = 0.6 + 0.4 / 4 = 0.7; others 0.1 each
    freq = np.bincount(traj.actions, minlength=4) / n
    se = np.sqrt(0.7 * 0.3 / n)
    assert abs(freq[3] - 0.7) < 4 * se
    np.testing.assert_allclose(freq[:3], 0.1, atol=4 * np.sqrt(0.09 / n))


def test_same_seed_same_data(world, expert):
    slippery = GridWorld(slip=0.2)
    a = collect_demonstrations(slippery, expert, 20, rng=42, epsilon=0.3)
    b = collect_demonstrations(slippery, expert, 20, rng=42, epsilon=0.3)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.actions, b.actions)
    np.testing.assert_array_equal(a.episode, b.episode)
    c = collect_demonstrations(slippery, expert, 20, rng=43, epsilon=0.3)
    assert a.states.size != c.states.size or np.any(a.states != c.states)
    # a Generator seeded the same way gives the same data as the int seed
    d = collect_demonstrations(slippery, expert, 20, rng=np.random.default_rng(42), epsilon=0.3)
    np.testing.assert_array_equal(a.states, d.states)


def test_duck_typed_rng_drives_exploration(world, expert):
    # random() always 0.0 < epsilon, so every action comes from integers(4): 0, 1, 2, 3, ...
    fake = FakeRRandom([0.0])
    traj = rollout(world, expert, rng=fake, epsilon=0.5, max_steps=6)
    np.testing.assert_array_equal(traj.actions, [0, 1, 2, 3, 0, 1])
    # up (bump), down, left (bump), right, up, down
    np.testing.assert_array_equal(traj.states, [0, 0, 5, 5, 6, 1])
    assert fake.n_random == 6 and fake.n_integers == 6


def test_duck_typed_rng_not_exploring(world, expert):
    # explore only when random() < epsilon (R's runif(1) < epsilon): a draw equal to epsilon
    # does not explore
    for u in (0.99, 0.5):
        fake = FakeRRandom([u])
        traj = rollout(world, expert, rng=fake, epsilon=0.5)
        np.testing.assert_array_equal(traj.actions, [DOWN] * 4 + [RIGHT] * 4)
        assert fake.n_random == 8 and fake.n_integers == 0


def test_deterministic_run_consumes_no_random_numbers(world, expert):
    fake = FakeRRandom([0.5])
    demos = collect_demonstrations(world, expert, 3, rng=fake)
    assert demos.n_pairs == 24
    assert fake.n_random == 0 and fake.n_integers == 0


def test_stochastic_policy_matrix_frequencies():
    mdp = self_loop(3)
    pi = np.array([[0.2, 0.5, 0.3]])
    n = 20_000
    traj = rollout(mdp, pi, rng=2024, max_steps=n)
    freq = np.bincount(traj.actions, minlength=3) / n
    np.testing.assert_allclose(freq, pi[0], atol=4 * np.sqrt(0.25 / n))


def test_zero_probability_actions_are_never_taken():
    mdp = self_loop(4)
    pi = np.array([[0.0, 0.5, 0.0, 0.5]])
    traj = rollout(mdp, pi, rng=5, max_steps=5000)
    counts = np.bincount(traj.actions, minlength=4)
    assert counts[0] == 0 and counts[2] == 0
    assert counts[1] > 0 and counts[3] > 0


def test_stochastic_policy_uses_duck_typed_rng():
    mdp = self_loop(3)
    pi = np.array([[0.2, 0.5, 0.3]])
    # cdf [0.2, 0.7, 1.0]: u=0.1 -> 0, u=0.2 -> 1 (ties go right), u=0.69 -> 1, u=0.75 -> 2
    fake = FakeRRandom([0.1, 0.2, 0.69, 0.75, 0.999])
    traj = rollout(mdp, pi, rng=fake, max_steps=5)
    np.testing.assert_array_equal(traj.actions, [0, 1, 1, 2, 2])


def test_callable_policy(world, expert):
    traj = rollout(world, lambda s: expert[s], rng=0)
    np.testing.assert_array_equal(traj.states, rollout(world, expert, rng=0).states)
    always_right = rollout(world, lambda s: RIGHT, max_steps=10)
    np.testing.assert_array_equal(always_right.states, [0, 1, 2, 3, 4, 4, 4, 4, 4, 4])
    with pytest.raises(ValueError, match="action returned by policy"):
        rollout(world, lambda s: 4)
    with pytest.raises(TypeError, match="action returned by policy"):
        rollout(world, lambda s: 1.0)


def test_make_actor():
    act = make_actor([2, 0], 2, 3)
    assert act(0, None) == 2 and act(1, None) == 0
    with pytest.raises(ValueError, match="policy"):
        make_actor([0, 1, 2], 2, 3)
    with pytest.raises(ValueError, match="policy"):
        make_actor([0, 3], 2, 3)


def test_start_distribution_is_sampled():
    mdp = TabularMDP([[0], [1], [2]], rewards=[0.0, 0.0, 0.0], gamma=0.5,
                     start=[0.5, 0.0, 0.5], terminal=[2])
    demos = collect_demonstrations(mdp, [0, 0, 0], 200, rng=0, max_steps=1)
    firsts = np.array([t.final_state for t in demos.trajectories])
    assert set(np.unique(firsts)) == {0, 2}
    assert 60 < np.sum(firsts == 0) < 140


# ---------------------------------------------------------------------- demonstration sets


def test_collect_demonstrations_counts():
    world = GridWorld(slip=0.2)
    expert = value_iteration(world).policy
    demos = collect_demonstrations(world, expert, 10, rng=3, epsilon=0.15)
    lengths = [len(t) for t in demos.trajectories]
    assert demos.n_episodes == 10
    assert demos.n_pairs == sum(lengths) == demos.states.size == demos.actions.size
    np.testing.assert_array_equal(demos.episode, np.repeat(np.arange(10), lengths))
    np.testing.assert_array_equal(demos.states, np.concatenate([t.states for t in demos.trajectories]))
    np.testing.assert_array_equal(demos.actions, np.concatenate([t.actions for t in demos.trajectories]))
    assert demos.states.dtype == np.int64
    assert all(t.states[0] == 0 for t in demos.trajectories)
    # every consecutive pair within an episode is a possible transition
    from companion.core.demos import check_demonstrations
    assert check_demonstrations(demos, world) is demos


def test_collect_demonstrations_with_fixed_start(world, expert):
    demos = collect_demonstrations(world, expert, 2, rng=0, start=22)
    np.testing.assert_array_equal(demos.states, [22, 23, 22, 23])
    np.testing.assert_array_equal(demos.episode, [0, 0, 1, 1])


def test_visit_counts_and_distinct_states():
    demos = Demonstrations.from_pairs(states=[3, 0, 3, 5, 3], actions=[1, 1, 2, 0, 1])
    np.testing.assert_array_equal(demos.visit_counts(7), [1, 0, 0, 3, 0, 1, 0])
    np.testing.assert_array_equal(demos.distinct_states(), [0, 3, 5])
    with pytest.raises(ValueError, match="n_states"):
        demos.visit_counts(5)
    with pytest.raises(ValueError, match="n_states"):
        demos.visit_counts(0)


def test_from_pairs():
    demos = Demonstrations.from_pairs(np.array([0, 5, 10]), [1, 1, 3])
    assert demos.n_pairs == 3 and demos.n_episodes == 1
    np.testing.assert_array_equal(demos.episode, [0, 0, 0])
    assert demos.trajectories == []


@pytest.mark.parametrize("states, actions, exc, argname", [
    ([0, 1], [1], ValueError, "actions"),
    ([], [], ValueError, "states"),
    ([0.5, 1], [1, 1], TypeError, "states"),
    ([[0, 1]], [[1, 1]], ValueError, "states"),
])
def test_from_pairs_errors(states, actions, exc, argname):
    with pytest.raises(exc, match=argname):
        Demonstrations.from_pairs(states, actions)


def test_add_aggregates_and_offsets_episodes(world, expert):
    a = collect_demonstrations(world, expert, 2, rng=0, start=22)
    b = collect_demonstrations(world, expert, 3, rng=0, start=23)
    c = a + b
    assert c.n_pairs == a.n_pairs + b.n_pairs == 7
    np.testing.assert_array_equal(c.states, [22, 23, 22, 23, 23, 23, 23])
    np.testing.assert_array_equal(c.episode, [0, 0, 1, 1, 2, 3, 4])
    assert c.n_episodes == 5
    assert len(c.trajectories) == 5
    p = Demonstrations.from_pairs([1], [0]) + Demonstrations.from_pairs([2, 3], [0, 0])
    np.testing.assert_array_equal(p.episode, [0, 1, 1])
    assert p.n_episodes == 2
    with pytest.raises(TypeError):
        a + [1, 2]


def test_n_episodes_after_adding_pairs_to_trajectories(world, expert):
    a = collect_demonstrations(world, expert, 3, rng=0)
    b = Demonstrations.from_pairs([0, 5], [1, 1])
    c = a + b
    assert np.unique(c.episode).size == 4
    assert c.n_episodes == 4


def test_add_keeps_episode_ids_aligned_with_trajectories(world, expert):
    t_long = rollout(world, expert, start=0, max_steps=2)
    t_empty = rollout(world, expert, start=24)             # starts in the goal: no pairs
    t_other = rollout(world, expert, start=22)
    left = Demonstrations.from_trajectories([t_long, t_empty])
    right = Demonstrations.from_trajectories([t_other])
    combined = left + right
    together = Demonstrations.from_trajectories([t_long, t_empty, t_other])
    np.testing.assert_array_equal(combined.episode, together.episode)


def test_from_trajectories_with_empty_episode(world, expert):
    t_empty = rollout(world, expert, start=24)
    demos = Demonstrations.from_trajectories([t_empty, rollout(world, expert, start=23)])
    np.testing.assert_array_equal(demos.states, [23])
    np.testing.assert_array_equal(demos.episode, [1])
    assert demos.n_episodes == 2


@pytest.mark.parametrize("call, exc, argname", [
    (lambda w, p: collect_demonstrations(w, p, 0), ValueError, "n_episodes"),
    (lambda w, p: collect_demonstrations(w, p, 2.0), TypeError, "n_episodes"),
    (lambda w, p: collect_demonstrations(w, p, 2, epsilon=1.5), ValueError, "epsilon"),
    (lambda w, p: collect_demonstrations(w, p, 2, epsilon=-0.1), ValueError, "epsilon"),
    (lambda w, p: collect_demonstrations(w, p, 2, rng="seed"), TypeError, "rng"),
    (lambda w, p: collect_demonstrations(w, p, 2, rng=np.random.RandomState(0)), TypeError, "rng"),
    (lambda w, p: collect_demonstrations(w, p, 2, max_steps=-1), ValueError, "max_steps"),
    (lambda w, p: collect_demonstrations(w, p, 2, start=25), ValueError, "start"),
    (lambda w, p: collect_demonstrations("world", p, 2), TypeError, "mdp"),
    (lambda w, p: collect_demonstrations(w, p[:5], 2), ValueError, "policy"),
    (lambda w, p: rollout(w, p, epsilon=2.0), ValueError, "epsilon"),
    (lambda w, p: rollout(w, p, rng=1.5), TypeError, "rng"),
    (lambda w, p: rollout(w, p, start=-1), ValueError, "start"),
    (lambda w, p: rollout(w, p, max_steps=2.5), TypeError, "max_steps"),
    (lambda w, p: rollout(None, p), TypeError, "mdp"),
    (lambda w, p: rollout(w, np.full((25, 4), 0.3)), ValueError, "policy"),
    (lambda w, p: Demonstrations.from_trajectories([]), ValueError, "trajectories"),
    (lambda w, p: Demonstrations.from_trajectories([1, 2]), TypeError, "trajectories"),
])
def test_bad_input_names_the_argument(world, expert, call, exc, argname):
    with pytest.raises(exc, match=argname):
        call(world, expert)


# ---------------------------------------------------------------------- intended labels (DART)
def test_intended_labels_clean_and_noisy():
    from companion.worlds.corridor import Corridor
    c = Corridor()
    expert = c.expert_policy()
    clean = collect_demonstrations(c, expert, 10, rng=0, max_steps=20, labels="intended")
    assert clean.n_pairs == 200 and c.on_rope[clean.states].all()
    assert np.array_equal(clean.actions, expert[clean.states])
    noisy = collect_demonstrations(c, expert, 200, rng=0, max_steps=50, labels="intended",
                                   label_noise=1.0)
    assert c.on_rope[noisy.states].all()            # label noise does not move the walker
    freq = np.bincount(noisy.actions, minlength=3) / noisy.n_pairs
    assert np.allclose(freq, 1 / 3, atol=0.02)
    dart = collect_demonstrations(c, expert, 20, rng=0, max_steps=50, epsilon=0.3,
                                  labels="intended")
    assert (~c.on_rope[dart.states]).any()          # the injected noise reaches the ground ...
    assert np.array_equal(dart.actions, expert[dart.states])   # ... and is labelled by the expert
    executed = np.concatenate([t.actions for t in dart.trajectories])
    assert (executed != dart.actions).any()         # the trajectories keep what was executed
    rec = collect_demonstrations(c, expert, 15, rng=0, max_steps=3, labels="intended",
                                 starts=c.ground_states)
    firsts = np.array([t.states[0] for t in rec.trajectories])
    assert (~c.on_rope[firsts]).all()


def test_collector_validation():
    from companion.worlds.corridor import Corridor
    c = Corridor(length=3)
    expert = c.expert_policy()
    with pytest.raises(ValueError, match="n_episodes"):
        collect_demonstrations(c, expert, 0)
    with pytest.raises(ValueError, match="label_noise"):
        collect_demonstrations(c, expert, 1, label_noise=1.5)
    with pytest.raises(ValueError, match="epsilon"):
        collect_demonstrations(c, expert, 1, epsilon=-0.1)
    with pytest.raises(ValueError, match="starts"):
        collect_demonstrations(c, expert, 1, starts=[])
    with pytest.raises(ValueError, match="start"):
        collect_demonstrations(c, expert, 1, start=0, starts=[0, 1])
    with pytest.raises(ValueError, match="policy"):
        collect_demonstrations(c, np.eye(3)[expert], 1, labels="intended")
    with pytest.raises(ValueError, match="labels"):
        collect_demonstrations(c, expert, 1, labels="meant")


# ---------------------------------------------------------------------- demonstrations against the MDP
@pytest.mark.parametrize("states, actions", [([-1, 0], [1, 1]), ([0, 1], [1, -3])])
def test_negative_indices_are_refused(states, actions):
    # -1 used to index the last state silently
    with pytest.raises(ValueError, match="non-negative"):
        Demonstrations.from_pairs(states, actions)


def test_demonstrations_from_another_mdp_are_refused(world, expert):
    from companion.core.demos import check_demonstrations
    big = GridWorld(shape=(6, 6))
    demos = collect_demonstrations(big, value_iteration(big).policy, 2, rng=0)
    with pytest.raises(ValueError, match="demos holds state .* the MDP has 25 states"):
        check_demonstrations(demos, world)
    with pytest.raises(ValueError, match="action 7"):
        check_demonstrations(Demonstrations.from_pairs([0, 1], [1, 7]), world)
    with pytest.raises(TypeError, match="demos"):
        check_demonstrations([0, 1], world)
    ok = collect_demonstrations(world, expert, 2, rng=0)
    assert check_demonstrations(ok, world) is ok


def test_demonstrations_through_a_wall_are_refused(world, expert):
    from companion.core.demos import check_demonstrations
    demos = collect_demonstrations(world, expert, 1, rng=0)        # 0 -> 5 -> 10 -> ... (down)
    walled = GridWorld(walls=[(2, 0)])
    with pytest.raises(ValueError, match="from state 5 action 1 leads to state 10"):
        check_demonstrations(demos, walled)
    # the same states with noise-free labels but executed noisy actions: checked on execution
    dart = collect_demonstrations(world, expert, 3, rng=0, epsilon=0.5, labels="intended")
    assert check_demonstrations(dart, world) is dart


def test_negative_seed_names_the_argument(world, expert):
    with pytest.raises(ValueError, match="rng"):
        rollout(world, expert, rng=-1)
    with pytest.raises(ValueError, match="rng"):
        collect_demonstrations(world, expert, 1, rng=-5)


def test_one_start_rule_for_every_caller(world, expert):
    from companion.core.demos import draw_start
    starts = world.nonterminal_states
    # a set of starts draws one rng.integers(len(starts)), in the order given
    for seed in range(5):
        want = int(starts[np.random.default_rng(seed).integers(starts.size)])
        assert draw_start(world, seed, starts=starts) == want
        assert rollout(world, expert, seed, starts=starts).states[0] == want
        assert collect_demonstrations(world, expert, 1, seed, starts=starts).states[0] == want
    # one start, or a point-mass start distribution, draws nothing
    fake = FakeRRandom([0.5])
    assert draw_start(world, fake, start=3) == 3 and draw_start(world, fake) == 0
    assert draw_start(world, fake, starts=[7]) == 7
    assert fake.n_random == fake.n_integers == 0


def test_a_start_distribution_is_drawn_by_inversion(world, expert):
    from companion.core.demos import draw_start, uniform_start
    starts = world.nonterminal_states
    dist = uniform_start(starts, world.n_states)
    for seed in range(5):
        u = np.random.default_rng(seed).random()
        want = int(starts[int(u * starts.size)])                # inversion of one uniform
        assert draw_start(world, seed, start=dist) == want
        assert draw_start(world.replace(start=dist), seed) == want     # = the MDP's own start
    with pytest.raises(ValueError, match="start"):
        draw_start(world, 0, start=np.ones(25))
