"""Tests for companion.soft beyond those in test_maxent.py: convergence and the fast backup."""

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from companion.mdp import TabularMDP
from companion.soft import soft_value_iteration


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
