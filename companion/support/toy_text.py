"""The bridge to Gymnasium, both ways.

*From Gymnasium.* :func:`from_gymnasium` reads a toy-text environment's transition table
(``env.unwrapped.P``: for every state and action a list of ``(probability, next_state, reward,
terminated)`` entries) into a :class:`GymnasiumMDP`, a :class:`~companion.core.mdp.TabularMDP` on
which every method of the book runs unchanged:

>>> import gymnasium as gym
>>> mdp = from_gymnasium(gym.make("FrozenLake-v1"), gamma=0.99)
>>> mdp.n_states, mdp.n_observations, int(mdp.terminal.sum())   # 16 cells + 5 ended copies
(21, 16, 5)

The two libraries mark the end of an episode in different places. Gymnasium flags a
*transition* (``terminated`` in each entry); the companion flags a *state* (an episode ends on
entering a terminal state, whose value is then fixed at zero). The adapter keeps every
Gymnasium state as a live companion state with the same index and routes each terminating
transition into ``s'`` to an absorbing *ended-in-s'* copy of ``s'`` (state ``nS + j``). So

- a terminating transition into a state that is otherwise live is still terminal, and a
  non-terminating transition into a state Gymnasium treats as terminal elsewhere (Taxi has
  these, from states no episode starts in) still continues, as it does in Gymnasium;
- values with ``terminal_value=0`` (the default of :mod:`companion.core.planning`) are Gymnasium's
  expected discounted returns ``E[sum_t gamma^t r_{t+1}]`` up to termination;
- the copies keep *where* an episode ended, so a reward on states (what linear IRL learns)
  can tell FrozenLake's goal from its holes, and success means entering a goal copy.

``mdp.observation`` maps every companion state back to its Gymnasium observation, so features
defined on observations, an ``(nS, k)`` array ``phi``, become ``phi[mdp.observation]``, and a
policy over companion states is read at an observation ``o`` as ``policy[o]``.

*To Gymnasium.* :class:`MDPEnv` is a real :class:`gymnasium.Env` over any ``TabularMDP``:
``reset(seed=, options=)``, ``step`` returning ``(obs, reward, terminated, truncated, info)``,
``render()`` in ``"ansi"`` mode, and Gymnasium's own ``P`` table, so the two directions compose.
:func:`register_envs` registers the companion's worlds with Gymnasium; it is an explicit call,
so importing this module changes no global state:

>>> ids = register_envs()
>>> env = gym.make("companion/GridWorld-v0")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, _ = env.step(1)       # down
>>> obs, reward, terminated, truncated
(5, -0.1, False, False)

Gymnasium 1.4.0's current toy-text ids are ``FrozenLake-v1``, ``FrozenLake8x8-v1``,
``CliffWalking-v1``, ``CliffWalkingSlippery-v1`` and ``Taxi-v4``; ``Taxi-v3``,
``CliffWalking-v0`` and ``FrozenLake-v0`` raise ``DeprecatedEnv``. ``Blackjack-v1`` has no
transition table (its state is a tuple and its deck is infinite) and is rejected.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from typing import Any, Self

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from numpy.typing import NDArray

from ..core.checks import (
    as_float_array,
    as_index_array,
    check_gamma,
    check_int,
    check_probability,
    check_seed,
)
from ..core.demos import Demonstrations, Policy, Trajectory, make_actor
from ..core.mdp import TabularMDP, check_mdp, sample_index, start_distribution

__all__ = ["GymnasiumMDP", "from_gymnasium", "record_episodes", "MDPEnv", "register_envs",
           "COMPANION_ENV_IDS", "make_gridworld", "make_corridor", "make_cue_maze",
           "make_braking_road"]

# Entries whose probabilities sum to one within this tolerance are accepted (Taxi's rainy
# 0.8 + 0.1 + 0.1 is off by one rounding error).
_SUM_TOL = 1e-8


class GymnasiumMDP(TabularMDP):
    """A :class:`~companion.core.mdp.TabularMDP` read from a Gymnasium environment.

    Built by :func:`from_gymnasium`; see the module notes for the state layout. States
    ``0..nS-1`` are Gymnasium's states (live), states ``nS..`` the absorbing ended-in copies.

    Attributes
    ----------
    n_observations : int
        Gymnasium's ``nS``.
    observation : ndarray of int (S,)
        The Gymnasium observation of every companion state (a copy maps to the state it copies).
    terminal_copy : ndarray of int (nS,)
        Index of the ended-in copy of each Gymnasium state, -1 where no transition ends there.
    transition_reward : ndarray (S, A, K)
        Reward of each listed successor (the mean when merged entries differed); ``reward`` is
        its expectation. :class:`MDPEnv` pays these on a step.
    env_id : str or None
        The registered id of the environment read, when it has one.
    """

    n_observations: int
    observation: NDArray[np.int64]
    terminal_copy: NDArray[np.int64]
    transition_reward: NDArray[np.float64]
    env_id: str | None

    def replace(self, *, rewards: npt.ArrayLike | None = None, **kwargs: Any) -> Self:
        """:meth:`TabularMDP.replace <companion.core.mdp.TabularMDP.replace>`; with ``rewards``, the
        per-successor rewards (``transition_reward``, what :class:`MDPEnv` pays) follow them.

        :meth:`~companion.core.mdp.TabularMDP.with_rewards` calls this, so both pay the new reward.
        """
        new = super().replace(rewards=rewards, **kwargs)
        if rewards is not None:
            new.transition_reward = _successor_rewards(new)
        return new

    def __repr__(self) -> str:
        return (f"GymnasiumMDP(env_id={self.env_id!r}, n_observations={self.n_observations}, "
                f"n_states={self.n_states}, n_actions={self.n_actions}, "
                f"K={self.n_successors}, gamma={self.gamma})")


def _successor_rewards(mdp: TabularMDP) -> NDArray[np.float64]:
    """Reward paid on moving to each listed successor, (S, A, K)."""
    if mdp.state_reward is not None:
        return mdp.state_reward[mdp.next_states]
    return np.broadcast_to(mdp.reward[:, :, None], mdp.next_states.shape).copy()


# ============================================================================ from Gymnasium
def _space_size(space: object, what: str) -> int | None:
    if space is None:
        return None
    if not isinstance(space, spaces.Discrete):
        raise ValueError(f"env.{what} must be a Discrete space for a tabular MDP, got "
                         f"{type(space).__name__}")
    if int(space.start) != 0:
        raise ValueError(f"env.{what} must start at 0, got Discrete(start={int(space.start)})")
    return int(space.n)


def _table_size(u: object, attr: str, space_attr: str) -> int:
    """``nS``/``nA`` from the attribute or the space, checked to agree."""
    from_space = _space_size(getattr(u, space_attr, None), space_attr)
    n = getattr(u, attr, None)
    if n is None:
        if from_space is None:
            raise ValueError(f"env has neither {attr} nor a Discrete {space_attr}; the number "
                             f"of {'states' if attr == 'nS' else 'actions'} is unknown")
        return from_space
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or int(n) < 1:
        raise ValueError(f"env.{attr} must be a positive integer, got {n!r}")
    if from_space is not None and from_space != int(n):
        raise ValueError(f"env.{attr} = {int(n)} disagrees with env.{space_attr}.n = {from_space}")
    return int(n)


def _flatten(table: object, n_s: int, n_a: int) -> tuple[NDArray[Any], ...]:
    """Gymnasium's P as flat arrays (state, action, p, next, reward, terminated)."""
    if not isinstance(table, (Mapping, Sequence)) or isinstance(table, (str, bytes)):
        raise ValueError(f"env.P must map states to actions to transition lists, got "
                         f"{type(table).__name__}")
    rows = []
    for s in range(n_s):
        try:
            by_action = table[s]
        except (KeyError, IndexError):
            raise ValueError(f"env.P has no entry for state {s} (nS = {n_s})") from None
        for a in range(n_a):
            try:
                entries = by_action[a]
            except (KeyError, IndexError, TypeError):
                raise ValueError(f"env.P[{s}] has no entry for action {a} (nA = {n_a})") from None
            if len(entries) == 0:
                raise ValueError(f"env.P[{s}][{a}] is empty: every action needs a successor")
            for e in entries:
                if len(e) != 4:
                    raise ValueError(f"env.P[{s}][{a}] entries must be (probability, next_state, "
                                     f"reward, terminated), got {e!r}")
                rows.append((s, a, *e))
    cols = list(zip(*rows))
    state = np.asarray(cols[0], dtype=np.int64)
    action = np.asarray(cols[1], dtype=np.int64)
    prob = as_float_array(cols[2], "env.P probabilities", exact=True)
    nxt = np.asarray(cols[3])
    if not np.issubdtype(nxt.dtype, np.integer):
        raise ValueError(f"env.P next states must be integers, got dtype {nxt.dtype}")
    nxt = as_index_array(nxt, "env.P next states", n=n_s)
    reward = as_float_array(cols[4], "env.P rewards", exact=True)
    term = np.asarray(cols[5])
    if term.dtype != bool:
        raise ValueError(f"env.P terminated flags must be booleans, got dtype {term.dtype}")
    if np.any(prob < 0):
        raise ValueError("env.P probabilities must be non-negative")
    sums = np.bincount(state * n_a + action, weights=prob, minlength=n_s * n_a)
    bad = np.flatnonzero(np.abs(sums - 1.0) > _SUM_TOL)
    if bad.size:
        s, a = divmod(int(bad[0]), n_a)
        raise ValueError(f"env.P[{s}][{a}] probabilities sum to {sums[bad[0]]:.12g}, not 1")
    keep = prob > 0
    return state[keep], action[keep], prob[keep], nxt[keep], reward[keep], term[keep]


def _start_from_env(u: object, start: int | npt.ArrayLike | None, n_s: int) -> NDArray[np.float64]:
    if start is not None:
        return start_distribution(start, n_s)
    for attr in ("initial_state_distrib", "isd"):
        isd = getattr(u, attr, None)
        if isd is not None:
            try:
                return start_distribution(np.asarray(isd, dtype=float), n_s)
            except ValueError as exc:
                raise ValueError(f"env.{attr} is not a start distribution over the {n_s} "
                                 f"states: {exc}") from None
    raise ValueError("env has no start distribution (neither initial_state_distrib nor isd); "
                     "pass start= (a state index or a distribution over the nS states)")


def from_gymnasium(env: object, *, gamma: float = 0.99, start: int | npt.ArrayLike | None = None,
                   goals: npt.ArrayLike | None = None) -> GymnasiumMDP:
    """Read a tabular Gymnasium environment into a :class:`GymnasiumMDP`, exactly.

    Parameters
    ----------
    env : gymnasium.Env
        A toy-text environment (``FrozenLake-v1``, ``FrozenLake8x8-v1``, ``CliffWalking-v1``,
        ``Taxi-v4``, ...) or anything whose ``unwrapped`` has the table ``P[s][a] = [(p, s',
        r, terminated), ...]`` and ``nS``/``nA`` or Discrete spaces. Wrappers (``TimeLimit``
        from ``gym.make``) are looked through; the step cap is not part of the MDP (pass it as
        ``max_steps`` to :func:`companion.core.evaluation.evaluate_policy`).
    gamma : float in [0, 1), default 0.99
        Discount of the MDP (Gymnasium defines none).
    start : int or array (nS,), optional
        Start state or distribution. Default: the environment's ``initial_state_distrib``
        (or ``isd``); an environment with neither needs ``start``.
    goals : sequence of int, optional
        Gymnasium states whose *ended-in* copies count as success. Default: the states entered
        by the terminating transitions of highest reward (FrozenLake's goal, Taxi's delivered
        passenger, CliffWalking's goal). Pass ``()`` for none.

    Returns
    -------
    GymnasiumMDP

    Notes
    -----
    Duplicate entries (the same ``s'`` and the same ``terminated`` flag, as FrozenLake lists
    when a slip and the intended move both hit a wall) are merged, their probabilities added
    and their rewards averaged by probability; zero-probability entries are dropped. Rewards
    are stored as expected rewards ``r(s, a) = sum_{s'} p(s'|s,a) r(s,a,s')``, shape (S, A)
    (the companion's own :func:`~companion.core.demos.rollout` pays these), and per successor in
    ``transition_reward`` (what :class:`MDPEnv` pays, as Gymnasium does).

    Examples
    --------
    >>> import gymnasium as gym
    >>> from companion.core.planning import value_iteration
    >>> mdp = from_gymnasium(gym.make("Taxi-v4"))
    >>> mdp.n_states, mdp.n_actions, mdp.is_deterministic
    (504, 6, True)
    >>> round(float(value_iteration(mdp).values @ mdp.start_dist), 3)   # discounted, gamma 0.99
    6.327
    """
    gamma = check_gamma(gamma)
    u = getattr(env, "unwrapped", env)
    name = type(u).__name__
    table = getattr(u, "P", None)
    if table is None:
        raise ValueError(f"env ({name}) has no transition table: from_gymnasium needs "
                         "env.unwrapped.P[s][a] = [(probability, next_state, reward, terminated), "
                         "...], as the toy-text environments FrozenLake, CliffWalking and Taxi have")
    if getattr(u, "fickle_passenger", False):
        raise ValueError("env has fickle_passenger=True: its destination changes outside env.P, "
                         "so the table does not describe the dynamics")
    n_s = _table_size(u, "nS", "observation_space")
    n_a = _table_size(u, "nA", "action_space")
    state, action, prob, nxt, reward, term = _flatten(table, n_s, n_a)

    # Terminating transitions go to the ended-in copy of their successor.
    ended = np.unique(nxt[term])
    copy_of = np.full(n_s, -1, dtype=np.int64)
    copy_of[ended] = n_s + np.arange(ended.size)
    n_c = n_s + ended.size
    succ = np.where(term, copy_of[nxt], nxt)

    # Merge duplicates: one entry per (s, a, companion successor).
    key = (state * n_a + action) * n_c + succ
    uniq, inv = np.unique(key, return_inverse=True)
    p_m = np.bincount(inv, weights=prob)
    r_m = np.bincount(inv, weights=prob * reward) / p_m
    pair, succ_m = np.divmod(uniq, n_c)
    first = np.searchsorted(pair, pair, side="left")
    rank = np.arange(uniq.size) - first
    k = int(rank.max()) + 1
    # Padding repeats the pair's first successor with probability zero.
    next_states = np.empty((n_c, n_a, k), dtype=np.int64)
    next_states[:n_s] = succ_m[np.searchsorted(pair, np.arange(n_s * n_a))].reshape(n_s, n_a, 1)
    next_states[n_s:] = np.arange(n_s, n_c)[:, None, None]          # copies absorb
    probs = np.zeros((n_c, n_a, k))
    probs[n_s:, :, 0] = 1.0
    trans_r = np.zeros((n_c, n_a, k))
    s_m, a_m = np.divmod(pair, n_a)
    next_states[s_m, a_m, rank] = succ_m
    probs[s_m, a_m, rank] = p_m
    trans_r[s_m, a_m, rank] = r_m

    rewards = np.sum(probs * trans_r, axis=2)                      # r(s, a), (S, A)

    start_dist = np.zeros(n_c)
    start_dist[:n_s] = _start_from_env(u, start, n_s)

    if goals is None:
        goal_states: npt.ArrayLike = (np.unique(nxt[term & (reward == reward[term].max())])
                                      if term.any() else [])
    else:
        goal_states = as_index_array(goals, "goals", n=n_s, ndim=1)
        never = goal_states[copy_of[goal_states] < 0]
        if never.size:
            raise ValueError(f"goals: no transition of env terminates in state {int(never[0])}")
    goal_mask = np.zeros(n_c, dtype=bool)
    goal_mask[copy_of[np.asarray(goal_states, dtype=np.int64)]] = True

    terminal = np.zeros(n_c, dtype=bool)
    terminal[n_s:] = True
    mdp = object.__new__(GymnasiumMDP)
    TabularMDP.__init__(mdp, next_states, rewards, gamma, probs=probs, terminal=terminal,
                        start=start_dist, goals=goal_mask, action_names=_action_names(u, n_a))
    mdp.n_observations = n_s
    mdp.observation = np.r_[np.arange(n_s), ended].astype(np.int64)
    mdp.terminal_copy = copy_of
    mdp.transition_reward = trans_r
    spec = getattr(env, "spec", None) or getattr(u, "spec", None)
    mdp.env_id = getattr(spec, "id", None)
    return mdp


def record_episodes(env: gym.Env[Any, Any], policy: Policy, n_episodes: int, *, mdp: GymnasiumMDP,
                    seed: int | np.integer[Any] | None = None, epsilon: float = 0.0) -> Demonstrations:
    """Play ``policy`` in the real Gymnasium environment and keep the episodes as
    :class:`~companion.core.demos.Demonstrations` over ``mdp``'s states.

    This is how demonstrations come from a Gymnasium environment (and how a learned policy is
    checked there): observations are the live states, rewards are what ``env.step`` paid, and
    an episode that *terminated* ends in the ended-in copy of its last observation (so its
    ``final_state`` is terminal in ``mdp``, as the companion's own rollouts are); a truncated
    one (``gym.make``'s step cap) ends in its last live state.

    Parameters
    ----------
    env : gymnasium.Env
        The environment ``mdp`` was read from (with its wrappers: the step cap applies).
    policy : array (S,) or (S, A), or callable ``state -> action``
        A policy over ``mdp``'s states (only the live ones are ever asked).
    n_episodes : int >= 1
    mdp : GymnasiumMDP
        From :func:`from_gymnasium` on this environment.
    seed : int >= 0, optional
        Seeds the environment at the first reset (later resets continue its stream) and the
        policy's own random choices. A Generator is refused: ``env.reset`` takes an int.
    epsilon : float in [0, 1], default 0
        Probability of a uniformly random action instead of the policy's at each step.

    Returns
    -------
    Demonstrations

    Examples
    --------
    >>> import gymnasium as gym
    >>> from companion.core.planning import value_iteration
    >>> env = gym.make("CliffWalking-v1", max_episode_steps=100)
    >>> mdp = from_gymnasium(env)
    >>> demos = record_episodes(env, value_iteration(mdp).policy, 2, mdp=mdp, seed=0)
    >>> demos.n_pairs, [t.discounted_return(1.0) for t in demos.trajectories]
    (26, [-13.0, -13.0])
    """
    if not isinstance(mdp, GymnasiumMDP):
        raise TypeError(f"mdp must be a GymnasiumMDP from from_gymnasium, got {type(mdp).__name__}")
    n_episodes = check_int(n_episodes, "n_episodes", low=1)
    epsilon = check_probability(epsilon, "epsilon")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, numbers.Integral)):
        raise TypeError(f"seed must be None or an integer >= 0 (it seeds env.reset, which takes "
                        f"an int), got {type(seed).__name__}")
    seed = check_seed(seed, "seed")                  # a Python int: what env.reset accepts
    space = getattr(env, "observation_space", None)
    if not isinstance(space, spaces.Discrete) or int(space.n) != mdp.n_observations:
        raise ValueError(f"env must have a Discrete({mdp.n_observations}) observation space "
                         f"to match mdp, got {space!r}")
    act = make_actor(policy, mdp.n_states, mdp.n_actions)
    rng = np.random.default_rng(seed)
    trajs = []
    for i in range(n_episodes):
        obs, _ = env.reset(seed=seed if i == 0 else None)
        states, actions, rewards = [], [], []
        terminated = truncated = False
        while not (terminated or truncated):
            s = int(obs)
            a = int(rng.integers(mdp.n_actions)) if epsilon > 0 and rng.random() < epsilon \
                else act(s, rng)
            obs, r, terminated, truncated, _ = env.step(a)
            states.append(s)
            actions.append(a)
            rewards.append(float(r))
        final = int(mdp.terminal_copy[int(obs)]) if terminated else int(obs)
        if final < 0:
            raise ValueError(f"env terminated in state {int(obs)}, which env.P never ends in; "
                             "was mdp read from this environment?")
        trajs.append(Trajectory(np.array(states, dtype=np.int64), np.array(actions, dtype=np.int64),
                                np.array(rewards), final, bool(terminated)))
    return Demonstrations.from_trajectories(trajs)


# Action names of the toy-text environments, in index order (from their documentation).
_TOY_TEXT_ACTIONS = {
    "FrozenLakeEnv": ("left", "down", "right", "up"),
    "CliffWalkingEnv": ("up", "right", "down", "left"),
    "TaxiEnv": ("south", "north", "east", "west", "pickup", "dropoff"),
}


def _action_names(u: object, n_a: int) -> tuple[str, ...] | None:
    names = _TOY_TEXT_ACTIONS.get(type(u).__name__)
    return names if names is not None and len(names) == n_a else None


# ============================================================================ to Gymnasium
class MDPEnv(gym.Env):
    """Any :class:`~companion.core.mdp.TabularMDP` as a :class:`gymnasium.Env`.

    Observations are state indices (for a :class:`GymnasiumMDP`, Gymnasium's own states: an
    ended-in copy is observed as the state it copies). ``terminated`` is True on entering a
    terminal state; the environment never truncates (``gym.make`` adds a ``TimeLimit`` for the
    registered ids). A step pays the reward of the successor drawn: the entering-state reward
    when the MDP has one, else ``r(s, a)`` (a :class:`GymnasiumMDP` pays Gymnasium's own).
    An episode starts live: ``reset(options={"state": s})`` refuses a terminal ``s``.

    Parameters
    ----------
    mdp : TabularMDP
    render_mode : None or "ansi"

    Attributes
    ----------
    mdp : the MDP
    P : dict
        Gymnasium's transition table ``P[obs][a] = [(p, obs', r, terminated), ...]``, built on
        first use; a terminal state's entries are a self-loop with ``terminated=True``, as in
        FrozenLake. :func:`from_gymnasium` reads it back.
    initial_state_distrib : ndarray (nS,)
    state : int or None
        The current companion state.

    Examples
    --------
    >>> from companion.worlds import GridWorld
    >>> env = MDPEnv(GridWorld.from_map(["SG"]), render_mode="ansi")
    >>> env.reset(seed=0)
    (0, {'state': 0})
    >>> env.step(3)[:3]                      # right, into the goal
    (1, 10.0, True)
    >>> print(env.render())
    S@
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    mdp: TabularMDP
    observation_space: spaces.Discrete
    action_space: spaces.Discrete
    initial_state_distrib: NDArray[np.float64]
    state: int | None
    lastaction: int | None
    _table: dict[int, dict[int, list[tuple[float, int, float, bool]]]] | None

    def __init__(self, mdp: TabularMDP, *, render_mode: str | None = None) -> None:
        check_mdp(mdp)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'ansi', got {render_mode!r}")
        self.mdp = mdp
        self.render_mode = render_mode
        self._obs = np.asarray(getattr(mdp, "observation", np.arange(mdp.n_states)), dtype=np.int64)
        n_obs = int(getattr(mdp, "n_observations", mdp.n_states))
        self.observation_space = spaces.Discrete(n_obs)
        self.action_space = spaces.Discrete(mdp.n_actions)
        if isinstance(mdp, GymnasiumMDP):
            self._reward = mdp.transition_reward
        else:
            self._reward = _successor_rewards(mdp)
        self._cdf = np.cumsum(mdp.probs, axis=-1)
        # (numpy's stubs type bincount as ints; with weights it counts in floats)
        self.initial_state_distrib = np.bincount(  # type: ignore[assignment]
            self._obs, weights=mdp.start_dist, minlength=n_obs)
        self.state = None
        self.lastaction = None
        self._table = None

    @property
    def P(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
        if self._table is None:
            self._table = self._build_table()
        return self._table

    def _build_table(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
        mdp, obs = self.mdp, self._obs
        n_obs = self.observation_space.n
        # One companion state per observation: the live one where there is one.
        order = np.lexsort((mdp.terminal, obs))
        rep = order[np.searchsorted(obs[order], np.arange(n_obs))]
        table = {}
        for o, s in enumerate(rep.tolist()):
            if mdp.terminal[s]:
                table[o] = {a: [(1.0, o, 0.0, True)] for a in range(mdp.n_actions)}
                continue
            live = mdp.probs[s] > 0
            table[o] = {
                a: [(float(p), int(obs[s2]), float(r), bool(mdp.terminal[s2]))
                    for p, s2, r in zip(mdp.probs[s, a][live[a]], mdp.next_states[s, a][live[a]],
                                        self._reward[s, a][live[a]])]
                for a in range(mdp.n_actions)}
        return table

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        """Start an episode; ``options={"state": s}`` starts it in companion state ``s``.

        ``s`` must be a non-terminal state: a Gymnasium episode starts live (``reset``
        returns no ``terminated`` flag, and ``step`` would have nothing to do), so a terminal
        ``s`` is refused here with a ``ValueError`` rather than at the first ``step``. A start
        drawn from ``mdp.start_dist`` is not refused: an MDP whose start distribution covers
        a terminal state gives an episode that is over at once, and ``step`` says so.
        """
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"options must be a dict or None, got {type(options).__name__}")
        options = options or {}
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"options: unknown keys {sorted(unknown)}; only 'state' is understood")
        if "state" in options:
            state = check_int(options["state"], "options['state']", low=0,
                              high=self.mdp.n_states - 1)
            if self.mdp.terminal[state]:
                raise ValueError(f"options['state'] must be a non-terminal state (an episode "
                                 f"cannot start where episodes end), got terminal state {state}")
            self.state = state
        else:
            self.state = self.mdp.sample_start(self.np_random)
        self.lastaction = None
        return int(self._obs[self.state]), {"state": int(self.state)}

    def step(self, action: int | np.integer[Any]) -> tuple[int, float, bool, bool, dict[str, Any]]:
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        if self.mdp.terminal[self.state]:
            if self.lastaction is None:
                raise RuntimeError(f"the episode started in terminal state {self.state} (reset() "
                                   "drew it from mdp.start_dist), so it is over; call reset()")
            raise RuntimeError("the episode has terminated; call reset()")
        a = check_int(action, "action", low=0, high=self.mdp.n_actions - 1)
        s = self.state
        k = sample_index(self.mdp.probs[s, a], self.np_random)
        s2 = int(self.mdp.next_states[s, a, k])
        self.state, self.lastaction = s2, a
        return (int(self._obs[s2]), float(self._reward[s, a, k]), bool(self.mdp.terminal[s2]),
                False, {"state": s2, "prob": float(self.mdp.probs[s, a, k])})

    def render(self) -> str | None:
        if self.render_mode is None:
            gym.logger.warn("render() was called without a render_mode; create the environment "
                            "with render_mode='ansi'")
            return None
        mdp, s = self.mdp, self.state
        picture = getattr(mdp, "render", None)
        if picture is not None and hasattr(mdp, "n_cols"):
            lines = [list(line) for line in picture().splitlines()]
            if s is not None:
                r, c = divmod(s, mdp.n_cols)
                lines[r][c] = "@"
            return "\n".join("".join(line) for line in lines)
        where = "not started" if s is None else f"state {s} of {mdp.n_states}"
        if self.lastaction is not None:
            where += f" (after {mdp.action_names[self.lastaction]})"
        return where

    def __repr__(self) -> str:
        return f"MDPEnv({self.mdp!r})"


# ============================================================================ registration
def make_gridworld(render_mode: str | None = None, desc: str | Sequence[str] | None = None,
                   **kwargs: Any) -> MDPEnv:
    """``companion/GridWorld-v0``: :class:`~companion.worlds.gridworld.GridWorld` (the source's 5 x 5
    world by default); ``desc`` is an ASCII map for
    :meth:`~companion.worlds.gridworld.GridWorld.from_map`, the other keywords go to the world."""
    from ..worlds.gridworld import GridWorld
    world = GridWorld(**kwargs) if desc is None else GridWorld.from_map(desc, **kwargs)
    return MDPEnv(world, render_mode=render_mode)


def make_corridor(render_mode: str | None = None, **kwargs: Any) -> MDPEnv:
    """``companion/Corridor-v0``: the tightrope :class:`~companion.worlds.corridor.Corridor`."""
    from ..worlds.corridor import Corridor
    return MDPEnv(Corridor(**kwargs), render_mode=render_mode)


def make_cue_maze(render_mode: str | None = None, **kwargs: Any) -> MDPEnv:
    """``companion/CueMaze-v0``: the T-maze :class:`~companion.worlds.cue_maze.CueMaze`."""
    from ..worlds.cue_maze import CueMaze
    return MDPEnv(CueMaze(**kwargs), render_mode=render_mode)


def make_braking_road(render_mode: str | None = None, **kwargs: Any) -> MDPEnv:
    """``companion/BrakingRoad-v0``: :class:`~companion.worlds.braking_road.BrakingRoad`."""
    from ..worlds.braking_road import BrakingRoad
    return MDPEnv(BrakingRoad(**kwargs), render_mode=render_mode)


#: Registered ids, their factories and step caps (the source's 50 steps).
COMPANION_ENV_IDS = {
    "companion/GridWorld-v0": ("make_gridworld", 50),
    "companion/Corridor-v0": ("make_corridor", 50),
    "companion/CueMaze-v0": ("make_cue_maze", 50),
    "companion/BrakingRoad-v0": ("make_braking_road", 50),
}


def register_envs() -> list[str]:
    """Register the companion's worlds with Gymnasium; returns the list of ids.

    An explicit call (importing the module registers nothing), safe to repeat: ids already in
    ``gym.registry`` are left as they are. Then ``gym.make("companion/GridWorld-v0")`` and the
    other ids of :data:`COMPANION_ENV_IDS` build :class:`MDPEnv` objects.
    """
    for env_id, (factory, steps) in COMPANION_ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=f"{__name__}:{factory}", max_episode_steps=steps)
    return list(COMPANION_ENV_IDS)
