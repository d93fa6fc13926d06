"""Tests for companion.worlds.gridworld: geometry, walls, slip, rewards, maps, memory."""

import numpy as np
import pytest
from scipy import sparse

from companion.worlds.gridworld import ACTIONS, GridWorld, source_gridworld

UP, DOWN, LEFT, RIGHT = range(4)


def test_source_world_layout():
    world = GridWorld()
    assert (world.n_rows, world.n_cols, world.n_states, world.n_actions) == (5, 5, 25, 4)
    assert world.start_state == 0
    np.testing.assert_array_equal(np.flatnonzero(world.goals), [24])
    np.testing.assert_array_equal(np.flatnonzero(world.traps), [12])
    np.testing.assert_array_equal(np.flatnonzero(world.terminal), [12, 24])
    assert not world.walls.any()
    assert world.gamma == 0.95
    assert world.is_deterministic
    assert world.action_names == ACTIONS


def test_source_gridworld_equals_default():
    a, b = GridWorld(), source_gridworld()
    np.testing.assert_array_equal(a.next_states, b.next_states)
    np.testing.assert_array_equal(a.probs, b.probs)
    np.testing.assert_array_equal(a.reward, b.reward)
    np.testing.assert_array_equal(a.terminal, b.terminal)
    assert a.gamma == b.gamma and a.start_state == b.start_state


def test_int_shape_means_square():
    world = GridWorld(3, goals=[(2, 2)], traps=[])
    assert (world.n_rows, world.n_cols) == (3, 3)


@pytest.mark.parametrize("state, action, expected", [
    (0, UP, 0), (0, LEFT, 0), (0, DOWN, 5), (0, RIGHT, 1),       # top-left corner
    (4, UP, 4), (4, RIGHT, 4), (4, LEFT, 3),                     # top-right corner
    (20, DOWN, 20), (20, LEFT, 20), (20, UP, 15),                # bottom-left corner
    (24, DOWN, 24), (24, RIGHT, 24),                             # bottom-right (goal)
    (12, UP, 7), (12, DOWN, 17), (12, LEFT, 11), (12, RIGHT, 13),  # centre
    (9, RIGHT, 9), (10, LEFT, 10),                               # edges, not corners
])
def test_moves_and_border_bumps(state, action, expected):
    world = GridWorld()
    assert world.next_states[state, action, 0] == expected


def test_walls_block_and_are_not_terminal():
    world = GridWorld.from_map(["S#.",
                                "...",
                                "..G"])
    wall = world.to_state(0, 1)
    assert world.walls[wall] and not world.terminal[wall]
    assert world.next_states[0, RIGHT, 0] == 0                 # bumps into the wall
    assert world.next_states[world.to_state(1, 1), UP, 0] == world.to_state(1, 1)
    assert world.next_states[world.to_state(0, 2), LEFT, 0] == world.to_state(0, 2)
    assert world.next_states[world.to_state(1, 1), RIGHT, 0] == world.to_state(1, 2)
    # no move from an open cell ends in the wall
    assert not np.any(world.next_states[~world.walls] == wall)


def test_from_map_symbols():
    world = GridWorld.from_map(["S..",
                                ".#.",
                                "X.G"])
    assert world.n_states == 9
    assert world.start_state == 0
    np.testing.assert_array_equal(np.flatnonzero(world.walls), [4])
    np.testing.assert_array_equal(np.flatnonzero(world.traps), [6])
    np.testing.assert_array_equal(np.flatnonzero(world.goals), [8])
    np.testing.assert_array_equal(np.flatnonzero(world.terminal), [6, 8])


def test_from_map_accepts_one_string_and_passes_keywords():
    world = GridWorld.from_map("""
        ..S.
        G..X
    """, gamma=0.5, slip=0.1, step_reward=-1.0)
    assert (world.n_rows, world.n_cols) == (2, 4)
    assert world.start_state == 2
    assert world.gamma == 0.5 and world.slip == 0.1
    np.testing.assert_array_equal(world.state_reward, [-1, -1, -1, -1, 10, -1, -1, -10])


def test_from_map_multiple_goals():
    world = GridWorld.from_map(["G.S.G"])
    np.testing.assert_array_equal(np.flatnonzero(world.goals), [0, 4])


@pytest.mark.parametrize("rows, pattern", [
    (["S.?", "..G"], "rows"),                 # unknown symbol
    (["S.o", "..G"], "unknown map symbol 'o' at row 0, column 2"),
    (["...", "..G"], "rows"),                 # no start
    (["S.S", "..G"], "rows"),                 # two starts
    (["S..", ".G"], "rows"),                  # ragged
    ([], "rows"),
    (["S..", ""], "rows"),
    (["S..", "..."], "goals"),                # no goal at all
])
def test_from_map_errors(rows, pattern):
    with pytest.raises(ValueError, match=pattern):
        GridWorld.from_map(rows)


def test_slip_tables():
    world = GridWorld(slip=0.2)
    assert world.next_states.shape == (25, 4, 3)
    np.testing.assert_allclose(world.probs, np.broadcast_to([0.8, 0.1, 0.1], (25, 4, 3)))
    assert not world.is_deterministic
    # centre-ish cell 6 (row 1, col 1): up intends 1, slips to 5 (left) and 7 (right)
    np.testing.assert_array_equal(world.next_states[6, UP], [1, 5, 7])
    # left intends 5, slips to 1 (up) and 11 (down)
    np.testing.assert_array_equal(world.next_states[6, LEFT], [5, 1, 11])


@pytest.mark.parametrize("slip", [0.1, 0.2, 0.5, 1.0])
def test_slip_successor_distribution_of_corner(slip):
    world = GridWorld(slip=slip)
    # top-left, up: intended move bumps (stay), left slip bumps (stay), right slip -> 1
    d_up = world.successor_distribution(0, UP)
    expected = np.zeros(25)
    expected[0] = 1 - slip / 2
    expected[1] = slip / 2
    np.testing.assert_allclose(d_up, expected)
    # top-left, down: intended 5, left slip stays, right slip -> 1
    d_down = world.successor_distribution(0, DOWN)
    expected = np.zeros(25)
    expected[5] = 1 - slip
    expected[0] = slip / 2
    expected[1] = slip / 2
    np.testing.assert_allclose(d_down, expected)


def test_slip_interior_intended_and_perpendicular():
    world = GridWorld((5, 5), slip=0.3, traps=[])
    d = world.successor_distribution(world.to_state(2, 2), RIGHT)
    assert d[world.to_state(2, 3)] == pytest.approx(0.7)
    assert d[world.to_state(1, 2)] == pytest.approx(0.15)
    assert d[world.to_state(3, 2)] == pytest.approx(0.15)
    assert d[world.to_state(2, 1)] == 0.0             # never backwards
    assert d.sum() == pytest.approx(1.0)


def test_slip_respects_walls():
    world = GridWorld.from_map(["S#.", "...", "..G"], slip=0.2)
    d = world.successor_distribution(world.to_state(1, 1), LEFT)   # up-slip hits the wall
    assert d[world.to_state(1, 0)] == pytest.approx(0.8)
    assert d[world.to_state(1, 1)] == pytest.approx(0.1)           # stays put
    assert d[world.to_state(2, 1)] == pytest.approx(0.1)


def test_rewards_of_entering():
    world = GridWorld()
    expected = np.full(25, -0.1)
    expected[24], expected[12] = 10.0, -10.0
    np.testing.assert_array_equal(world.state_reward, expected)
    assert world.reward[19, DOWN] == 10.0                  # into the goal
    assert world.reward[7, DOWN] == -10.0                  # into the trap
    assert world.reward[0, RIGHT] == -0.1
    assert world.reward[0, UP] == -0.1                     # bumping also costs a step


def test_rewards_with_slip_are_expectations():
    world = GridWorld(slip=0.2)
    # from 7 (row 1, col 2) down: 0.8 trap, 0.1 to 6, 0.1 to 8
    assert world.reward[7, DOWN] == pytest.approx(0.8 * -10 + 0.2 * -0.1)


def test_custom_rewards():
    world = GridWorld((2, 2), goals=[(1, 1)], traps=[(0, 1)], goal_reward=1.0,
                      trap_reward=-5.0, step_reward=0.0)
    np.testing.assert_array_equal(world.state_reward, [0.0, -5.0, 0.0, 1.0])


def test_to_rc_to_state_round_trip():
    world = GridWorld((3, 4), goals=[(2, 3)], traps=[])
    for s in range(world.n_states):
        r, c = world.to_rc(s)
        assert isinstance(r, int) and isinstance(c, int)
        assert world.to_state(r, c) == s
    assert world.to_rc(7) == (1, 3)
    rows, cols = world.to_rc(np.arange(12))
    np.testing.assert_array_equal(rows, np.repeat([0, 1, 2], 4))
    np.testing.assert_array_equal(cols, np.tile([0, 1, 2, 3], 3))


@pytest.mark.parametrize("call, argname", [
    (lambda w: w.to_state(3, 0), "row"),
    (lambda w: w.to_state(0, 4), "col"),
    (lambda w: w.to_state(-1, 0), "row"),
    (lambda w: w.to_rc(12), "state"),
    (lambda w: w.as_grid(np.zeros(11)), "values"),
])
def test_geometry_errors(call, argname):
    world = GridWorld((3, 4), goals=[(2, 3)], traps=[])
    with pytest.raises(ValueError, match=argname):
        call(world)


def test_as_grid_reshapes_row_major():
    world = GridWorld((2, 3), goals=[(1, 2)], traps=[])
    np.testing.assert_array_equal(world.as_grid(np.arange(6)), [[0, 1, 2], [3, 4, 5]])
    assert world.as_grid(np.zeros((6, 4))).shape == (2, 3, 4)


def test_render():
    world = GridWorld()
    assert world.render() == "S....\n.....\n..X..\n.....\n....G"
    policy = np.full(25, DOWN)
    policy[20:24] = RIGHT
    policy[7] = RIGHT
    assert world.render(policy) == "vvvvv\nvv>vv\nvvXvv\nvvvvv\n>>>>G"
    walled = GridWorld.from_map(["S#.", "...", "X.G"])
    assert walled.render() == "S#.\n...\nX.G"
    assert walled.render(np.full(9, LEFT)) == "<#<\n<<<\nX<G"


def test_nonterminal_states_exclude_walls_and_terminals():
    world = GridWorld.from_map(["S#.",
                                ".#.",
                                "X.G"])
    np.testing.assert_array_equal(world.nonterminal_states, [0, 2, 3, 5, 7])
    assert GridWorld().nonterminal_states.size == 23


def test_repr():
    assert repr(GridWorld()) == ("GridWorld(shape=(5, 5), n_goals=1, n_traps=1, n_walls=0, "
                                 "slip=0.0, gamma=0.95)")


@pytest.mark.parametrize("kwargs, argname", [
    (dict(goals=[(5, 0)]), "goals"),
    (dict(goals=[(0, -1)]), "goals"),
    (dict(traps=[(2, 5)]), "traps"),
    (dict(walls=[(9, 9)]), "walls"),
    (dict(start=(5, 5)), "start"),
    (dict(goals=[]), "goals"),
    (dict(traps=[(4, 4)]), "distinct"),             # trap on the goal
    (dict(walls=[(0, 0)]), "distinct"),             # wall on the start
    (dict(shape=(5,)), "shape"),
    (dict(shape=(0, 5)), r"shape\[0\]"),
    (dict(slip=1.5), "slip"),
    (dict(slip=-0.1), "slip"),
    (dict(gamma=1.0), "gamma"),
    (dict(step_reward=np.inf), "step_reward"),
])
def test_bad_construction_raises_value_error(kwargs, argname):
    with pytest.raises(ValueError, match=argname):
        GridWorld(**kwargs)


# ---------------------------------------------------------------------- memory


def test_large_slippery_grid_tables_are_linear_in_states():
    n = 100
    world = GridWorld((n, n), start=(0, 0), goals=[(n - 1, n - 1)], traps=[(50, 50)], slip=0.2)
    S, A, K = world.n_states, world.n_actions, world.n_successors
    assert (S, A, K) == (10_000, 4, 3)
    assert world.next_states.size == S * 4 * 3
    assert world.probs.size == S * 4 * 3
    # no attribute anywhere holds an S x S array
    for name, value in vars(world).items():
        if isinstance(value, np.ndarray):
            assert value.size <= S * A * K, name
    policy = np.full(S, DOWN)
    p = world.policy_matrix(policy)
    assert sparse.issparse(p)
    assert p.shape == (S, S)
    assert p.nnz <= S * A * K
    np.testing.assert_allclose(np.asarray(p.sum(axis=1)).ravel(), (~world.terminal).astype(float))


# ---------------------------------------------------------------------- cells of goals, traps, walls


@pytest.mark.parametrize("kwargs, argname", [
    (dict(goals=[4, 4]), "goals"),                  # one cell (4, 4), or the states 4 and 4?
    (dict(goals=(4, 4)), "goals"),
    (dict(traps=[2, 2]), "traps"),
    (dict(walls=[1, 2, 3]), "walls"),
])
def test_a_flat_sequence_of_ints_is_refused_and_the_fix_shown(kwargs, argname):
    with pytest.raises(ValueError, match=rf"{argname} must be a sequence of \(row, col\) cells, "
                                         r"got the flat sequence .*write one cell as \[\("):
        GridWorld(**kwargs)


def test_a_flat_sequence_of_three_ints_gets_a_clear_error_not_numpy_reshape():
    with pytest.raises(ValueError, match=r"goals must be a sequence of \(row, col\) cells, got "
                                         r"the flat sequence \[1, 2, 3\]"):
        GridWorld(goals=[1, 2, 3])


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(goals=[(1, 2, 3)]), ValueError, r"goals must be a sequence of \(row, col\) cells"),
    (dict(walls=[(1, 2), (3,)]), ValueError, r"walls must be a sequence of \(row, col\) cells"),
    (dict(goals=[(1.5, 2)]), TypeError, r"goals must hold integer \(row, col\) coordinates"),
    (dict(start=5), ValueError, r"start must be one \(row, col\) cell"),
    (dict(start=[(0, 0)]), ValueError, r"start must be one \(row, col\) cell"),
])
def test_malformed_cells_name_the_argument(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        GridWorld(**kwargs)


def test_sequences_of_cells_keep_their_meaning():
    # the forms the book passes: lists of (row, col) pairs, of one or more cells, or empty
    assert GridWorld(goals=[(4, 4)]).goals.nonzero()[0].tolist() == [24]
    two = GridWorld(goals=[(0, 4), (4, 0)], traps=[], walls=())
    assert two.goals.nonzero()[0].tolist() == [4, 20]
    assert GridWorld(goals=np.array([[4, 4]])).goals.nonzero()[0].tolist() == [24]
    assert GridWorld(goals=[(4.0, 4.0)]).goals.nonzero()[0].tolist() == [24]   # whole numbers
