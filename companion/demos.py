"""Rollouts and demonstration data sets.

A *demonstration set* is what imitation learning starts from: the state-action pairs an expert
produced, kept together with the episodes they came from. :func:`rollout` runs one episode of
a policy (optionally epsilon-greedy, as the source chapter's expert is), and
:func:`collect_demonstrations` runs many and stacks them into :class:`Demonstrations`.

Random numbers come from ``rng``: a seed, a :class:`numpy.random.Generator`, or
:class:`companion.rstats.RRandom` (R's stream, to reproduce the source's figures). Only two
calls are used, ``rng.random()`` and ``rng.integers(n)``, and only when something is actually
random, so a run on R's stream consumes exactly the draws the R code consumed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._checks import as_index_array, check_int, check_probability, check_real, check_rng
from .mdp import as_policy_matrix, check_mdp

__all__ = ["Trajectory", "Demonstrations", "rollout", "collect_demonstrations", "make_actor",
           "epsilon_greedy"]


@dataclass(frozen=True)
class Trajectory:
    """One episode: ``states[t]`` and ``actions[t]`` for each step, the reward received after
    it, the state the episode ended in, and whether that state is terminal (rather than the
    step cap being hit)."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    final_state: int
    terminated: bool

    def __len__(self):
        return int(self.states.size)

    def discounted_return(self, gamma):
        """``sum_t gamma^t r_{t+1}``."""
        return float(np.sum(self.rewards * gamma ** np.arange(self.rewards.size)))


@dataclass(frozen=True)
class Demonstrations:
    """State-action pairs from one or more episodes.

    Attributes
    ----------
    states, actions : ndarray of int, shape (N,)
        The pairs, episode after episode.
    episode : ndarray of int, shape (N,)
        Which episode each pair came from.
    trajectories : list of Trajectory
        The episodes themselves (final states included).
    """

    states: np.ndarray
    actions: np.ndarray
    episode: np.ndarray
    trajectories: list = field(default_factory=list, repr=False)

    @classmethod
    def from_trajectories(cls, trajectories):
        """Stack a list of :class:`Trajectory` into one data set."""
        trajectories = list(trajectories)
        if not trajectories:
            raise ValueError("trajectories must not be empty")
        if not all(isinstance(t, Trajectory) for t in trajectories):
            raise TypeError("trajectories must be a sequence of Trajectory objects")
        states = np.concatenate([t.states for t in trajectories]).astype(np.int64)
        actions = np.concatenate([t.actions for t in trajectories]).astype(np.int64)
        episode = np.concatenate([np.full(len(t), i) for i, t in enumerate(trajectories)]).astype(np.int64)
        return cls(states, actions, episode, trajectories)

    @classmethod
    def from_pairs(cls, states, actions):
        """A data set from bare state and action arrays (one episode, no trajectories)."""
        states = as_index_array(states, "states", ndim=1, allow_empty=False)
        actions = as_index_array(actions, "actions", ndim=1)
        if actions.shape != states.shape:
            raise ValueError(f"actions must have the same length as states ({states.size}), got {actions.size}")
        return cls(states, actions, np.zeros(states.size, dtype=np.int64), [])

    @property
    def n_pairs(self):
        return int(self.states.size)

    @property
    def n_episodes(self):
        return max(len(self.trajectories), int(np.unique(self.episode).size))

    def distinct_states(self):
        """Sorted array of the states that appear at least once."""
        return np.unique(self.states)

    def visit_counts(self, n_states):
        """How often each state appears, as an array of length ``n_states``."""
        n_states = check_int(n_states, "n_states", low=1)
        if self.states.size and self.states.max() >= n_states:
            raise ValueError(f"n_states={n_states} is smaller than the largest state {self.states.max()}")
        return np.bincount(self.states, minlength=n_states)

    def __add__(self, other):
        """Aggregate two data sets (DAgger's union), keeping episode ids distinct."""
        if not isinstance(other, Demonstrations):
            return NotImplemented
        # Empty episodes (a start in a terminal state) have a trajectory but no pairs.
        offset = max(len(self.trajectories), int(self.episode.max()) + 1 if self.episode.size else 0)
        return Demonstrations(np.concatenate([self.states, other.states]),
                              np.concatenate([self.actions, other.actions]),
                              np.concatenate([self.episode, other.episode + offset]),
                              list(self.trajectories) + list(other.trajectories))


def make_actor(policy, n_states, n_actions):
    """Turn a policy into a function ``act(state, rng) -> action``.

    ``policy`` may be an action per state (S,), a stochastic matrix (S, A), or any callable
    ``state -> action`` (a planner, a classifier wrapper, a human-in-the-loop stub).
    A deterministic policy draws no random numbers.
    """
    if callable(policy):
        def act(s, rng):
            a = policy(s)
            return check_int(a, "action returned by policy", low=0, high=n_actions - 1)
        return act
    if np.ndim(policy) == 1:
        table = as_index_array(policy, "policy", n=n_actions, ndim=1)
        if table.size != n_states:
            raise ValueError(f"policy must have one action per state ({n_states}), got {table.size}")
        return lambda s, rng: int(table[s])
    cdf = np.cumsum(as_policy_matrix(policy, n_states, n_actions), axis=1)

    def act(s, rng):
        row = cdf[s]
        return int(min(np.searchsorted(row, rng.random() * row[-1], side="right"), n_actions - 1))
    return act


def rollout(mdp, policy, rng=None, *, start=None, epsilon=0.0, max_steps=50):
    """Run one episode of ``policy`` in ``mdp``.

    At each step, if the current state is terminal the episode ends; otherwise, with
    probability ``epsilon`` a uniformly random action is taken instead of the policy's (one
    ``rng.random()`` per step decides, then ``rng.integers(A)`` picks the action, the order of
    the source chapter's ``runif(1) < epsilon`` and ``sample.int(4, 1)``).

    Parameters
    ----------
    mdp : TabularMDP
    policy : array (S,), array (S, A) or callable
        See :func:`make_actor`.
    rng : None, int, numpy Generator or RRandom
    start : int, optional
        Start state; drawn from ``mdp.start_dist`` when omitted.
    epsilon : float in [0, 1], default 0
        Exploration rate.
    max_steps : int, default 50
        Step cap (the source's 50).

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> from companion.planning import value_iteration
    >>> world = GridWorld()
    >>> expert = value_iteration(world).policy
    >>> traj = rollout(world, expert, rng=0)
    >>> len(traj), traj.final_state, traj.terminated
    (8, 24, True)
    """
    rng, epsilon, max_steps, act = _rollout_args(mdp, policy, rng, epsilon, max_steps)
    return _rollout(mdp, act, rng, start, epsilon, max_steps)


def _rollout_args(mdp, policy, rng, epsilon, max_steps):
    check_mdp(mdp)
    return (check_rng(rng), check_probability(epsilon, "epsilon"),
            check_int(max_steps, "max_steps", low=0), make_actor(policy, mdp.n_states, mdp.n_actions))


def _rollout(mdp, act, rng, start, epsilon, max_steps):
    s = mdp.sample_start(rng) if start is None else check_int(start, "start", low=0, high=mdp.n_states - 1)
    states, actions, rewards = [], [], []
    for _ in range(max_steps):
        if mdp.terminal[s]:
            break
        if epsilon > 0 and rng.random() < epsilon:
            a = int(rng.integers(mdp.n_actions))
        else:
            a = act(s, rng)
        s2 = mdp.sample_next(s, a, rng)
        states.append(s)
        actions.append(a)
        rewards.append(mdp.state_reward[s2] if mdp.state_reward is not None else mdp.reward[s, a])
        s = s2
    return Trajectory(np.array(states, dtype=np.int64), np.array(actions, dtype=np.int64),
                      np.array(rewards, dtype=float), int(s), bool(mdp.terminal[s]))


def collect_demonstrations(mdp, policy, n_episodes, rng=None, *, epsilon=0.0, max_steps=50,
                           start=None):
    """Run ``n_episodes`` rollouts of ``policy`` and stack them into :class:`Demonstrations`.

    The episodes share one random stream and run one after another, as the source chapter's
    loop does, so ``rng=RRandom(42)`` reproduces its data set exactly.

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> from companion.planning import value_iteration
    >>> world = GridWorld()
    >>> expert = value_iteration(world).policy
    >>> demos = collect_demonstrations(world, expert, 5, rng=1, epsilon=0.15)
    >>> demos.n_episodes
    5
    """
    n_episodes = check_int(n_episodes, "n_episodes", low=1)
    rng, epsilon, max_steps, act = _rollout_args(mdp, policy, rng, epsilon, max_steps)
    trajs = [_rollout(mdp, act, rng, start, epsilon, max_steps) for _ in range(n_episodes)]
    return Demonstrations.from_trajectories(trajs)


def epsilon_greedy(policy, n_actions, epsilon):
    """The (S, A) policy of a demonstrator that follows ``policy`` but, with probability
    ``epsilon``, takes a uniformly random action instead (the noise of
    :func:`companion.demos.collect_demonstrations`).

    Examples
    --------
    >>> epsilon_greedy([1, 0], 2, 0.2).tolist()
    [[0.1, 0.9], [0.9, 0.1]]
    """
    n_actions = check_int(n_actions, "n_actions", low=1)
    eps = check_real(epsilon, "epsilon", low=0.0, high=1.0)
    pi = np.asarray(policy)
    base = as_policy_matrix(pi, pi.shape[0], n_actions)
    return (1.0 - eps) * base + eps / n_actions
