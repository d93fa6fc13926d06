"""Tests for companion.cloning: behavioural cloning with scikit-learn classifiers."""

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.linear_model import LogisticRegression
from sklearn.tree import DecisionTreeClassifier
from sklearn.utils.validation import check_is_fitted

from companion.cloning import BehaviouralCloning
from companion.demos import Demonstrations, collect_demonstrations, rollout
from companion.features import onehot_states, row_col_onehot

UP, DOWN, LEFT, RIGHT = range(4)


@pytest.fixture(scope="module")
def all_start_demos(world, expert):
    """One expert episode from every non-terminal start."""
    trajs = [rollout(world, expert, start=s) for s in world.nonterminal_states]
    return Demonstrations.from_trajectories(trajs)


def test_tree_on_onehot_states_reproduces_expert_everywhere_demonstrated(world, expert,
                                                                         all_start_demos):
    bc = BehaviouralCloning(onehot_states(world), classifier=DecisionTreeClassifier(random_state=0))
    assert bc.fit(all_start_demos) is bc
    seen = all_start_demos.distinct_states()
    np.testing.assert_array_equal(seen, world.nonterminal_states)
    np.testing.assert_array_equal(bc.policy_[seen], expert[seen])
    assert bc.policy_.shape == (world.n_states,)
    assert bc.policy_.dtype == np.int64
    np.testing.assert_array_equal(bc.classes_, [DOWN, RIGHT])


def test_clone_from_start_episodes_copies_the_visited_states(world, expert):
    demos = collect_demonstrations(world, expert, 5, rng=0)
    bc = BehaviouralCloning(onehot_states(world),
                            classifier=DecisionTreeClassifier(random_state=0)).fit(demos)
    seen = demos.distinct_states()
    np.testing.assert_array_equal(seen, [0, 5, 10, 15, 20, 21, 22, 23])
    np.testing.assert_array_equal(bc.policy_[seen], expert[seen])
    np.testing.assert_array_equal(bc.predict(seen), expert[seen])
    # a clone only ever picks an action it saw
    assert set(np.unique(bc.policy_)) <= set(bc.classes_.tolist())


def test_fit_on_arrays_equals_fit_on_demonstrations(world, all_start_demos):
    phi = onehot_states(world)
    a = BehaviouralCloning(phi, classifier=DecisionTreeClassifier(random_state=0)).fit(all_start_demos)
    b = BehaviouralCloning(phi, classifier=DecisionTreeClassifier(random_state=0)).fit(
        all_start_demos.states, all_start_demos.actions)
    np.testing.assert_array_equal(a.policy_, b.policy_)


def test_logistic_regression_on_row_col_features(world):
    demos = Demonstrations.from_pairs(states=[0, 5, 10, 0], actions=[1, 1, 3, 1])
    bc = BehaviouralCloning(row_col_onehot(world),
                            classifier=LogisticRegression(C=1e4, max_iter=1000)).fit(demos)
    np.testing.assert_array_equal(bc.classes_, [1, 3])
    np.testing.assert_array_equal(bc.predict([0, 5, 10]), [1, 1, 3])


def test_predict_indexes_the_policy(world, all_start_demos):
    bc = BehaviouralCloning(onehot_states(world),
                            classifier=DecisionTreeClassifier(random_state=0)).fit(all_start_demos)
    states = np.array([3, 3, 0, 23])
    np.testing.assert_array_equal(bc.predict(states), bc.policy_[states])
    with pytest.raises(ValueError, match="states"):
        bc.predict([25])


def test_policy_matrix_zero_for_undemonstrated_actions(world, all_start_demos):
    bc = BehaviouralCloning(row_col_onehot(world),
                            classifier=LogisticRegression(max_iter=1000)).fit(all_start_demos)
    pm = bc.policy_matrix(4)
    assert pm.shape == (25, 4)
    np.testing.assert_array_equal(pm[:, [UP, LEFT]], 0.0)          # never demonstrated
    np.testing.assert_allclose(pm.sum(axis=1), 1.0)
    assert np.all(pm[:, [DOWN, RIGHT]] > 0)
    # the most probable action is the clone's deterministic choice
    np.testing.assert_array_equal(pm.argmax(axis=1), bc.policy_)


def test_policy_matrix_of_a_tree_is_one_hot(world, all_start_demos):
    bc = BehaviouralCloning(onehot_states(world),
                            classifier=DecisionTreeClassifier(random_state=0)).fit(all_start_demos)
    pm = bc.policy_matrix(4)
    seen = all_start_demos.distinct_states()
    np.testing.assert_array_equal(pm[seen], np.eye(4)[bc.policy_[seen]])


def test_template_classifier_is_not_fitted(world, all_start_demos):
    template = DecisionTreeClassifier(random_state=0)
    bc = BehaviouralCloning(onehot_states(world), classifier=template).fit(all_start_demos)
    check_is_fitted(bc.classifier_)
    with pytest.raises(NotFittedError):
        check_is_fitted(template)
    assert bc.classifier_ is not template


class PredictOnly:
    """A classifier with fit and predict but no predict_proba: always the first label."""

    def fit(self, X, y):
        self.label = int(y[0])
        return self

    def predict(self, X):
        return np.full(len(X), self.label)


def test_duck_typed_classifier_and_missing_predict_proba(world):
    demos = Demonstrations.from_pairs([0, 1], [3, 1])
    bc = BehaviouralCloning(onehot_states(world), classifier=PredictOnly()).fit(demos)
    np.testing.assert_array_equal(bc.policy_, np.full(25, 3))
    with pytest.raises(TypeError, match="predict_proba"):
        bc.policy_matrix(4)


class NoFit:
    def predict(self, X):
        return np.zeros(len(X), int)


@pytest.mark.parametrize("make, exc, pattern", [
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=NoFit()).fit(
        Demonstrations.from_pairs([0], [1])), TypeError, "classifier"),
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=object()).fit(
        Demonstrations.from_pairs([0], [1])), TypeError, "classifier"),
    # a demonstration set whose only episode starts in the goal holds no pairs
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=DecisionTreeClassifier()).fit(
        Demonstrations.from_trajectories([rollout(w, e, start=24)])), ValueError, "demos"),
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=DecisionTreeClassifier()).fit(
        np.array([], dtype=int), np.array([], dtype=int)), ValueError, "demos"),
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=DecisionTreeClassifier()).fit(
        [0, 1]), ValueError, "actions"),
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=DecisionTreeClassifier()).fit(
        Demonstrations.from_pairs([0], [1]), actions=[1]), ValueError, "actions"),
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=DecisionTreeClassifier()).fit(
        [0, 1], [1]), ValueError, "actions"),
    (lambda w, e: BehaviouralCloning(onehot_states(w), classifier=DecisionTreeClassifier()).fit(
        [0, 30], [1, 1]), ValueError, "states"),
    (lambda w, e: BehaviouralCloning(np.eye(5), classifier=DecisionTreeClassifier()).fit(
        Demonstrations.from_pairs([0, 7], [1, 1])), ValueError, "features"),
    (lambda w, e: BehaviouralCloning(np.ones(25), classifier=DecisionTreeClassifier()).fit(
        Demonstrations.from_pairs([0], [1])), ValueError, "features"),
])
def test_fit_errors(world, expert, make, exc, pattern):
    with pytest.raises(exc, match=pattern):
        make(world, expert)


def test_predict_and_policy_matrix_before_fit_raise(world):
    bc = BehaviouralCloning(onehot_states(world), classifier=DecisionTreeClassifier())
    with pytest.raises(RuntimeError, match="fit"):
        bc.predict([0])
    with pytest.raises(RuntimeError, match="fit"):
        bc.policy_matrix(4)


def test_default_classifier_is_the_r_glm(world):
    pytest.importorskip("companion.rstats")
    demos = Demonstrations.from_pairs(states=[0, 5, 10, 0], actions=[1, 1, 3, 1])
    bc = BehaviouralCloning(row_col_onehot(world)).fit(demos)
    np.testing.assert_array_equal(bc.classes_, [1, 3])
    np.testing.assert_array_equal(bc.policy_[[0, 5, 10]], [1, 1, 3])


def test_cloning_is_a_scikit_learn_estimator(world, all_start_demos):
    from sklearn.base import clone
    bc = BehaviouralCloning(onehot_states(world), DecisionTreeClassifier(random_state=0, max_depth=3))
    assert bc.get_params()["classifier__max_depth"] == 3
    twin = clone(bc).set_params(classifier__max_depth=None)
    assert twin.classifier.max_depth is None and bc.classifier.max_depth == 3
    before = bc.get_params(deep=False)
    bc.fit(all_start_demos)
    assert bc.get_params(deep=False) == before and bc.classifier is before["classifier"]


@pytest.mark.parametrize("make, exc, pattern", [
    # the classifier's class instead of an instance
    (lambda w: BehaviouralCloning(onehot_states(w), DecisionTreeClassifier).fit(
        Demonstrations.from_pairs([0], [1])), TypeError, "instance.*DecisionTreeClassifier()"),
    # one class: logistic regression cannot be fitted, and says so in our words
    (lambda w: BehaviouralCloning(onehot_states(w), LogisticRegression()).fit(
        Demonstrations.from_pairs([0, 1], [1, 1])), ValueError, "single action"),
    (lambda w: BehaviouralCloning(onehot_states(w), DecisionTreeClassifier()).fit(
        [0, 1], [1, -2]), ValueError, "actions"),
    (lambda w: BehaviouralCloning(onehot_states(w), DecisionTreeClassifier()).fit(
        [0, 1], [1, 4], mdp=w), ValueError, "actions"),
    (lambda w: BehaviouralCloning(onehot_states(w), DecisionTreeClassifier()).fit(
        Demonstrations.from_pairs([0, 1], [1, 9]), mdp=w), ValueError, "action 9"),
])
def test_bad_inputs_get_clear_errors(world, make, exc, pattern):
    with pytest.raises(exc, match=pattern):
        make(world)


def test_one_class_is_fine_for_a_classifier_that_accepts_it(world):
    bc = BehaviouralCloning(onehot_states(world), DecisionTreeClassifier()).fit(
        Demonstrations.from_pairs([0, 1], [1, 1]))
    assert set(bc.policy_.tolist()) == {1}
