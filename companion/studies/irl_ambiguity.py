"""Studies of the page *Inverse RL and the ambiguity of rewards* (``book/irl_ambiguity.ipynb``).

- :func:`constant_window` -- the exact interval of constants ``c`` for which a policy stays
  optimal when ``c`` is added to every reward of an episodic task (found by bisection).
- :func:`loiter_constant` and :func:`exit_constant` -- the closed forms of the window's two
  ends on a gridworld: the constant at which loitering for ever starts to beat the goal, and
  the one at which the nearest exit (the trap) starts to beat a longer walk to the goal.
- :func:`fixed_length_q` -- finite-horizon Q-values when every episode lasts exactly ``horizon``
  steps (an ended episode sits out the remaining steps, still paid the constant), the case in
  which a constant is harmless although the task is episodic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.checks import check_int, check_real
from ..core.mdp import check_mdp
from ..methods.rewards import add_constant, is_policy_optimal, reward_spec

__all__ = ["ConstantWindow", "constant_window", "loiter_constant", "exit_constant",
           "fixed_length_q"]


@dataclass(frozen=True)
class ConstantWindow:
    """The constants ``c`` in ``[lower, upper]`` keep the policy optimal for ``R + c``.

    Attributes
    ----------
    lower, upper : float
        The window's ends, each to within ``tol``.
    lower_states, upper_states : ndarray of int
        The states where the policy stops being optimal just outside each end.
    """

    lower: float
    upper: float
    lower_states: np.ndarray
    upper_states: np.ndarray


def _optimal(mdp, policy, c, tol):
    return is_policy_optimal(mdp, policy, reward=add_constant(mdp, c), tol=tol)


def _bisect(mdp, policy, inside, outside, tol, q_tol):
    # Invariant: optimal at `inside`, not optimal at `outside`.
    while abs(outside - inside) > tol:
        mid = 0.5 * (inside + outside)
        if _optimal(mdp, policy, mid, q_tol).optimal:
            inside = mid
        else:
            outside = mid
    failing = _optimal(mdp, policy, outside, q_tol)
    return inside, np.flatnonzero(failing.gaps > q_tol)


def constant_window(mdp, policy, *, low=-50.0, high=50.0, tol=1e-9, q_tol=1e-9):
    """The interval of constants that leave ``policy`` optimal in the episodic form.

    Adds ``c`` to every reward with :func:`companion.methods.rewards.add_constant` (terminal values
    unchanged) and asks :func:`companion.methods.rewards.is_policy_optimal` whether ``policy`` is still
    optimal. The policy must be optimal at ``c = 0`` and not at ``low`` or ``high``; each end
    is then found by bisection to within ``tol``.

    Parameters
    ----------
    mdp : TabularMDP
    policy : array of int (S,) or array (S, A)
    low, high : float, default -50 and 50
        Constants outside the window on either side.
    tol : float, default 1e-9
        Width of the final bisection bracket.
    q_tol : float, default 1e-9
        Tolerance on Q-value gaps passed to ``is_policy_optimal``.

    Returns
    -------
    ConstantWindow

    Examples
    --------
    >>> from companion.worlds.gridworld import source_gridworld
    >>> from companion.core.planning import value_iteration
    >>> world = source_gridworld()
    >>> expert = value_iteration(world, terminal_value="reward").policy
    >>> window = constant_window(world, expert)
    >>> round(window.lower, 3), round(window.upper, 3)
    (-5.043, 0.632)
    """
    check_mdp(mdp)
    low = check_real(low, "low", high=0.0, high_open=True)
    high = check_real(high, "high", low=0.0, low_open=True)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    q_tol = check_real(q_tol, "q_tol", low=0.0, low_open=True)
    if not _optimal(mdp, policy, 0.0, q_tol).optimal:
        raise ValueError("policy must be optimal for the unchanged reward (c = 0)")
    for name, c in (("low", low), ("high", high)):
        if _optimal(mdp, policy, c, q_tol).optimal:
            raise ValueError(f"{name} must lie outside the window (the policy is still optimal "
                             f"at c = {c}); pass a larger bracket")
    lower, lower_states = _bisect(mdp, policy, 0.0, low, tol, q_tol)
    upper, upper_states = _bisect(mdp, policy, 0.0, high, tol, q_tol)
    return ConstantWindow(lower, upper, lower_states, upper_states)


def loiter_constant(goal_reward, step_reward, gamma):
    """The constant above which wandering for ever beats entering the goal.

    Entering the goal pays ``goal_reward + c`` and ends the episode; wandering among ordinary
    cells pays ``(step_reward + c) / (1 - gamma)``. The two are equal at
    ``c = ((1 - gamma) goal_reward - step_reward) / gamma``; from any cell a walk of ``d`` moves
    to the goal differs from wandering by ``gamma^(d-1)`` times the same difference, so every
    cell switches at this one constant.

    Examples
    --------
    >>> round(loiter_constant(10.0, -0.1, 0.95) * 19, 9)     # 12/19 on the book's gridworld
    12.0
    """
    goal_reward = check_real(goal_reward, "goal_reward")
    step_reward = check_real(step_reward, "step_reward")
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    return ((1.0 - gamma) * goal_reward - step_reward) / gamma


def exit_constant(goal_reward, trap_reward, step_reward, gamma, goal_moves):
    """The constant below which stepping into an adjacent trap beats a walk to the goal.

    From a cell next to the trap whose shortest walk to the goal takes ``goal_moves`` moves,
    the trap pays ``trap_reward + c`` at once and the walk pays
    ``(step_reward + c) (1 - gamma^(n-1)) / (1 - gamma) + gamma^(n-1) (goal_reward + c)`` with
    ``n = goal_moves``; the function returns the ``c`` at which they are equal.

    Examples
    --------
    >>> round(exit_constant(10.0, -10.0, -0.1, 0.95, 5), 3)
    -5.043
    """
    goal_reward = check_real(goal_reward, "goal_reward")
    trap_reward = check_real(trap_reward, "trap_reward")
    step_reward = check_real(step_reward, "step_reward")
    gamma = check_real(gamma, "gamma", low=0.0, high=1.0, low_open=True, high_open=True)
    n = check_int(goal_moves, "goal_moves", low=2)
    a = (1.0 - gamma ** (n - 1)) / (1.0 - gamma)      # discounted number of ordinary steps
    b = gamma ** (n - 1)                              # discount of the goal's entry
    # trap + c = a (step + c) + b (goal + c)  <=>  c (1 - a - b) = a step + b goal - trap
    return (a * step_reward + b * goal_reward - trap_reward) / (1.0 - a - b)


def fixed_length_q(mdp, constant, horizon, *, pad=True):
    """Q-values of a task in which every episode lasts exactly ``horizon`` steps.

    The reward of ``mdp`` plus ``constant`` is paid at every step. An episode that enters a
    terminal state keeps its place on the clock: it sits out the remaining steps, paid only
    ``constant`` per step, so the ``constant`` is collected ``horizon`` times by every episode
    and adds the same ``constant (1 - gamma^(horizon - t)) / (1 - gamma)`` to every Q-value at
    time ``t``. (With ``constant = 0`` this is the ordinary episodic task under a step cap.)

    Parameters
    ----------
    mdp : TabularMDP
    constant : float
    horizon : int >= 1
    pad : bool, default True
        ``False`` ends an episode at its terminal state instead (worth zero afterwards), so
        episodes that end early collect the constant fewer times: the ordinary episodic task
        under a step cap, for comparison.

    Returns
    -------
    ndarray (horizon, S, A)
        ``q[t, s, a]``: the value of taking ``a`` in ``s`` with ``horizon - t`` steps left.

    Examples
    --------
    >>> from companion.worlds.gridworld import source_gridworld
    >>> world = source_gridworld()
    >>> q0, q1 = fixed_length_q(world, 0.0, 30), fixed_length_q(world, 1.0, 30)
    >>> live = ~world.terminal
    >>> bool(np.allclose(q1[:, live] - q0[:, live], (q1 - q0)[:, live][:, :1, :1]))
    True
    """
    check_mdp(mdp)
    constant = check_real(constant, "constant")
    horizon = check_int(horizon, "horizon", low=1)
    if not isinstance(pad, (bool, np.bool_)):
        raise TypeError(f"pad must be a bool, got {type(pad).__name__}")
    gamma = mdp.gamma
    r = reward_spec(mdp).reward + constant                       # (S, A), reward on entering
    q = np.empty((horizon,) + r.shape)
    v_next = np.zeros(mdp.n_states)                              # no steps left: worth nothing
    for t in range(horizon - 1, -1, -1):
        q[t] = r + gamma * mdp.expect(v_next)
        left = horizon - t                                       # steps left at time t
        sit_out = constant * (1.0 - gamma ** left) / (1.0 - gamma) if gamma < 1 else constant * left
        v_next = np.where(mdp.terminal, sit_out if pad else 0.0, q[t].max(axis=1))
    return q
