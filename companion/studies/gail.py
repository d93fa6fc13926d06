"""Studies of the page *Generative adversarial imitation* (``book/gail.ipynb``).

- :func:`imitation_study` -- GAIL and cloning fitted to the same demonstrations, over seeds.
- :func:`one_state_saddle` -- the saddle point of a one-state game with an entropy bonus.
- :func:`tail_behaviour` -- whether a learning curve settles, cycles or swings irregularly.
"""

from __future__ import annotations
from ..occupancy import absorbing_occupancy
from .._checks import as_float_array, as_index_array, check_int, check_real
from ..mdp import check_mdp
from ..demos import as_seeds, collect_demonstrations, epsilon_greedy
from dataclasses import dataclass
from ..evaluation import episode_outcomes, evaluate_policy
import numpy as np
from ..gail import occupancy_distance


__all__ = ["ImitationStudy", "imitation_study", "OneStateSaddle", "one_state_saddle",
           "TailBehaviour", "tail_behaviour"]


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
        terminal state (the trap), and expected episode length (:func:`~companion.evaluation.episode_outcomes`).
    tv : ndarray
        Total variation between the method's occupancy and the demonstrator's *exact*
        occupancy (:func:`~companion.occupancy.absorbing_occupancy`, normalised), not the sample's.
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
        As in :func:`companion.demos.collect_demonstrations`.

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


# ------------------------------------------------------- the saddle point with an entropy bonus
@dataclass(frozen=True)
class OneStateSaddle:
    """Result of :func:`one_state_saddle`.

    Attributes
    ----------
    q : ndarray (A,)
        The learner's action distribution that minimises the objective.
    d_star : ndarray (A,)
        The optimal discriminator against it, ``p / (p + q)``.
    reward : ndarray (A,)
        Its logit reward ``log D* - log(1 - D*) = log(p / q)``.
    objective : float
        The minimum value.
    """

    q: np.ndarray
    d_star: np.ndarray
    reward: np.ndarray
    objective: float


def _entropy(q):
    return float(-np.sum(np.where(q > 0, q * np.log(np.where(q > 0, q, 1.0)), 0.0)))


def one_state_saddle(p, entropy, *, objective="js"):
    """The learner's best distribution in a one-state, one-step GAIL game, and ``D*`` against it.

    With a single state the occupancies are action distributions: ``p`` the expert's, ``q``
    the learner's. The learner minimises

    - ``objective="js"``: ``2 JS(p, q) - entropy * H(q)``, the saddle-point objective of GAIL
      after the discriminator is maximised out;
    - ``objective="kl"``: ``KL(q || p) - entropy * H(q)``, the objective whose stationary
      points a learner trained on the *logit* reward ``log D - log(1 - D)`` settles at (as in
      adversarial IRL). Its minimiser has the closed form ``q ~ p ** (1 / (1 + entropy))``.

    The minimum is found numerically (L-BFGS over the softmax logits of ``q``, started from
    ``p``), for both objectives, so the closed form is a check, not an input.

    Parameters
    ----------
    p : array of float (A,)
        The expert's action distribution: positive, summing to one.
    entropy : float >= 0
        The entropy weight ``lambda``. With 0 the minimiser is ``p`` and ``D* = 1/2``.
    objective : {"js", "kl"}, default "js"

    Returns
    -------
    OneStateSaddle

    Examples
    --------
    >>> out = one_state_saddle([0.85, 0.05, 0.05, 0.05], 0.05)
    >>> out.d_star.round(3).tolist()
    [0.511, 0.444, 0.444, 0.444]
    >>> one_state_saddle([0.85, 0.05, 0.05, 0.05], 0.0).d_star.round(3).tolist()
    [0.5, 0.5, 0.5, 0.5]
    """
    from scipy.optimize import minimize

    p = as_float_array(p, "p", ndim=1)
    if p.size < 2 or np.any(p <= 0) or not np.isclose(p.sum(), 1.0, atol=1e-9):
        raise ValueError("p must hold at least two positive probabilities summing to one")
    lam = check_real(entropy, "entropy", low=0.0)
    if objective not in ("js", "kl"):
        raise ValueError(f"objective must be 'js' or 'kl', got {objective!r}")
    log_p = np.log(p)

    def value_and_grad(z):
        z = z - z.max()
        q = np.exp(z) / np.exp(z).sum()
        log_q = np.log(q)
        if objective == "js":
            log_m = np.log(0.5 * (p + q))
            # 2 JS = KL(p || m) + KL(q || m); d(2 JS)/dq = log(q / m)
            value = np.sum(p * (log_p - log_m)) + np.sum(q * (log_q - log_m))
            dq = log_q - log_m
        else:
            value = np.sum(q * (log_q - log_p))
            dq = log_q - log_p + 1.0
        value += lam * np.sum(q * log_q)              # - lambda H(q)
        dq = dq + lam * (log_q + 1.0)
        return value, q * (dq - q @ dq)               # chain rule through the softmax

    res = minimize(value_and_grad, log_p.copy(), jac=True, method="L-BFGS-B",
                   options={"gtol": 1e-12, "ftol": 1e-15, "maxiter": 1000})
    z = res.x - res.x.max()
    q = np.exp(z) / np.exp(z).sum()
    return OneStateSaddle(q=q, d_star=p / (p + q), reward=log_p - np.log(q),
                          objective=float(res.fun))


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
