"""Tests for companion.worlds.features: state feature maps."""

import numpy as np
import pytest

from companion.worlds.features import (
    feature_names_row_col,
    goal_distance,
    hazard_indicator,
    onehot_states,
    row_col_onehot,
    stack_features,
)
from companion.worlds.gridworld import GridWorld


def test_onehot_states():
    np.testing.assert_array_equal(onehot_states(3), np.eye(3))
    np.testing.assert_array_equal(onehot_states(np.int64(2)), np.eye(2))
    assert onehot_states(GridWorld()).shape == (25, 25)
    for bad in (0, -1):
        with pytest.raises(ValueError, match="n_states"):
            onehot_states(bad)
    for bad in (2.5, "3", True):
        with pytest.raises(TypeError, match="n_states"):
            onehot_states(bad)


def test_row_col_onehot_docstring_example():
    phi = row_col_onehot(GridWorld((2, 3), goals=[(1, 2)], traps=[]))
    assert phi.shape == (6, 5)
    np.testing.assert_array_equal(phi[4], [0, 1, 0, 1, 0])      # row 1, column 1


@pytest.mark.parametrize("shape", [(5, 5), (2, 3), (4, 7), (1, 4)])
def test_row_col_onehot_structure(shape):
    world = GridWorld(shape, goals=[(shape[0] - 1, shape[1] - 1)], traps=[])
    n_rows, n_cols = shape
    phi = row_col_onehot(world)
    assert phi.shape == (n_rows * n_cols, n_rows + n_cols)
    np.testing.assert_array_equal(phi.sum(axis=1), np.full(world.n_states, 2.0))
    np.testing.assert_array_equal(phi[:, :n_rows].sum(axis=1), 1.0)
    for s in range(world.n_states):
        r, c = world.to_rc(s)
        assert phi[s, r] == 1.0 and phi[s, n_rows + c] == 1.0


@pytest.mark.parametrize("shape", [(5, 5), (2, 3), (4, 7)])
def test_row_col_onehot_is_rank_deficient_with_intercept(shape):
    world = GridWorld(shape, goals=[(shape[0] - 1, shape[1] - 1)], traps=[])
    phi = row_col_onehot(world)
    design = np.hstack([np.ones((world.n_states, 1)), phi])
    n_rows, n_cols = shape
    # the intercept equals both the sum of row indicators and the sum of column indicators
    assert np.linalg.matrix_rank(design) == n_rows + n_cols - 1
    assert np.linalg.matrix_rank(phi) == n_rows + n_cols - 1
    assert design.shape[1] - np.linalg.matrix_rank(design) == 2    # R's two NA coefficients


def test_feature_names_row_col():
    assert feature_names_row_col(GridWorld((2, 3), goals=[(1, 2)], traps=[])) == \
        ["r1", "r2", "c1", "c2", "c3"]


def test_goal_distance_values():
    world = GridWorld()
    raw = goal_distance(world, normalise=False)
    assert raw.shape == (25, 1)
    assert raw[0, 0] == 8.0 and raw[24, 0] == 0.0 and raw[12, 0] == 4.0 and raw[4, 0] == 4.0
    np.testing.assert_allclose(goal_distance(world), raw / 8.0)
    assert goal_distance(world)[0, 0] == 1.0


def test_goal_distance_nearest_of_several_goals():
    world = GridWorld.from_map(["G...S",
                                ".....",
                                "....G"])
    d = goal_distance(world, normalise=False)[:, 0]
    np.testing.assert_array_equal(world.as_grid(d), [[0, 1, 2, 3, 2],
                                                     [1, 2, 3, 2, 1],
                                                     [2, 3, 2, 1, 0]])
    np.testing.assert_allclose(goal_distance(world)[:, 0], d / 6.0)


def test_goal_distance_one_row_world():
    world = GridWorld.from_map(["SG"])          # normaliser n_rows + n_cols - 2 = 1
    np.testing.assert_allclose(goal_distance(world)[:, 0], [1.0, 0.0])


def test_hazard_indicator():
    world = GridWorld.from_map(["S.X", "X.G"])
    h = hazard_indicator(world)
    assert h.shape == (6, 1)
    np.testing.assert_array_equal(h[:, 0], [0, 0, 1, 1, 0, 0])
    np.testing.assert_array_equal(hazard_indicator(GridWorld())[:, 0], np.eye(25)[12])


def test_stack_features():
    world = GridWorld()
    phi = stack_features(row_col_onehot(world), goal_distance(world), hazard_indicator(world))
    assert phi.shape == (25, 12)
    np.testing.assert_array_equal(phi[:, :10], row_col_onehot(world))
    np.testing.assert_array_equal(phi[:, 11], hazard_indicator(world)[:, 0])


@pytest.mark.parametrize("maps, pattern", [
    ((), "maps"),
    ((np.zeros((3, 2)), np.zeros((4, 1))), "maps"),
    ((np.zeros(3),), r"maps\[0\]"),
    ((np.zeros((3, 1)), np.full((3, 1), np.nan)), r"maps\[1\]"),
])
def test_stack_features_errors(maps, pattern):
    with pytest.raises(ValueError, match=pattern):
        stack_features(*maps)


@pytest.mark.parametrize("fn", [row_col_onehot, goal_distance, hazard_indicator,
                                feature_names_row_col])
def test_grid_features_reject_non_grids(fn):
    with pytest.raises(TypeError, match="grid"):
        fn(np.eye(3))
