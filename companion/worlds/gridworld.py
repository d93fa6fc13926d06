"""Gridworlds: the book's running example.

A :class:`GridWorld` is a :class:`~companion.core.mdp.TabularMDP` laid out on a rectangle of
cells, numbered row-major from the top-left (state ``s = row * n_cols + col``, zero-based).
The four actions are up, down, left and right, in that order (the source chapter's order;
its R code prints them as 1-4). A move into the border or into a wall leaves the agent where
it is. Goals and traps are terminal; every other cell costs a small step reward on entry.

The defaults build the source chapter's world exactly: a 5 x 5 grid, start in the top-left
corner, goal in the bottom-right corner (+10), one trap in the centre (-10), step reward -0.1,
discount 0.95. :meth:`GridWorld.from_map` builds one from an ASCII picture.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Self

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..core.checks import as_index_array, check_int, check_probability, check_real
from ..core.mdp import TabularMDP

__all__ = ["GridWorld", "source_gridworld", "ACTIONS", "ACTION_DELTAS", "MAP_SYMBOLS"]

ACTIONS = ("up", "down", "left", "right")
#: (row, column) displacement of each action.
ACTION_DELTAS = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]])
# For slips: the two directions perpendicular to each action.
_PERPENDICULAR = np.array([[2, 3], [2, 3], [0, 1], [0, 1]])

#: Symbols understood by :meth:`GridWorld.from_map`.
MAP_SYMBOLS = {".": "free", "S": "start", "G": "goal", "X": "trap", "#": "wall"}


class GridWorld(TabularMDP):
    """A rectangular gridworld with a start, goals, traps and walls.

    Parameters
    ----------
    shape : int or (int, int), default (5, 5)
        Number of rows and columns (an int means a square grid).
    start : (int, int), default (0, 0)
        Start cell (row, column), zero-based.
    goals : sequence of (int, int), optional
        Goal cells: terminal, entering one gives ``goal_reward`` and counts as success.
        Default: the bottom-right corner.
    traps : sequence of (int, int), optional
        Trap cells: terminal, entering one gives ``trap_reward``. Default: the centre cell
        ``(n_rows // 2, n_cols // 2)`` on grids of at least 3 x 3, none on smaller ones.
    walls : sequence of (int, int), default ()
        Blocked cells; a move into one leaves the agent in place.

        ``goals``, ``traps`` and ``walls`` are always *sequences* of cells, even of one:
        ``goals=[(4, 4)]``. A flat sequence of integers, ``goals=[4, 4]`` or ``(4, 4)``, is
        refused rather than read as one cell, since it could as well mean the state indices
        4 and 4 (a :class:`~companion.core.mdp.TabularMDP` takes state indices).
    goal_reward, trap_reward, step_reward : float
        Rewards for entering a goal, a trap, or any other cell (defaults 10, -10, -0.1).
    gamma : float, default 0.95
        Discount factor in [0, 1).
    slip : float, default 0.0
        Probability that a move goes sideways instead: each of the two perpendicular
        directions is taken with probability ``slip / 2``.

    Raises
    ------
    ValueError
        When a cell is not a (row, col) pair of integers inside the grid, a flat sequence is
        given for ``goals``, ``traps`` or ``walls``, no goal is given, or two of start,
        goals, traps and walls share a cell.
    TypeError
        When a cell's coordinates are not integers (``(1.5, 2)``).

    Examples
    --------
    >>> world = GridWorld()            # the source chapter's 5 x 5 world
    >>> world.n_states, world.start_state, world.to_state(4, 4)
    (25, 0, 24)
    >>> int(world.next_states[0, 1, 0])     # moving down from the top-left corner
    5
    """

    # Cleared by replace(rewards=...): they no longer describe the copy's rewards.
    _reward_attributes = ("goal_reward", "trap_reward", "step_reward")

    n_rows: int
    n_cols: int
    walls: NDArray[np.bool_]
    traps: NDArray[np.bool_]
    slip: float
    goal_reward: float | None          # None on a copy with other rewards (replace)
    trap_reward: float | None
    step_reward: float | None

    def __init__(self, shape: int | Sequence[int] = (5, 5), *, start: Sequence[int] = (0, 0),
                 goals: Sequence[Sequence[int]] | None = None,
                 traps: Sequence[Sequence[int]] | None = None,
                 walls: Sequence[Sequence[int]] = (), goal_reward: float = 10.0,
                 trap_reward: float = -10.0, step_reward: float = -0.1, gamma: float = 0.95,
                 slip: float = 0.0) -> None:
        if np.ndim(shape) == 0:
            shape = (shape, shape)
        # (a pair from here on, which mypy cannot tell from np.ndim)
        if len(shape) != 2:  # type: ignore[arg-type]
            raise ValueError(f"shape must be an int or a pair (n_rows, n_cols), got {shape!r}")
        n_rows = check_int(shape[0], "shape[0]", low=1)  # type: ignore[index]
        n_cols = check_int(shape[1], "shape[1]", low=1)  # type: ignore[index]
        self.n_rows, self.n_cols = n_rows, n_cols
        n = n_rows * n_cols
        if goals is None:
            goals = [(n_rows - 1, n_cols - 1)]
        if traps is None:
            traps = [(n_rows // 2, n_cols // 2)] if min(n_rows, n_cols) >= 3 else []

        def cells(arg: Sequence[Sequence[int]], name: str) -> NDArray[np.int64]:
            arr = _cell_array(arg, name)
            if arr.size and (arr[:, 0].min() < 0 or arr[:, 0].max() >= n_rows
                             or arr[:, 1].min() < 0 or arr[:, 1].max() >= n_cols):
                raise ValueError(f"{name} must lie inside the {n_rows}x{n_cols} grid, got {arr.tolist()}")
            return arr[:, 0] * n_cols + arr[:, 1]

        try:
            start_shape = np.shape(start)
        except ValueError:                            # ragged
            start_shape = None
        if start_shape != (2,):
            raise ValueError(f"start must be one (row, col) cell such as (0, 0), got {start!r}")
        start_s = cells([start], "start")[0]
        goal_s, trap_s, wall_s = cells(goals, "goals"), cells(traps, "traps"), cells(walls, "walls")
        if goal_s.size == 0:
            raise ValueError("goals must name at least one cell")
        occupied = np.concatenate([[start_s], goal_s, trap_s, wall_s])
        if np.unique(occupied).size != occupied.size:
            raise ValueError("start, goals, traps and walls must be distinct cells")
        self.walls = np.zeros(n, dtype=bool)
        self.walls[wall_s] = True
        self.traps = np.zeros(n, dtype=bool)
        self.traps[trap_s] = True
        self.slip = check_probability(slip, "slip")
        self.goal_reward = check_real(goal_reward, "goal_reward")
        self.trap_reward = check_real(trap_reward, "trap_reward")
        self.step_reward = check_real(step_reward, "step_reward")

        # Intended move of every (state, action), all at once.
        rows, cols = np.divmod(np.arange(n), n_cols)
        r2 = np.clip(rows[:, None] + ACTION_DELTAS[None, :, 0], 0, n_rows - 1)
        c2 = np.clip(cols[:, None] + ACTION_DELTAS[None, :, 1], 0, n_cols - 1)
        target = r2 * n_cols + c2
        stay = np.broadcast_to(np.arange(n)[:, None], target.shape)
        moves = np.where(self.walls[target], stay, target)          # (S, A)
        # Terminal cells keep their ordinary moves: planners fix their value and episodes
        # stop there, and the source's greedy policy is printed for them too.
        if self.slip > 0:
            side = moves[:, _PERPENDICULAR]                          # (S, A, 2)
            next_states = np.concatenate([moves[:, :, None], side], axis=2)
            probs = np.broadcast_to([1 - self.slip, self.slip / 2, self.slip / 2],
                                    next_states.shape).copy()
        else:
            next_states, probs = moves, None

        state_reward = np.full(n, self.step_reward)
        state_reward[goal_s] = self.goal_reward
        state_reward[trap_s] = self.trap_reward
        super().__init__(next_states, state_reward, gamma, probs=probs,
                         terminal=np.concatenate([goal_s, trap_s]), start=int(start_s),
                         goals=goal_s, action_names=ACTIONS)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_map(cls, rows: str | Sequence[str], **kwargs: Any) -> Self:
        """Build a gridworld from an ASCII map, one string per row.

        Symbols: ``.`` free, ``S`` start (exactly one), ``G`` goal, ``X`` trap, ``#`` wall.
        Keyword arguments (rewards, ``gamma``, ``slip``) go to :class:`GridWorld`.

        Examples
        --------
        >>> world = GridWorld.from_map(["S..",
        ...                             ".#.",
        ...                             "X.G"])
        >>> world.n_states, int(world.walls.sum()), world.goals.nonzero()[0].tolist()
        (9, 1, [8])
        """
        if isinstance(rows, str):
            rows = [line for line in rows.strip().splitlines()]
        rows = [str(r).strip() for r in rows]
        if not rows or any(len(r) == 0 for r in rows):
            raise ValueError("rows must be a non-empty list of non-empty strings")
        if len({len(r) for r in rows}) != 1:
            raise ValueError(f"rows must all have the same length, got lengths {[len(r) for r in rows]}")
        found: dict[str, list[tuple[int, int]]] = {k: [] for k in MAP_SYMBOLS}
        for i, line in enumerate(rows):
            for j, ch in enumerate(line):
                if ch not in MAP_SYMBOLS:
                    raise ValueError(f"rows: unknown map symbol {ch!r} at row {i}, column {j}; "
                                     f"expected one of {''.join(MAP_SYMBOLS)}")
                found[ch].append((i, j))
        if len(found["S"]) != 1:
            raise ValueError(f"rows must contain exactly one start 'S', found {len(found['S'])}")
        return cls((len(rows), len(rows[0])), start=found["S"][0], goals=found["G"],
                   traps=found["X"], walls=found["#"], **kwargs)

    # ------------------------------------------------------------------ geometry
    def to_rc(self, state: npt.ArrayLike) -> tuple[int, int] | tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(row, column) of a state index (vectorised over arrays)."""
        s = as_index_array(state, "state", n=self.n_states)
        r, c = np.divmod(s, self.n_cols)
        return (int(r), int(c)) if s.ndim == 0 else (r, c)

    def to_state(self, row: int, col: int) -> int:
        """State index of a (row, column) cell."""
        row = check_int(row, "row", low=0, high=self.n_rows - 1)
        col = check_int(col, "col", low=0, high=self.n_cols - 1)
        return row * self.n_cols + col

    @property
    def nonterminal_states(self) -> NDArray[np.int64]:
        """The cells an episode can start in (neither terminal nor a wall), as state indices."""
        return np.flatnonzero(~self.terminal & ~self.walls)

    def as_grid(self, values: npt.ArrayLike) -> NDArray[Any]:
        """Reshape a per-state vector (S,) into an (n_rows, n_cols) array."""
        values = np.asarray(values)
        if values.shape[:1] != (self.n_states,):
            raise ValueError(f"values must have length {self.n_states}, got shape {values.shape}")
        return values.reshape(self.n_rows, self.n_cols, *values.shape[1:])

    def render(self, policy: npt.ArrayLike | None = None) -> str:
        """An ASCII picture of the grid; with ``policy``, arrows on the open cells."""
        arrows = "^v<>"
        if policy is not None:
            policy = as_index_array(policy, "policy", n=self.n_actions, ndim=1)
            if policy.size != self.n_states:
                raise ValueError(f"policy must have {self.n_states} entries, got {policy.size}")
        out = []
        for r in range(self.n_rows):
            line = []
            for c in range(self.n_cols):
                s = r * self.n_cols + c
                if self.walls[s]:
                    ch = "#"
                elif self.goals[s]:
                    ch = "G"
                elif self.traps[s]:
                    ch = "X"
                elif policy is not None:
                    ch = arrows[int(policy[s])]
                elif s == self.start_state:
                    ch = "S"
                else:
                    ch = "."
                line.append(ch)
            out.append("".join(line))
        return "\n".join(out)

    def __repr__(self) -> str:
        return (f"GridWorld(shape=({self.n_rows}, {self.n_cols}), n_goals={int(self.goals.sum())}, "
                f"n_traps={int(self.traps.sum())}, n_walls={int(self.walls.sum())}, "
                f"slip={self.slip}, gamma={self.gamma})")


def _cell_array(arg: object, name: str) -> NDArray[np.int64]:
    """``arg``, a sequence of (row, col) cells, as an int array (n, 2); refused otherwise.

    A flat sequence of integers is refused, even one of length two: ``[4, 4]`` could mean the
    cell (4, 4) or the state indices 4 and 4 (a :class:`~companion.core.mdp.TabularMDP` takes
    states), and reading it either way silently would be a guess.
    """
    try:
        arr = np.asarray(arg)
    except ValueError:                                # ragged: cells of different lengths
        arr = np.asarray(arg, dtype=object)
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if arr.ndim == 1 and arr.dtype != object:
        one = f"[{tuple(arr.tolist()[:2])}]" if arr.size == 2 else "[(4, 4)]"
        raise ValueError(f"{name} must be a sequence of (row, col) cells, got the flat sequence "
                         f"{arr.tolist()!r}: write one cell as {one} and two as [(0, 4), (4, 0)] "
                         "(state s is the cell divmod(s, n_cols))")
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must be a sequence of (row, col) cells, such as [(0, 4), "
                         f"(4, 0)], got {np.asarray(arg, dtype=object).tolist()!r}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr) & (arr == np.round(arr))):
        raise TypeError(f"{name} must hold integer (row, col) coordinates, got {arr.tolist()!r}")
    return as_index_array(arr, name)


def source_gridworld() -> GridWorld:
    """The source chapter's 5 x 5 world (start top-left, goal bottom-right, trap at the centre).

    Rewards +10 for the goal, -10 for the trap, -0.1 per step; discount 0.95; moves that bump
    the border stay put.
    """
    return GridWorld((5, 5), start=(0, 0), goals=[(4, 4)], traps=[(2, 2)], goal_reward=10.0,
                     trap_reward=-10.0, step_reward=-0.1, gamma=0.95)
