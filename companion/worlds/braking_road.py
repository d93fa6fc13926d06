"""The braking road: a car approaching an obstacle, with a brake light the clone can see.

The world of the causal-confusion pitfall (de Haan, Jayaraman & Levine 2019). The expert reacts
at a random distance and brakes until the car halts; the brake light is on exactly when the
previous action was "brake", so in the expert's data it predicts the action at every step but
the one where braking starts.

References
----------
de Haan, P., Jayaraman, D. & Levine, S. (2019). Causal confusion in imitation learning.
*NeurIPS*.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..core.checks import RandomLike, as_index_array, check_gamma, check_int, check_rng
from ..core.demos import Demonstrations
from ..core.mdp import TabularMDP

__all__ = ["ROAD_ACTIONS", "DRIVE", "BRAKE", "BrakingRoad"]


# ============================================================================ causal confusion
#: Action names of :class:`BrakingRoad`, in index order.
ROAD_ACTIONS = ("drive", "brake")
DRIVE, BRAKE = 0, 1


class BrakingRoad(TabularMDP):
    """A car approaching an obstacle, with a brake light that shows the previous action.

    The car starts ``length`` cells from the obstacle. Every step it moves one cell closer,
    unless the step completes a stop: ``brake_steps`` consecutive brakes bring it to a halt in
    the cell where the last one is applied (success, reward +1). Driving releases the brake and
    loses the progress. Entering the obstacle's cell is a crash (failure, reward -1).

    The state is ``(distance, progress)`` with ``progress`` the number of consecutive brakes so
    far, ``0..brake_steps-1``. The *brake light* is on exactly when ``progress > 0``, i.e. when
    the previous action was "brake": it is an effect of the expert's action, not a cause.

    The expert reacts at a distance drawn uniformly from ``reaction = (low, high)``: at
    ``progress = 0`` it starts braking with hazard ``1 / (distance - low + 1)`` inside that range,
    always below it and never above it; once braking it keeps braking until the car halts.
    With ``low >= brake_steps`` it always halts in time.

    Parameters
    ----------
    length : int >= 1, default 16
        Starting distance.
    brake_steps : int >= 1, default 4
        Consecutive brakes needed to halt.
    reaction : (int, int), default (9, 12)
        Range of the expert's reaction distance; ``brake_steps <= low <= high <= length``.
    stretch : int >= 1, default 4
        Width of the stretches of road in :meth:`features` (the clone's coarse position).
    gamma : float, default 0.99

    Attributes
    ----------
    distance, progress : ndarray of int (S,)
        0 for the terminal states.
    light : ndarray of bool (S,)
    CRASH, HALT : int
        Indices of the terminal states.

    Examples
    --------
    >>> road = BrakingRoad(length=3, brake_steps=2, reaction=(2, 3), stretch=1)
    >>> road.n_states, road.action_names
    (8, ('drive', 'brake'))
    >>> road.next_states[:6, :, 0].tolist()     # rows (distance, progress), distance 1 first
    [[6, 6], [6, 7], [0, 1], [0, 7], [2, 3], [2, 7]]
    """

    length: int
    brake_steps: int
    reaction: tuple[int, int]
    stretch: int
    distance: NDArray[np.int64]
    progress: NDArray[np.int64]
    light: NDArray[np.bool_]
    CRASH: int
    HALT: int

    def __init__(self, length: int = 16, brake_steps: int = 4, reaction: Sequence[int] = (9, 12), *,
                 stretch: int = 4, gamma: float = 0.99) -> None:
        length = check_int(length, "length", low=1)
        brake_steps = check_int(brake_steps, "brake_steps", low=1)
        if np.ndim(reaction) != 1 or len(reaction) != 2:
            raise ValueError(f"reaction must be a pair (low, high), got {reaction!r}")
        low = check_int(reaction[0], "reaction[0]", low=brake_steps, high=length)
        high = check_int(reaction[1], "reaction[1]", low=low, high=length)
        self.stretch = check_int(stretch, "stretch", low=1)
        gamma = check_gamma(gamma)
        B = brake_steps
        n_live = length * B
        self.CRASH, self.HALT = n_live, n_live + 1
        d, k = np.divmod(np.arange(n_live), B)
        d = d + 1                                              # distances 1..length
        closer = np.where(d == 1, self.CRASH, (d - 2) * B)     # index of (d - 1, 0)
        drive = closer
        brake = np.where(k + 1 == B, self.HALT, np.where(d == 1, self.CRASH, closer + k + 1))
        nxt = np.vstack([np.c_[drive, brake], [[self.CRASH] * 2, [self.HALT] * 2]])
        rewards = np.zeros(n_live + 2)
        rewards[self.CRASH], rewards[self.HALT] = -1.0, 1.0
        self.length, self.brake_steps, self.reaction = length, B, (low, high)
        self.distance = np.r_[d, 0, 0]
        self.progress = np.r_[k, 0, 0]
        self.light = self.progress > 0
        super().__init__(nxt, rewards, gamma, terminal=[self.CRASH, self.HALT], goals=[self.HALT],
                         start=(length - 1) * B, action_names=ROAD_ACTIONS)

    @property
    def n_stretches(self) -> int:
        """Number of stretches of road in :meth:`features` (the nearest one is stretch 0)."""
        return -(-self.length // self.stretch)

    def to_state(self, distance: int, progress: int) -> int:
        """Index of the state ``(distance, progress)``.

        >>> BrakingRoad(length=3, brake_steps=2, reaction=(2, 3)).to_state(2, 1)
        3
        """
        d = check_int(distance, "distance", low=1, high=self.length)
        k = check_int(progress, "progress", low=0, high=self.brake_steps - 1)
        return (d - 1) * self.brake_steps + k

    def brake_probability(self) -> NDArray[np.float64]:
        """The expert's probability of braking in every state, (S,).

        >>> road = BrakingRoad(length=5, brake_steps=2, reaction=(2, 4))
        >>> [round(float(p), 3) for p in road.brake_probability()[::2][:5]]   # progress 0
        [1.0, 1.0, 0.5, 0.333, 0.0]
        """
        low, high = self.reaction
        d = self.distance
        hazard = np.where(d < low, 1.0, 1.0 / np.maximum(d - low + 1, 1))
        p = np.where(self.progress > 0, 1.0, hazard)
        p = np.where(d > high, 0.0, p)                 # far away: drive, even after a brake
        return np.where(self.terminal, 0.0, p)

    def expert_policy(self) -> NDArray[np.float64]:
        """The expert as a stochastic policy (S, 2): columns drive, brake."""
        p = self.brake_probability()
        return np.c_[1.0 - p, p]

    def labeller(self, rng: RandomLike = None) -> Callable[[int], int]:
        """The expert on call, for DAgger: ``state -> action`` drawn from its policy.

        One ``rng.random()`` per question.

        >>> road = BrakingRoad()
        >>> ask = road.labeller(rng=0)
        >>> ask(road.to_state(3, 0)), ask(road.to_state(16, 0))     # near: brake; far: drive
        (1, 0)
        """
        rng = check_rng(rng)
        p = self.brake_probability()

        def ask(s: int) -> int:
            return int(rng.random() < p[int(s)])
        return ask

    def features(self, *, light: bool = True, stretch: int | None = None) -> NDArray[np.float64]:
        """One-hot stretch of road (nearest first), then the brake light; terminal rows zero.

        Parameters
        ----------
        light : bool, default True
            Append the brake-light column.
        stretch : int, optional
            Width of a stretch; default ``self.stretch``. ``stretch=1`` is the exact distance.

        >>> road = BrakingRoad(length=4, brake_steps=2, reaction=(2, 3), stretch=2)
        >>> road.features()[road.to_state(3, 1)].tolist()       # far stretch, light on
        [0.0, 1.0, 1.0]
        """
        width = self.stretch if stretch is None else check_int(stretch, "stretch", low=1)
        n = -(-self.length // width)
        live = ~self.terminal
        out = np.zeros((self.n_states, n))
        out[live, (self.distance[live] - 1) // width] = 1.0
        if light:
            out = np.hstack([out, (self.light & live).astype(float)[:, None]])
        return out

    def feature_names(self, *, light: bool = True, stretch: int | None = None) -> list[str]:
        """Names of the columns of :meth:`features`, e.g. ``"distance 1-4"`` and ``"light"``."""
        width = self.stretch if stretch is None else check_int(stretch, "stretch", low=1)
        n = -(-self.length // width)
        names = []
        for j in range(n):
            lo, hi = j * width + 1, min((j + 1) * width, self.length)
            names.append(f"distance {lo}" if lo == hi else f"distance {lo}-{hi}")
        return names + (["light"] if light else [])

    def stretch_table(self, policy: npt.ArrayLike | None = None, demos: Demonstrations | None = None
                      ) -> NDArray[np.int64] | tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Action or data summary per (stretch, light) cell of the clone's input.

        With ``policy`` (an action per state, (S,)): the action in each cell, -1 where no
        state has that combination. With ``demos``: the number of demonstrated pairs in each
        cell and the share of them labelled "brake" (NaN where there are none).

        Returns
        -------
        ndarray (n_stretches, 2) of int, or a pair of arrays (counts, brake share)
            Row ``j`` is stretch ``j`` (nearest first); columns are light off, light on.

        Examples
        --------
        >>> road = BrakingRoad(length=4, brake_steps=2, reaction=(2, 3), stretch=2)
        >>> road.stretch_table(policy=np.full(road.n_states, 1)).tolist()
        [[1, 1], [1, 1]]
        """
        live = ~self.terminal
        j = np.where(live, (self.distance - 1) // self.stretch, 0)
        cell = j * 2 + self.light
        if (policy is None) == (demos is None):
            raise ValueError("give exactly one of policy and demos")
        if policy is not None:
            pol = as_index_array(policy, "policy", n=self.n_actions, ndim=1)
            if pol.size != self.n_states:
                raise ValueError(f"policy must have one action per state ({self.n_states})")
            out = np.full(self.n_stretches * 2, -1, dtype=np.int64)
            # All states of a cell share the clone's input, hence its action: take any one.
            out[cell[live]] = pol[live]
            return out.reshape(self.n_stretches, 2)
        if not isinstance(demos, Demonstrations):
            raise TypeError(f"demos must be a Demonstrations set, got {type(demos).__name__}")
        c = cell[demos.states]
        counts = np.bincount(c, minlength=self.n_stretches * 2)
        brakes = np.bincount(c, weights=(demos.actions == BRAKE).astype(float),
                             minlength=self.n_stretches * 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(counts > 0, brakes / np.maximum(counts, 1), np.nan)
        return counts.reshape(-1, 2), share.reshape(-1, 2)

    def __repr__(self) -> str:
        return (f"BrakingRoad(length={self.length}, brake_steps={self.brake_steps}, "
                f"reaction={self.reaction}, stretch={self.stretch})")
