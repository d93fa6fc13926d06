"""Linear rewards, reward transformations, and a test of whether a policy is optimal.

Inverse RL looks for a reward that explains a behaviour. This module holds the pieces every
IRL method shares:

- linear rewards ``R(s) = w . phi(s)`` built from a feature map (an ``(S, k)`` matrix, see
  :mod:`companion.worlds.features`), user-defined feature maps from a function, and the least-squares
  question "can this reward be written as ``w . phi``?";
- the transformations that leave optimal behaviour unchanged, and the conditions under which
  they do: positive scaling, adding a constant, and potential-based shaping
  ``F(s, a, s') = gamma Phi(s') - Phi(s)`` (Ng, Harada & Russell 1999);
- :func:`is_policy_optimal`, which re-plans under a reward and reports by how much the
  policy's own actions fall short of the best action in every state.

Terminal values. An episode ends on entering a terminal state, and the planners of
:mod:`companion.core.planning` give a terminal state a fixed value (what standing in it is worth).
A transformation changes rewards *and* may have to change those values, so every
transformation here returns a :class:`RewardSpec` holding both: the expected reward ``(S, A)``
of each state-action pair and the terminal values ``(S,)``. Shaping needs a reward on
transitions ``(s, a, s')``; its expectation over ``s'`` is taken with
:meth:`~companion.core.mdp.TabularMDP.expect`, which is all a planner needs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..core.checks import as_float_array, as_index_array, check_features, check_int, check_real, check_reward
from ..core.mdp import TabularMDP, as_policy_matrix, check_mdp
from ..core.planning import (
    plan,
    terminal_values,
    value_iteration,  # noqa: F401  (used by the doctests)
)

__all__ = [
    "RewardSpec",
    "OptimalityCheck",
    "linear_reward",
    "features_from_function",
    "fit_linear_reward",
    "reward_spec",
    "scale_reward",
    "add_constant",
    "potential_shaping",
    "is_policy_optimal",
]


@dataclass(frozen=True)
class RewardSpec:
    """A reward as a planner sees it.

    Attributes
    ----------
    reward : ndarray (S, A)
        Expected immediate reward of each state-action pair.
    terminal_value : ndarray (S,)
        Fixed value of each terminal state (entries of other states are ignored, kept 0).
    """

    reward: NDArray[np.float64]
    terminal_value: NDArray[np.float64]


def linear_reward(phi: npt.ArrayLike, w: npt.ArrayLike) -> NDArray[np.float64]:
    """The state reward ``R(s) = w . phi(s)`` for every state, shape (S,).

    Parameters
    ----------
    phi : array (S, k)
        Feature map, row ``s`` is ``phi(s)``.
    w : array (k,)
        Reward weights.

    Examples
    --------
    >>> linear_reward([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]], [2.0, -1.0]).tolist()
    [2.0, -1.0, 1.0]
    """
    phi = as_float_array(phi, "phi", ndim=2)
    w = as_float_array(w, "w", shape=(phi.shape[1],))
    return phi @ w


def features_from_function(n_states: int | TabularMDP, fn: Callable[[Any], npt.ArrayLike], *,
                           vectorized: bool = False) -> NDArray[np.float64]:
    """A user-defined feature map: ``phi[s] = fn(s)`` for every state, shape (S, k).

    Parameters
    ----------
    n_states : int or TabularMDP
        Number of states (or an MDP to take it from).
    fn : callable
        ``fn(s) -> sequence of k numbers`` for one state index; with ``vectorized=True``,
        ``fn(states) -> array (S, k)`` (or ``(S,)`` for one feature) for all states at once.
    vectorized : bool, default False

    Examples
    --------
    Goal, trap and "ordinary cell" indicators of the source's world, from a function:

    >>> from companion.worlds.gridworld import source_gridworld
    >>> world = source_gridworld()
    >>> phi = features_from_function(world, lambda s: [world.goals[s], world.traps[s],
    ...                                                not world.terminal[s]])
    >>> phi.shape, phi[24].tolist(), phi[0].tolist()
    ((25, 3), [1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    """
    if isinstance(n_states, TabularMDP):
        n_states = n_states.n_states
    n_states = check_int(n_states, "n_states", low=1)
    if not callable(fn):
        raise TypeError(f"fn must be callable, got {type(fn).__name__}")
    if vectorized:
        out = np.asarray(fn(np.arange(n_states)), dtype=float)
        if out.ndim == 1:
            out = out[:, None]
    else:
        # A Python callable per state cannot be vectorised; this runs once per feature map.
        out = np.array([np.asarray(fn(s), dtype=float).reshape(-1) for s in range(n_states)])
    return check_features(out, n_states, "fn output")


#: Singular values of a feature matrix below this fraction of its largest count as zero in
#: :func:`fit_linear_reward`: features dependent in exact arithmetic stay dependent.
RANK_TOL = 1e-10


def fit_linear_reward(phi: npt.ArrayLike, reward: npt.ArrayLike, *,
                      rank_tol: float = RANK_TOL) -> tuple[NDArray[np.floating[Any]], float]:
    """Least-squares weights ``w`` with ``phi @ w ~ reward``, and the largest residual.

    A residual of (numerically) zero means the reward lies in the linear class spanned by the
    features; a large one means no ``w`` reproduces it, the misspecified case.

    Features that are linearly dependent in exact arithmetic (row and column indicators both
    sum to one in every state) have a smallest singular value that is zero only up to
    rounding, and a change in the last bits of ``phi`` makes it ``1e-12`` or so. Read as a
    real direction, that noise would let the fit reach a little way outside the class the
    features span, by an amount rounding decides. So singular values below
    ``rank_tol`` times the largest count as zero (``numpy.linalg.lstsq``'s ``rcond``): the
    residual is that of the projection on the span the features have in exact arithmetic,
    whenever the independent directions are well clear of ``rank_tol``.

    Returns
    -------
    w : ndarray (k,)
        Minimum-norm least-squares weights.
    max_residual : float
        ``max_s |phi(s) . w - R(s)|``.

    Examples
    --------
    >>> w, res = fit_linear_reward([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]], [2.0, -1.0, 1.0])
    >>> [round(float(v), 6) for v in w], round(res, 9)
    ([2.0, -1.0], 0.0)

    Two copies of one feature, one moved in its last bits, still span one direction:

    >>> x = np.array([[1.0, 1.0 + 1e-13], [0.0, 0.0], [1.0, 1.0]])
    >>> round(fit_linear_reward(x, [1.0, 0.0, 0.0])[1], 9)
    0.5
    """
    phi = as_float_array(phi, "phi", ndim=2)
    reward = as_float_array(reward, "reward", shape=(phi.shape[0],))
    rank_tol = check_real(rank_tol, "rank_tol", low=0.0, high=1.0)
    w, *_ = np.linalg.lstsq(phi, reward, rcond=rank_tol)
    return w, float(np.max(np.abs(phi @ w - reward)))


def _reward_sa(mdp: TabularMDP, reward: npt.ArrayLike | RewardSpec | None) -> NDArray[np.float64]:
    """An (S, A) reward from None (the MDP's own), a state reward (S,) or an (S, A) array."""
    if reward is None:
        return mdp.reward.copy()
    if isinstance(reward, RewardSpec):
        reward = reward.reward
    r = check_reward(reward, mdp.n_states, mdp.n_actions)
    # An (S,) reward is received on entering s': its expectation over s' is the (S, A) reward.
    return mdp.expect(r) if r.ndim == 1 else r.copy()


def reward_spec(mdp: TabularMDP, reward: npt.ArrayLike | RewardSpec | None = None, *,
                terminal_value: float | str | npt.ArrayLike = 0.0) -> RewardSpec:
    """Bundle a reward and terminal values into a :class:`RewardSpec`.

    ``reward`` is None (the MDP's own), a state reward (S,) received on entering a state, an
    (S, A) expected reward, or a RewardSpec (returned unchanged). ``terminal_value`` is a
    number, an array (S,) or ``"reward"`` (see :func:`companion.core.planning.terminal_values`).
    """
    check_mdp(mdp)
    if isinstance(reward, RewardSpec):
        return reward
    return RewardSpec(_reward_sa(mdp, reward), terminal_values(mdp, terminal_value))


def scale_reward(mdp: TabularMDP, factor: float, *, reward: npt.ArrayLike | RewardSpec | None = None,
                 terminal_value: float | str | npt.ArrayLike = 0.0) -> RewardSpec:
    """Multiply rewards and terminal values by ``factor``.

    Every return is multiplied by ``factor``, so a positive factor keeps the optimal policies
    and a negative one turns the best behaviour into the worst.

    Examples
    --------
    >>> from companion.worlds.gridworld import source_gridworld
    >>> spec = scale_reward(source_gridworld(), 5.0)
    >>> float(spec.reward[23, 3])      # moving right into the goal: 5 * 10
    50.0
    """
    check_mdp(mdp)
    factor = check_real(factor, "factor")
    base = reward_spec(mdp, reward, terminal_value=terminal_value)
    return RewardSpec(factor * base.reward, factor * base.terminal_value)


def add_constant(mdp: TabularMDP, constant: float, *, reward: npt.ArrayLike | RewardSpec | None = None,
                 terminal_value: float | str | npt.ArrayLike = 0.0,
                 absorbing: bool = False) -> RewardSpec:
    """Add ``constant`` to every reward.

    In an episodic MDP this is *not* harmless: an episode of ``T`` steps gains
    ``constant * (1 - gamma^T) / (1 - gamma)``, which depends on when it ends, so a positive
    constant rewards postponing the end and a negative one rewards ending early.
    ``absorbing=True`` treats each terminal state as an absorbing state that keeps paying the
    constant for ever, i.e. adds ``constant / (1 - gamma)`` to the terminal values; then every
    return shifts by the same ``constant / (1 - gamma)`` and the optimal policies are unchanged
    (the continuing-task view, in which the invariance holds).

    Examples
    --------
    >>> from companion.worlds.gridworld import source_gridworld
    >>> world = source_gridworld()
    >>> spec = add_constant(world, 1.0, absorbing=True)
    >>> round(float(spec.terminal_value[24]), 6), round(float(spec.reward[0, 1]), 6)
    (20.0, 0.9)
    """
    check_mdp(mdp)
    constant = check_real(constant, "constant")
    base = reward_spec(mdp, reward, terminal_value=terminal_value)
    tv = base.terminal_value
    if absorbing:
        tv = np.where(mdp.terminal, tv + constant / (1.0 - mdp.gamma), 0.0)
    return RewardSpec(base.reward + constant, tv)


def potential_shaping(mdp: TabularMDP, potential: npt.ArrayLike, *,
                      reward: npt.ArrayLike | RewardSpec | None = None,
                      terminal_value: float | str | npt.ArrayLike = 0.0,
                      adjust_terminal: bool = True) -> RewardSpec:
    """Add the potential-based shaping term ``F(s, a, s') = gamma Phi(s') - Phi(s)``.

    The shaped expected reward is ``r(s, a) + gamma E[Phi(s') | s, a] - Phi(s)``. Along any
    episode the shaping terms telescope to ``gamma^T Phi(s_T) - Phi(s_0)``, so the value of
    every state changes by ``-Phi(s)`` and the optimal policies stay the same -- provided the
    terminal values are shifted by ``-Phi`` as well (``adjust_terminal=True``), which is the
    same as requiring ``Phi = 0`` on terminal states (Ng, Harada & Russell 1999). With
    ``adjust_terminal=False`` the end-of-episode term ``gamma^T Phi(s_T)`` survives and can
    change which behaviour is best.

    Parameters
    ----------
    mdp : TabularMDP
    potential : array (S,)
        The potential ``Phi``.
    reward : None, array (S,) or (S, A), or RewardSpec
        Reward to shape; the MDP's own by default.
    terminal_value : float, array (S,) or "reward", default 0.0
        Terminal values of the unshaped reward.
    adjust_terminal : bool, default True

    References
    ----------
    Ng, A. Y., Harada, D. & Russell, S. (1999). Policy invariance under reward
    transformations: theory and application to reward shaping. ICML.

    Examples
    --------
    >>> from companion.worlds.gridworld import source_gridworld
    >>> world = source_gridworld()
    >>> phi = np.linspace(0.0, 1.0, world.n_states)
    >>> spec = potential_shaping(world, phi)
    >>> q = plan(world, spec.reward, terminal_value=spec.terminal_value).q
    >>> q0 = value_iteration(world).q
    >>> bool(np.allclose(q, q0 - phi[:, None], atol=1e-6))   # Q' = Q - Phi(s)
    True
    """
    check_mdp(mdp)
    pot = as_float_array(potential, "potential", shape=(mdp.n_states,))
    base = reward_spec(mdp, reward, terminal_value=terminal_value)
    shaped = base.reward + mdp.gamma * mdp.expect(pot) - pot[:, None]
    tv = base.terminal_value
    if adjust_terminal:
        tv = np.where(mdp.terminal, tv - pot, 0.0)
    return RewardSpec(shaped, tv)


@dataclass(frozen=True)
class OptimalityCheck:
    """Result of :func:`is_policy_optimal`.

    Attributes
    ----------
    optimal : bool
        Whether every action the policy takes (with positive probability) in the checked states
        attains ``max_a Q(s, a)`` within the tolerance.
    max_gap : float
        The largest shortfall ``max_a Q(s, a) - Q(s, a_pi)`` over those states and actions.
    gaps : ndarray (S,)
        The shortfall per state (0 for states not checked).
    n_optimal_actions : ndarray of int (S,)
        How many actions attain the maximum in each state (all of them under a zero reward).
    q : ndarray (S, A)
        The optimal action values under the reward.
    states : ndarray of int
        The states checked.
    """

    optimal: bool
    max_gap: float
    gaps: NDArray[np.float64]
    n_optimal_actions: NDArray[np.int64]
    q: NDArray[np.float64]
    states: NDArray[np.int64]

    def __bool__(self) -> bool:
        return self.optimal


def _validate_optimality(mdp: TabularMDP, policy: npt.ArrayLike, reward: npt.ArrayLike | RewardSpec | None,
                         terminal_value: float | str | npt.ArrayLike, states: npt.ArrayLike | None,
                         tol: float) -> tuple[NDArray[np.float64], RewardSpec, NDArray[np.int64], float]:
    """The checks at :func:`is_policy_optimal`'s door."""
    check_mdp(mdp)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    pi = as_policy_matrix(policy, mdp.n_states, mdp.n_actions)
    spec = reward_spec(mdp, reward, terminal_value=terminal_value)
    if states is None:
        states = mdp.nonterminal_states
    return pi, spec, as_index_array(states, "states", n=mdp.n_states, ndim=1), tol


def _planning_tol(mdp: TabularMDP, spec: RewardSpec, tol: float) -> float:
    """A value-iteration tolerance that puts the Q error far below ``tol``, floored relative to
    the size of the values (which floating point cannot beat)."""
    scale = max(1.0, float(np.abs(spec.reward).max()) / (1.0 - mdp.gamma),
                float(np.abs(spec.terminal_value).max()))
    return max(min(1e-10, tol * (1.0 - mdp.gamma) / 10.0), 1e-13 * scale)


def is_policy_optimal(mdp: TabularMDP, policy: npt.ArrayLike, *,
                      reward: npt.ArrayLike | RewardSpec | None = None,
                      terminal_value: float | str | npt.ArrayLike = 0.0,
                      states: npt.ArrayLike | None = None, tol: float = 1e-6) -> OptimalityCheck:
    """Is ``policy`` optimal for a reward? Re-plan and compare Q-values.

    The optimal ``Q*`` under the reward is computed by value iteration; the policy is optimal
    when in every checked state each action it may take attains ``max_a Q*(s, a)`` within
    ``tol``. Comparing Q-values rather than greedy policies matters: where several actions tie
    (the diagonal of the book's grid), a re-planned greedy policy may pick another of them.

    Parameters
    ----------
    mdp : TabularMDP
    policy : array (S,) or (S, A)
    reward : None, array (S,), array (S, A) or RewardSpec
        The reward to test; the MDP's own by default. A RewardSpec brings its terminal values.
    terminal_value : float, array (S,) or "reward", default 0.0
        Terminal values when ``reward`` is not a RewardSpec.
    states : array of int, optional
        States to check; default all non-terminal states (``mdp.nonterminal_states``).
    tol : float, default 1e-6
        Absolute tolerance on the Q-gap.

    Returns
    -------
    OptimalityCheck

    Examples
    --------
    >>> from companion.worlds.gridworld import source_gridworld
    >>> world = source_gridworld()
    >>> expert = value_iteration(world, terminal_value="reward").policy
    >>> bool(is_policy_optimal(world, expert)), bool(is_policy_optimal(world, np.zeros(25, int)))
    (True, False)
    """
    pi, spec, states, tol = _validate_optimality(mdp, policy, reward, terminal_value, states, tol)
    q = plan(mdp, spec.reward, terminal_value=spec.terminal_value,
             tol=_planning_tol(mdp, spec, tol), max_iter=100_000).q
    short = q.max(axis=1, keepdims=True) - q                     # (S, A), >= 0
    gaps = np.zeros(mdp.n_states)
    gaps[states] = np.max(np.where(pi[states] > 0, short[states], 0.0), axis=1)
    n_opt = np.sum(short <= tol, axis=1)
    max_gap = float(gaps[states].max()) if states.size else 0.0
    return OptimalityCheck(optimal=bool(max_gap <= tol), max_gap=max_gap, gaps=gaps,
                           n_optimal_actions=n_opt, q=q, states=states)
