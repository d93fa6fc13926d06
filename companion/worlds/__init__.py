"""Every environment of the book, one small file each (in the spirit of Gymnasium's toy-text).

- :mod:`companion.worlds.gridworld` -- gridworlds, the source chapter's 5 x 5 world among them;
- :mod:`companion.worlds.corridor` -- the tightrope corridor, where one mistake is enough;
- :mod:`companion.worlds.cue_maze` -- a T-maze whose cue is seen only at the start;
- :mod:`companion.worlds.braking_road` -- a car, an obstacle, and a tell-tale brake light;
- :mod:`companion.worlds.shortcut` -- a world with a shortcut its demonstrator does not know.

Every world is a :class:`companion.core.mdp.TabularMDP`.
"""

from .braking_road import BRAKE, DRIVE, ROAD_ACTIONS, BrakingRoad
from .corridor import Corridor
from .cue_maze import CUE_ACTIONS, CueMaze
from .gridworld import ACTION_DELTAS, GridWorld, source_gridworld
from .shortcut import SHORTCUT_MAP, shortcut_worlds

__all__ = ["GridWorld", "source_gridworld", "ACTION_DELTAS", "Corridor", "CueMaze", "CUE_ACTIONS",
           "BrakingRoad", "ROAD_ACTIONS", "DRIVE", "BRAKE", "shortcut_worlds", "SHORTCUT_MAP"]
