"""Pitfalls of imitation learning, made measurable.

Three failure modes of the practical-guidance page need worlds of their own; everything else on
that page reuses the experiments of the earlier pages.

- **Hidden state.** :class:`CueMaze` is a T-maze whose correct arm is announced by a cue that
  is visible only in the first cell. The expert remembers the cue; a clone that sees only the
  current observation cannot (:meth:`CueMaze.observation_features`), and one given enough
  history can (:meth:`CueMaze.window_features`, :meth:`CueMaze.memory_features`).
  :func:`hidden_state_study` clones the expert under several feature maps, over data sizes and
  seeds.
- **Causal confusion** (de Haan, Jayaraman & Levine 2019). :class:`BrakingRoad` is a car
  approaching an obstacle. The expert reacts at a random distance and then brakes until the car
  halts; the clone sees the stretch of road it is on and a *brake light* that is on exactly when
  the previous action was "brake". In the expert's data the light predicts the action at every
  step but the one where braking starts, so a clone can explain the data by copying the light,
  and a clone that copies its own light never starts braking. :func:`causal_confusion_study`
  measures this clone against one without the light, one with the exact distance, and DAgger
  (Ross, Gordon & Bagnell 2011) started from the confused clone.
- **The clone's ceiling.** :func:`clone_ceiling_study` clones a systematically mediocre
  teacher at growing data sizes and compares the clones with planning on a reward: the true one,
  and one recovered by maximum-entropy IRL (:class:`companion.maxent.MaxEntIRL`).

References
----------
de Haan, P., Jayaraman, D. & Levine, S. (2019). Causal confusion in imitation learning.
*NeurIPS*. Ross, S., Gordon, G. J. & Bagnell, J. A. (2011). A reduction of imitation learning
and structured prediction to no-regret online learning. *AISTATS*. Ziebart, B. D., Maas, A.,
Bagnell, J. A. & Dey, A. K. (2008). Maximum entropy inverse reinforcement learning. *AAAI*.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from ._checks import as_float_array, as_index_array, check_gamma, check_int, check_probability, check_rng
from .cloning import BehaviouralCloning
from .demos import Demonstrations, collect_demonstrations
from .evaluation import evaluate_policy
from .mdp import TabularMDP, check_mdp

__all__ = [
    "CUE_ACTIONS",
    "CueMaze",
    "HiddenStateStudy",
    "hidden_state_study",
    "ROAD_ACTIONS",
    "DRIVE",
    "BRAKE",
    "BrakingRoad",
    "ConfusionStudy",
    "causal_confusion_study",
    "CeilingStudy",
    "clone_ceiling_study",
]


def _default_tree():
    from sklearn.tree import DecisionTreeClassifier
    return DecisionTreeClassifier(random_state=0)


def _sizes(sizes, name="sizes"):
    arr = as_index_array(np.atleast_1d(sizes), name, ndim=1, allow_empty=False)
    if arr.min() < 1:
        raise ValueError(f"{name} must hold positive episode counts, got {int(arr.min())}")
    return arr


def _seeds(seeds):
    return as_index_array(np.atleast_1d(seeds), "seeds", ndim=1, allow_empty=False)


def _check_classifier(classifier, proba=True):
    if classifier is None:
        return _default_tree()
    for method in ("fit", "predict") + (("predict_proba",) if proba else ()):
        if not callable(getattr(classifier, method, None)):
            raise TypeError(f"classifier must have a {method}() method, got {type(classifier).__name__}")
    return classifier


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

    def __init__(self, length=4, *, gamma=0.95):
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

    def to_state(self, cue, cell):
        """Index of the state with ``cue`` (0 left, 1 right) in ``cell``.

        >>> CueMaze(length=2).to_state(1, 0)
        3
        """
        cue = check_int(cue, "cue", low=0, high=1)
        cell = check_int(cell, "cell", low=0, high=self.length)
        return cue * (self.length + 1) + cell

    def expert_policy(self):
        """Walk on, then turn to the cued side: an action per state, (S,).

        >>> CueMaze(length=1).expert_policy().tolist()
        [0, 1, 0, 2, 0, 0, 0]
        """
        at_junction = self.cell == self.length
        return np.where(at_junction, 1 + self.cue, 0).astype(np.int64)

    def observation_features(self):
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

    def window_features(self, lags):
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

    def memory_features(self):
        """The current observation plus the cue remembered from cell 0, (S, length + 5).

        >>> maze = CueMaze(length=1)
        >>> maze.memory_features()[maze.to_state(1, 1)].tolist()
        [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        """
        live = self.cell >= 0
        memory = np.zeros((self.n_states, 2))
        memory[live, self.cue[live]] = 1.0
        return np.hstack([self.observation_features(), memory])

    def __repr__(self):
        return f"CueMaze(length={self.length}, n_states={self.n_states})"


@dataclass(frozen=True)
class HiddenStateStudy:
    """Results of :func:`hidden_state_study`.

    Attributes
    ----------
    names : list of str
        The feature maps, in the order given.
    sizes, seeds : ndarray of int
    success : ndarray (n_maps, n_sizes, n_seeds)
        Success of the clone (its most probable action) from the two start states, exactly.
    stochastic_success : ndarray (n_maps, n_sizes, n_seeds)
        The same when the clone samples its predicted probabilities.
    fork_probs : ndarray (n_maps, n_sizes, n_seeds, 2, 3)
        The clone's predicted action probabilities at the junction, for cue left and right.
    expert_success : float
    """

    names: list
    sizes: np.ndarray
    seeds: np.ndarray
    success: np.ndarray
    stochastic_success: np.ndarray
    fork_probs: np.ndarray
    expert_success: float

    def index(self, name):
        """Position of the feature map ``name``."""
        if name not in self.names:
            raise ValueError(f"name must be one of {self.names}, got {name!r}")
        return self.names.index(name)


def hidden_state_study(maze, feature_maps, sizes, seeds, *, classifier=None):
    """Clone the cue-maze expert under several feature maps, data sizes and seeds.

    For each size ``n`` and seed, ``n`` expert episodes are drawn with numpy's Generator seeded
    by ``(seed, n)`` (the same data for every feature map), a
    :class:`~companion.cloning.BehaviouralCloning` policy is fitted per map and evaluated
    exactly from both start states.

    Parameters
    ----------
    maze : CueMaze
    feature_maps : dict of str -> array (S, k)
    sizes : sequence of int >= 1
        Expert episodes per data set.
    seeds : sequence of int
    classifier : optional
        Any classifier with ``fit``, ``predict`` and ``predict_proba``; default
        ``DecisionTreeClassifier(random_state=0)``.

    Returns
    -------
    HiddenStateStudy

    Examples
    --------
    >>> maze = CueMaze(length=2)
    >>> maps = {"now": maze.observation_features(), "memory": maze.memory_features()}
    >>> study = hidden_state_study(maze, maps, [20], [0])
    >>> study.success[:, 0, 0].tolist()
    [0.5, 1.0]
    """
    if not isinstance(maze, CueMaze):
        raise TypeError(f"maze must be a CueMaze, got {type(maze).__name__}")
    if not isinstance(feature_maps, dict) or not feature_maps:
        raise ValueError("feature_maps must be a non-empty dict of name -> (S, k) array")
    maps = {}
    for name, phi in feature_maps.items():
        maps[str(name)] = as_float_array(phi, f"feature_maps[{name!r}]", ndim=2)
        if maps[str(name)].shape[0] != maze.n_states:
            raise ValueError(f"feature_maps[{name!r}] must have one row per state ({maze.n_states})")
    sizes, seeds = _sizes(sizes), _seeds(seeds)
    clf = _check_classifier(classifier)
    expert = maze.expert_policy()
    steps = maze.length + 2
    shape = (len(maps), sizes.size, seeds.size)
    success, stochastic = np.zeros(shape), np.zeros(shape)
    fork = np.zeros(shape + (2, maze.n_actions))
    for i, n in enumerate(sizes.tolist()):
        for j, seed in enumerate(seeds.tolist()):
            demos = collect_demonstrations(maze, expert, n, np.random.default_rng([seed, n]),
                                           max_steps=steps)
            for m, phi in enumerate(maps.values()):
                bc = BehaviouralCloning(phi, clf).fit(demos)
                probs = bc.policy_matrix(maze.n_actions)
                success[m, i, j] = evaluate_policy(maze, bc.policy_, starts=maze.start_states,
                                                   max_steps=steps).success_rate
                stochastic[m, i, j] = evaluate_policy(maze, probs, starts=maze.start_states,
                                                      max_steps=steps).success_rate
                fork[m, i, j] = probs[maze.junction_states]
    ev = evaluate_policy(maze, expert, starts=maze.start_states, max_steps=steps)
    return HiddenStateStudy(list(maps), sizes, seeds, success, stochastic, fork, ev.success_rate)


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

    def __init__(self, length=16, brake_steps=4, reaction=(9, 12), *, stretch=4, gamma=0.99):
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
    def n_stretches(self):
        """Number of stretches of road in :meth:`features` (the nearest one is stretch 0)."""
        return -(-self.length // self.stretch)

    def to_state(self, distance, progress):
        """Index of the state ``(distance, progress)``.

        >>> BrakingRoad(length=3, brake_steps=2, reaction=(2, 3)).to_state(2, 1)
        3
        """
        d = check_int(distance, "distance", low=1, high=self.length)
        k = check_int(progress, "progress", low=0, high=self.brake_steps - 1)
        return (d - 1) * self.brake_steps + k

    def brake_probability(self):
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

    def expert_policy(self):
        """The expert as a stochastic policy (S, 2): columns drive, brake."""
        p = self.brake_probability()
        return np.c_[1.0 - p, p]

    def labeller(self, rng=None):
        """The expert on call, for DAgger: ``state -> action`` drawn from its policy.

        One ``rng.random()`` per question.

        >>> road = BrakingRoad()
        >>> ask = road.labeller(rng=0)
        >>> ask(road.to_state(3, 0)), ask(road.to_state(16, 0))     # near: brake; far: drive
        (1, 0)
        """
        rng = check_rng(rng)
        p = self.brake_probability()

        def ask(s):
            return int(rng.random() < p[int(s)])
        return ask

    def features(self, *, light=True, stretch=None):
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

    def feature_names(self, *, light=True, stretch=None):
        """Names of the columns of :meth:`features`, e.g. ``"distance 1-4"`` and ``"light"``."""
        width = self.stretch if stretch is None else check_int(stretch, "stretch", low=1)
        n = -(-self.length // width)
        names = []
        for j in range(n):
            lo, hi = j * width + 1, min((j + 1) * width, self.length)
            names.append(f"distance {lo}" if lo == hi else f"distance {lo}-{hi}")
        return names + (["light"] if light else [])

    def stretch_table(self, policy=None, demos=None):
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

    def __repr__(self):
        return (f"BrakingRoad(length={self.length}, brake_steps={self.brake_steps}, "
                f"reaction={self.reaction}, stretch={self.stretch})")


@dataclass(frozen=True)
class ConfusionStudy:
    """Results of :func:`causal_confusion_study`; arrays are indexed ``[size, seed]``.

    Attributes
    ----------
    sizes, seeds : ndarray of int
    confused : ndarray
        Success (halting) rate of the clone given the stretch and the brake light.
    no_light : ndarray
        The clone given the stretch only.
    exact : ndarray
        The clone given the exact distance and the light.
    dagger : ndarray
        DAgger's final policy, started from the confused clone's data, same features.
    light_importance : ndarray
        Share of the confused clone's feature importance that falls on the light (for
        classifiers with ``feature_importances_``, else NaN).
    copy_light : ndarray
        Share of the confused clone's states in which its action is "brake if and only if
        the light is on".
    dagger_queries : ndarray of int
        Questions DAgger put to the expert.
    n_pairs : ndarray of int
        Demonstrated pairs.
    expert_success : float
    """

    sizes: np.ndarray
    seeds: np.ndarray
    confused: np.ndarray
    no_light: np.ndarray
    exact: np.ndarray
    dagger: np.ndarray
    light_importance: np.ndarray
    copy_light: np.ndarray
    dagger_queries: np.ndarray
    n_pairs: np.ndarray
    expert_success: float


def causal_confusion_study(road, sizes, seeds, *, classifier=None, n_rounds=3,
                           episodes_per_round=5):
    """Clone the braking expert with and without the brake light, and with DAgger.

    For each size ``n`` and seed, ``n`` expert episodes are drawn with numpy's Generator
    seeded by ``(seed, n)``. On the same data, clones are fitted on (stretch, light), on the
    stretch alone and on (exact distance, light); DAgger (:func:`companion.dagger.dagger`)
    starts from the first clone's data and runs ``n_rounds`` rounds of
    ``episodes_per_round`` learner episodes, labelled by :meth:`BrakingRoad.labeller` on
    ``Generator([seed, n, 1])``. Every policy is evaluated exactly from the start.

    Parameters
    ----------
    road : BrakingRoad
    sizes : sequence of int >= 1
    seeds : sequence of int
    classifier : optional
        Default ``DecisionTreeClassifier(random_state=0)``.
    n_rounds : int >= 1, default 3
    episodes_per_round : int >= 1, default 5

    Returns
    -------
    ConfusionStudy

    Examples
    --------
    >>> study = causal_confusion_study(BrakingRoad(), [20], [0], n_rounds=2)
    >>> [float(x[0, 0]) for x in (study.confused, study.no_light, study.exact, study.dagger)]
    [0.0, 1.0, 1.0, 1.0]
    """
    from .dagger import dagger      # DAgger builds on cloning; imported where it is used

    if not isinstance(road, BrakingRoad):
        raise TypeError(f"road must be a BrakingRoad, got {type(road).__name__}")
    sizes, seeds = _sizes(sizes), _seeds(seeds)
    clf = _check_classifier(classifier)
    n_rounds = check_int(n_rounds, "n_rounds", low=1)
    episodes_per_round = check_int(episodes_per_round, "episodes_per_round", low=1)
    expert = road.expert_policy()
    steps = road.length + 1                       # every step moves closer or halts
    start = [road.start_state]
    phi = road.features()
    phi_stretch = road.features(light=False)
    phi_exact = road.features(stretch=1)
    live = ~road.terminal

    def success(policy):
        return evaluate_policy(road, policy, starts=start, max_steps=steps).success_rate

    shape = (sizes.size, seeds.size)
    out = {k: np.zeros(shape) for k in ("confused", "no_light", "exact", "dagger", "imp", "copy")}
    queries, pairs = np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=np.int64)
    for i, n in enumerate(sizes.tolist()):
        for j, seed in enumerate(seeds.tolist()):
            demos = collect_demonstrations(road, expert, n, np.random.default_rng([seed, n]),
                                           max_steps=steps)
            pairs[i, j] = demos.n_pairs
            bc = BehaviouralCloning(phi, clf).fit(demos)
            out["confused"][i, j] = success(bc.policy_)
            imp = getattr(bc.classifier_, "feature_importances_", None)
            out["imp"][i, j] = np.nan if imp is None else float(imp[-1] / max(np.sum(imp), 1e-300))
            out["copy"][i, j] = float(np.mean(bc.policy_[live] == road.light[live]))
            out["no_light"][i, j] = success(BehaviouralCloning(phi_stretch, clf).fit(demos).policy_)
            out["exact"][i, j] = success(BehaviouralCloning(phi_exact, clf).fit(demos).policy_)
            run = dagger(road, road.labeller(np.random.default_rng([seed, n, 1])), phi, clf,
                         n_iter=n_rounds, episodes_per_iter=episodes_per_round,
                         initial_demos=demos, max_steps=steps, rng=np.random.default_rng([seed, n, 2]),
                         eval_starts=start, eval_max_steps=steps)
            out["dagger"][i, j] = run.records[-1].success_rate
            queries[i, j] = run.records[-1].n_queries
    return ConfusionStudy(sizes, seeds, out["confused"], out["no_light"], out["exact"],
                          out["dagger"], out["imp"], out["copy"], queries, pairs, success(expert))


# ============================================================================ the ceiling
@dataclass(frozen=True)
class CeilingStudy:
    """Results of :func:`clone_ceiling_study`; arrays are indexed ``[size, seed]``.

    Attributes
    ----------
    sizes, seeds : ndarray of int
    clone_returns, clone_success : ndarray
        The clones' mean discounted return and success rate over every non-terminal start.
    irl_returns : ndarray or None
        The plan on the reward recovered by MaxEnt IRL from the same demonstrations.
    irl_weights : ndarray (n_sizes, n_seeds, m) or None
        The recovered reward weights.
    clone_policies, irl_policies : ndarray of int (n_sizes, n_seeds, S)
        The clones and the plans (the latter None without IRL).
    teacher_return, optimal_return : float
        The teacher's, and the plan on the true reward (value iteration).
    """

    sizes: np.ndarray
    seeds: np.ndarray
    clone_returns: np.ndarray
    clone_success: np.ndarray
    irl_returns: object
    irl_weights: object
    clone_policies: np.ndarray
    irl_policies: object
    teacher_return: float
    optimal_return: float


def clone_ceiling_study(mdp, teacher, sizes, seeds, *, features=None, classifier=None,
                        noise=0.15, max_steps=50, irl_features=None, irl_l2=1e-3):
    """Clone a teacher at growing data sizes; compare with planning on a reward.

    For each size ``n`` and seed, the teacher records ``n`` episodes from uniformly drawn
    non-terminal starts with execution noise ``noise``, each state labelled with the action the
    teacher meant (:func:`companion.compounding.record_demonstrations`, on
    ``Generator([seed, n])``). A :class:`~companion.cloning.BehaviouralCloning` policy is fitted
    and evaluated exactly from every non-terminal start. With ``irl_features``, a
    :class:`companion.maxent.MaxEntIRL` reward with those features is fitted to the same
    episodes (horizon ``max_steps``, ridge ``irl_l2``) and its greedy plan on ``mdp`` is
    evaluated the same way.

    Parameters
    ----------
    mdp : TabularMDP
        The real task: dynamics and the true reward.
    teacher : int array (S,)
        The demonstrator's policy (e.g. optimal for a wrong model of the world).
    sizes : sequence of int >= 1
    seeds : sequence of int
    features : array (S, k), optional
        The clone's features; default one-hot states (a clone that can copy any table).
    classifier : optional
        Default ``DecisionTreeClassifier(random_state=0)``.
    noise : float, default 0.15
    max_steps : int, default 50
    irl_features : array (S, m), optional
    irl_l2 : float, default 1e-3

    Returns
    -------
    CeilingStudy

    Examples
    --------
    >>> from companion.rl import shortcut_worlds
    >>> from companion.planning import value_iteration
    >>> maze, believed = shortcut_worlds()
    >>> study = clone_ceiling_study(maze, value_iteration(believed).policy, [200], [0])
    >>> round(float(study.clone_returns[0, 0]), 3), round(study.teacher_return, 3)
    (7.006, 7.006)
    """
    from .compounding import record_demonstrations
    from .planning import value_iteration

    check_mdp(mdp)
    if np.ndim(teacher) != 1:
        raise ValueError("teacher must be one action per state, shape (S,)")
    teacher = as_index_array(teacher, "teacher", n=mdp.n_actions, ndim=1)
    if teacher.size != mdp.n_states:
        raise ValueError(f"teacher must have one action per state ({mdp.n_states}), got {teacher.size}")
    sizes, seeds = _sizes(sizes), _seeds(seeds)
    phi = np.eye(mdp.n_states) if features is None else as_float_array(features, "features", ndim=2)
    if phi.shape[0] != mdp.n_states:
        raise ValueError(f"features must have one row per state ({mdp.n_states})")
    clf = _check_classifier(classifier, proba=False)
    noise = check_probability(noise, "noise")
    max_steps = check_int(max_steps, "max_steps", low=1)
    irl = None
    if irl_features is not None:
        from .maxent import MaxEntIRL
        psi = as_float_array(irl_features, "irl_features", ndim=2)
        if psi.shape[0] != mdp.n_states:
            raise ValueError(f"irl_features must have one row per state ({mdp.n_states})")
        irl = MaxEntIRL(psi, horizon=max_steps, l2=irl_l2)
    starts = mdp.nonterminal_states

    shape = (sizes.size, seeds.size)
    returns, succ = np.zeros(shape), np.zeros(shape)
    irl_returns = np.zeros(shape) if irl is not None else None
    irl_weights = np.zeros(shape + (psi.shape[1],)) if irl is not None else None
    clones = np.zeros(shape + (mdp.n_states,), dtype=np.int64)
    plans = clones.copy() if irl is not None else None
    for i, n in enumerate(sizes.tolist()):
        for j, seed in enumerate(seeds.tolist()):
            demos = record_demonstrations(mdp, teacher, n, np.random.default_rng([seed, n]),
                                          episode_length=max_steps, injected_noise=noise,
                                          starts=starts)
            clones[i, j] = BehaviouralCloning(phi, clf).fit(demos).policy_
            ev = evaluate_policy(mdp, clones[i, j], max_steps=max_steps)
            returns[i, j], succ[i, j] = ev.mean_return, ev.success_rate
            if irl is not None:
                model = copy.deepcopy(irl).fit(mdp, demos)
                irl_weights[i, j] = model.weights_
                plans[i, j] = model.planned_policy(mdp)
                irl_returns[i, j] = evaluate_policy(mdp, plans[i, j], max_steps=max_steps).mean_return
    teacher_return = evaluate_policy(mdp, teacher, max_steps=max_steps).mean_return
    optimal_return = evaluate_policy(mdp, value_iteration(mdp).policy, max_steps=max_steps).mean_return
    return CeilingStudy(sizes, seeds, returns, succ, irl_returns, irl_weights, clones, plans,
                        teacher_return, optimal_return)
