"""Planning on a known MDP: value iteration, greedy policies, exact policy evaluation.

These are the "RL with a model" solvers that the imitation and inverse-RL methods call: the
expert of every experiment is a value-iteration policy, and IRL methods solve the forward
problem for each candidate reward. All backups are vectorised over states and actions through
:meth:`companion.core.mdp.TabularMDP.expect`; policy evaluation is one sparse linear solve.

Terminal states. An episode ends on entering a terminal state, so a planner needs the value of
standing in one. ``terminal_value=0`` is the textbook convention. The source chapter's R code
instead sets a terminal state's value to its own reward (so a move into the goal is worth
``10 + 0.95 * 10``); pass ``terminal_value="reward"`` to reproduce it. Both give the same
greedy policy on the book's gridworld, but only the second reproduces the source's numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray
from scipy.sparse import identity
from scipy.sparse.linalg import spsolve

from .checks import as_float_array, as_index_array, check_int, check_real, warn_not_converged
from .mdp import SuccessorValues, TabularMDP, as_policy_matrix, check_mdp

__all__ = [
    "ValueIterationResult",
    "value_iteration",
    "PolicyIterationResult",
    "policy_iteration",
    "plan",
    "q_values",
    "greedy_policy",
    "TIE_TOL",
    "policy_evaluation",
    "terminal_values",
]



def terminal_values(mdp: TabularMDP,
                    terminal_value: float | str | npt.ArrayLike = 0.0) -> NDArray[np.float64]:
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


def q_values(mdp: TabularMDP, values: npt.ArrayLike,
             terminal_value: float | str | npt.ArrayLike = 0.0) -> NDArray[np.float64]:
    """One Bellman backup: ``Q(s, a) = r(s, a) + gamma * E[V(s') | s, a]``.

    ``values`` holds V for every state; the entries of terminal states are replaced by their
    fixed terminal values before the backup.
    """
    check_mdp(mdp)
    v = as_float_array(values, "values", shape=(mdp.n_states,))
    return _q(mdp, np.where(mdp.terminal, terminal_values(mdp, terminal_value), v))


def _q(mdp: TabularMDP, v: NDArray[np.float64]) -> NDArray[np.float64]:
    """The backup of :func:`q_values` on checked values (terminal entries already fixed)."""
    return mdp.reward + mdp.gamma * mdp.expect(v)


#: Actions whose values are within this much (relative to the table's largest magnitude, or
#: absolute below 1) of a state's best value count as tied (:func:`greedy_policy`).
TIE_TOL = 1e-9


def greedy_policy(q: npt.ArrayLike, *, tie_tol: float = TIE_TOL) -> NDArray[np.int64]:
    """The greedy policy of a Q table (S, A): in each state, the lowest-index action whose
    value is within ``tie_tol`` of the best.

    Actions tied in exact arithmetic (two routes of equal length on a symmetric grid) come
    out of a computation a rounding error apart, and which one is larger is then decided by
    the CPU's summation order, not by the MDP. So values within
    ``tie_tol * max(1, max |q|)`` of a state's maximum count as tied, and ties go to the
    first action, like R's ``which.max``: that is what makes the book's expert prefer "down"
    over "right" on every machine. ``tie_tol=0`` is a plain ``argmax``.

    Examples
    --------
    >>> greedy_policy([[1.0, 1.0 + 1e-14, 0.0], [0.0, 2.0, 3.0]]).tolist()
    [0, 2]
    """
    q = as_float_array(q, "q", ndim=2)
    tie_tol = check_real(tie_tol, "tie_tol", low=0.0)
    best = q.max(axis=1, keepdims=True)
    slack = tie_tol * max(1.0, float(np.max(np.abs(best)))) if q.size else 0.0
    return np.argmax(q >= best - slack, axis=1)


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
        Greedy policy (:func:`greedy_policy`: values within :data:`TIE_TOL` of the best count as
        tied, and ties go to the first action), defined for every state, terminal ones included.
    n_iter : int
        Sweeps performed.
    converged : bool
        Whether the largest change of a sweep fell below ``tol``.
    """

    values: NDArray[np.float64]
    q: NDArray[np.float64]
    policy: NDArray[np.int64]
    n_iter: int
    converged: bool


class _Sweeper:
    """The Bellman optimality sweep ``V <- max_a Q_V(s, a)`` on action-major tables.

    The arithmetic is that of :func:`q_values` followed by ``q.max(axis=1)``, operation for
    operation (so the values are bitwise the same), but laid out as (K, A, S) arrays
    (:meth:`TabularMDP._tables`): one ``np.take`` gathers every successor value, and the sum
    over successors and the maximum over actions run over the leading axis, as element-wise
    passes over S, instead of as a short-axis reduction per state. Buffers are allocated once.
    """

    def __init__(self, mdp: TabularMDP, fixed: NDArray[np.float64]) -> None:
        self.expect = SuccessorValues(mdp)
        self.gamma = mdp.gamma
        self.reward = np.ascontiguousarray(mdp.reward.T)           # (A, S)
        self.term = np.flatnonzero(mdp.terminal)
        self.fixed = fixed[self.term]
        self.diff = np.empty(mdp.n_states)

    def __call__(self, v: NDArray[np.float64], out: NDArray[np.float64]) -> float:
        """Write the swept values into ``out``; return the sup-norm change ``max |out - v|``."""
        q = self.expect(v)                                         # k = 0, 1, ... in order
        q *= self.gamma
        q += self.reward
        np.maximum.reduce(q, axis=0, out=out)
        out[self.term] = self.fixed
        np.subtract(out, v, out=self.diff)
        np.abs(self.diff, out=self.diff)
        return float(self.diff.max())


def value_iteration(mdp: TabularMDP, *, tol: float = 1e-8, max_iter: int = 10_000,
                    terminal_value: float | str | npt.ArrayLike = 0.0,
                    initial_values: npt.ArrayLike | None = None) -> ValueIterationResult:
    """Solve the Bellman optimality equation by synchronous value iteration.

    Each sweep computes ``V_{k+1}(s) = max_a Q_{V_k}(s, a)`` for all states at once, with
    terminal states held at their terminal value, starting from ``V_0 = 0`` (or
    ``initial_values``).

    Stopping rule and guarantee. The sweeps stop at the first ``k`` with
    ``max_s |V_{k+1}(s) - V_k(s)| < tol`` (the source chapter's rule, with tolerance 1e-8).
    The sweep is a ``gamma``-contraction in the sup norm (terminal states are fixed), so then

    ``max_s |V_{k+1}(s) - V*(s)| <= gamma / (1 - gamma) * tol``,

    and the greedy policy of ``V_{k+1}`` (the returned ``policy``) is within
    ``2 * gamma / (1 - gamma) * tol`` of optimal in every state (Puterman 1994, Theorem 6.3.1;
    Bertsekas 2012, Vol. II, Section 1.3). For ``gamma = 0.95`` and ``tol = 1e-8`` the value
    error is below 1.9e-7. The bound grows as ``gamma`` nears one, and so does the number of
    sweeps (about ``log(tol) / log(gamma)``); :func:`policy_iteration` is exact instead.

    Parameters
    ----------
    mdp : TabularMDP
    tol : float, default 1e-8
        Stopping tolerance on the sup-norm change of a sweep.
    max_iter : int, default 10000
        Cap on the number of sweeps; ``converged`` reports whether the tolerance was met, and
        a ``sklearn.exceptions.ConvergenceWarning`` is issued when it was not.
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
    Processes*, Section 6.3. Bertsekas, D. P. (2012). *Dynamic Programming and Optimal
    Control*, Vol. II, 4th ed. Sutton & Barto (2018), Section 4.4.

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
    sweep = _Sweeper(mdp, fixed)
    v_new = np.empty_like(v)
    converged = False
    n_iter = 0
    for n_iter in range(1, max_iter + 1):  # noqa: B007  (n_iter is returned after the loop)
        delta = sweep(v, v_new)
        v, v_new = v_new, v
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


def plan(mdp: TabularMDP, reward: npt.ArrayLike, *, terminal_value: float | str | npt.ArrayLike = 0.0,
         gamma: float | None = None, tol: float = 1e-8, max_iter: int = 10_000,
         initial_values: npt.ArrayLike | None = None) -> ValueIterationResult:
    """Plan greedily on a (learned) reward: value iteration on ``mdp``'s dynamics with ``reward``.

    The last step of every reward-learning method: the reward is put on the MDP's dynamics
    (:meth:`~companion.core.mdp.TabularMDP.replace`) and solved by :func:`value_iteration`.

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


def policy_evaluation(mdp: TabularMDP, policy: npt.ArrayLike, *,
                      terminal_value: float | str | npt.ArrayLike = 0.0) -> NDArray[np.float64]:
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


@dataclass(frozen=True)
class PolicyIterationResult:
    """Output of :func:`policy_iteration`; the fields mean what they mean for value iteration.

    Attributes
    ----------
    values : ndarray (S,)
        Exact values of the final policy (terminal states hold their terminal value).
    q : ndarray (S, A)
        One backup of ``values``.
    policy : ndarray of int (S,)
        Greedy policy of ``q``: the first action within rounding (:data:`TIE_TOL` relative) of the
        maximum, so that actions tied in exact arithmetic go to the lowest index, as in
        :func:`value_iteration`.
    n_iter : int
        Policy evaluations performed.
    converged : bool
        Whether an improvement step left the policy unchanged before ``max_iter``.
    """

    values: NDArray[np.float64]
    q: NDArray[np.float64]
    policy: NDArray[np.int64]
    n_iter: int
    converged: bool


def policy_iteration(mdp: TabularMDP, *, terminal_value: float | str | npt.ArrayLike = 0.0,
                     max_iter: int = 1_000,
                     initial_policy: npt.ArrayLike | None = None) -> PolicyIterationResult:
    """Solve the Bellman optimality equation by policy iteration (Howard 1960).

    Alternates an exact evaluation of the current policy (:func:`policy_evaluation`, one sparse
    solve) with a greedy improvement, ``pi_{k+1}(s) = argmax_a Q_{V_{pi_k}}(s, a)``. An action
    is changed only when another is better by more than rounding (:data:`TIE_TOL` relative to the
    largest value), so ties cannot make it cycle; it stops when no action changes. Each
    improvement is monotone, and there are finitely many policies, so it ends at an optimal
    policy after finitely many (in practice a handful of) evaluations, with values exact to
    the solver's rounding rather than within a tolerance (Puterman 1994, Theorem 6.4.2).

    Parameters
    ----------
    mdp : TabularMDP
    terminal_value : float, array (S,) or "reward", default 0.0
        As in :func:`value_iteration`.
    max_iter : int, default 1000
        Cap on the evaluations; a ``sklearn.exceptions.ConvergenceWarning`` is issued if
        it is reached.
    initial_policy : array of int (S,), optional
        The first policy evaluated; by default the greedy policy of the immediate reward.

    Returns
    -------
    PolicyIterationResult

    References
    ----------
    Howard, R. A. (1960). *Dynamic Programming and Markov Processes*. Puterman, M. L. (1994).
    *Markov Decision Processes*, Section 6.4.

    Examples
    --------
    >>> from companion.worlds import GridWorld
    >>> world = GridWorld()
    >>> pi, vi = policy_iteration(world), value_iteration(world)
    >>> pi.converged, bool(np.array_equal(pi.policy, vi.policy))
    (True, True)
    """
    check_mdp(mdp)
    max_iter = check_int(max_iter, "max_iter", low=1)
    fixed = terminal_values(mdp, terminal_value)
    if initial_policy is None:
        policy = greedy_policy(_q(mdp, fixed))
    else:
        policy = as_index_array(initial_policy, "initial_policy", n=mdp.n_actions, ndim=1)
        if policy.shape != (mdp.n_states,):
            raise ValueError(f"initial_policy must have one action per state, shape "
                             f"({mdp.n_states},), got {policy.shape}")
    rows = np.arange(mdp.n_states)
    converged = False
    for n_iter in range(1, max_iter + 1):  # noqa: B007  (n_iter is returned after the loop)
        v = policy_evaluation(mdp, policy, terminal_value=terminal_value)
        q = _q(mdp, v)
        best = greedy_policy(q)
        slack = TIE_TOL * max(1.0, float(np.max(np.abs(v))))
        better = q[rows, best] > q[rows, policy] + slack
        if not np.any(better):
            converged = True
            break
        policy = np.where(better, best, policy)
    if not converged:
        warn_not_converged("policy_iteration", max_iter, "the policy still changed")
    # Exact ties come out of the solve a rounding error apart: give them to the first action.
    return PolicyIterationResult(values=v, q=q, policy=greedy_policy(q),
                                 n_iter=n_iter, converged=converged)
