"""Measuring policies by what they achieve, not by how closely they copy.

The book's refrain is that action accuracy on the expert's own states is a proxy; the task is
measured by rolling the policy out. :func:`evaluate_policy` does that *exactly*: instead of
sampling episodes it propagates success probabilities and expected discounted returns backwards
over the step cap, for every start state at once (``max_steps`` sparse matrix-vector products).
On a deterministic world with a deterministic policy this is the same as running one episode
from each start, which is what the source chapter does; with slip or a stochastic policy it is
the expectation that Monte-Carlo episodes would only estimate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from .checks import as_float_array, as_index_array, check_distribution, check_int, check_real
from .mdp import TabularMDP, as_policy_matrix, check_mdp
from .occupancy import check_horizon, state_visitation

__all__ = ["PolicyEvaluation", "evaluate_policy", "action_accuracy", "episode_outcomes",
           "once_per_policy"]

T = TypeVar("T")


@dataclass(frozen=True)
class PolicyEvaluation:
    """Task performance of a policy from a set of start states.

    Attributes
    ----------
    starts : ndarray of int
        The start states.
    success : ndarray of float
        Probability of reaching a goal within the step cap, per start.
    returns : ndarray of float
        Expected discounted return ``sum_t gamma^t r_{t+1}`` within the cap, per start.
    """

    starts: NDArray[np.int64]
    success: NDArray[np.float64]
    returns: NDArray[np.float64]

    @property
    def success_rate(self) -> float:
        """Mean success probability over the start states."""
        return float(np.mean(self.success))

    @property
    def mean_return(self) -> float:
        """Mean discounted return over the start states."""
        return float(np.mean(self.returns))


def evaluate_policy(mdp: TabularMDP, policy: npt.ArrayLike, *, starts: npt.ArrayLike | None = None,
                    max_steps: int = 50, gamma: float | None = None) -> PolicyEvaluation:
    """Success rate and discounted return of ``policy`` from each start state, exactly.

    Parameters
    ----------
    mdp : TabularMDP
        Success means entering one of ``mdp.goals``.
    policy : array (S,) or (S, A)
        An action per state or a stochastic policy.
    starts : array of int, optional
        Start states; by default every non-terminal state (the source chapter's protocol,
        which exposes the states the demonstrations never covered).
    max_steps : int, default 50
        Episode length cap, at most :data:`companion.core.occupancy.MAX_HORIZON` (``10**6``).
    gamma : float in [0, 1], optional
        Discount of the return; defaults to ``mdp.gamma``. ``gamma=1`` gives the undiscounted
        finite-horizon total, as in the horizon-``T`` cost analyses of behavioural cloning.

    Returns
    -------
    PolicyEvaluation

    Raises
    ------
    ValueError
        When ``max_steps`` exceeds :data:`~companion.core.occupancy.MAX_HORIZON` (one backward
        sweep per step: the sweeps stop early, with the same result, once the values no
        longer change, but a policy that never ends an episode would sweep to the end), or
        ``starts`` is omitted and ``mdp`` has no non-terminal state to start from.

    Notes
    -----
    With ``h`` steps left, ``R_h = r_pi + gamma P_pi R_{h-1}`` and
    ``G_h = goal + (1 - goal) P_pi G_{h-1}``, where ``P_pi`` has zero rows for terminal states
    (nothing happens after the end) and ``R_0 = G_0 - goal = 0``.

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> from companion.core.planning import value_iteration
    >>> world = GridWorld()
    >>> ev = evaluate_policy(world, value_iteration(world).policy)
    >>> ev.success_rate, round(ev.mean_return, 3)
    (1.0, 8.246)
    """
    check_mdp(mdp)
    max_steps = check_horizon(max_steps, "max_steps", instead=_LONG_RUN)
    g = mdp.gamma if gamma is None else check_real(gamma, "gamma", low=0.0, high=1.0)
    pi = as_policy_matrix(policy, mdp.n_states, mdp.n_actions)
    if starts is None:
        starts = mdp.nonterminal_states
        if starts.size == 0:
            raise ValueError(f"mdp must have a non-terminal state to start from when starts is "
                             f"omitted, got an MDP whose {mdp.n_states} states are all terminal"
                             f"{' or walls' if hasattr(mdp, 'walls') else ''}; pass starts= to "
                             "choose the start states")
    starts = as_index_array(starts, "starts", n=mdp.n_states, ndim=1, allow_empty=False)

    # From the policy as given: an action per state makes exact 0/1 weights (pi, a checked
    # copy, would be taken as a stochastic policy and moved in its last bits by the
    # robustness check, so that a sure success would come out as 1 - 1e-13).
    p_pi = mdp.policy_matrix(policy)                  # terminal rows are zero
    live = ~mdp.terminal
    r_pi = np.where(live, np.sum(pi * mdp.reward, axis=1), 0.0)
    goal = mdp.goals.astype(float)
    ret, succ = _backward_sweeps(p_pi, r_pi, goal, g, max_steps)
    return PolicyEvaluation(starts=starts, success=succ[starts], returns=ret[starts])


#: What to use instead of a longer step cap (the cap's error message says it).
_LONG_RUN = ("companion.core.planning.policy_evaluation, the infinite-horizon values (gamma < 1)")


def _csr_columns(mat: Any) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """The rows of a CSR matrix as (K, S) tables of columns and weights, K its widest row.

    Entry ``k`` of row ``i`` is the row's ``k``-th stored entry, in storage order; shorter
    rows are padded with weight zero (column 0), which adds a signed zero after the row's
    own terms and so changes no sum of finite values.
    """
    n_rows = mat.shape[0]
    counts = np.diff(mat.indptr)
    width = int(counts.max()) if n_rows else 0
    rows = np.repeat(np.arange(n_rows), counts)
    slot = np.arange(mat.nnz) - np.repeat(mat.indptr[:-1], counts)
    cols = np.zeros((width, n_rows), dtype=np.intp)
    weights = np.zeros((width, n_rows))
    cols[slot, rows] = mat.indices
    weights[slot, rows] = mat.data
    return cols, weights


def _backward_sweeps(p_pi: Any, r_pi: NDArray[np.float64], goal: NDArray[np.float64], g: float,
                     max_steps: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``R_h = r_pi + g P_pi R_{h-1}`` and ``G_h = goal + (1 - goal) P_pi G_{h-1}``, h = 1..max_steps.

    Both recursions advance together, and ``P_pi x`` is formed as the CSR product does it:
    for each row, ``0.0`` plus the products ``p_j x(s'_j)`` added one by one in storage
    order (numpy adds fewer than eight terms sequentially), so the results are those of
    ``p_pi @ x`` bit for bit at a fraction of its per-call cost on small matrices. Rows with
    eight or more entries use the sparse product itself.

    A sweep is a function of the previous values alone, so once one leaves them unchanged,
    bit for bit, every later sweep does too: this is checked every 16 sweeps, and the loop
    stops there with the result of the full loop (a policy that ends every episode within
    ``L`` steps reaches that point after ``L`` sweeps).
    """
    n = p_pi.shape[0]
    ret, succ = np.zeros(n), goal.copy()
    if max_steps == 0:
        return ret, succ
    cols, weights = _csr_columns(p_pi)
    if cols.shape[0] >= 8:
        for h in range(max_steps):
            before = (ret, succ)
            ret = r_pi + g * (p_pi @ ret)
            succ = goal + (1.0 - goal) * (p_pi @ succ)
            if h & 15 == 15 and _same_bits(ret, before[0]) and _same_bits(succ, before[1]):
                break
        return ret, succ
    x = np.stack([ret, succ])                         # (2, S): returns, successes
    flat = x.reshape(-1)                              # a view: one flat gather per step
    cols = np.stack([cols, cols + n])
    weights = np.stack([weights, weights])
    scale = np.stack([np.full(n, g), 1.0 - goal])     # g * y == y * g, element by element
    shift = np.stack([r_pi, goal])
    prod = np.empty(cols.shape)
    y = np.empty((2, n))
    before = np.empty_like(x)
    for h in range(max_steps):
        check = h & 15 == 15
        if check:
            before[...] = x
        flat.take(cols, out=prod)
        prod *= weights
        np.add.reduce(prod, axis=1, out=y, initial=0.0)
        np.multiply(y, scale, out=x)
        x += shift
        if check and _same_bits(x, before):
            break                                     # a fixed point: the rest repeat it
    return x[0].copy(), x[1].copy()


def _same_bits(a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
    """True when two float arrays hold the same bits (so -0.0 differs from 0.0)."""
    return np.array_equal(a.view(np.uint64), b.view(np.uint64))


def action_accuracy(policy: npt.ArrayLike, states: npt.ArrayLike, actions: npt.ArrayLike, *,
                    n_actions: int | None = None) -> float:
    """Mean probability that ``policy`` takes the labelled action, over ``(state, action)`` pairs.

    For a deterministic policy (S,) this is the fraction of pairs on which it agrees with the
    label; for a stochastic policy (S, A) it is ``mean_i pi(a_i | s_i)``, so one minus it is
    the policy's error rate on those states. This is the *proxy* metric: how well a clone copies
    the labels it was trained on.

    Parameters
    ----------
    policy : array (S,) of int or array (S, A)
    states, actions : arrays of int (N,)
    n_actions : int, optional
        The number of actions, to check ``actions`` against (taken from a stochastic policy's
        columns when omitted); negative actions are refused in any case.

    Examples
    --------
    >>> action_accuracy([1, 0, 3], states=[0, 1, 2, 2], actions=[1, 0, 3, 2])
    0.75
    >>> action_accuracy([[0.9, 0.1], [0.5, 0.5]], states=[0, 1], actions=[0, 0])
    0.7
    """
    if np.ndim(policy) == 2:
        pi = check_distribution(as_float_array(policy, "policy", ndim=2), "policy (rows)")
        n_actions = pi.shape[1] if n_actions is None else check_int(n_actions, "n_actions", low=1)
        if pi.shape[1] != n_actions:
            raise ValueError(f"policy must have one column per action ({n_actions}), got {pi.shape[1]}")
    else:
        pi = as_index_array(policy, "policy", ndim=1)
        if n_actions is not None:
            n_actions = check_int(n_actions, "n_actions", low=1)
            as_index_array(pi, "policy", n=n_actions)
    n_states = pi.shape[0]
    states = as_index_array(states, "states", n=n_states, ndim=1, allow_empty=False)
    actions = as_index_array(actions, "actions", ndim=1)
    if actions.shape != states.shape:
        raise ValueError(f"actions must have the same length as states ({states.size}), got {actions.size}")
    if actions.min() < 0 or (n_actions is not None and actions.max() >= n_actions):
        bound = "" if n_actions is None else f" below {n_actions}"
        raise ValueError(f"actions must hold action indices >= 0{bound}, got values in "
                         f"[{actions.min()}, {actions.max()}]")
    if pi.ndim == 2:
        return float(np.mean(pi[states, actions]))
    return float(np.mean(pi[states] == actions))


def episode_outcomes(mdp: TabularMDP, policy: npt.ArrayLike, *, max_steps: int = 50) -> dict[str, float]:
    """How an episode from the start distribution ends, exactly: a dict with ``"goal"`` (the
    probability of entering a goal), ``"other_terminal"`` (of entering a terminal state that
    is not a goal, e.g. a trap) and ``"length"`` (the expected number of actions, at most
    ``max_steps``).

    Examples
    --------
    >>> from companion.worlds.gridworld import GridWorld
    >>> world = GridWorld()
    >>> out = episode_outcomes(world, [1] * 25)          # always down: to the bottom, then stuck
    >>> out["goal"], out["length"]
    (0.0, 50.0)
    """
    check_mdp(mdp)
    max_steps = check_horizon(max_steps, "max_steps", low=1, instead=None)
    # With gamma = 1, Pr(s_t = s) for a terminal s is the probability of entering it at t.
    _, steps = state_visitation(mdp, policy, horizon=max_steps, gamma=1.0, per_step=True)
    entered = steps.sum(axis=0) * mdp.terminal
    return {"goal": float(entered @ mdp.goals),
            "other_terminal": float(entered @ (mdp.terminal & ~mdp.goals)),
            "length": float(steps[:max_steps, ~mdp.terminal].sum())}


def once_per_policy(evaluate: Callable[[npt.ArrayLike], T]) -> Callable[[npt.ArrayLike], T]:
    """``evaluate(policy)``, computed once per distinct policy table and reused for its repeats.

    A study that fits many clones often gets the same table back (two data sets, two seeds);
    an exact, deterministic evaluation of a repeat would only compute the same numbers again.
    Tables are told apart by their dtype, shape and bytes.

    Examples
    --------
    >>> calls = []
    >>> size = once_per_policy(lambda pi: calls.append(1) or len(pi))
    >>> size([0, 1]), size([0, 1]), size([1, 1]), len(calls)
    (2, 2, 2, 2)
    """
    done: dict[tuple[str, tuple[int, ...], bytes], T] = {}

    def cached(policy: npt.ArrayLike) -> T:
        pi = np.asarray(policy)
        key = (pi.dtype.str, pi.shape, pi.tobytes())
        if key not in done:
            done[key] = evaluate(policy)
        return done[key]
    return cached
