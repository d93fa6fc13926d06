"""The tightrope: a corridor world in which one mistake is enough to be lost.

Behavioural cloning's compounding error (Ross & Bagnell 2010) needs three ingredients: an
expert whose states cover a narrow ridge, a learner that errs with a small probability on
that ridge, and states off the ridge where nothing was demonstrated. :class:`Corridor` has
exactly these and nothing else, so that the cost gap between a clone and the expert can be
measured exactly over horizons spanning several decades.

Layout. The rope is a loop of ``length`` positions. Next to every rope position lie
``width`` cells of ground on each side, so a state is a pair (position, offset) with the
offset in ``-width..width`` and offset 0 the rope itself. Every action moves one position
along the loop; ``forward`` keeps the offset, ``left`` and ``right`` change it by one (an
offset never goes beyond ``width``: the far edge of the ground holds you). Because the rope
is a loop and the dynamics are the same at every position, the state does not encode time,
and one MDP serves every horizon ``T``.

Costs. Entering a ground cell costs 1, entering the rope costs 0, so the per-step cost is
``c(s, a) = 1{s' off the rope}`` in [0, 1] and ``J(pi) = E[sum_{t<T} c(s_t, a_t)]`` counts the
steps ended off the rope. The MDP stores rewards ``-c`` (entering-state convention), so
``companion.core.evaluation.evaluate_policy(corridor, pi, gamma=1.0, max_steps=T)`` returns
``-J`` exactly; :func:`companion.methods.compounding.expected_cost` wraps this.

The expert walks forward on the rope and, on the ground, steps towards the rope: a
recovery action exists everywhere, but an expert who never leaves the rope never shows it.
The expert's cost is 0 at every horizon; a policy that always errs pays 1 at every step.

>>> c = Corridor(length=4)
>>> c.n_states, c.n_actions, c.action_names
(12, 3, ('forward', 'left', 'right'))
>>> c.expert_policy().reshape(4, 3).tolist()[0]     # offsets -1, 0, +1 at position 0
[2, 0, 1]
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..core.checks import check_gamma, check_int
from ..core.demos import uniform_start
from ..core.mdp import TabularMDP, start_distribution

__all__ = ["Corridor", "CORRIDOR_ACTIONS", "FORWARD", "LEFT", "RIGHT"]

#: Action names, in index order.
CORRIDOR_ACTIONS = ("forward", "left", "right")
FORWARD, LEFT, RIGHT = 0, 1, 2
# Change of the lateral offset made by each action.
_LATERAL_STEP = np.array([0, -1, 1])


class Corridor(TabularMDP):
    """A looped tightrope with ``width`` ground cells on either side of it.

    Parameters
    ----------
    length : int, default 10
        Number of positions along the rope (a loop: position ``length - 1`` leads to 0).
    width : int, default 1
        Ground cells on each side of the rope. With ``width = 1`` a single step towards the
        rope recovers from any fall.
    start : None, int or array (S,), default None
        ``None`` starts uniformly on the rope (then the expert's state distribution is the
        same at every time step); an int is a rope *position*; an array is a distribution
        over all states.
    gamma : float, default 0.99
        Stored discount (required by :class:`~companion.core.mdp.TabularMDP`); the horizon-``T`` analyses use
        ``gamma = 1``.

    Attributes
    ----------
    length, width, n_lateral : int
        ``n_lateral = 2 * width + 1`` cells across.
    position, offset : ndarray of int (S,)
        Position along the rope and lateral offset (0 on the rope, negative to the left) of
        each state; state ``s = position * n_lateral + offset + width``.
    on_rope : ndarray of bool (S,)
    cost : ndarray (S, A)
        ``c(s, a) = 1{the move ends off the rope}``, i.e. ``-reward``.

    Examples
    --------
    >>> c = Corridor(length=3)
    >>> s = c.to_state(0, 0)                    # position 0, on the rope
    >>> [int(c.next_states[s, a, 0]) for a in range(3)]
    [4, 3, 5]
    >>> c.cost[s].tolist()                      # only forward stays on the rope
    [0.0, 1.0, 1.0]
    >>> bool(c.on_rope[c.start_dist > 0].all())
    True
    """

    length: int
    width: int
    n_lateral: int
    position: NDArray[np.int64]
    offset: NDArray[np.int64]
    on_rope: NDArray[np.bool_]

    def __init__(self, length: int = 10, width: int = 1, *, start: int | npt.ArrayLike | None = None,
                 gamma: float = 0.99) -> None:
        length = check_int(length, "length", low=1)
        width = check_int(width, "width", low=1)
        gamma = check_gamma(gamma)
        n_lat = 2 * width + 1
        n_states = length * n_lat
        position, lateral = np.divmod(np.arange(n_states), n_lat)
        offset = lateral - width
        # Every action advances one position; the lateral step is clipped at the far edge.
        new_pos = (position[:, None] + 1) % length
        new_off = np.clip(offset[:, None] + _LATERAL_STEP[None, :], -width, width)
        next_states = new_pos * n_lat + new_off + width
        on_rope = offset == 0
        entering_cost = (~on_rope).astype(float)

        self.length, self.width, self.n_lateral = length, width, n_lat
        self.position, self.offset, self.on_rope = position, offset, on_rope
        start_dist = self._start_distribution(start, n_states)
        super().__init__(next_states, -entering_cost, gamma, start=start_dist,
                         action_names=CORRIDOR_ACTIONS)

    def _start_distribution(self, start: int | npt.ArrayLike | None, n_states: int) -> NDArray[np.float64]:
        if start is None:
            return self.on_rope / self.on_rope.sum()
        if np.ndim(start) == 0:
            pos = check_int(start.item() if isinstance(start, np.ndarray) else start, "start",
                            low=0, high=self.length - 1)
            dist = np.zeros(n_states)
            dist[self.to_state(pos, 0)] = 1.0
            return dist
        return start_distribution(start, n_states)

    # ------------------------------------------------------------------ geometry
    @property
    def cost(self) -> NDArray[np.float64]:
        """Per-step cost ``c(s, a) = -reward`` in {0, 1}, shape (S, A)."""
        return 0.0 - self.reward          # "0.0 -" avoids printing -0.0

    @property
    def rope_states(self) -> NDArray[np.int64]:
        """Indices of the rope states (offset 0), the only states the expert ever visits."""
        return np.flatnonzero(self.on_rope)

    @property
    def ground_states(self) -> NDArray[np.int64]:
        """Indices of the off-rope states, where no expert demonstration ever goes."""
        return np.flatnonzero(~self.on_rope)

    def to_state(self, position: int, offset: int) -> int:
        """State index of rope ``position`` and lateral ``offset`` (0 is the rope).

        >>> Corridor(length=5, width=2).to_state(1, -2)
        5
        """
        pos = check_int(position, "position", low=0, high=self.length - 1)
        off = check_int(offset, "offset", low=-self.width, high=self.width)
        return pos * self.n_lateral + off + self.width

    def with_start(self, start: int | npt.ArrayLike | None) -> Corridor:
        """A copy with another start: as the ``start`` parameter, or a list of state indices.

        An integer array of state indices means "uniformly among these states"; a float array
        of shape (S,) is a distribution.

        Used for demonstrations from perturbed start states:

        >>> c = Corridor(length=4)
        >>> perturbed = c.with_start(c.ground_states)     # indices: uniform over them
        >>> bool(perturbed.start_dist[c.ground_states].sum() == 1.0)
        True
        """
        arr = np.asarray(start) if start is not None else None
        if arr is not None and arr.ndim == 1 and np.issubdtype(arr.dtype, np.integer):
            # A list of state indices: start uniformly among them.
            return self.replace(start=uniform_start(arr, self.n_states, "start"))
        return self.replace(start=self._start_distribution(start, self.n_states))

    # ------------------------------------------------------------------ policies and features
    def expert_policy(self) -> NDArray[np.int64]:
        """The expert: ``forward`` on the rope, a step towards the rope on the ground, (S,).

        It is optimal at every horizon (its cost is 0 from every rope state) and it recovers
        from every fall, but from a rope start it never shows a recovery.
        """
        return np.where(self.offset < 0, RIGHT, np.where(self.offset > 0, LEFT, FORWARD)).astype(np.int64)

    def lateral_features(self) -> NDArray[np.float64]:
        """Indicators of the off-rope offsets, shape (S, 2 * width): where the walker stands.

        The rope is the reference category (a row of zeros), as in R's treatment coding, so a
        classifier with an intercept is identified: its behaviour on the rope is the
        intercept, and on a ground cell never seen in the data it stays the intercept. The
        position along the rope is deliberately left out: it is irrelevant to the task, so a
        clone's error rate is the same everywhere on the rope. Columns are the offsets
        ``-width..-1, 1..width``.

        >>> Corridor(length=2).lateral_features()[:3].tolist()
        [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]
        """
        onehot = np.eye(self.n_lateral)[self.offset + self.width]
        return np.delete(onehot, self.width, axis=1)

    def contact_features(self) -> NDArray[np.float64]:
        """Indicator of *ground underfoot*, shape (S, 1): the side of a fall is hidden.

        A partial observation (rope is the reference, 0): off the rope the walker cannot tell
        which way it fell, so no function of this feature alone recovers reliably (see the
        history remedy in :mod:`companion.methods.compounding`).

        >>> Corridor(length=1).contact_features().ravel().tolist()
        [1.0, 0.0, 1.0]
        """
        return (~self.on_rope).astype(float)[:, None]

    def __repr__(self) -> str:
        return (f"Corridor(length={self.length}, width={self.width}, n_states={self.n_states}, "
                f"n_actions={self.n_actions})")
