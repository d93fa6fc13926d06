"""Behavioural cloning: imitation as supervised learning.

The demonstrations are a labelled data set (input ``phi(s)``, label ``a``) and the policy is a
classifier fitted to it (Pomerleau 1989; the reduction analysed by Ross & Bagnell 2010). Any
object with ``fit(X, y)`` and ``predict(X)`` is a valid policy class: scikit-learn estimators as
they are, or :class:`companion.rstats.OneVsRestGLM`, the source chapter's one-vs-rest logistic
regression reproduced the way R's ``glm`` fits it.
"""

from __future__ import annotations

import copy

import numpy as np

from ._checks import as_float_array, as_index_array, check_int
from .demos import Demonstrations

__all__ = ["BehaviouralCloning"]


class BehaviouralCloning:
    """Fit a classifier from state features to expert actions; read off a tabular policy.

    Parameters
    ----------
    features : array (S, k)
        Feature map, row ``s`` is ``phi(s)`` (see :mod:`companion.features`).
    classifier : object with ``fit`` and ``predict``, optional
        Copied before fitting, so one template can be reused. Default:
        :class:`companion.rstats.OneVsRestGLM`.

    Attributes
    ----------
    classifier_ : the fitted classifier
    policy_ : ndarray of int (S,)
        The clone's action in every state, including states never demonstrated.
    classes_ : ndarray
        Actions seen in the demonstrations (a clone can only ever pick one of these).

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> from companion.features import row_col_onehot
    >>> from companion.demos import Demonstrations
    >>> world = GridWorld()
    >>> demos = Demonstrations.from_pairs(states=[0, 5, 10, 0], actions=[1, 1, 3, 1])
    >>> bc = BehaviouralCloning(row_col_onehot(world)).fit(demos)
    >>> bc.classes_.tolist(), int(bc.policy_[0])
    ([1, 3], 1)
    """

    def __init__(self, features, classifier=None):
        self.features = features
        self.classifier = classifier

    def fit(self, demos, actions=None):
        """Fit on a :class:`Demonstrations` set (or on ``states, actions`` arrays)."""
        phi = as_float_array(self.features, "features", ndim=2)
        if isinstance(demos, Demonstrations):
            if actions is not None:
                raise ValueError("actions must be omitted when demos is a Demonstrations set")
            states, acts = demos.states, demos.actions
        else:
            if actions is None:
                raise ValueError("actions is required when demos is an array of states")
            states = as_index_array(demos, "states", n=phi.shape[0], ndim=1)
            acts = as_index_array(actions, "actions", ndim=1)
        if states.size == 0:
            raise ValueError("demos must contain at least one state-action pair")
        if states.max() >= phi.shape[0]:
            raise ValueError(f"demos mention state {states.max()} but features has {phi.shape[0]} rows")
        if acts.shape != states.shape:
            raise ValueError("actions must have one entry per state")
        clf = self.classifier
        if clf is None:
            from .rstats import OneVsRestGLM
            clf = OneVsRestGLM()
        for method in ("fit", "predict"):
            if not callable(getattr(clf, method, None)):
                raise TypeError(f"classifier must have a {method}() method, got {type(clf).__name__}")
        clf = copy.deepcopy(clf)
        clf.fit(phi[states], acts)
        self.classifier_ = clf
        self.classes_ = np.unique(acts)
        self.policy_ = np.asarray(clf.predict(phi)).astype(np.int64)
        return self

    def predict(self, states):
        """The clone's actions in the given states."""
        self._check_fitted()
        states = as_index_array(states, "states", n=self.policy_.size)
        return self.policy_[states]

    def policy_matrix(self, n_actions):
        """The clone as a stochastic (S, A) policy from the classifier's ``predict_proba``.

        Columns of actions never demonstrated are zero.
        """
        self._check_fitted()
        n_actions = check_int(n_actions, "n_actions", low=1)
        proba = getattr(self.classifier_, "predict_proba", None)
        if proba is None:
            raise TypeError("the classifier has no predict_proba(); use policy_ instead")
        # Columns of predict_proba follow the classifier's own class order.
        classes = np.asarray(getattr(self.classifier_, "classes_", self.classes_)).astype(np.int64)
        if classes.max() >= n_actions:
            raise ValueError(f"n_actions must exceed the largest demonstrated action {classes.max()}, "
                             f"got {n_actions}")
        phi = np.asarray(self.features, dtype=float)
        out = np.zeros((phi.shape[0], n_actions))
        out[:, classes] = proba(phi)
        return out

    def _check_fitted(self):
        if not hasattr(self, "policy_"):
            raise RuntimeError("this BehaviouralCloning is not fitted yet; call fit() first")
