"""Behavioural cloning: imitation as supervised learning.

The demonstrations are a labelled data set (input ``phi(s)``, label ``a``) and the policy is a
classifier fitted to it (Pomerleau 1989; the reduction analysed by Ross & Bagnell 2010). Any
object with ``fit(X, y)`` and ``predict(X)`` is a valid policy class: scikit-learn estimators as
they are, or :class:`companion.rstats.OneVsRestGLM`, the source chapter's one-vs-rest logistic
regression reproduced the way R's ``glm`` fits it (the default of :class:`BehaviouralCloning`).
:func:`default_classifier` is the lightly regularised logistic regression of the clones that act
by their predicted probabilities (the tightrope, DAgger and comparison pages).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, clone

from ._checks import as_float_array, as_index_array, check_classifier, check_int
from .demos import Demonstrations, check_demonstrations

__all__ = ["BehaviouralCloning", "default_classifier"]


def default_classifier():
    """``LogisticRegression(C=100.0, max_iter=1000)``: the classifier of clones that act by their
    predicted probabilities.

    Light regularisation, so that the fitted probabilities follow the data (the label
    frequencies) rather than the penalty: on one-hot state features it estimates each visited
    state's demonstrated action frequencies, lightly smoothed; scikit-learn's default ``C = 1``
    would leak the recovery labels of DART data onto the tightrope.

    >>> default_classifier().C
    100.0
    """
    from sklearn.linear_model import LogisticRegression
    return LogisticRegression(C=100.0, max_iter=1000)


class BehaviouralCloning(BaseEstimator):
    """Fit a classifier from state features to expert actions; read off a tabular policy.

    Parameters
    ----------
    features : array (S, k)
        Feature map, row ``s`` is ``phi(s)`` (see :mod:`companion.features`).
    classifier : object with ``fit`` and ``predict``, optional
        Cloned (:func:`sklearn.base.clone`) before fitting, so one template can be reused.
        Default: :class:`companion.rstats.OneVsRestGLM`.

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

    def fit(self, demos, actions=None, *, mdp=None):
        """Fit the classifier on the demonstrated pairs and tabulate its policy.

        Behavioural cloning is empirical risk minimisation over the policy class ``Pi``:

        ``pi_hat = argmin_{pi in Pi} (1/N) sum_{i=1}^N loss(pi(phi(s_i)), a_i)``,

        with the loss the classifier's own (log-loss for logistic regression, impurity for a
        tree). The clone's action in *every* state, demonstrated or not, is then
        ``policy_[s] = pi_hat(phi(s))``.

        Parameters
        ----------
        demos : Demonstrations, or array of int (N,) of states
        actions : array of int (N,), only with an array of states
        mdp : TabularMDP, optional
            When given, ``demos`` is checked against it first
            (:func:`companion.demos.check_demonstrations`: ranges and feasible steps).

        Returns
        -------
        self
        """
        phi = as_float_array(self.features, "features", ndim=2)
        states, acts = self._pairs(demos, actions, phi.shape[0], mdp)
        clf = clone(self._template(), safe=False)
        self.classes_ = np.unique(acts)
        try:
            clf.fit(phi[states], acts)
        except ValueError as exc:
            if self.classes_.size > 1:
                raise
            raise ValueError(f"demos hold a single action ({int(self.classes_[0])}), and "
                             f"{type(clf).__name__} cannot be fitted on one class; record more "
                             "episodes, add label noise, or use a classifier that accepts one "
                             "class (a decision tree)") from exc
        self.classifier_ = clf
        self.policy_ = np.asarray(clf.predict(phi)).astype(np.int64)
        return self

    def _template(self):
        if self.classifier is None:
            from .rstats import OneVsRestGLM
            return OneVsRestGLM()
        return check_classifier(self.classifier)

    @staticmethod
    def _pairs(demos, actions, n_states, mdp):
        """The (states, actions) arrays to fit on, checked; ``demos`` named as the user passed it."""
        if isinstance(demos, Demonstrations):
            if actions is not None:
                raise ValueError("actions must be omitted when demos is a Demonstrations set")
            if mdp is not None:
                check_demonstrations(demos, mdp)
            states, acts = demos.states, demos.actions
        else:
            if actions is None:
                raise ValueError("actions is required when demos is an array of states")
            states = as_index_array(demos, "states", n=n_states, ndim=1)
            acts = as_index_array(actions, "actions", ndim=1)
            if acts.size and acts.min() < 0:
                raise ValueError(f"actions must hold non-negative action indices, got {int(acts.min())}")
            if mdp is not None and acts.size and acts.max() >= mdp.n_actions:
                raise ValueError(f"actions must be below the MDP's {mdp.n_actions} actions, "
                                 f"got {int(acts.max())}")
        if states.size == 0:
            raise ValueError("demos must contain at least one state-action pair")
        if states.max() >= n_states:
            raise ValueError(f"demos mention state {states.max()} but features has {n_states} rows")
        if acts.shape != states.shape:
            raise ValueError("actions must have one entry per state")
        return states, acts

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
