"""Studies of the page *Generative adversarial imitation* (``book/gail.ipynb``).

- :func:`imitation_study` -- GAIL and cloning fitted to the same demonstrations, over seeds.
"""

from __future__ import annotations
from ..occupancy import absorbing_occupancy
from .._checks import as_index_array, check_int, check_real
from ..mdp import check_mdp
from ..demos import as_seeds, collect_demonstrations, epsilon_greedy
from dataclasses import dataclass
from ..evaluation import episode_outcomes, evaluate_policy
import numpy as np
from ..gail import occupancy_distance


__all__ = ["ImitationStudy", "imitation_study"]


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
