"""Pictures of gridworld policies and per-cell quantities.

:func:`plot_policy` draws a policy as arrows (goal ``G``, trap ``X``, start ``S``, walls in grey),
and can colour in red the cells where it disagrees with a reference policy.
:func:`plot_grid_values` shades cells by a number (visit counts, values, rewards) and can write
the numbers in. Both draw on a given matplotlib ``Axes`` (or a new one) and return it, so pages
compose them into multi-panel figures.
"""

from __future__ import annotations

import numpy as np

from ._checks import as_float_array, as_index_array
from .worlds.gridworld import ACTION_DELTAS, GridWorld

__all__ = ["plot_policy", "plot_grid_values", "plot_visit_counts"]

DISAGREE_COLOUR = "#d62728"


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(figsize=(4, 4))
    return ax


def _frame(ax, grid, title):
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


def plot_policy(grid, policy, *, ax=None, title=None, reference=None, show_start=True):
    """Draw a deterministic policy as arrows on the grid.

    Parameters
    ----------
    grid : GridWorld
    policy : array of int (S,)
        Action per state (0 up, 1 down, 2 left, 3 right).
    ax : matplotlib Axes, optional
    title : str, optional
    reference : array of int (S,), optional
        Another policy (e.g. the expert's); cells where ``policy`` differs get red arrows.
    show_start : bool, default True
        Mark the start cell with a blue ``S``.

    Returns
    -------
    matplotlib Axes
    """
    if not isinstance(grid, GridWorld):
        raise TypeError(f"grid must be a GridWorld, got {type(grid).__name__}")
    policy = as_index_array(policy, "policy", n=grid.n_actions, ndim=1)
    if policy.size != grid.n_states:
        raise ValueError(f"policy must have {grid.n_states} entries, got {policy.size}")
    if reference is not None:
        reference = as_index_array(reference, "reference", n=grid.n_actions, ndim=1)
        if reference.size != grid.n_states:
            raise ValueError(f"reference must have {grid.n_states} entries, got {reference.size}")
    ax = _axes(ax)
    _frame(ax, grid, title)
    rows, cols = np.divmod(np.arange(grid.n_states), grid.n_cols)
    for s in range(grid.n_states):
        r, c = rows[s], cols[s]
        if grid.walls[s]:
            ax.add_patch(_rect(c, r, "0.55"))
            continue
        if grid.goals[s]:
            ax.text(c, r, "G", ha="center", va="center", fontsize=15, fontweight="bold", color="#2ca02c")
            continue
        if grid.traps[s]:
            ax.text(c, r, "X", ha="center", va="center", fontsize=15, fontweight="bold", color=DISAGREE_COLOUR)
            continue
        dr, dc = ACTION_DELTAS[policy[s]]
        colour = DISAGREE_COLOUR if reference is not None and policy[s] != reference[s] else "black"
        ax.annotate("", xy=(c + 0.34 * dc, r + 0.34 * dr), xytext=(c - 0.2 * dc, r - 0.2 * dr),
                    arrowprops=dict(arrowstyle="-|>", lw=2, color=colour, mutation_scale=14),
                    zorder=3)
        if show_start and s == grid.start_state:
            ax.text(c - 0.3, r + 0.3, "S", ha="center", va="center", fontsize=9, color="#1f4fbf",
                    fontweight="bold")
    return ax


def _rect(c, r, colour, alpha=1.0):
    from matplotlib.patches import Rectangle
    return Rectangle((c - 0.5, r - 0.5), 1, 1, facecolor=colour, edgecolor="0.75", alpha=alpha, zorder=0)


def plot_grid_values(grid, values, *, ax=None, title=None, cmap="Blues", fmt="{:g}",
                     annotate=True, vmin=None, vmax=None, colorbar=False):
    """Shade each cell by ``values[s]`` (optionally writing the number in).

    Returns the Axes; the image (for a colour bar) is ``ax.images[-1]``.
    """
    if not isinstance(grid, GridWorld):
        raise TypeError(f"grid must be a GridWorld, got {type(grid).__name__}")
    values = as_float_array(values, "values", shape=(grid.n_states,))
    ax = _axes(ax)
    img = grid.as_grid(values)
    im = ax.imshow(img, cmap=cmap, vmin=vmin, vmax=vmax, zorder=0,
                   extent=(-0.5, grid.n_cols - 0.5, grid.n_rows - 0.5, -0.5))
    _frame(ax, grid, title)
    if annotate:
        # White text on dark cells, black on light ones, judged by the cell colour's luminance,
        # so that sequential and diverging colour maps both stay readable.
        rgba = im.cmap(im.norm(values))
        luminance = rgba[:, :3] @ np.array([0.299, 0.587, 0.114])
        for s in range(grid.n_states):
            r, c = divmod(s, grid.n_cols)
            ax.text(c, r, fmt.format(values[s]), ha="center", va="center", fontsize=9,
                    color="white" if luminance[s] < 0.5 else "black")
    if colorbar:
        ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    return ax


def plot_visit_counts(grid, counts, *, ax=None, title="Demonstration visit counts"):
    """How often each cell appears in a data set, as a shaded, annotated grid."""
    counts = np.asarray(counts)
    return plot_grid_values(grid, counts, ax=ax, title=title, fmt="{:.0f}", vmin=0)
