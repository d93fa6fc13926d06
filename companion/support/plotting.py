"""The book's figure style, and pictures of gridworld policies and per-cell quantities.

The style
---------
The HTML book's text column is 672 CSS px wide at desktop width. Every figure is drawn for
that column at **100 CSS px per inch**: a full-width figure is :data:`TEXT_WIDTH_IN` = 6.72 in
wide and a font of F pt is shown ``F * 100 / 72`` CSS px tall (10 pt -> 13.9 px, 8 pt -> 11.1 px;
the book's floor of :data:`MIN_DISPLAY_PX` = 9 px is 6.5 pt). A figure W inches wide shown
scaled to the column instead shows F pt as ``F * 672 / (72 * W)`` px, which is why the
11-inch figures of the first draft had 6-7 px tick labels.

A page calls, once, in its set-up cell::

    from companion.support.plotting import use_book_style
    use_book_style()

and then makes every figure with the size helpers, for example::

    from companion.support import plotting
    fig, ax = plotting.subplots()                      # one panel, 6.72 x 4.17 in
    fig, axes = plotting.subplots(2)                   # two side by side, 6.72 x 2.89 in
    fig, axes = plotting.subplots(3)                   # 2 x 2 minus one (line plots: <= 2 columns),
                                                       # 6.72 x 5.78 in
    fig, ax = plotting.subplots(1, kind="grid")        # one gridworld, 3.6 x 3.9 in
    fig, axes = plotting.subplots(3, kind="grid")      # three gridworlds in a row (<= 3), 6.72 x 2.54 in

(:func:`figsize` gives the same sizes for code that calls ``plt.subplots`` itself; never draw
wider than 6.72 in, or everything shrinks). With the style, titles are 10.5 pt, body text and
axis labels 10 pt (13.9 px), tick labels and legends 9 pt (12.5 px), numbers written in grid
cells 7-10 pt (9.7-13.9 px; pass ``fontsize=`` to fix one). Labels are written in mathtext,
``ax.set_xlabel(r"$\\beta$")``, ``label=r"$\\pi_2$"``, never "beta" or "pi_2". At a phone's 420 px
the column is about 390 px, which would show a full-width figure at 58 % (9 pt -> 7 px). So
the book keeps each figure at least as wide as :func:`readable_width` says its text needs
(the Sphinx extension ``_ext/book_sphinx.py`` turns it into a CSS class), and a figure wider
than the phone's column scrolls sideways in its own box; the browser check asserts 9 px at
both widths.

:func:`use_book_style` sets the rcParams in :data:`BOOK_RC` (``book_style()`` is the same as a
context manager) and, inside IPython, replaces the inline backend's PNG formatter with
:func:`figure_png`: figures are saved at :data:`SAVE_DPI` = 150 dpi, the output's display
width is set to 100 px per inch (so a narrow figure is not blown up to the column), and the
PNG carries two ``tEXt`` chunks, ``companion.min_font_pt`` (the smallest font size, in points,
of any text actually drawn; mathtext sub- and superscripts are drawn about 0.7 times smaller
than that nominal size) and ``companion.dpi``. The browser check (``tools/check_html.py``) reads
them and computes the smallest text as displayed: ``min_font_pt * dpi / 72`` image pixels,
times the ratio of the image's displayed width to its natural width.

Alt text: a figure made by a notebook cell gets its alt text from the cell's metadata,
next to the caption::

    "mystnb": {"figure": {"caption": "...", "name": "fig-..."},
               "image": {"alt": "Two gridworlds of arrows: ..."}}

The alt text says what the figure shows (not its file name).

The grid pictures
-----------------
:func:`plot_policy` draws a policy as arrows (goal ``G``, trap ``X``, start ``S``, walls in
grey) and can colour in red the cells where it disagrees with a reference policy.
:func:`plot_grid_values` shades cells by a number (visit counts, values, rewards), writes the
numbers in at a size that fits the cell, marks the goal and trap cells with coloured frames and
letters, and can add a colour bar. :func:`plot_visit_counts` is the counts' version. All draw
on a given ``Axes`` (or a new one) and return it.
"""

from __future__ import annotations

import base64
import contextlib
import math
import struct
import zlib
from collections.abc import Iterator
from io import BytesIO
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..core.checks import as_float_array, as_index_array, check_int, check_real
from ..worlds.gridworld import ACTION_DELTAS, GridWorld

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Colormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle
    from matplotlib.typing import RcKeyType

__all__ = [
    "BOOK_RC", "TEXT_WIDTH_IN", "CSS_PX_PER_IN", "SAVE_DPI", "MIN_DISPLAY_PX",
    "use_book_style", "book_style", "figsize", "subplots", "displayed_px",
    "smallest_font_pt", "figure_png", "read_png_text", "readable_width",
    "plot_policy", "plot_grid_values", "plot_visit_counts",
    "COLOURS", "PALETTE", "DISAGREE_COLOUR", "GOAL_COLOUR", "TRAP_COLOUR",
]

#: Width of the book's text column at desktop width, in CSS px.
TEXT_COLUMN_PX = 672
#: CSS px per inch of figure (figures are drawn at the size they are shown).
CSS_PX_PER_IN = 100
#: Width of a full-width figure, in inches (6.72).
TEXT_WIDTH_IN = TEXT_COLUMN_PX / CSS_PX_PER_IN
#: Resolution figures are saved at, in dpi (1.5 image px per CSS px, sharp on hi-dpi screens).
SAVE_DPI = 150
#: The smallest text, in CSS px as displayed at desktop width, that the book allows.
MIN_DISPLAY_PX = 9.0
MIN_FONT_PT = MIN_DISPLAY_PX * 72 / CSS_PX_PER_IN    # 6.48 pt
CELL_FONT_RANGE = (7.0, 10.0)                        # in-cell numbers: 9.7 to 13.9 px

#: The book's colours, the palette of Okabe & Ito (2008), *Color universal design*, whose
#: eight colours stay distinct under the common colour-vision deficiencies (Wong 2011, *Points
#: of view: Color blindness*, Nature Methods 8, 441). Figures take their colours from here, by
#: name, and tell their series apart by marker or line style as well, never by colour alone.
COLOURS = {
    "blue": "#0072B2",
    "orange": "#E69F00",
    "green": "#009E73",           # Okabe & Ito's bluish green
    "vermillion": "#D55E00",
    "purple": "#CC79A7",          # reddish purple
    "sky": "#56B4E9",
    "yellow": "#F0E442",
    "black": "#000000",
}
#: The order in which a plot's lines take the colours (matplotlib's property cycle).
PALETTE = [COLOURS[k] for k in ("blue", "orange", "green", "vermillion", "purple", "sky", "black")]

#: The arrows of cells where a policy differs from its reference (:func:`plot_policy`).
DISAGREE_COLOUR = COLOURS["vermillion"]
#: The goal's letter G in the gridworld drawings.
GOAL_COLOUR = COLOURS["green"]
#: The trap's letter X in the gridworld drawings.
TRAP_COLOUR = COLOURS["vermillion"]
#: The start's letter S in the gridworld drawings.
START_COLOUR = COLOURS["blue"]
WALL_COLOUR = "0.55"

PNG_KEY_FONT = "companion.min_font_pt"
PNG_KEY_DPI = "companion.dpi"

#: The rcParams of the book's matplotlib style (applied by :func:`use_book_style`).
BOOK_RC: dict[RcKeyType, Any] = {
    "figure.figsize": (TEXT_WIDTH_IN, 4.2),
    "figure.dpi": CSS_PX_PER_IN,
    "savefig.dpi": SAVE_DPI,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "savefig.pad_inches": 0.03,                      # keeps a full-width figure within 6.8 in
    "figure.constrained_layout.use": True,
    "font.size": 10.0,
    "axes.titlesize": 10.5,
    "axes.labelsize": 10.0,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
    "legend.fontsize": 9.0,
    "legend.title_fontsize": 9.0,
    "legend.framealpha": 0.9,
    "figure.titlesize": 11.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": False,
    "axes.formatter.use_mathtext": True,
    "mathtext.fontset": "dejavusans",
    "lines.linewidth": 1.8,
    "lines.markersize": 5.0,
    "image.cmap": "viridis",
    "axes.prop_cycle": f"cycler(color={PALETTE!r})",     # matplotlib parses the string
}

# The rows x columns a panel count is laid out in: line plots at most two side by side (a
# 3.4 in panel still has room for 9 pt tick labels), square gridworlds at most three.
_MAX_COLS = {"plot": 2, "grid": 3}
_PANEL_ASPECT = {"plot": 0.62, "grid": 1.0}


def use_book_style() -> None:
    """Apply the book's figure style (call once, in a page's set-up cell).

    Sets the rcParams in :data:`BOOK_RC` and, when running inside IPython, registers
    :func:`figure_png` as the PNG formatter of matplotlib figures, so every figure shown by the
    notebook carries its smallest font size and dpi for the browser check. Calling it again is
    harmless.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    matplotlib.rcParams.update(BOOK_RC)
    # pyplot loads its backend lazily, with the first figure; the inline backend registers its
    # own PNG formatter then, so load it now, before ours replaces it.
    plt.close(plt.figure())
    try:
        from IPython import get_ipython
    except ImportError:                                # plain Python: nothing to register
        return
    shell = get_ipython()
    if shell is None:
        return
    from matplotlib.figure import Figure
    formatters = shell.display_formatter.formatters
    for mime in ("image/svg+xml", "image/jpeg", "application/pdf"):
        formatters[mime].pop(Figure, None)             # one image per figure, the PNG below
    formatters["image/png"].for_type(Figure, _ipython_png)


@contextlib.contextmanager
def book_style() -> Iterator[None]:
    """The book's rcParams for the duration of a ``with`` block (no formatter is registered)."""
    import matplotlib
    with matplotlib.rc_context(BOOK_RC):
        yield


def _layout(n_panels: int, kind: str, cols: int | None) -> tuple[int, int, int]:
    n_panels = check_int(n_panels, "n_panels", low=1)
    if kind not in _MAX_COLS:
        raise ValueError(f"kind must be 'plot' or 'grid', got {kind!r}")
    if cols is None:
        cols = min(n_panels, _MAX_COLS[kind])
    else:
        cols = check_int(cols, "cols", low=1, high=n_panels)
    return n_panels, math.ceil(n_panels / cols), cols


def figsize(n_panels: int = 1, *, kind: str = "plot", cols: int | None = None,
            panel_aspect: float | None = None) -> tuple[float, float]:
    """Width and height (inches) of a figure of ``n_panels`` panels for the text column.

    Parameters
    ----------
    n_panels : int, default 1
    kind : {"plot", "grid"}
        ``"plot"``: line/bar/scatter panels, at most two per row, full width (6.72 in); panel
        height over width 0.62 for one column, 0.86 for two (one panel: 6.72 x 4.17 in, two:
        6.72 x 2.89 in, three or four: 2 x 2, 6.72 x 5.78 in). ``"grid"``: square gridworld
        panels, at most three per row, 0.3 in added per row for a title; one grid is 3.6 in wide
        (shown 360 px), two or three fill the width (two: 6.72 x 3.66 in, three: 6.72 x 2.54 in).
    cols : int, optional
        Columns (at most ``n_panels``); rows follow.
    panel_aspect : float, optional
        Panel height over panel width.

    Returns
    -------
    (float, float)

    Examples
    --------
    >>> figsize()
    (6.72, 4.17)
    >>> figsize(2)
    (6.72, 2.89)
    >>> figsize(3, kind="grid")
    (6.72, 2.54)
    >>> figsize(3)
    (6.72, 5.78)
    >>> figsize(3, cols=3, panel_aspect=0.9)
    (6.72, 2.02)
    """
    n_panels, rows, cols = _layout(n_panels, kind, cols)
    aspect = _PANEL_ASPECT[kind] if panel_aspect is None else check_real(
        panel_aspect, "panel_aspect", low=0.05, high=5.0)
    if kind == "grid" and n_panels == 1 and cols == 1:
        width = 3.6
    else:
        width = TEXT_WIDTH_IN
    panel_w = width / cols
    if kind == "plot":
        # Axis labels and ticks take roughly the same height whatever the panel size, so a
        # narrow panel gets a taller aspect than a wide one.
        if panel_aspect is None and cols > 1:
            aspect = 0.86
        height = rows * panel_w * aspect
    else:
        height = rows * (panel_w * aspect + 0.3)     # room for a one-line title
    return (round(width, 2), round(height, 2))


def subplots(n_panels: int = 1, *, kind: str = "plot", cols: int | None = None,
             panel_aspect: float | None = None, **kwargs: Any) -> tuple[Figure, Any]:
    """A figure of ``n_panels`` axes sized by :func:`figsize`.

    Returns ``(fig, ax)`` for one panel and ``(fig, axes)`` with a flat array of exactly
    ``n_panels`` axes otherwise (unused cells of the last row are removed). Other keyword
    arguments go to ``plt.subplots`` (e.g. ``sharey=True``).
    """
    import matplotlib.pyplot as plt
    n_panels, rows, cols = _layout(n_panels, kind, cols)
    if "figsize" in kwargs:
        raise TypeError("subplots sets figsize itself; call plt.subplots to choose your own")
    fig, axes = plt.subplots(rows, cols, squeeze=False,
                             figsize=figsize(n_panels, kind=kind, cols=cols, panel_aspect=panel_aspect),
                             **kwargs)
    axes = axes.ravel()
    for ax in axes[n_panels:]:
        ax.remove()
    axes = axes[:n_panels]
    return (fig, axes[0]) if n_panels == 1 else (fig, axes)


def displayed_px(font_pt: float, fig_width_in: float, *, column_px: float = TEXT_COLUMN_PX) -> float:
    """CSS px height of a ``font_pt`` font in a figure ``fig_width_in`` wide, as shown in the book.

    The book shows a figure at 100 CSS px per inch, shrunk to the column if wider.

    >>> round(displayed_px(10, 6.72), 1), round(displayed_px(8, 11), 1)
    (13.9, 6.8)
    """
    font_pt = check_real(font_pt, "font_pt", low=0, low_open=True)
    fig_width_in = check_real(fig_width_in, "fig_width_in", low=0, low_open=True)
    column_px = check_real(column_px, "column_px", low=0, low_open=True)
    shown_width = min(fig_width_in * CSS_PX_PER_IN, column_px)
    return font_pt / 72 * CSS_PX_PER_IN * shown_width / (fig_width_in * CSS_PX_PER_IN)


class _TextRecorder:
    """Collects the font size of every non-empty text a renderer draws."""

    def __init__(self) -> None:
        self.sizes: list[float] = []

    @contextlib.contextmanager
    def recording(self) -> Iterator[_TextRecorder]:
        from matplotlib.backends.backend_agg import RendererAgg
        draw_text, draw_tex = RendererAgg.draw_text, RendererAgg.draw_tex
        sizes = self.sizes

        def text(renderer: Any, gc: Any, x: float, y: float, s: str, prop: Any, angle: float,
                 ismath: bool | str = False, mtext: Any = None) -> None:
            if str(s).strip():
                sizes.append(prop.get_size_in_points())
            return draw_text(renderer, gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)

        def tex(renderer: Any, gc: Any, x: float, y: float, s: str, prop: Any, angle: float, *,
                mtext: Any = None) -> None:
            if str(s).strip():
                sizes.append(prop.get_size_in_points())
            return draw_tex(renderer, gc, x, y, s, prop, angle, mtext=mtext)

        RendererAgg.draw_text, RendererAgg.draw_tex = text, tex  # type: ignore[method-assign]
        try:
            yield self
        finally:
            RendererAgg.draw_text, RendererAgg.draw_tex = draw_text, draw_tex  # type: ignore[method-assign]


def _render(fig: Figure, dpi: float, bbox_inches: Any) -> tuple[bytes, float | None]:
    from matplotlib.figure import Figure
    if not isinstance(fig, Figure):
        raise TypeError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    dpi = check_real(dpi, "dpi", low=10, high=1200)
    buf = BytesIO()
    recorder = _TextRecorder()
    with recorder.recording():
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches=bbox_inches,
                    facecolor=fig.get_facecolor(), edgecolor=fig.get_edgecolor())
    smallest = min(recorder.sizes) if recorder.sizes else None
    return buf.getvalue(), smallest


def smallest_font_pt(fig: Figure) -> float | None:
    """The smallest font size (points) of any non-empty text drawn in ``fig`` (None if none).

    Only text that is actually drawn counts (tick labels of hidden ticks do not).
    """
    return _render(fig, 72, "tight")[1]


def figure_png(fig: Figure, *, dpi: float = SAVE_DPI,
               bbox_inches: Any = "tight") -> tuple[bytes, dict[str, Any]]:
    """PNG bytes of ``fig`` with its smallest font size and dpi in ``tEXt`` chunks.

    Returns
    -------
    (bytes, dict)
        The PNG and the recorded values ``{"min_font_pt": float or None, "dpi": float,
        "width_px": int, "height_px": int}``.
    """
    png, smallest = _render(fig, dpi, bbox_inches)
    text = {PNG_KEY_DPI: f"{float(dpi):g}"}
    if smallest is not None:
        text[PNG_KEY_FONT] = f"{smallest:.3f}"
    png = _add_png_text(png, text)
    width, height = struct.unpack(">II", png[16:24])
    return png, {"min_font_pt": smallest, "dpi": float(dpi), "width_px": width, "height_px": height}


def _ipython_png(fig: Figure) -> tuple[str, dict[str, int]] | None:
    if not fig.axes and not fig.lines:                 # as IPython does: no image for an empty figure
        return None
    png, info = figure_png(fig)
    # Shown at 100 CSS px per inch of figure (the book column is 672 px = 6.72 in).
    width = round(info["width_px"] * CSS_PX_PER_IN / info["dpi"])
    return base64.b64encode(png).decode("ascii"), {"width": width}


def _add_png_text(png: bytes, text: dict[str, str]) -> bytes:
    """Insert ``tEXt`` chunks just before IEND."""
    if png[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("png is not a PNG image")
    chunks = b""
    for key, value in text.items():
        body = key.encode("latin-1") + b"\0" + value.encode("latin-1")
        chunks += struct.pack(">I", len(body)) + b"tEXt" + body + struct.pack(
            ">I", zlib.crc32(b"tEXt" + body) & 0xFFFFFFFF)
    iend = png.rindex(b"IEND") - 4
    return png[:iend] + chunks + png[iend:]


def read_png_text(png: bytes | bytearray) -> dict[str, str]:
    """The ``tEXt`` chunks of PNG bytes, as a dict of str."""
    if png[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("png is not a PNG image")
    out, pos = {}, 8
    while pos + 8 <= len(png):
        length, kind = struct.unpack(">I4s", png[pos:pos + 8])
        if kind == b"tEXt":
            key, _, value = png[pos + 8:pos + 8 + length].partition(b"\0")
            out[key.decode("latin-1")] = value.decode("latin-1")
        if kind == b"IEND":
            break
        pos += 12 + length
    return out


def readable_width(png: bytes | bytearray, min_px: float = MIN_DISPLAY_PX) -> float | None:
    """The narrowest display width, in CSS px, at which a figure's smallest text is shown at
    ``min_px`` CSS px, from the record :func:`figure_png` writes; ``None`` without one.

    Text of ``min_font_pt`` points saved at ``dpi`` is ``min_font_pt * dpi / 72`` image pixels
    tall, and the image is scaled by its display width over its width in pixels.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(figsize=(6.72, 3))
    >>> _ = ax.set_xlabel("x", fontsize=9)
    >>> ax.tick_params(labelsize=9)
    >>> png, info = figure_png(fig, dpi=150)
    >>> round(readable_width(png) / info["width_px"], 3)   # 9 px of 9 pt at 150 dpi
    0.48
    >>> plt.close(fig)
    """
    if not isinstance(png, (bytes, bytearray)):
        raise TypeError(f"png must be the bytes of a PNG image, got {type(png).__name__}")
    if not min_px > 0:
        raise ValueError(f"min_px must be a positive size in CSS px, got {min_px!r}")
    text = read_png_text(png)
    if PNG_KEY_FONT not in text:
        return None
    pt, dpi = float(text[PNG_KEY_FONT]), float(text.get(PNG_KEY_DPI, SAVE_DPI))
    width_px = struct.unpack(">I", png[16:20])[0]
    return min_px * width_px / (pt * dpi / 72)


# --------------------------------------------------------------------------- grid pictures

def _axes(ax: Axes | None, grid: GridWorld) -> Axes:
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(figsize=figsize(1, kind="grid"))
    return ax


def _cell_pt(ax: Axes, grid: GridWorld) -> float:
    """Approximate side of one cell in points (before the layout engine trims the axes)."""
    box = ax.get_position()
    w_in, h_in = ax.figure.get_size_inches()  # type: ignore[union-attr]  # (a SubFigure has none)
    side = min(box.width * w_in / grid.n_cols, box.height * h_in / grid.n_rows) * 72
    return side


def _frame(ax: Axes, grid: GridWorld, title: str | None) -> None:
    ax.set_xlim(-0.5, grid.n_cols - 0.5)
    ax.set_ylim(grid.n_rows - 0.5, -0.5)          # row 0 at the top, as in the printed matrix
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    for k in range(grid.n_rows + 1):
        ax.plot([-0.5, grid.n_cols - 0.5], [k - 0.5, k - 0.5], color="0.75", lw=0.8, zorder=1)
    for k in range(grid.n_cols + 1):
        ax.plot([k - 0.5, k - 0.5], [-0.5, grid.n_rows - 0.5], color="0.75", lw=0.8, zorder=1)
    if title:
        ax.set_title(title)


def _rect(c: float | np.integer[Any], r: float | np.integer[Any], colour: str, alpha: float = 1.0,
          **kwargs: Any) -> Rectangle:
    from matplotlib.patches import Rectangle
    kw: dict[str, Any] = dict(facecolor=colour, edgecolor="0.75", alpha=alpha, zorder=0)
    kw.update(kwargs)
    return Rectangle((c - 0.5, r - 0.5), 1, 1, **kw)


def _check_grid(grid: object) -> None:
    if not isinstance(grid, GridWorld):
        raise TypeError(f"grid must be a GridWorld, got {type(grid).__name__}")


def plot_policy(grid: GridWorld, policy: npt.ArrayLike, *, ax: Axes | None = None, title: str | None = None,
                reference: npt.ArrayLike | None = None, show_start: bool = True) -> Axes:
    """Draw a deterministic policy as arrows on the grid.

    Parameters
    ----------
    grid : GridWorld
    policy : array of int (S,)
        Action per state (0 up, 1 down, 2 left, 3 right).
    ax : matplotlib Axes, optional
    title : str, optional
    reference : array of int (S,), optional
        Another policy (e.g. the expert's); cells where ``policy`` differs are shaded and get
        vermillion arrows (:data:`~companion.support.plotting.DISAGREE_COLOUR`), so the difference
        does not rest on colour alone.
    show_start : bool, default True
        Mark the start cell with a blue ``S``.

    Returns
    -------
    matplotlib Axes
    """
    _check_grid(grid)
    policy = as_index_array(policy, "policy", n=grid.n_actions, ndim=1)
    if policy.size != grid.n_states:
        raise ValueError(f"policy must have {grid.n_states} entries, got {policy.size}")
    if reference is not None:
        reference = as_index_array(reference, "reference", n=grid.n_actions, ndim=1)
        if reference.size != grid.n_states:
            raise ValueError(f"reference must have {grid.n_states} entries, got {reference.size}")
    ax = _axes(ax, grid)
    _frame(ax, grid, title)
    cell = _cell_pt(ax, grid)
    letter_pt = float(np.clip(0.4 * cell, 9.0, 15.0))
    start_pt = float(np.clip(0.22 * cell, 7.5, 10.0))
    arrow_scale = float(np.clip(0.35 * cell, 7.0, 14.0))
    rows, cols = np.divmod(np.arange(grid.n_states), grid.n_cols)
    for s in range(grid.n_states):
        r, c = rows[s], cols[s]
        if grid.walls[s]:
            ax.add_patch(_rect(c, r, WALL_COLOUR))
            continue
        if grid.goals[s]:
            ax.text(c, r, "G", ha="center", va="center", fontsize=letter_pt, fontweight="bold",
                    color=GOAL_COLOUR)
            continue
        if grid.traps[s]:
            ax.text(c, r, "X", ha="center", va="center", fontsize=letter_pt, fontweight="bold",
                    color=TRAP_COLOUR)
            continue
        dr, dc = ACTION_DELTAS[policy[s]]
        differs = reference is not None and policy[s] != reference[s]
        colour = DISAGREE_COLOUR if differs else "black"
        if differs:                                   # shaded too: not colour alone
            ax.add_patch(_rect(c, r, DISAGREE_COLOUR, alpha=0.2))
        ax.annotate("", xy=(c + 0.34 * dc, r + 0.34 * dr), xytext=(c - 0.2 * dc, r - 0.2 * dr),
                    arrowprops=dict(arrowstyle="-|>", lw=max(1.2, arrow_scale / 7), color=colour,
                                    mutation_scale=arrow_scale),
                    zorder=3)
        if show_start and s == grid.start_state:
            ax.text(c - 0.3, r + 0.3, "S", ha="center", va="center", fontsize=start_pt,
                    color=START_COLOUR, fontweight="bold")
    return ax


def plot_grid_values(grid: GridWorld, values: npt.ArrayLike, *, ax: Axes | None = None,
                     title: str | None = None, cmap: str | Colormap = "Blues", fmt: str = "{:g}",
                     annotate: bool = True, vmin: float | None = None, vmax: float | None = None,
                     colorbar: bool | None = None, colorbar_label: str | None = None,
                     markers: bool = True, fontsize: float | None = None) -> Axes:
    """Shade each cell by ``values[s]``, write the numbers in, mark the goal and trap cells.

    Parameters
    ----------
    grid : GridWorld
    values : array of float (S,)
    ax : matplotlib Axes, optional
    title : str, optional
    cmap : str or Colormap, default "Blues"
    fmt : str, default "{:g}"
        Format of the numbers written in the cells.
    annotate : bool, default True
        Write the numbers in (wall cells get none).
    vmin, vmax : float, optional
        Colour scale limits.
    colorbar : bool, optional
        Add a colour bar. Default: only when the numbers are not written in (then colour is the
        only way to read a cell's number).
    colorbar_label : str, optional
        The colour bar's label (mathtext welcome); passing one turns the colour bar on.
    markers : bool, default True
        Frame the goal cells in green and the trap cells in red, with a small ``G``/``X`` in
        the cell's corner (or centred when the numbers are not written in); walls are grey.
    fontsize : float, optional
        Size (pt) of the numbers; by default the largest in 7-10 pt that fits the cell.

    Returns
    -------
    matplotlib Axes
        The image is ``ax.images[-1]``; the colour bar, if any, is ``ax.images[-1].colorbar``.
    """
    _check_grid(grid)
    values = as_float_array(values, "values", shape=(grid.n_states,))
    if fontsize is not None:
        fontsize = check_real(fontsize, "fontsize", low=MIN_FONT_PT, high=30)
    ax = _axes(ax, grid)
    img = grid.as_grid(values)
    im = ax.imshow(img, cmap=cmap, vmin=vmin, vmax=vmax, zorder=0,
                   extent=(-0.5, grid.n_cols - 0.5, grid.n_rows - 0.5, -0.5))
    _frame(ax, grid, title)
    cell = _cell_pt(ax, grid)
    for s in np.flatnonzero(grid.walls):
        r, c = divmod(int(s), grid.n_cols)
        ax.add_patch(_rect(c, r, WALL_COLOUR, zorder=2))
    if annotate:
        texts = [fmt.format(v) for v in values]
        if fontsize is None:
            # DejaVu Sans digits are about 0.6 em wide; leave a little margin in the cell.
            widest = max(len(t) for t, w in zip(texts, grid.walls) if not w) if (~grid.walls).any() else 1
            fontsize = float(np.clip(0.9 * cell / (0.6 * max(widest, 1)), *CELL_FONT_RANGE))
        # White text on dark cells, black on light ones, judged by the cell colour's luminance,
        # so that sequential and diverging colour maps both stay readable.
        rgba: Any = im.cmap(im.norm(values))          # (n, 4): a colour per value
        luminance = rgba[:, :3] @ np.array([0.299, 0.587, 0.114])
        for s in range(grid.n_states):
            if grid.walls[s]:
                continue
            r, c = divmod(s, grid.n_cols)
            ax.text(c, r, texts[s], ha="center", va="center", fontsize=fontsize,
                    color="white" if luminance[s] < 0.5 else "black", zorder=4)
    if markers:
        letter_pt = float(np.clip(0.22 * cell, 7.5, 10.0)) if annotate else float(
            np.clip(0.4 * cell, 9.0, 15.0))
        for cells, colour, letter in ((grid.goals, GOAL_COLOUR, "G"), (grid.traps, TRAP_COLOUR, "X")):
            for s in np.flatnonzero(cells):
                r, c = divmod(int(s), grid.n_cols)
                ax.add_patch(_rect(c, r, "none", edgecolor=colour, lw=2.2, zorder=3))
                if annotate:
                    ax.text(c - 0.44, r - 0.42, letter, ha="left", va="top", fontsize=letter_pt,
                            fontweight="bold", color=colour, zorder=5,
                            bbox=dict(boxstyle="square,pad=0.08", fc="white", ec="none", alpha=0.85))
                else:
                    ax.text(c, r, letter, ha="center", va="center", fontsize=letter_pt,
                            fontweight="bold", color=colour, zorder=5,
                            bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.85))
    if colorbar is None:
        colorbar = (not annotate) or colorbar_label is not None
    if colorbar:
        cb = ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        if colorbar_label is not None:
            cb.set_label(colorbar_label)
    return ax


def plot_visit_counts(grid: GridWorld, counts: npt.ArrayLike, *, ax: Axes | None = None,
                      title: str | None = "Demonstration visit counts", **kwargs: Any) -> Axes:
    """How often each cell appears in a data set, as a shaded, annotated grid.

    Other keyword arguments go to :func:`plot_grid_values`.
    """
    counts = np.asarray(counts)
    kwargs.setdefault("fmt", "{:.0f}")
    kwargs.setdefault("vmin", 0)
    return plot_grid_values(grid, counts, ax=ax, title=title, **kwargs)
