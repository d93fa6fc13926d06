"""A gridworld with a shortcut its demonstrator does not know about.

:func:`shortcut_worlds` returns the true world and the map the demonstrator believed in; the
demonstrator's optimal policy on its belief is a systematically mediocre teacher.
"""

from __future__ import annotations

from typing import Any

from .gridworld import GridWorld

__all__ = ["SHORTCUT_MAP", "shortcut_worlds"]


SHORTCUT_MAP = ("S.....",
                "......",
                "#.###.",
                "......",
                "......",
                "G.....")
"""The 6 x 6 world of :func:`shortcut_worlds`: a wall across the third row with two gaps."""


def shortcut_worlds(**kwargs: Any) -> tuple[GridWorld, GridWorld]:
    """A world with a shortcut its demonstrator does not know about.

    Returns ``(world, believed)``: ``world`` is :data:`SHORTCUT_MAP` (start top-left, goal
    bottom-left, a wall across the third row with a gap in the second column and one in the
    last); ``believed`` is the same map with the near gap walled up, the map the demonstrator
    planned on. Its optimal policy is a sensible expert that takes the long way round through
    the far gap, so every clone of it inherits the detour: a systematically mediocre teacher.
    Keyword arguments (rewards, ``gamma``, ``slip``) go to both worlds.

    Examples
    --------
    >>> from companion.core.planning import value_iteration
    >>> world, believed = shortcut_worlds()
    >>> world.render(value_iteration(believed).policy).splitlines()[:3]   # the detour
    ['vvvvvv', '>>>>>v', '#v###v']
    >>> world.render(value_iteration(world).policy).splitlines()[:3]      # the shortcut
    ['vvvvvv', '>v<<<v', '#v###v']
    """

    believed_map = list(SHORTCUT_MAP)
    believed_map[2] = "#####."
    return GridWorld.from_map(list(SHORTCUT_MAP), **kwargs), GridWorld.from_map(believed_map, **kwargs)
