"""Model-free reinforcement learning on a tabular MDP: Q-learning, from scratch or warm-started.

Everything else in the package plans with the model. Here the agent only *acts* and observes
``(s, a, r, s')``, as in the chapter's picture of RL as the forward map from a reward to a
policy, and this module records what that costs: the number of environment steps.

:func:`q_learning` runs Watkins' tabular Q-learning (Watkins & Dayan 1992; Sutton & Barto
2018, Section 6.5) with an epsilon-greedy behaviour policy and a constant step size. Every
``eval_every`` steps it evaluates the *greedy* policy of the current table exactly with
:func:`companion.evaluation.evaluate_policy` (no Monte-Carlo noise in the learning curve), so a
curve is a function of environment steps and nothing else.

Warm start. Given ``init_policy`` (for instance a behavioural-cloning policy), the initial
table is the base table with the policy's action in each state raised to ``bonus`` above the
best other action: ``Q0(s, pi(s)) = max_a base(s, a) + bonus``. The greedy policy of ``Q0`` is
then exactly ``pi``, and the agent's first episodes follow the clone (plus exploration). The
bonus is not a belief about values; it is overwritten by experience: where the clone's action
is good its value is pulled to its true value, where it is bad (into a trap, or a detour) the
value falls below the alternatives and the greedy policy departs from the clone. This is the
tabular version of "supervised fine-tuning, then RL".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_float_array, as_index_array, check_int, check_probability, check_real, check_rng
from .evaluation import evaluate_policy
from .mdp import check_mdp
from .planning import greedy_policy

__all__ = [
    "QLearningResult",
    "warm_start_q",
    "q_learning",
    "steps_to_reach",
]


@dataclass(frozen=True)
class QLearningResult:
    """Output of :func:`q_learning`.

    Attributes
    ----------
    q : ndarray (S, A)
        The final table.
    initial_q : ndarray (S, A)
        The table the run started from.
    policy : ndarray of int (S,)
        Greedy policy of ``q`` (ties to the lowest action).
    steps : ndarray of int (n_evals,)
        Environment steps taken when each evaluation was made: ``0, eval_every, 2 eval_every,
        ...`` and ``n_steps`` (always the last entry).
    returns, success : ndarray (n_evals,)
        Mean discounted return and success rate of the greedy policy at those steps, over the
        evaluation starts (exact, :func:`companion.evaluation.evaluate_policy`).
    episode_lengths : ndarray of int
        Steps of every episode, the last (possibly unfinished) one included; they sum to
        ``n_steps``.
    """

    q: np.ndarray
    initial_q: np.ndarray
    policy: np.ndarray
    steps: np.ndarray
    returns: np.ndarray
    success: np.ndarray
    episode_lengths: np.ndarray

    @property
    def n_episodes(self):
        """Number of episodes begun (the last may be unfinished)."""
        return int(self.episode_lengths.size)


def warm_start_q(policy, base, *, bonus=1.0):
    """A Q table whose greedy policy is ``policy``: ``Q0(s, pi(s)) = max_a base(s, a) + bonus``.

    Parameters
    ----------
    policy : array of int (S,)
        The policy to start from (e.g. a clone's ``policy_``).
    base : array (S, A)
        The table to start from otherwise (zeros for a plain start).
    bonus : float > 0, default 1
        How far the policy's action is raised above the best other action.

    Examples
    --------
    >>> q0 = warm_start_q([2, 0], np.zeros((2, 3)), bonus=0.5)
    >>> q0.tolist(), np.argmax(q0, axis=1).tolist()
    ([[0.0, 0.0, 0.5], [0.5, 0.0, 0.0]], [2, 0])
    """
    base = as_float_array(base, "base", ndim=2)
    pol = as_index_array(policy, "policy", n=base.shape[1], ndim=1)
    if pol.shape != (base.shape[0],):
        raise ValueError(f"policy must have one action per state ({base.shape[0]}), got {pol.size}")
    bonus = check_real(bonus, "bonus", low=0.0, low_open=True)
    q0 = base.copy()
    q0[np.arange(pol.size), pol] = base.max(axis=1) + bonus
    return q0


def q_learning(mdp, n_steps, rng=None, *, alpha=0.5, epsilon=0.1, init_q=0.0, init_policy=None,
               bonus=1.0, starts=None, max_episode_steps=50, eval_every=100, eval_starts=None,
               eval_max_steps=50):
    """Tabular Q-learning for ``n_steps`` environment steps, with an exact learning curve.

    At each step in state ``s`` the agent takes a uniformly random action with probability
    ``epsilon`` and otherwise a greedy one (ties broken uniformly at random), observes the
    reward ``r`` of entering ``s'`` and updates

    ``Q(s, a) <- Q(s, a) + alpha * (r + gamma * max_a' Q(s', a') - Q(s, a))``,

    with no bootstrap when ``s'`` is terminal. An episode ends on entering a terminal state or
    after ``max_episode_steps`` steps (a time limit: the last update still bootstraps), and the
    next one starts from ``starts``.

    Parameters
    ----------
    mdp : TabularMDP
        The reward used is the entering-state reward ``mdp.state_reward[s']`` when the MDP has
        one, else ``mdp.reward[s, a]``.
    n_steps : int
        Environment steps (transitions) to take in total.
    rng : None, int, numpy Generator or RRandom
    alpha : float in (0, 1], default 0.5
        Step size.
    epsilon : float in [0, 1], default 0.1
        Exploration rate of the behaviour policy.
    init_q : float or array (S, A), default 0
        The initial table (a constant fills every entry).
    init_policy : array of int (S,), optional
        Warm start: raise this policy's actions above ``init_q`` by ``bonus`` (see
        :func:`warm_start_q`), so that the initial greedy policy is ``init_policy``.
    bonus : float > 0, default 1
        The warm-start margin.
    starts : array of int, optional
        Start states of the training episodes, drawn uniformly ("exploring starts"); by
        default from ``mdp.start_dist``.
    max_episode_steps : int, default 50
        Time limit of a training episode.
    eval_every : int, default 100
        Evaluate the greedy policy after every ``eval_every`` steps (and at 0 and ``n_steps``).
    eval_starts : array of int, optional
        Start states of the evaluation (default: every non-terminal state).
    eval_max_steps : int, default 50
        Step cap of the evaluation.

    Returns
    -------
    QLearningResult

    References
    ----------
    Watkins, C. J. C. H. & Dayan, P. (1992). Q-learning. *Machine Learning* 8, 279-292.
    Sutton, R. S. & Barto, A. G. (2018). *Reinforcement Learning: An Introduction*, 6.5.

    Examples
    --------
    A two-state chain: action 1 enters the rewarding terminal state.

    >>> from companion.mdp import TabularMDP
    >>> chain = TabularMDP([[0, 1], [1, 1]], rewards=[0.0, 1.0], gamma=0.9, terminal=[1],
    ...                    goals=[1])
    >>> res = q_learning(chain, 200, rng=0, alpha=1.0, epsilon=1.0, eval_every=100)
    >>> res.q[0].round(3).tolist(), res.steps.tolist(), res.success.tolist()
    ([0.9, 1.0], [0, 100, 200], [0.0, 1.0, 1.0])
    """
    check_mdp(mdp)
    n_steps = check_int(n_steps, "n_steps", low=0)
    rng = check_rng(rng)
    alpha = check_real(alpha, "alpha", low=0.0, high=1.0, low_open=True)
    epsilon = check_probability(epsilon, "epsilon")
    max_episode_steps = check_int(max_episode_steps, "max_episode_steps", low=1)
    eval_every = check_int(eval_every, "eval_every", low=1)
    eval_max_steps = check_int(eval_max_steps, "eval_max_steps", low=0)
    n_s, n_a = mdp.n_states, mdp.n_actions
    if np.ndim(init_q) == 0:
        q = np.full((n_s, n_a), check_real(init_q, "init_q"))
    else:
        q = as_float_array(init_q, "init_q", shape=(n_s, n_a)).copy()
    if init_policy is not None:
        q = warm_start_q(init_policy, q, bonus=bonus)
    if starts is not None:
        starts = as_index_array(starts, "starts", n=n_s, ndim=1, allow_empty=False)
        if np.any(mdp.terminal[starts]):
            raise ValueError("starts must not contain terminal states")
    if eval_starts is not None:
        eval_starts = as_index_array(eval_starts, "eval_starts", n=n_s, ndim=1, allow_empty=False)
    initial_q = q.copy()

    # Python scalars and lists in the step loop: it is sequential, so keep each step cheap.
    gamma = mdp.gamma
    terminal = mdp.terminal.tolist()
    deterministic = mdp.is_deterministic
    table = mdp.next_states[:, :, 0].tolist()
    state_reward = None if mdp.state_reward is None else mdp.state_reward.tolist()
    reward = mdp.reward.tolist()

    def new_start():
        s0 = mdp.sample_start(rng) if starts is None else int(starts[rng.integers(starts.size)])
        if terminal[s0]:
            raise ValueError("the start distribution puts mass on a terminal state; pass starts")
        return s0

    cache = {}

    def evaluate():
        # Exact evaluation, computed once per distinct greedy policy.
        pi = greedy_policy(q)
        key = pi.tobytes()
        if key not in cache:
            ev = evaluate_policy(mdp, pi, starts=eval_starts, max_steps=eval_max_steps)
            cache[key] = (ev.mean_return, ev.success_rate)
        return cache[key]

    steps, rets, succ, lengths = [0], [], [], []
    r0, s0 = evaluate()
    rets.append(r0)
    succ.append(s0)
    s, t_ep = (new_start() if n_steps > 0 else None), 0
    for t in range(1, n_steps + 1):
        row = q[s]
        if epsilon > 0 and rng.random() < epsilon:
            a = int(rng.integers(n_a))
        else:
            best = np.flatnonzero(row == row.max())
            a = int(best[0]) if best.size == 1 else int(best[rng.integers(best.size)])
        s2 = table[s][a] if deterministic else mdp.sample_next(s, a, rng)
        r = state_reward[s2] if state_reward is not None else reward[s][a]
        target = r if terminal[s2] else r + gamma * q[s2].max()
        row[a] += alpha * (target - row[a])
        t_ep += 1
        if terminal[s2] or t_ep >= max_episode_steps:
            lengths.append(t_ep)
            if t < n_steps:
                s, t_ep = new_start(), 0
        else:
            s = s2
        if t % eval_every == 0 or t == n_steps:
            steps.append(t)
            r_t, s_t = evaluate()
            rets.append(r_t)
            succ.append(s_t)
    if n_steps > 0 and (not lengths or sum(lengths) < n_steps):
        lengths.append(t_ep)                     # the unfinished last episode
    return QLearningResult(q=q, initial_q=initial_q, policy=greedy_policy(q),
                           steps=np.array(steps, dtype=np.int64), returns=np.array(rets),
                           success=np.array(succ), episode_lengths=np.array(lengths, dtype=np.int64))


def steps_to_reach(steps, curve, threshold):
    """First number of steps at which ``curve >= threshold`` (``inf`` if it never does).

    ``curve`` may be 2-D (runs x evaluations); the answer is then one number per run.

    Examples
    --------
    >>> steps_to_reach([0, 10, 20, 30], [0.0, 0.5, 1.0, 0.9], 0.9)
    20.0
    >>> steps_to_reach([0, 10], [[0.0, 0.1], [1.0, 1.0]], 0.5).tolist()
    [inf, 0.0]
    """
    steps = as_float_array(steps, "steps", ndim=1)
    curve = as_float_array(curve, "curve")
    if curve.shape[-1] != steps.size or curve.ndim not in (1, 2):
        raise ValueError(f"curve must have shape (n,) or (runs, n) with n = {steps.size}, "
                         f"got {curve.shape}")
    threshold = check_real(threshold, "threshold")
    hit = curve >= threshold
    first = np.where(hit.any(axis=-1), steps[np.argmax(hit, axis=-1)], np.inf)
    return first if curve.ndim == 2 else float(first)
