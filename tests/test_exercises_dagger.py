"""The claims of the DAgger page's exercise solutions, re-checked on other seeds."""

import numpy as np
import pytest
from sklearn.tree import DecisionTreeClassifier

from companion.core.demos import rollout
from companion.core.planning import value_iteration
from companion.studies.dagger import dagger_vs_cloning, tightrope_dagger
from companion.worlds.corridor import Corridor
from companion.worlds.features import row_col_onehot
from companion.worlds.gridworld import source_gridworld

HORIZONS = np.unique(np.round(np.geomspace(5, 500, 21)).astype(int))


def test_ex1_telescoping_example_by_enumeration():
    # One state, a_1 costs 0 and a_2 costs 1; expert takes a_1, learner a_2 with prob. q.
    for q in (0.1, 0.35, 1.0):
        for T in (1, 2, 5):
            learner_cost = T * q                   # expected cost, step by step
            rhs = sum(q * 1.0 for _ in range(T))   # Q^E_t(s, a_2) - V^E_t(s) = 1
            assert np.isclose(learner_cost, rhs)


def test_ex2_mixing_sum_is_bounded_for_geometric_schedules():
    for p in (0.5, 0.8, 0.9):
        for T in (10, 100, 1000):
            n0 = np.floor(np.log(T) / np.log(1 / p))
            for N in (5, 50, 500):
                total = sum(min(1.0, T * p ** i) for i in range(1, N + 1))
                assert total <= n0 + 1 / (1 - p) + 1e-12
                assert total < (1 + np.log(T)) / (1 - p)          # the page's form
    # beta_i = 1/i decays but its sum grows: about T (1 + log(N / T)) for N > T
    for T in (10, 100):
        for N in (10 * T, 100 * T):
            total = sum(min(1.0, T / i) for i in range(1, N + 1))
            assert abs(total / (T * (1 + np.log(N / T))) - 1) < 0.05
    # and the coupling bound 1 - (1 - beta)^(t - 1) <= min(1, T beta)
    for beta in (0.0, 0.01, 0.3, 1.0):
        for T in (1, 10, 100):
            assert all(1 - (1 - beta) ** (t - 1) <= min(1.0, T * beta) + 1e-12
                       for t in range(1, T + 1))


def test_ex3_queries_with_the_expert_always_acting_match_the_route_lengths():
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    lengths = np.array([len(rollout(world, expert, start=int(s), max_steps=50).states)
                        for s in world.nonterminal_states])
    res = dagger_vs_cloning(world, expert, row_col_onehot(world),
                            DecisionTreeClassifier(random_state=0), range(20, 26),
                            beta=lambda i: 1.0, n_initial=10, n_iter=8, episodes_per_iter=5,
                            control=False)
    predicted = 8 * 5 * lengths.mean()
    assert abs(res.n_queries[:, -1].mean() / predicted - 1) < 0.2


@pytest.mark.parametrize("seed", [5, 6])
def test_ex4_one_round_makes_the_tightrope_linear(seed):
    run = tightrope_dagger(Corridor(), HORIZONS, seed=seed, n_iter=1)
    assert run.dagger_curve.slope < 1.1
    assert run.dagger_curve.gaps[-1] < run.bc_curve.gaps[-1] / 50
