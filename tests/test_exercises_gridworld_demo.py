"""The claims of the gridworld demo page's exercise solutions, re-checked on other seeds.

The page's solutions run on numpy seeds 0-199 (exercise 1) and on the page's own data set
(exercises 2 and 3); here other seeds must lead to the same conclusions.
"""

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.neighbors import KNeighborsClassifier
from sklearn.tree import DecisionTreeClassifier

from companion.cloning import BehaviouralCloning
from companion.demos import collect_demonstrations
from companion.evaluation import evaluate_policy
from companion.features import onehot_states, row_col_onehot
from companion.planning import value_iteration
from companion.rstats import OneVsRestGLM, RRandom
from companion.studies.gridworld_demo import cloning_sweep
from companion.worlds.gridworld import source_gridworld

ABOVE_TRAP = 7          # row 2, column 3: the expert's one right turn off the bottom row
RIGHT = 3


@pytest.fixture(scope="module")
def setting():
    world = source_gridworld()
    expert = value_iteration(world, tol=1e-8, terminal_value="reward").policy
    return world, expert, row_col_onehot(world)


def test_ex1_more_data_helps_on_average_but_no_clone_matches_the_expert(setting):
    world, expert, phi = setting
    sweep = cloning_sweep(world, expert, phi, [10, 160], seeds=range(3000, 3012),
                          epsilon=0.15, max_steps=50, classifier=OneVsRestGLM())
    mean10, mean160 = sweep.success.mean(axis=1)
    assert mean160 > mean10
    assert np.all(sweep.success[1] < 1.0)
    acc = sweep.accuracy.mean(axis=1)
    assert abs(acc[0] - acc[1]) < 0.02


def test_ex2_an_integer_seed_is_numpy_stream_not_r_stream(setting):
    world, expert, _ = setting
    for seed in (1, 7, 42, 123):
        d_np = collect_demonstrations(world, expert, 40, seed, epsilon=0.15, max_steps=50)
        d_r = collect_demonstrations(world, expert, 40, RRandom(seed), epsilon=0.15,
                                     max_steps=50)
        assert d_np.n_pairs != d_r.n_pairs or not np.array_equal(d_np.states, d_r.states)
    d42 = collect_demonstrations(world, expert, 40, 42, epsilon=0.15, max_steps=50)
    assert d42.n_pairs == 368                      # the number the page's note quotes


def test_ex3_no_classifier_turns_right_where_the_data_never_go(setting):
    world, expert, phi = setting
    coords = np.array([world.to_rc(s) for s in range(world.n_states)], dtype=float)
    checked = 0
    for seed in range(1, 14):
        demos = collect_demonstrations(world, expert, 40, seed, epsilon=0.15, max_steps=50)
        if ABOVE_TRAP in demos.states:
            continue
        checked += 1
        for features, classifier in [
                (phi, LogisticRegression(max_iter=1000)),
                (onehot_states(world.n_states), LogisticRegression(max_iter=1000)),
                (coords, DecisionTreeClassifier(random_state=0)),
                (coords, KNeighborsClassifier(n_neighbors=1))]:
            policy = BehaviouralCloning(features, classifier).fit(demos).policy_
            assert policy[ABOVE_TRAP] != RIGHT
            assert evaluate_policy(world, policy, max_steps=50).success_rate < 1.0
    assert checked >= 5


def test_ex6_the_port_sometimes_keeps_an_aliased_column_and_then_never_converges(setting):
    """... and which fits do depends on the order of the pairs, not only on the data."""
    world, expert, phi = setting
    extra = stalled = flipped = 0
    for seed in range(300, 316):
        d = collect_demonstrations(world, expert, 160, np.random.default_rng([seed, 160]),
                                   epsilon=0.15, max_steps=50)
        X = phi[d.states]
        rank = np.linalg.matrix_rank(np.column_stack([np.ones(len(X)), X]))
        port = OneVsRestGLM().fit(X, d.actions)
        grouped = OneVsRestGLM(solver="grouped").fit(X, d.actions)
        assert np.all(grouped.rank_ == rank) and np.all(grouped.converged_)
        assert np.all(port.rank_ <= rank + 1)
        over = port.rank_ > rank
        extra += int(over.sum())
        stalled += int((~port.converged_[over]).sum())
        np.testing.assert_array_equal(port.predict(phi)[~world.terminal],
                                      grouped.predict(phi)[~world.terminal])
        # the same pairs in reverse order: rounding, not the data, decides the extra column
        backwards = OneVsRestGLM().fit(X[::-1], d.actions[::-1])
        flipped += int(np.sum((backwards.rank_ > rank) != over))
        np.testing.assert_array_equal(backwards.predict(phi)[~world.terminal],
                                      port.predict(phi)[~world.terminal])
    assert extra > 0 and stalled == extra
    assert flipped > 0
