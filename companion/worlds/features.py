"""State feature maps ``phi(s)``.

A feature map is an ``(S, k)`` matrix whose row ``s`` is ``phi(s)``. Cloning uses it as the
classifier's input; linear inverse RL writes the reward as ``R(s) = w . phi(s)``. Keeping the
map as a matrix makes "features of every state" one indexing operation (``phi[states]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..core.checks import as_float_array, check_int
from ..core.mdp import TabularMDP
from .gridworld import GridWorld

__all__ = ["onehot_states", "row_col_onehot", "goal_distance", "hazard_indicator",
           "stack_features", "feature_names_row_col"]


def _check_grid(grid: object) -> GridWorld:
    if not isinstance(grid, GridWorld):
        raise TypeError(f"grid must be a GridWorld, got {type(grid).__name__}")
    return grid


def onehot_states(n_states: int | np.integer[Any] | TabularMDP) -> NDArray[np.float64]:
    """The identity feature map: one indicator per state, shape (S, S)."""
    if isinstance(n_states, TabularMDP):
        n_states = n_states.n_states
    return np.eye(check_int(n_states, "n_states", low=1))


def row_col_onehot(grid: GridWorld) -> NDArray[np.float64]:
    """One-hot row followed by one-hot column: shape (S, n_rows + n_cols).

    The source chapter's cloning features. With an intercept in the model, the last row
    indicator and the last column indicator are linear combinations of the others, which is
    why R reports two of the coefficients as ``NA``.

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> row_col_onehot(GridWorld((2, 3)))[4]      # row 1, column 1
    array([0., 1., 0., 1., 0.])
    """
    grid = _check_grid(grid)
    rows, cols = np.divmod(np.arange(grid.n_states), grid.n_cols)
    return np.hstack([np.eye(grid.n_rows)[rows], np.eye(grid.n_cols)[cols]])


def feature_names_row_col(grid: GridWorld) -> list[str]:
    """Names ``r1..rN, c1..cM`` of :func:`row_col_onehot`'s columns (R's 1-based names)."""
    grid = _check_grid(grid)
    return [f"r{i + 1}" for i in range(grid.n_rows)] + [f"c{j + 1}" for j in range(grid.n_cols)]


def goal_distance(grid: GridWorld, *, normalise: bool = True) -> NDArray[np.float64]:
    """Manhattan distance to the nearest goal, shape (S, 1); scaled to [0, 1] by default."""
    grid = _check_grid(grid)
    rows, cols = np.divmod(np.arange(grid.n_states), grid.n_cols)
    g_rows, g_cols = np.divmod(np.flatnonzero(grid.goals), grid.n_cols)
    dist = np.min(np.abs(rows[:, None] - g_rows) + np.abs(cols[:, None] - g_cols), axis=1).astype(float)
    if normalise:
        dist /= max(grid.n_rows + grid.n_cols - 2, 1)
    return dist[:, None]


def hazard_indicator(grid: GridWorld) -> NDArray[np.float64]:
    """Indicator of trap cells, shape (S, 1)."""
    grid = _check_grid(grid)
    return grid.traps.astype(float)[:, None]


def stack_features(*maps: npt.ArrayLike) -> NDArray[np.float64]:
    """Concatenate feature maps with the same number of rows."""
    if not maps:
        raise ValueError("maps must contain at least one feature matrix")
    mats = [as_float_array(m, f"maps[{i}]", ndim=2) for i, m in enumerate(maps)]
    if len({m.shape[0] for m in mats}) != 1:
        raise ValueError(f"maps must all have the same number of rows, got {[m.shape[0] for m in mats]}")
    return np.hstack(mats)
