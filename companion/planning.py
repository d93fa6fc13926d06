"""Planning on a known MDP: value iteration, greedy policies, exact policy evaluation.

These are the "RL with a model" solvers that the imitation and inverse-RL methods call: the
expert of every experiment is a value-iteration policy, and IRL methods solve the forward
problem for each candidate reward. All backups are vectorised over states and actions through
:meth:`companion.mdp.TabularMDP.expect`; policy evaluation is one sparse linear solve.

Terminal states. An episode ends on entering a terminal state, so a planner needs the value of
standing in one. ``terminal_value=0`` is the textbook convention. The source chapter's R code
instead sets a terminal state's value to its own reward (so a move into the goal is worth
``10 + 0.95 * 10``); pass ``terminal_value="reward"`` to reproduce it. Both give the same
greedy policy on the book's gridworld, but only the second reproduces the source's numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import identity
from scipy.sparse.linalg import spsolve

from ._checks import as_float_array, check_int, check_real, warn_not_converged
from .mdp import as_policy_matrix, check_mdp

__all__ = [
    "ValueIterationResult",
    "value_iteration",
    "plan",
    "q_values",
    "greedy_policy",
    "policy_evaluation",
    "terminal_values",
]



def terminal_values(mdp, terminal_value=0.0):
    """The fixed values of terminal states as a vector (S,), zero elsewhere.

    ``terminal_value`` is a number, an array of shape (S,), or ``"reward"`` (each terminal
    state's entering reward, the source chapter's convention).
    """
    check_mdp(mdp)
    if isinstance(terminal_value, str):
        if terminal_value != "reward":
            raise ValueError(f"terminal_value must be a number, an array or 'reward', got {terminal_value!r}")
        if mdp.state_reward is None:
            raise ValueError("terminal_value='reward' needs an MDP built from state rewards of shape (S,)")
        vals = mdp.state_reward
    elif np.ndim(terminal_value) == 0:
        vals = np.full(mdp.n_states, check_real(terminal_value, "terminal_value"))
    else:
        vals = as_float_array(terminal_value, "terminal_value", shape=(mdp.n_states,))
    return np.where(mdp.terminal, vals, 0.0)


def q_values(mdp, values, terminal_value=0.0):
    """One Bellman backup: ``Q(s, a) = r(s, a) + gamma * E[V(s') | s, a]``.

    ``values`` holds V for every state; the entries of terminal states are replaced by their
    fixed terminal values before the backup.
    """
    check_mdp(mdp)
    v = as_float_array(values, "values", shape=(mdp.n_states,))
    return _q(mdp, np.where(mdp.terminal, terminal_values(mdp, terminal_value), v))


def _q(mdp, v):
    """The backup of :func:`q_values` on checked values (terminal entries already fixed)."""
    return mdp.reward + mdp.gamma * mdp.expect(v)


def greedy_policy(q):
    """The greedy policy of a Q table (S, A); ties go to the lowest action index.

    Ties matter on symmetric grids: like R's ``which.max`` (and numpy's ``argmax``) the first
    maximum wins, which is what makes the book's expert prefer "down" over "right".
    """
    q = as_float_array(q, "q", ndim=2)
    return np.argmax(q, axis=1)


@dataclass(frozen=True)
class ValueIterationResult:
    """Output of :func:`value_iteration`.

    Attributes
    ----------
    values : ndarray (S,)
        State values (terminal states hold their fixed terminal value).
    q : ndarray (S, A)
        Action values from one backup of ``values``.
    policy : ndarray of int (S,)
        Greedy policy (first maximum), defined for every state, terminal ones included.
    n_iter : int
        Sweeps performed.
    converged : bool
        Whether the largest change of a sweep fell below ``tol``.
    """

    values: np.ndarray
    q: np.ndarray
    policy: np.ndarray
    n_iter: int
    converged: bool


def value_iteration(mdp, *, tol=1e-8, max_iter=10_000, terminal_value=0.0, initial_values=None):
    """Solve the Bellman optimality equation by synchronous value iteration.

    Each sweep computes ``V_new(s) = max_a Q_V(s, a)`` for all states at once, with terminal
    states held at their terminal value, and stops when ``max |V_new - V| < tol`` (the
    source chapter's rule: values start at zero, tolerance 1e-8).

    Parameters
    ----------
    mdp : TabularMDP
    tol : float, default 1e-8
        Stopping tolerance on the sup-norm change of a sweep.
    max_iter : int, default 10000
        Cap on the number of sweeps; ``converged`` reports whether the tolerance was met.
    terminal_value : float, array (S,) or "reward", default 0.0
        Value of standing in a terminal state; see the module notes.
    initial_values : array (S,), optional
        Starting values (zeros by default).

    Returns
    -------
    ValueIterationResult

    References
    ----------
    Bellman, R. (1957). *Dynamic Programming*. Puterman, M. L. (1994). *Markov Decision
    Processes*, Section 6.3. Sutton & Barto (2018), Section 4.4.

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> res = value_iteration(GridWorld(), terminal_value="reward")
    >>> res.converged, int(res.policy[0])      # the expert goes down from the start
    (True, 1)
    """
    check_mdp(mdp)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    max_iter = check_int(max_iter, "max_iter", low=1)
    fixed = terminal_values(mdp, terminal_value)
    v = np.zeros(mdp.n_states) if initial_values is None else as_float_array(
        initial_values, "initial_values", shape=(mdp.n_states,)).copy()
    converged = False
    n_iter = 0
    for n_iter in range(1, max_iter + 1):
        q = _q(mdp, v)
        v_new = np.where(mdp.terminal, fixed, q.max(axis=1))
        delta = np.max(np.abs(v_new - v))
        v = v_new
        if delta < tol:
            converged = True
            break
    if not converged:
        warn_not_converged("value_iteration", max_iter,
                           f"the last sweep changed the values by {delta:.3g} >= tol={tol:g} "
                           f"(gamma={mdp.gamma:g}); raise max_iter or tol")
    q = _q(mdp, v)
    return ValueIterationResult(values=v, q=q, policy=greedy_policy(q), n_iter=n_iter,
                                converged=converged)


def plan(mdp, reward, *, terminal_value=0.0, gamma=None, tol=1e-8, max_iter=10_000,
         initial_values=None):
    """Plan greedily on a (learned) reward: value iteration on ``mdp``'s dynamics with ``reward``.

    The last step of every reward-learning method: the reward is put on the MDP's dynamics
    (:meth:`~companion.mdp.TabularMDP.replace`) and solved by :func:`value_iteration`.

    Parameters
    ----------
    mdp : TabularMDP
        Dynamics, terminal states and (unless ``gamma`` is given) discount; its own reward is
        not used.
    reward : array (S,) or (S, A)
        An entering-state reward (S,), the convention of the MDP constructor, or a
        state-action reward (S, A).
    terminal_value : float, array (S,) or "reward", default 0.0
        Value of standing in a terminal state (as in :func:`value_iteration`). 0 makes the
        greedy policy maximise the discounted reward of the states occupied before the end,
        the convention of the occupancy-based methods.
    gamma : float in [0, 1), optional
        Discount to plan with; defaults to ``mdp.gamma``.
    tol, max_iter, initial_values
        As in :func:`value_iteration`.

    Returns
    -------
    ValueIterationResult
        ``.policy`` is the greedy policy, ``.values`` and ``.q`` its values.

    Examples
    --------
    >>> from companion.worlds import GridWorld
    >>> world = GridWorld()
    >>> learned = -world.state_reward              # a reward that prefers the trap
    >>> int(plan(world, learned).policy[7])         # above the trap, go down into it
    1
    """
    check_mdp(mdp)
    model = mdp.replace(rewards=reward, gamma=gamma)
    return value_iteration(model, tol=tol, max_iter=max_iter, terminal_value=terminal_value,
                           initial_values=initial_values)


def policy_evaluation(mdp, policy, *, terminal_value=0.0):
    """Exact infinite-horizon value of a policy by one sparse linear solve.

    Solves ``V = r_pi + gamma * P_pi V`` on the non-terminal states with terminal states fixed
    at their terminal value. ``policy`` is an action per state (S,) or a stochastic (S, A)
    matrix. The system is sparse (S x S with at most A*K entries a row), so grids of tens of
    thousands of cells solve in well under a second.

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> world = GridWorld()
    >>> res = value_iteration(world, terminal_value="reward")
    >>> v = policy_evaluation(world, res.policy, terminal_value="reward")
    >>> bool(np.allclose(v, res.values, atol=1e-6))
    True
    """
    check_mdp(mdp)
    pi = as_policy_matrix(policy, mdp.n_states, mdp.n_actions)
    fixed = terminal_values(mdp, terminal_value)
    r_pi = np.where(mdp.terminal, fixed, np.sum(pi * mdp.reward, axis=1))
    a = identity(mdp.n_states, format="csr") - mdp.gamma * mdp.policy_matrix(pi)
    return np.asarray(spsolve(a.tocsc(), r_pi), dtype=float)
