"""Studies of the page *Apprenticeship learning* (``book/apprenticeship.ipynb``).

- :func:`feature_expectation_errors` -- how the error of empirical feature expectations falls
  with the number of trajectories (the Hoeffding rate).
"""

from __future__ import annotations

import numpy as np

from ..core.checks import as_float_array, as_index_array, check_int, check_real
from ..core.mdp import check_mdp
from ..core.occupancy import state_action_occupancy, trajectory_feature_counts
from ..methods.apprenticeship import MixturePolicy

__all__ = ["feature_expectation_errors", "occupancy_policy"]


def feature_expectation_errors(trajectories, phi, gamma, mu_true, sizes, *, max_blocks=None):
    """Sup-norm errors of ``mu_hat`` from disjoint blocks of ``m`` trajectories, for each ``m``.

    The trajectories are cut into ``len(trajectories) // m`` consecutive disjoint blocks (at
    most ``max_blocks``); each block's estimate is
    :func:`companion.core.occupancy.empirical_feature_expectations` (the mean of
    :func:`~companion.core.occupancy.trajectory_feature_counts`), and its error is
    ``||mu_hat - mu_true||_inf``. With independent episodes the blocks are independent draws
    of the estimator. ``mu_true`` should be the exact value for the same step cap
    (``feature_expectations(..., horizon=max_steps)``), for which the estimate is unbiased.

    Returns
    -------
    list of ndarray
        ``errors[i]`` holds one error per block for ``sizes[i]``.
    """
    trajectories = list(trajectories)
    if not trajectories:
        raise ValueError("trajectories must not be empty")
    phi = as_float_array(phi, "phi", ndim=2)
    mu_true = as_float_array(mu_true, "mu_true", shape=(phi.shape[1],))
    sizes = as_index_array(sizes, "sizes", ndim=1, allow_empty=False)
    if sizes.min() < 1 or sizes.max() > len(trajectories):
        raise ValueError(f"sizes must lie in [1, {len(trajectories)}] (the number of trajectories), "
                         f"got [{sizes.min()}, {sizes.max()}]")
    if max_blocks is not None:
        max_blocks = check_int(max_blocks, "max_blocks", low=1)
    # One estimate per trajectory, then block means (the estimator is an average).
    per_traj = trajectory_feature_counts(trajectories, phi, gamma)
    out = []
    for m in sizes:
        n_blocks = len(trajectories) // m
        if max_blocks is not None:
            n_blocks = min(n_blocks, max_blocks)
        est = per_traj[: n_blocks * m].reshape(n_blocks, m, -1).mean(axis=1)
        out.append(np.max(np.abs(est - mu_true), axis=1))
    return out


# ---------------------------------------------------------------------------------------------
# The stationary policy with a mixture's occupancy (hence its feature expectations)
# ---------------------------------------------------------------------------------------------


def occupancy_policy(mdp, mixture, *, gamma=None):
    """The stationary policy with the same discounted occupancy as a mixture of policies.

    A :class:`~companion.methods.apprenticeship.MixturePolicy` draws one component per episode; its
    discounted state-action occupancy is ``rho = sum_j omega_j rho_j``. The stationary policy
    ``pi(a | s) = rho(s, a) / sum_b rho(s, b)`` (uniform where ``rho(s, .) = 0``) has exactly
    that occupancy: ``d_mix`` solves the flow equation ``d = rho_0 + gamma P_pi^T d`` of ``pi``,
    whose solution is unique. So it has the mixture's feature expectations for every ``phi``,
    while randomising at every step instead of once per episode.

    Parameters
    ----------
    mdp : TabularMDP
    mixture : MixturePolicy
    gamma : float in [0, 1), optional
        Discount of the occupancy; defaults to ``mdp.gamma``.

    Returns
    -------
    ndarray (S, A)
        A stochastic policy (rows sum to one).

    Examples
    --------
    >>> from companion.methods.apprenticeship import MixturePolicy
    >>> from companion.core.occupancy import feature_expectations
    >>> from companion.worlds.gridworld import source_gridworld
    >>> world = source_gridworld()
    >>> mix = MixturePolicy([np.full(25, 1), np.full(25, 3)], [0.3, 0.7])
    >>> pi = occupancy_policy(world, mix)
    >>> phi = np.eye(25)
    >>> bool(np.allclose(feature_expectations(world, pi, phi), mix.feature_expectations(world, phi)))
    True
    """
    check_mdp(mdp)
    if not isinstance(mixture, MixturePolicy):
        raise TypeError(f"mixture must be a MixturePolicy, got {type(mixture).__name__}")
    if gamma is not None:
        gamma = check_real(gamma, "gamma", low=0.0, high=1.0, high_open=True)
    rho = sum(w * state_action_occupancy(mdp, p, gamma=gamma)
              for w, p in zip(mixture.weights, mixture.policies) if w > 0)
    mass = rho.sum(axis=1, keepdims=True)
    uniform = np.full_like(rho, 1.0 / mdp.n_actions)
    return np.where(mass > 0, rho / np.where(mass > 0, mass, 1.0), uniform)
