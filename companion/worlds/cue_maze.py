"""The cue maze: a T-maze whose correct arm is announced only in its first cell.

The world of the hidden-state pitfall. The expert remembers the cue; a clone that sees only the
current cell cannot, and one given enough history can (:meth:`CueMaze.observation_features`,
:meth:`CueMaze.window_features`, :meth:`CueMaze.memory_features`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..core.checks import check_gamma, check_int
from ..core.mdp import TabularMDP

__all__ = ["CUE_ACTIONS", "CueMaze"]


# ============================================================================ hidden state
#: Action names of :class:`CueMaze`, in index order.
CUE_ACTIONS = ("forward", "left", "right")


class CueMaze(TabularMDP):
    """A T-maze whose correct arm is shown by a cue in the first cell only.

    An episode starts in cell 0 of a corridor with a cue, "left" or "right", drawn with equal
    probability. The corridor is one-way: every action moves the agent one cell on, so the
    only decision is at the junction, cell ``length``. There "left" and "right" enter an arm
    and "forward" runs into a dead end; all three end the episode. Entering the arm named by
    the cue is success (reward +1), the other arm or the dead end is failure (-1).

    The true state is ``(cue, cell)``, so the MDP is Markov and its expert, which walks on
    and turns to the cued side, succeeds always. The learner is told less: the observation of a
    cell (:meth:`observation_features`) shows the cell and, in cell 0 only, the cue. Because the
    corridor is one-way, the whole history of observations is a function of the state, which is
    what makes the history features exact.

    Parameters
    ----------
    length : int >= 1, default 4
        Cells from the cue to the junction.
    gamma : float, default 0.95

    Attributes
    ----------
    length : int
    cue, cell : ndarray of int (S,)
        Cue (0 left, 1 right) and cell of every state; -1 for the three terminal states.
    CORRECT, WRONG, DEAD_END : int
        Indices of the terminal states.
    start_states, junction_states : ndarray of int
        The two states ``(cue, 0)`` and the two ``(cue, length)``, cue 0 first.

    Examples
    --------
    >>> maze = CueMaze(length=1)
    >>> maze.n_states, maze.action_names
    (7, ('forward', 'left', 'right'))
    >>> maze.next_states[maze.to_state(0, 1), :, 0].tolist()   # cue left, at the junction
    [6, 4, 5]
    """

    length: int
    cue: NDArray[np.int64]
    cell: NDArray[np.int64]
    CORRECT: int
    WRONG: int
    DEAD_END: int
    start_states: NDArray[np.int64]
    junction_states: NDArray[np.int64]

    def __init__(self, length: int = 4, *, gamma: float = 0.95) -> None:
        length = check_int(length, "length", low=1)
        gamma = check_gamma(gamma)
        n_cells = length + 1
        n_corr = 2 * n_cells
        self.CORRECT, self.WRONG, self.DEAD_END = n_corr, n_corr + 1, n_corr + 2
        n_states = n_corr + 3
        cue, cell = np.divmod(np.arange(n_corr), n_cells)
        nxt = np.empty((n_states, 3), dtype=np.int64)
        # One-way corridor: every action moves on; at the junction the action picks the exit.
        nxt[:n_corr] = (np.arange(n_corr) + 1)[:, None]
        junction = cell == length
        turn_left = np.where(cue[junction] == 0, self.CORRECT, self.WRONG)
        turn_right = np.where(cue[junction] == 1, self.CORRECT, self.WRONG)
        nxt[:n_corr][junction] = np.c_[np.full(2, self.DEAD_END), turn_left, turn_right]
        nxt[n_corr:] = np.arange(n_corr, n_states)[:, None]          # terminal self-loops
        rewards = np.zeros(n_states)
        rewards[[self.WRONG, self.DEAD_END]] = -1.0
        rewards[self.CORRECT] = 1.0
        self.length = length
        self.cue = np.r_[cue, -1, -1, -1]
        self.cell = np.r_[cell, -1, -1, -1]
        self.start_states = np.flatnonzero(self.cell == 0)
        self.junction_states = np.flatnonzero(self.cell == length)
        start = np.zeros(n_states)
        start[self.start_states] = 0.5
        super().__init__(nxt, rewards, gamma, terminal=[self.CORRECT, self.WRONG, self.DEAD_END],
                         goals=[self.CORRECT], start=start, action_names=CUE_ACTIONS)

    def to_state(self, cue: int, cell: int) -> int:
        """Index of the state with ``cue`` (0 left, 1 right) in ``cell``.

        >>> CueMaze(length=2).to_state(1, 0)
        3
        """
        cue = check_int(cue, "cue", low=0, high=1)
        cell = check_int(cell, "cell", low=0, high=self.length)
        return cue * (self.length + 1) + cell

    def expert_policy(self) -> NDArray[np.int64]:
        """Walk on, then turn to the cued side: an action per state, (S,).

        >>> CueMaze(length=1).expert_policy().tolist()
        [0, 1, 0, 2, 0, 0, 0]
        """
        at_junction = self.cell == self.length
        return np.where(at_junction, 1 + self.cue, 0).astype(np.int64)

    def observation_features(self) -> NDArray[np.float64]:
        """What the learner sees now: one-hot cell, then "cue left"/"cue right" shown in cell 0.

        Shape (S, length + 3); terminal rows are zero. Two states that differ only in the
        cue have the same row everywhere except in cell 0.

        >>> CueMaze(length=1).observation_features()[:4].tolist()
        [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 0.0]]
        """
        live = self.cell >= 0
        out = np.zeros((self.n_states, self.length + 3))
        out[live, self.cell[live]] = 1.0
        shown = self.cell == 0
        out[shown, self.length + 1 + self.cue[shown]] = 1.0
        return out

    def window_features(self, lags: int) -> NDArray[np.float64]:
        """The current observation and the ``lags`` previous ones, side by side (frame stacking).

        Shape (S, (lags + 1) (length + 3)); block ``j`` is the observation ``j`` steps ago,
        zero before the start. At the junction the cue is in the window iff ``lags >= length``.

        >>> maze = CueMaze(length=1)
        >>> w = maze.window_features(1)
        >>> w.shape, w[maze.to_state(1, 1), 4:].tolist()     # one step ago: cell 0, cue right
        ((7, 8), [1.0, 0.0, 0.0, 1.0])
        """
        lags = check_int(lags, "lags", low=0)
        obs = self.observation_features()
        blocks = []
        for j in range(lags + 1):
            # In the one-way corridor the state j steps ago is simply s - j (same cue row).
            earlier = (self.cell >= j)
            block = np.zeros_like(obs)
            idx = np.flatnonzero(earlier)
            block[idx] = obs[idx - j]
            blocks.append(block)
        return np.hstack(blocks)

    def memory_features(self) -> NDArray[np.float64]:
        """The current observation plus the cue remembered from cell 0, (S, length + 5).

        >>> maze = CueMaze(length=1)
        >>> maze.memory_features()[maze.to_state(1, 1)].tolist()
        [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        """
        live = self.cell >= 0
        memory = np.zeros((self.n_states, 2))
        memory[live, self.cue[live]] = 1.0
        return np.hstack([self.observation_features(), memory])

    def __repr__(self) -> str:
        return f"CueMaze(length={self.length}, n_states={self.n_states})"
