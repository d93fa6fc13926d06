"""Tests for companion.support.plotting: arrows, labels, colours and errors (no pixels compared)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.text import Annotation  # noqa: E402

from companion.core.planning import value_iteration  # noqa: E402
from companion.support import plotting  # noqa: E402
from companion.support.plotting import (  # noqa: E402
    COLOURS,
    DISAGREE_COLOUR,
    GOAL_COLOUR,
    TRAP_COLOUR,
    plot_grid_values,
    plot_policy,
    plot_visit_counts,
)
from companion.worlds.gridworld import GridWorld  # noqa: E402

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


def patch_cell(patch, n_cols):
    """The state a cell-sized rectangle covers."""
    x, y = patch.get_xy()
    return int(round(y + 0.5)) * n_cols + int(round(x + 0.5))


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


def test_disagreeing_cells_are_marked(expert):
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
    assert DISAGREE_COLOUR == COLOURS["vermillion"]
    shaded = {patch_cell(p, world.n_cols) for p in ax.patches if p.get_alpha() == 0.2}
    assert shaded == set(changed)             # shaded as well: the difference is not colour alone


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
    ax = plot_grid_values(world, values, title="values", markers=False)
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
    assert sorted(t.get_text() for t in ax.texts) == ["G", "X"]       # markers only, no numbers
    assert ax.images[-1].get_clim() == (-5, 30)
    assert len(ax.figure.axes) == 2                  # the colour bar has its own axes


def test_plot_grid_values_constant_values_do_not_divide_by_zero():
    ax = plot_grid_values(GridWorld(), np.ones(25), fmt="{:.1f}", markers=False)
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
    ax = plot_visit_counts(world, counts, markers=False)
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 25
    assert texts[0] == "7" and texts[5] == "3" and texts[10] == "1" and texts[24] == "0"
    assert ax.images[-1].get_clim()[0] == 0
    assert ax.get_title() == "Demonstration visit counts"


# ----------------------------------------------------------------- markers, colour bars, fonts

def frame_cell(p):
    x, y = p.get_xy()
    return int(round(y + 0.5)), int(round(x + 0.5))


def test_grid_values_mark_goal_and_trap_in_every_mode():
    world = GridWorld()                          # goal (4, 4), trap (2, 2)
    for kwargs in (dict(), dict(annotate=False)):
        fig, ax = plt.subplots()
        plot_grid_values(world, np.arange(25.0), ax=ax, **kwargs)
        goal = [p for p in ax.patches if np.allclose(p.get_edgecolor(), to_rgba(GOAL_COLOUR))]
        trap = [p for p in ax.patches if np.allclose(p.get_edgecolor(), to_rgba(TRAP_COLOUR))]
        assert [frame_cell(p) for p in goal] == [(4, 4)]
        assert [frame_cell(p) for p in trap] == [(2, 2)]
        letters = {t.get_text(): t for t in ax.texts if t.get_text() in ("G", "X")}
        assert set(letters) == {"G", "X"}
        assert to_rgba(letters["G"].get_color()) == to_rgba(GOAL_COLOUR)
        # the letter sits inside its cell
        gx, gy = letters["G"].get_position()
        assert 3.5 <= gx <= 4.5 and 3.5 <= gy <= 4.5
        plt.close(fig)


def test_visit_counts_also_carry_markers_and_walls_get_no_number():
    world = GridWorld.from_map(["S#..",
                                ".#X.",
                                "...G"])
    counts = np.arange(world.n_states)
    ax = plot_visit_counts(world, counts)
    texts = [t.get_text() for t in ax.texts]
    assert "G" in texts and "X" in texts
    numbers = [t for t in texts if t not in ("G", "X")]
    # the two wall cells (states 1 and 5) get a grey patch and no number
    assert "1" not in numbers and "5" not in numbers and len(numbers) == world.n_states - 2
    greys = [p for p in ax.patches if np.allclose(p.get_facecolor(), to_rgba("0.55"))]
    assert sorted(frame_cell(p) for p in greys) == [(0, 1), (1, 1)]


def test_colour_bar_when_colour_alone_encodes_the_number():
    world = GridWorld()
    ax = plot_grid_values(world, np.arange(25.0), annotate=False)
    cb = ax.images[-1].colorbar
    assert cb is not None and len(ax.figure.axes) == 2
    ax2 = plot_grid_values(world, np.arange(25.0))                     # numbers written in
    assert ax2.images[-1].colorbar is None and len(ax2.figure.axes) == 1
    ax3 = plot_grid_values(world, np.arange(25.0), colorbar_label=r"$r(s)$")
    assert ax3.images[-1].colorbar.ax.get_ylabel() == r"$r(s)$"
    ax4 = plot_grid_values(world, np.arange(25.0), annotate=False, colorbar=False)
    assert ax4.images[-1].colorbar is None


def test_cell_numbers_fit_the_cell_and_stay_readable():
    world = GridWorld()
    fig, axes = plotting.subplots(3, kind="grid")
    short = plot_grid_values(world, np.arange(25.0), ax=axes[0], markers=False)
    long_ = plot_grid_values(world, -np.linspace(10, 20, 25), ax=axes[1], fmt="{:.2f}", markers=False)
    s_size = {t.get_fontsize() for t in short.texts}
    l_size = {t.get_fontsize() for t in long_.texts}
    assert len(s_size) == 1 and len(l_size) == 1
    assert l_size.pop() < s_size.pop() <= plotting.CELL_FONT_RANGE[1]
    fixed = plot_grid_values(world, np.arange(25.0), ax=axes[2], fontsize=9, markers=False)
    assert {t.get_fontsize() for t in fixed.texts} == {9}
    with pytest.raises(ValueError, match="fontsize"):
        plot_grid_values(world, np.arange(25.0), fontsize=4)


@pytest.mark.parametrize("n, kind, rows, cols", [
    (1, "plot", 1, 1), (2, "plot", 1, 2), (3, "plot", 2, 2), (4, "plot", 2, 2),
    (1, "grid", 1, 1), (3, "grid", 1, 3), (5, "grid", 2, 3),
])
def test_subplots_layout_and_width(n, kind, rows, cols):
    fig, axes = plotting.subplots(n, kind=kind)
    axes = np.atleast_1d(axes)
    assert len(axes) == n == len(fig.axes)
    spec = axes[0].get_subplotspec().get_gridspec()
    assert (spec.nrows, spec.ncols) == (rows, cols)
    w, h = fig.get_size_inches()
    assert w <= plotting.TEXT_WIDTH_IN + 1e-9 and h > 0
    assert (w, h) == pytest.approx(plotting.figsize(n, kind=kind))


@pytest.mark.parametrize("kwargs, exc, name", [
    (dict(n_panels=0), ValueError, "n_panels"),
    (dict(n_panels=2.5), TypeError, "n_panels"),
    (dict(kind="bars"), ValueError, "kind"),
    (dict(n_panels=2, cols=3), ValueError, "cols"),
    (dict(panel_aspect=0), ValueError, "panel_aspect"),
])
def test_figsize_errors(kwargs, exc, name):
    with pytest.raises(exc, match=name):
        plotting.figsize(**kwargs)


def test_subplots_rejects_figsize():
    with pytest.raises(TypeError, match="figsize"):
        plotting.subplots(2, figsize=(3, 3))


def test_displayed_px_matches_the_column_arithmetic():
    # 10 pt in a full-width figure: 10/72 in at 100 px per inch
    assert plotting.displayed_px(10, 6.72) == pytest.approx(13.89, abs=0.01)
    # the first draft's 11 in figures with 8 pt ticks, shrunk to 672 px
    assert plotting.displayed_px(8, 11) == pytest.approx(8 * 672 / (72 * 11))
    # a narrow figure is not enlarged
    assert plotting.displayed_px(10, 3) == pytest.approx(plotting.displayed_px(10, 6.72))
    with pytest.raises(ValueError, match="font_pt"):
        plotting.displayed_px(0, 5)
    with pytest.raises(TypeError, match="fig_width_in"):
        plotting.displayed_px(10, "5")


def test_styled_figures_have_readable_smallest_text(expert):
    world = GridWorld()
    with plotting.book_style():
        fig, axes = plotting.subplots(3, kind="grid")
        plot_policy(world, expert, ax=axes[0], title=r"$\pi_E$")
        plot_grid_values(world, np.linspace(-10, 10, 25), ax=axes[1], fmt="{:.1f}")
        plot_visit_counts(world, np.arange(25) * 40, ax=axes[2])
        grid_min = plotting.smallest_font_pt(fig)
        fig2, axes2 = plotting.subplots(2)
        axes2[0].plot([0, 1], [0, 1], label=r"$\mu_E$")
        axes2[0].legend()
        axes2[1].set_xlabel(r"$\beta$")
        plot_min = plotting.smallest_font_pt(fig2)
    for fig_, smallest in ((fig, grid_min), (fig2, plot_min)):
        assert smallest >= plotting.MIN_FONT_PT
        w = fig_.get_size_inches()[0]
        assert plotting.displayed_px(smallest, w) >= plotting.MIN_DISPLAY_PX
    assert plot_min == 9.0                           # tick and legend labels
    # an unstyled 11 in figure with 8 pt ticks is what the checker must flag
    bad, ax = plt.subplots(figsize=(11, 4))
    ax.tick_params(labelsize=8)
    ax.plot([0, 1])
    assert plotting.smallest_font_pt(bad) == 8.0
    assert plotting.displayed_px(8.0, 11) < plotting.MIN_DISPLAY_PX


def test_smallest_font_ignores_hidden_and_empty_text():
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    ax.tick_params(labelsize=11)
    ax.text(0.5, 0.5, "tiny", fontsize=3, visible=False)
    ax.text(0.5, 0.5, "   ", fontsize=2)
    ax.annotate("", xy=(0, 0), xytext=(1, 1), fontsize=1, arrowprops=dict(arrowstyle="->"))
    assert plotting.smallest_font_pt(fig) == 11.0
    ax.text(0.2, 0.2, "shown", fontsize=5)
    assert plotting.smallest_font_pt(fig) == 5.0
    empty = plt.figure()
    assert plotting.smallest_font_pt(empty) is None
    with pytest.raises(TypeError, match="fig"):
        plotting.smallest_font_pt("figure")


def test_figure_png_records_font_and_dpi_in_text_chunks():
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1])
    ax.tick_params(labelsize=7.5)
    png, info = plotting.figure_png(fig, dpi=120)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    text = plotting.read_png_text(png)
    assert float(text["companion.min_font_pt"]) == 7.5 == info["min_font_pt"]
    assert float(text["companion.dpi"]) == 120 == info["dpi"]
    # the chunks keep the PNG valid: matplotlib reads it back at the recorded size
    img = plt.imread(__import__("io").BytesIO(png))
    assert img.shape[:2] == (info["height_px"], info["width_px"])
    assert 4 * 120 * 0.8 < info["width_px"] < 4 * 120 * 1.05      # tight bounding box
    # 7.5 pt at 120 dpi is 12.5 image px: 9 px of it at 9 / 12.5 of the image's width
    assert plotting.readable_width(png) == pytest.approx(info["width_px"] * 9 / 12.5)
    assert plotting.readable_width(png, min_px=12.5) == pytest.approx(info["width_px"])
    with pytest.raises(ValueError, match="png"):
        plotting.read_png_text(b"GIF89a")
    with pytest.raises(ValueError, match="dpi"):
        plotting.figure_png(fig, dpi=0)


def test_readable_width_without_a_record_and_bad_input():
    bare = __import__("io").BytesIO()
    fig, ax = plt.subplots(figsize=(2, 2))
    fig.savefig(bare, format="png")
    plt.close(fig)
    assert plotting.readable_width(bare.getvalue()) is None         # no record: unknown
    with pytest.raises(TypeError, match="png"):
        plotting.readable_width("figure.png")
    with pytest.raises(ValueError, match="min_px"):
        plotting.readable_width(bare.getvalue(), min_px=0)
    with pytest.raises(ValueError, match="png"):
        plotting.readable_width(b"GIF89a")


def test_ipython_formatter_sets_width_at_100_px_per_inch():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1])
    data, md = plotting._ipython_png(fig)
    png = __import__("base64").b64decode(data)
    width_px = int.from_bytes(png[16:20], "big")
    assert md["width"] == round(width_px * 100 / plotting.SAVE_DPI)
    assert "companion.min_font_pt" in plotting.read_png_text(png)
    assert plotting._ipython_png(plt.figure()) is None


def test_use_book_style_sets_rcparams_and_registers_formatter(monkeypatch):
    import IPython
    from matplotlib.figure import Figure

    class Formatter:
        def __init__(self):
            self.types = {}

        def for_type(self, typ, func):
            self.types[typ] = func

        def pop(self, typ, default=None):
            return self.types.pop(typ, default)

    class Shell:
        class display_formatter:
            formatters = {m: Formatter() for m in
                          ("image/png", "image/svg+xml", "image/jpeg", "application/pdf")}

    Shell.display_formatter.formatters["image/svg+xml"].for_type(Figure, print)
    monkeypatch.setattr(IPython, "get_ipython", lambda: Shell)
    with matplotlib.rc_context():
        plotting.use_book_style()
        assert matplotlib.rcParams["font.size"] == 10
        assert matplotlib.rcParams["savefig.dpi"] == plotting.SAVE_DPI
        assert tuple(matplotlib.rcParams["figure.figsize"]) == pytest.approx((6.72, 4.2))
    f = Shell.display_formatter.formatters
    assert f["image/png"].types[Figure] is plotting._ipython_png
    assert Figure not in f["image/svg+xml"].types


def test_policy_arrows_and_letters_scale_with_the_cell(expert):
    world = GridWorld()
    big = plot_policy(world, expert)                       # one 3.6 in grid
    fig, axes = plotting.subplots(3, kind="grid")
    small = plot_policy(world, expert, ax=axes[0])
    g_big = [t for t in labels(big) if t.get_text() == "G"][0].get_fontsize()
    g_small = [t for t in labels(small) if t.get_text() == "G"][0].get_fontsize()
    assert 9 <= g_small <= g_big <= 15
    assert (arrows(small)[0].arrow_patch.get_mutation_scale()
            <= arrows(big)[0].arrow_patch.get_mutation_scale())


def test_notebook_figures_carry_width_and_text_size_through_the_kernel():
    # The inline backend loads lazily and registers its own PNG formatter; use_book_style must
    # win, so that the stored output is the PNG with the text-size record and a display width.
    import base64

    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("from companion.support import plotting\nplotting.use_book_style()"),
        nbformat.v4.new_code_cell("fig, axes = plotting.subplots(2)\naxes[0].plot([0, 1])\n"
                                  "axes[1].set_title(r'$\\pi_2$');"),
    ]
    NotebookClient(nb, kernel_name="python3", timeout=60).execute()
    images = [o for o in nb.cells[1].outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1
    png = base64.b64decode(images[0]["data"]["image/png"])
    text = plotting.read_png_text(png)
    assert float(text["companion.min_font_pt"]) == 9.0
    assert float(text["companion.dpi"]) == plotting.SAVE_DPI
    width_px = int.from_bytes(png[16:20], "big")
    shown = images[0]["metadata"]["image/png"]["width"]
    assert shown == round(width_px * 100 / plotting.SAVE_DPI)
    assert 640 <= shown <= 700                      # a full-width figure: about the 672 px column


# ---------------------------------------------------------------- the book's colours

def _code_of_the_book():
    """(where, source) of every code cell of the book and every module of the package."""
    import json
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1]
    for nb in sorted((root / "book").glob("*.ipynb")):
        for i, cell in enumerate(json.loads(nb.read_text())["cells"]):
            if cell["cell_type"] == "code":
                yield f"{nb.name} cell {i}", "".join(cell["source"])
    for mod in sorted((root / "companion").rglob("*.py")):
        yield str(mod.relative_to(root)), mod.read_text()


def _is_grey(hex_colour):
    r, g, b = (int(hex_colour[i:i + 2], 16) for i in (1, 3, 5))
    return max(r, g, b) - min(r, g, b) <= 8


def test_figures_take_their_colours_from_the_palette():
    """No figure of the book picks a colour outside the Okabe-Ito palette (greys aside), and none
    names red or green: the palette is what keeps series apart for colour-blind readers."""
    import re
    allowed = {c.lower() for c in COLOURS.values()}
    hex_colour = re.compile(r"""["'](#[0-9a-fA-F]{6})["']""")
    named = re.compile(r"""colou?r\s*=\s*["'](red|green|tab:\w+|C\d|r|g)["']""")
    offenders = []
    for where, src in _code_of_the_book():
        for m in hex_colour.finditer(src):
            c = m.group(1).lower()
            if c not in allowed and not _is_grey(c):
                offenders.append((where, c))
        offenders.extend((where, m.group(1)) for m in named.finditer(src))
        offenders.extend((where, m.group(1)) for m in re.finditer(
            r"""cmap\s*=\s*["']((?:RdYlGn|Spectral|jet|hsv|rainbow|gist_rainbow)(?:_r)?)["']""", src))
    assert offenders == []
