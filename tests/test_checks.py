"""Tests for companion.core.checks: the shared argument checks and the convergence warning."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.svm import SVC

from companion.core.checks import (
    check_classifier,
    check_features,
    check_gamma,
    check_reward,
    check_seed,
    warn_not_converged,
)

# ---------------------------------------------------------------------- gamma


@pytest.mark.parametrize("gamma", [0, 0.0, 0.5, 0.999999, np.float32(0.9)])
def test_check_gamma_accepts_discounts_in_zero_one(gamma):
    assert check_gamma(gamma) == pytest.approx(float(gamma))
    assert isinstance(check_gamma(gamma), float)


@pytest.mark.parametrize("gamma, exc", [
    (1.0, ValueError), (1, ValueError), (-0.1, ValueError), (1.5, ValueError),
    (np.nan, ValueError), (np.inf, ValueError), ("0.9", TypeError), (None, TypeError),
    (True, TypeError), ([0.9], TypeError),
])
def test_check_gamma_rejects_bad_discounts_naming_the_argument(gamma, exc):
    with pytest.raises(exc, match="discount"):
        check_gamma(gamma, "discount")


def test_check_gamma_allows_one_only_for_a_finite_horizon():
    assert check_gamma(1.0, finite_horizon=True) == 1.0
    with pytest.raises(ValueError, match=r"gamma must be < 1"):
        check_gamma(1.0)
    with pytest.raises(ValueError, match="gamma"):
        check_gamma(1.01, finite_horizon=True)


# ---------------------------------------------------------------------- seeds


@pytest.mark.parametrize("seed", [None, 0, 7, np.int64(3), 2**40])
def test_check_seed_accepts_none_and_non_negative_ints(seed):
    assert check_seed(seed) == seed


@pytest.mark.parametrize("seed, exc", [
    (-1, ValueError), (1.5, TypeError), (2.0, TypeError), ("3", TypeError), (True, TypeError),
    (np.random.default_rng(0), TypeError),
])
def test_check_seed_rejects_bad_seeds_naming_the_argument(seed, exc):
    with pytest.raises(exc, match="random_state"):
        check_seed(seed, "random_state")


# ---------------------------------------------------------------------- features


def test_check_features_returns_a_float_matrix():
    phi = check_features(np.eye(3, dtype=int), 3)
    assert phi.dtype == float and phi.shape == (3, 3)
    assert check_features([1, 2, 3], 3).shape == (3, 1)         # one feature per state


@pytest.mark.parametrize("features, exc", [
    (np.eye(4), ValueError),                    # wrong number of rows
    (np.zeros((3, 0)), ValueError),             # no feature
    (np.zeros((3, 2, 1)), ValueError),          # 3-D
    ([[0.0, np.nan]] * 3, ValueError),          # not finite
    ([["a", "b"]] * 3, TypeError),              # not numeric
])
def test_check_features_rejects_bad_matrices_naming_the_argument(features, exc):
    with pytest.raises(exc, match="phi"):
        check_features(features, 3, "phi")


# ---------------------------------------------------------------------- rewards


def test_check_reward_keeps_the_shape_it_is_given():
    assert check_reward([0, 1, 2], 3, 2).shape == (3,)
    r = check_reward(np.ones((3, 2), int), 3, 2)
    assert r.shape == (3, 2) and r.dtype == float


@pytest.mark.parametrize("reward, exc", [
    (np.zeros(4), ValueError), (np.zeros((3, 3)), ValueError), (np.zeros((2, 3)), ValueError),
    (np.zeros((3, 2, 1)), ValueError), ([0.0, np.inf, 0.0], ValueError), (["x"] * 3, TypeError),
    (np.float64(1.0), ValueError),
])
def test_check_reward_rejects_bad_rewards_naming_the_argument(reward, exc):
    with pytest.raises(exc, match="learned_reward"):
        check_reward(reward, 3, 2, "learned_reward")


# ---------------------------------------------------------------------- classifiers


def test_check_classifier_accepts_instances():
    clf = LogisticRegression()
    assert check_classifier(clf) is clf
    assert check_classifier(clf, proba=True) is clf
    assert check_classifier(SVC()) is not None                     # predict is enough


def test_check_classifier_rejects_a_class_with_a_clear_message():
    with pytest.raises(TypeError, match=r"model must be a classifier instance.*LogisticRegression\(\)"):
        check_classifier(LogisticRegression, "model")


def test_check_classifier_requires_the_methods_it_needs():
    with pytest.raises(TypeError, match=r"classifier .*lacks predict_proba"):
        check_classifier(SVC(), proba=True)          # SVC hides predict_proba unless probability=True
    with pytest.raises(TypeError, match=r"clf .*lacks fit, predict"):
        check_classifier(object(), "clf")
    with pytest.raises(TypeError, match="lacks predict"):
        check_classifier(type("FitOnly", (), {"fit": lambda self, X, y: self})(), "clf")


# ---------------------------------------------------------------------- convergence


def test_warn_not_converged_is_sklearns_convergence_warning():
    with pytest.warns(ConvergenceWarning, match=r"solver stopped at max_iter=5 without converging: try more"):
        warn_not_converged("solver", 5, "try more")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_not_converged("solver", 5)
    assert len(caught) == 1 and issubclass(caught[0].category, UserWarning)


# ----------------------------------------------------------------- the robustness check's perturbation
from companion.core import checks as _checks  # noqa: E402


def test_no_perturbation_unless_the_variable_is_set(monkeypatch):
    monkeypatch.delenv(_checks.PERTURB_ENV, raising=False)
    x = np.array([0.1, 0.2, 0.3])
    assert _checks.perturbation_scale() == 0.0
    np.testing.assert_array_equal(_checks.as_float_array(x, "x"), x)


def test_perturbation_moves_values_in_their_last_bits_only(monkeypatch):
    monkeypatch.setenv(_checks.PERTURB_ENV, "1e-12")
    monkeypatch.setattr(_checks, "_perturb_rng", None)
    x = np.array([[0.0, 1.0, -3.5], [2.0, 0.0, 1e-300]])
    y = _checks.as_float_array(x, "x")
    assert y.shape == x.shape and not np.array_equal(x, y)
    np.testing.assert_array_equal(y == 0.0, x == 0.0)          # zeros and signs are kept
    np.testing.assert_array_equal(np.sign(y), np.sign(x))
    assert np.all(np.abs(y - x) <= 1e-12 * np.abs(x))
    monkeypatch.setattr(_checks, "_perturb_rng", None)           # a fixed seed: the same draws
    np.testing.assert_array_equal(_checks.as_float_array(x, "x"), y)


def test_an_mdps_own_definition_is_not_perturbed(monkeypatch):
    monkeypatch.setenv(_checks.PERTURB_ENV, "1e-12")
    probs = np.array([0.25, 0.75])
    np.testing.assert_array_equal(_checks.as_float_array(probs, "probs", exact=True), probs)
    np.testing.assert_array_equal(_checks.check_distribution(probs, "probs"), probs)
    from companion.worlds import GridWorld
    assert GridWorld().is_deterministic                      # its ones stay exactly one
    np.testing.assert_array_equal(GridWorld(slip=0.2).probs.sum(axis=-1), 1.0)


@pytest.mark.parametrize("value", ["abc", "-1e-12", "0.5"])
def test_a_bad_perturbation_setting_is_named(monkeypatch, value):
    monkeypatch.setenv(_checks.PERTURB_ENV, value)
    with pytest.raises(ValueError, match=_checks.PERTURB_ENV):
        _checks.as_float_array([1.0], "x")
