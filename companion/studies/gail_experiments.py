"""Studies of the page *GAIL in practice* (``book/gail_experiments.ipynb``).

- :func:`imitation_study` -- GAIL and cloning fitted to the same demonstrations, over seeds.
- :func:`tail_behaviour` -- whether a learning curve settles, cycles or swings irregularly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.checks import as_float_array, as_index_array, check_int, check_real
from ..core.demos import as_seeds, collect_demonstrations, epsilon_greedy
from ..core.evaluation import episode_outcomes, evaluate_policy
from ..core.mdp import check_mdp
from ..core.occupancy import absorbing_occupancy
from ..methods.gail import occupancy_distance

__all__ = ["ImitationStudy", "imitation_study", "TailBehaviour", "tail_behaviour"]


# ---------------------------------------------------------------------------- experiments
@dataclass(frozen=True)
class ImitationStudy:
    """Results of :func:`imitation_study`; arrays are indexed ``[method, seed]``.

    Attributes
    ----------
    methods : tuple of str
    seeds : ndarray of int
    success, returns : ndarray
        Success rate and mean discounted return over every non-terminal start (the book's
        protocol).
    start_success, other_terminal, length : ndarray
        From the start distribution: probability of reaching a goal, of ending in another
        terminal state (the trap), and expected episode length
        (:func:`~companion.core.evaluation.episode_outcomes`).
    tv : ndarray
        Total variation between the method's occupancy and the demonstrator's *exact*
        occupancy (:func:`~companion.core.occupancy.absorbing_occupancy`, normalised), not the sample's.
    demonstrator : dict
        The same figures for the noisy demonstrator itself.
    """

    methods: tuple
    seeds: np.ndarray
    success: np.ndarray
    returns: np.ndarray
    start_success: np.ndarray
    other_terminal: np.ndarray
    length: np.ndarray
    tv: np.ndarray
    demonstrator: dict


def imitation_study(mdp, expert, methods, seeds, *, n_episodes=40, epsilon=0.15, max_steps=50):
    """Run several imitation methods on the same demonstration sets, over seeds.

    For each seed, ``n_episodes`` demonstrations of ``expert`` with exploration ``epsilon``
    are drawn with ``numpy.random.default_rng(seed)``; each method maps them to a policy,
    which is evaluated exactly.

    Parameters
    ----------
    mdp : TabularMDP
    expert : array of int (S,)
    methods : dict of str -> callable
        ``methods[name](demos)`` returns a policy, (S,) or (S, A).
    seeds : sequence of int
    n_episodes, epsilon, max_steps :
        As in :func:`companion.core.demos.collect_demonstrations`.

    Returns
    -------
    ImitationStudy
    """
    check_mdp(mdp)
    if not isinstance(methods, dict) or not methods:
        raise TypeError("methods must be a non-empty dict of name -> callable(demos)")
    if not all(callable(f) for f in methods.values()):
        raise TypeError("methods must map names to callables taking a Demonstrations set")
    seeds = as_seeds(seeds)
    n_episodes = check_int(n_episodes, "n_episodes", low=1)
    epsilon = check_real(epsilon, "epsilon", low=0.0, high=1.0)
    max_steps = check_int(max_steps, "max_steps", low=1)
    expert = as_index_array(expert, "expert", n=mdp.n_actions, ndim=1)
    demonstrator = epsilon_greedy(expert, mdp.n_actions, epsilon)
    rho_d = absorbing_occupancy(mdp, demonstrator, horizon=max_steps)

    def measure(policy):
        ev = evaluate_policy(mdp, policy, max_steps=max_steps)
        out = episode_outcomes(mdp, policy, max_steps=max_steps)
        tv = occupancy_distance(rho_d, absorbing_occupancy(mdp, policy, horizon=max_steps))
        return ev.success_rate, ev.mean_return, out["goal"], out["other_terminal"], out["length"], tv

    names = tuple(methods)
    table = np.zeros((6, len(names), seeds.size))
    for j, seed in enumerate(seeds):
        demos = collect_demonstrations(mdp, expert, n_episodes, np.random.default_rng(int(seed)),
                                       epsilon=epsilon, max_steps=max_steps)
        for i, name in enumerate(names):
            table[:, i, j] = measure(methods[name](demos))
    ref = dict(zip(("success", "returns", "start_success", "other_terminal", "length", "tv"),
                   measure(demonstrator)))
    return ImitationStudy(names, seeds, *table, demonstrator=ref)


# ------------------------------------------------------------------ how a learning curve ends
@dataclass(frozen=True)
class TailBehaviour:
    """Result of :func:`tail_behaviour`.

    Attributes
    ----------
    kind : {"settles", "cycle", "irregular", "unclear"}
    period : int or None
        The cycle's period (``kind == "cycle"``), else None.
    low, high : float
        The smallest and largest value of the window. They are properties of the run only for
        a curve that settles or cycles; for an irregular one they are whatever its rounding
        made them.
    spread : float
        ``high - low``.
    """

    kind: str
    period: int | None
    low: float
    high: float
    spread: float


def tail_behaviour(values, *, window=50, settle_tol=0.01, period_tol=1e-6, max_period=10):
    """How the last ``window`` values of a curve (a GAIL run's total variation) behave.

    - ``"settles"``: they spread over less than ``settle_tol / 5``;
    - ``"cycle"``: they spread over more than ``5 * settle_tol`` and repeat with some period
      ``p <= max_period`` to within ``period_tol`` (``max |x_t - x_{t-p}|``); the smallest such
      ``p`` is the period;
    - ``"irregular"``: they spread over more than ``5 * settle_tol`` and no period up to
      ``max_period`` brings them within ``settle_tol`` of themselves, the signature of a
      chaotic loop, whose late values a change in the last bits of the inputs reshuffles;
    - ``"unclear"``: anything else. The factors between the thresholds are margins: a curve
      near a threshold, whose label rounding could flip, is reported as unclear, not labelled.

    Examples
    --------
    >>> tail_behaviour(np.tile([0.1, 0.9], 30)).kind, tail_behaviour(np.tile([0.1, 0.9], 30)).period
    ('cycle', 2)
    >>> tail_behaviour(0.02 + 1e-5 / np.arange(1, 61)).kind
    'settles'
    >>> x = [0.3]
    >>> for _ in range(99):
    ...     x.append(3.9 * x[-1] * (1 - x[-1]))        # the logistic map, chaotic at 3.9
    >>> tail_behaviour(x).kind
    'irregular'
    """
    x = as_float_array(values, "values", ndim=1)
    window = check_int(window, "window", low=2)
    max_period = check_int(max_period, "max_period", low=1, high=window - 1)
    settle_tol = check_real(settle_tol, "settle_tol", low=0.0, low_open=True)
    period_tol = check_real(period_tol, "period_tol", low=0.0, low_open=True)
    if period_tol * 5 > settle_tol:
        raise ValueError("period_tol must be far below settle_tol (at most settle_tol / 5)")
    if x.size < window:
        raise ValueError(f"values must have at least window={window} entries, got {x.size}")
    tail = x[-window:]
    low, high = float(tail.min()), float(tail.max())
    spread = high - low
    residual = np.array([np.max(np.abs(tail[p:] - tail[:-p])) for p in range(1, max_period + 1)])
    if spread < settle_tol / 5:
        kind, period = "settles", None
    elif spread > 5 * settle_tol and residual.min() < period_tol:
        kind, period = "cycle", int(np.argmax(residual < period_tol)) + 1
    elif spread > 5 * settle_tol and residual.min() > settle_tol:
        kind, period = "irregular", None
    else:
        kind, period = "unclear", None
    return TailBehaviour(kind, period, low, high, spread)
