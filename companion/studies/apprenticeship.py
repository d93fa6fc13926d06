"""Studies of the page *Apprenticeship learning* (``book/apprenticeship.ipynb``).

- :func:`feature_expectation_errors` -- how the error of empirical feature expectations falls
  with the number of trajectories (the Hoeffding rate).
"""

from __future__ import annotations

import numpy as np

from .._checks import as_float_array, as_index_array, check_int
from ..occupancy import trajectory_feature_counts


__all__ = ["feature_expectation_errors"]


def feature_expectation_errors(trajectories, phi, gamma, mu_true, sizes, *, max_blocks=None):
    """Sup-norm errors of ``mu_hat`` from disjoint blocks of ``m`` trajectories, for each ``m``.

    The trajectories are cut into ``len(trajectories) // m`` consecutive disjoint blocks (at
    most ``max_blocks``); each block's estimate is
    :func:`companion.occupancy.empirical_feature_expectations` (the mean of
    :func:`~companion.occupancy.trajectory_feature_counts`), and its error is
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
