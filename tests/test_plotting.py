"""Tests for companion.plotting: arrows, labels, colours and errors (no pixels compared)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.text import Annotation  # noqa: E402

from companion.worlds.gridworld import GridWorld  # noqa: E402
from companion.planning import value_iteration  # noqa: E402
from companion.plotting import (  # noqa: E402
    DISAGREE_COLOUR,
    plot_grid_values,
    plot_policy,
    plot_visit_counts,
)

UP, DOWN, LEFT, RIGHT = range(4)


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def expert():
    return value_iteration(GridWorld(), terminal_value="reward").policy


def arrows(ax):
    return [t for t in ax.texts if isinstance(t, Annotation)]


def labels(ax):
    return [t for t in ax.texts if not isinstance(t, Annotation)]


def arrow_cell(ann, n_cols):
    """The state an arrow is drawn in: its tail and head straddle the cell centre."""
    (x1, y1), (x0, y0) = ann.xy, ann.xyann
    c, r = int(round((x0 + x1) / 2)), int(round((y0 + y1) / 2))
    return r * n_cols + c


def arrow_colour(ann):
    return ann.arrow_patch.get_edgecolor()


def test_plot_policy_draws_one_arrow_per_open_cell(expert):
    world = GridWorld()
    ax = plot_policy(world, expert, title="Expert")
    assert len(arrows(ax)) == 23
    assert sorted(t.get_text() for t in labels(ax)) == ["G", "S", "X"]
    assert ax.get_title() == "Expert"
    cells = sorted(arrow_cell(a, world.n_cols) for a in arrows(ax))
    assert cells == sorted(world.nonterminal_states.tolist())
    # without a reference every arrow is black
    for a in arrows(ax):
        np.testing.assert_allclose(arrow_colour(a), to_rgba("black"))


def test_arrows_point_in_the_action_direction(expert):
    world = GridWorld()
    ax = plot_policy(world, expert)
    by_cell = {arrow_cell(a, world.n_cols): a for a in arrows(ax)}
    for s, ann in by_cell.items():
        (x1, y1), (x0, y0) = ann.xy, ann.xyann
        dr, dc = {UP: (-1, 0), DOWN: (1, 0), LEFT: (0, -1), RIGHT: (0, 1)}[int(expert[s])]
        np.testing.assert_allclose([y1 - y0, x1 - x0], [0.54 * dr, 0.54 * dc])
    # start cell: the expert goes down (+ row, drawn downwards since row 0 is at the top)
    (_, y1), (_, y0) = by_cell[0].xy, by_cell[0].xyann
    assert y1 > y0
    assert ax.get_ylim()[0] > ax.get_ylim()[1]       # y axis inverted: row 0 on top


def test_disagreeing_cells_are_red(expert):
    world = GridWorld()
    clone = expert.copy()
    changed = [0, 7, 21]
    clone[0], clone[7], clone[21] = RIGHT, DOWN, UP
    clone[24] = LEFT                                  # terminal cells have no arrow anyway
    ax = plot_policy(world, clone, reference=expert)
    red = to_rgba(DISAGREE_COLOUR)
    reds = set()
    for a in arrows(ax):
        s = arrow_cell(a, world.n_cols)
        colour = arrow_colour(a)
        if np.allclose(colour, red):
            reds.add(s)
        else:
            np.testing.assert_allclose(colour, to_rgba("black"))
    assert reds == set(changed)
    assert DISAGREE_COLOUR.lower() == "#d62728"


def test_walls_are_grey_patches_and_show_start_off():
    world = GridWorld.from_map(["S#..",
                                ".#X.",
                                "...G"])
    policy = np.full(world.n_states, RIGHT)
    ax = plot_policy(world, policy, show_start=False)
    assert len(ax.patches) == 2
    for p in ax.patches:
        np.testing.assert_allclose(p.get_facecolor(), to_rgba("0.55"))
    assert len(arrows(ax)) == world.n_states - 2 - 1 - 1
    assert sorted(t.get_text() for t in labels(ax)) == ["G", "X"]


def test_plot_policy_uses_given_axes(expert):
    fig, (ax1, ax2) = plt.subplots(1, 2)
    out = plot_policy(GridWorld(), expert, ax=ax2)
    assert out is ax2
    assert len(ax1.texts) == 0 and len(arrows(ax2)) == 23


@pytest.mark.parametrize("kwargs, exc, argname", [
    (dict(policy=np.zeros(24, int)), ValueError, "policy"),
    (dict(policy=np.zeros(26, int)), ValueError, "policy"),
    (dict(policy=np.full(25, 4)), ValueError, "policy"),
    (dict(policy=np.zeros((25, 4))), ValueError, "policy"),
    (dict(reference=np.zeros(5, int)), ValueError, "reference"),
    (dict(grid="grid"), TypeError, "grid"),
])
def test_plot_policy_errors(expert, kwargs, exc, argname):
    args = {"grid": GridWorld(), "policy": expert, **kwargs}
    with pytest.raises(exc, match=argname):
        plot_policy(args.pop("grid"), args.pop("policy"), **args)


def test_plot_grid_values_labels_and_image():
    world = GridWorld((2, 3), goals=[(1, 2)], traps=[])
    values = np.array([0.0, 1.0, 2.0, 3.0, 4.5, 10.0])
    ax = plot_grid_values(world, values, title="values")
    assert [t.get_text() for t in ax.texts] == ["0", "1", "2", "3", "4.5", "10"]
    np.testing.assert_array_equal(ax.images[-1].get_array(), [[0, 1, 2], [3, 4.5, 10]])
    assert ax.get_title() == "values"
    # text colour follows the shade: dark cells get white text
    colours = [t.get_color() for t in ax.texts]
    assert colours[0] == "black" and colours[-1] == "white"
    positions = [t.get_position() for t in ax.texts]
    assert positions[4] == (1, 1)                    # state 4 = row 1, column 1


def test_plot_grid_values_without_annotation_and_with_colorbar():
    world = GridWorld()
    ax = plot_grid_values(world, np.arange(25.0), annotate=False, colorbar=True,
                          vmin=-5, vmax=30)
    assert len(ax.texts) == 0
    assert ax.images[-1].get_clim() == (-5, 30)
    assert len(ax.figure.axes) == 2                  # the colour bar has its own axes


def test_plot_grid_values_constant_values_do_not_divide_by_zero():
    ax = plot_grid_values(GridWorld(), np.ones(25), fmt="{:.1f}")
    assert len(ax.texts) == 25
    assert all(t.get_text() == "1.0" and t.get_color() == "black" for t in ax.texts)


@pytest.mark.parametrize("values, exc", [
    (np.zeros(24), ValueError),
    (np.zeros((5, 5)), ValueError),
    (np.full(25, np.nan), ValueError),
])
def test_plot_grid_values_errors(values, exc):
    with pytest.raises(exc, match="values"):
        plot_grid_values(GridWorld(), values)
    with pytest.raises(TypeError, match="grid"):
        plot_grid_values(np.eye(5), np.zeros(25))


def test_plot_visit_counts():
    world = GridWorld()
    counts = np.zeros(25, dtype=int)
    counts[[0, 5, 10]] = [7, 3, 1]
    ax = plot_visit_counts(world, counts)
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 25
    assert texts[0] == "7" and texts[5] == "3" and texts[10] == "1" and texts[24] == "0"
    assert ax.images[-1].get_clim()[0] == 0
    assert ax.get_title() == "Demonstration visit counts"
