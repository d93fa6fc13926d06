"""Studies of the page *Behavioural cloning* (``book/behavioural_cloning.ipynb``).

The tightrope's cloning protocol (:class:`companion.worlds.corridor.Corridor`): demonstrations
recorded under a :class:`CloningProtocol` (label noise, execution noise injected as in DART,
Laskey et al. 2017, recovery takes from perturbed starts, optional previous-action input) and
cloned by :func:`companion.methods.compounding.clone_policy` (:func:`run_protocol`), with the
clone's exact gap curve (:func:`compounding_experiment`).

The remedies for compounding error on the tightrope corridor, each measured over seeds against
the plain clone: more demonstrations, noise injection (DART), recovery demonstrations, and the
previous action as an input.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.checks import check_int, check_probability
from ..core.demos import Demonstrations, as_seeds, collect_demonstrations, uniform_start
from ..core.mdp import TabularMDP
from ..methods.compounding import (
    clone_policy,
    cost_gap,
    expert_error,
    gap_curve,
    history_features,
    lift_to_history,
    with_previous_action,
)
from ..worlds.corridor import Corridor

__all__ = ["CloningProtocol", "ProtocolRun", "run_protocol", "compounding_experiment",
           "RemedyEffect", "more_demonstrations", "noise_injection", "recovery_demonstrations",
           "history_input", "compare_remedies"]


# ---------------------------------------------------------------------------- the protocol
_OBSERVATIONS = ("lateral", "contact")


@dataclass(frozen=True)
class CloningProtocol:
    """How the tightrope demonstrations are recorded and what the clone observes.

    Attributes
    ----------
    n_episodes : int, default 50
        Demonstration takes from the corridor's start distribution (uniform on the rope).
    episode_length : int, default 100
        Steps per take.
    label_noise : float, default 0.003
        Probability that a recorded label is a uniformly random action (the slightly noisy
        demonstrator; two thirds of these are wrong, so the clone's error is about 0.002).
    injected_noise : float, default 0.0
        DART: probability that the demonstrator *executes* a random action (labels stay the
        expert's intended action).
    recovery_episodes : int, default 0
        Extra takes started uniformly on the ground (perturbed start states).
    recovery_length : int, default 5
        Steps per recovery take.
    observation : {"lateral", "contact"}, default "lateral"
        The clone's features: the lateral offset
        (:meth:`~companion.worlds.corridor.Corridor.lateral_features`), or only rope-versus-ground
        underfoot (:meth:`~companion.worlds.corridor.Corridor.contact_features`), which hides the
        side.
    previous_action : bool, default False
        Give the clone the previous action as well (the MDP of
        :func:`companion.methods.compounding.with_previous_action`).
    """

    n_episodes: int = 50
    episode_length: int = 100
    label_noise: float = 0.003
    injected_noise: float = 0.0
    recovery_episodes: int = 0
    recovery_length: int = 5
    observation: str = "lateral"
    previous_action: bool = False

    def __post_init__(self):
        check_int(self.n_episodes, "n_episodes", low=1)
        check_int(self.episode_length, "episode_length", low=1)
        check_probability(self.label_noise, "label_noise")
        check_probability(self.injected_noise, "injected_noise")
        check_int(self.recovery_episodes, "recovery_episodes", low=0)
        check_int(self.recovery_length, "recovery_length", low=1)
        if self.observation not in _OBSERVATIONS:
            raise ValueError(f"observation must be one of {_OBSERVATIONS}, got {self.observation!r}")
        if not isinstance(self.previous_action, (bool, np.bool_)):
            raise TypeError("previous_action must be a bool")
        if self.previous_action and self.recovery_episodes:
            raise ValueError("previous_action with recovery_episodes is not supported: a take "
                             "started on the ground has no previous action to show")


@dataclass(frozen=True)
class ProtocolRun:
    """One clone fitted under a :class:`CloningProtocol`, and where it lives.

    Attributes
    ----------
    mdp : TabularMDP
        The corridor, or its previous-action version when the clone sees history.
    policy : ndarray (S, A)
        The clone (acts by its predicted probabilities).
    expert : ndarray of int (S,)
    demos : Demonstrations
    n_ground_pairs : int
        Demonstrated pairs whose state is off the rope.
    """

    mdp: TabularMDP
    policy: np.ndarray
    expert: np.ndarray
    demos: Demonstrations
    n_ground_pairs: int


def _check_corridor(corridor):
    if not isinstance(corridor, Corridor):
        raise TypeError(f"corridor must be a Corridor, got {type(corridor).__name__}")
    return corridor


def run_protocol(corridor, protocol=None, seed=0, *, classifier=None):
    """Record demonstrations under ``protocol`` with numpy's Generator(``seed``) and clone.

    Returns
    -------
    ProtocolRun

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> run = run_protocol(Corridor(), CloningProtocol(), seed=0)
    >>> run.demos.n_pairs, run.n_ground_pairs
    (5000, 0)
    """
    _check_corridor(corridor)
    protocol = CloningProtocol() if protocol is None else protocol
    if not isinstance(protocol, CloningProtocol):
        raise TypeError(f"protocol must be a CloningProtocol, got {type(protocol).__name__}")
    seed = check_int(seed, "seed", low=0)
    rng = np.random.default_rng(seed)
    phi = (corridor.lateral_features() if protocol.observation == "lateral"
           else corridor.contact_features())
    mdp, expert, on_rope = corridor, corridor.expert_policy(), corridor.on_rope
    if protocol.previous_action:
        A = corridor.n_actions
        mdp, expert = with_previous_action(corridor), lift_to_history(expert, A)
        phi, on_rope = history_features(phi, A), lift_to_history(on_rope, A)
    demos = collect_demonstrations(mdp, expert, protocol.n_episodes, rng,
                                   max_steps=protocol.episode_length, labels="intended",
                                   label_noise=protocol.label_noise,
                                   epsilon=protocol.injected_noise)
    if protocol.recovery_episodes:
        demos = demos + collect_demonstrations(mdp, expert, protocol.recovery_episodes, rng,
                                               max_steps=protocol.recovery_length,
                                               labels="intended", label_noise=protocol.label_noise,
                                               start=uniform_start(corridor.ground_states,
                                                                   corridor.n_states))
    policy = clone_policy(demos, phi, corridor.n_actions, classifier)
    return ProtocolRun(mdp, policy, expert, demos, int(np.sum(~on_rope[demos.states])))


def compounding_experiment(corridor, horizons, seed=0, *, protocol=None, classifier=None,
                           saturation=0.1):
    """Clone under ``protocol``; measure its exact gap curve over ``horizons``.

    Returns
    -------
    companion.methods.compounding.GapCurve

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> curve = compounding_experiment(Corridor(), [5, 10, 20, 40, 80], seed=3)
    >>> 1.7 <= curve.slope <= 2.3, curve.under_bound
    (True, True)
    """
    run = run_protocol(corridor, protocol, seed, classifier=classifier)
    return gap_curve(run.mdp, run.policy, run.expert, horizons, saturation=saturation)


# ---------------------------------------------------------------------------- the remedies
@dataclass(frozen=True)
class RemedyEffect:
    """The cost gap at one horizon without and with a remedy, over seeds.

    Attributes
    ----------
    name : str
    horizon : int
    seeds : ndarray of int
    baseline, remedy : CloningProtocol
    baseline_gaps, gaps : ndarray (n_seeds,)
        ``J_T(clone) - J_T(expert)`` without and with the remedy, same seeds.
    baseline_epsilons, epsilons : ndarray (n_seeds,)
        The clones' error rates on the expert's states.
    ground_pairs : ndarray of int (n_seeds,)
        Demonstrated off-rope pairs under the remedy.
    """

    name: str
    horizon: int
    seeds: np.ndarray
    baseline: CloningProtocol
    remedy: CloningProtocol
    baseline_gaps: np.ndarray
    gaps: np.ndarray
    baseline_epsilons: np.ndarray
    epsilons: np.ndarray
    ground_pairs: np.ndarray

    @property
    def ratio(self):
        """Mean gap with the remedy over mean gap without it."""
        return float(np.mean(self.gaps) / np.mean(self.baseline_gaps))


def _gaps_over_seeds(corridor, protocol, seeds, horizon, classifier):
    gaps, eps, ground = [], [], []
    for seed in seeds:
        run = run_protocol(corridor, protocol, int(seed), classifier=classifier)
        gaps.append(cost_gap(run.mdp, run.policy, run.expert, [horizon])[0])
        eps.append(expert_error(run.mdp, run.policy, run.expert, [horizon])[0])
        ground.append(run.n_ground_pairs)
    return np.array(gaps), np.array(eps), np.array(ground, dtype=np.int64)


def _remedy(name, corridor, seeds, horizon, baseline, remedy, classifier, baseline_from=None):
    _check_corridor(corridor)
    seeds = as_seeds(seeds)
    horizon = check_int(horizon, "horizon", low=1)
    if baseline_from is None:
        b_gaps, b_eps, _ = _gaps_over_seeds(corridor, baseline, seeds, horizon, classifier)
    else:
        if not isinstance(baseline_from, RemedyEffect):
            raise TypeError(f"baseline_from must be a RemedyEffect, got {type(baseline_from).__name__}")
        if (baseline_from.baseline != baseline or baseline_from.horizon != horizon
                or not np.array_equal(baseline_from.seeds, seeds)):
            raise ValueError("baseline_from must share the base protocol, seeds and horizon")
        b_gaps, b_eps = baseline_from.baseline_gaps, baseline_from.baseline_epsilons
    gaps, eps, ground = _gaps_over_seeds(corridor, remedy, seeds, horizon, classifier)
    return RemedyEffect(name, horizon, seeds, baseline, remedy, b_gaps, gaps, b_eps, eps, ground)


def _base(base):
    base = CloningProtocol() if base is None else base
    if not isinstance(base, CloningProtocol):
        raise TypeError(f"base must be a CloningProtocol, got {type(base).__name__}")
    return base


def more_demonstrations(corridor, seeds, *, horizon=100, factor=10, base=None, classifier=None,
                        baseline_from=None):
    """Remedy 1: ``factor`` times as many demonstration takes of the same kind.

    ``corridor``, ``seeds``, ``horizon``, ``base``, ``classifier`` and ``baseline_from`` are
    described in :func:`compare_remedies`.

    Parameters
    ----------
    factor : int, default 10
        Multiplies ``base.n_episodes``.

    Returns
    -------
    RemedyEffect

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> eff = more_demonstrations(Corridor(), [0], horizon=50, factor=2)
    >>> eff.remedy.n_episodes, int(eff.ground_pairs[0])
    (100, 0)
    """
    base = _base(base)
    factor = check_int(factor, "factor", low=1)
    return _remedy("more demonstrations", corridor, seeds, horizon, base,
                   replace(base, n_episodes=base.n_episodes * factor), classifier, baseline_from)


def noise_injection(corridor, seeds, *, horizon=100, noise=0.2, base=None, classifier=None,
                    baseline_from=None):
    """Remedy 2: inject execution noise during collection, label with the expert (DART).

    ``corridor``, ``seeds``, ``horizon``, ``base``, ``classifier`` and ``baseline_from`` are
    described in :func:`compare_remedies`.

    Parameters
    ----------
    noise : float, default 0.2
        Probability that the demonstrator executes a random action (``injected_noise``).

    Returns
    -------
    RemedyEffect

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> eff = noise_injection(Corridor(), [0], horizon=50)
    >>> bool(eff.ground_pairs[0] > 0), eff.ratio < 0.5
    (True, True)
    """
    base = _base(base)
    noise = check_probability(noise, "noise")
    return _remedy("noise injection (DART)", corridor, seeds, horizon, base,
                   replace(base, injected_noise=noise), classifier, baseline_from)


def recovery_demonstrations(corridor, seeds, *, horizon=100, n_recovery=20, length=5, base=None,
                            classifier=None, baseline_from=None):
    """Remedy 3: add ``n_recovery`` expert takes started from perturbed (off-rope) states.

    ``corridor``, ``seeds``, ``horizon``, ``base``, ``classifier`` and ``baseline_from`` are
    described in :func:`compare_remedies`.

    Parameters
    ----------
    n_recovery : int, default 20
        Extra takes, each started uniformly among the ground states.
    length : int, default 5
        Steps per recovery take.

    Returns
    -------
    RemedyEffect

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> eff = recovery_demonstrations(Corridor(), [0], horizon=50, n_recovery=4)
    >>> int(eff.ground_pairs[0]) >= 4, eff.ratio < 0.5
    (True, True)
    """
    base = _base(base)
    n_recovery = check_int(n_recovery, "n_recovery", low=1)
    length = check_int(length, "length", low=1)
    return _remedy("recovery demonstrations", corridor, seeds, horizon, base,
                   replace(base, recovery_episodes=n_recovery, recovery_length=length),
                   classifier, baseline_from)


def history_input(corridor, seeds, *, horizon=100, noise=0.2, base=None, classifier=None):
    """Remedy 4: give the clone the previous action, where the present observation is ambiguous.

    Both clones see only rope-versus-ground underfoot (``observation="contact"``), so off the
    rope the side is hidden, and both learn from DART data (``injected_noise=noise``), which
    contain recoveries. The baseline has to guess the side; the remedy also sees its previous
    action, which tells it which way it fell. Without recovery data, history has nothing to
    learn from (see the page).

    ``corridor``, ``seeds``, ``horizon``, ``base`` and ``classifier`` are described in
    :func:`compare_remedies`.

    Parameters
    ----------
    noise : float, default 0.2
        The DART noise of both clones' demonstrations.

    Returns
    -------
    RemedyEffect

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> eff = history_input(Corridor(), [0], horizon=50)
    >>> eff.baseline.observation, eff.remedy.previous_action, eff.ratio < 0.8
    ('contact', True, True)
    """
    base = replace(_base(base), observation="contact", injected_noise=check_probability(noise, "noise"))
    return _remedy("previous-action input", corridor, seeds, horizon, base,
                   replace(base, previous_action=True), classifier)


def compare_remedies(corridor, seeds, *, horizon=100, base=None, factor=10, noise=0.2,
                     n_recovery=20, recovery_length=5, classifier=None):
    """All four remedies at one horizon and on the same seeds; returns a list of RemedyEffect.

    The first three share the plain behavioural-cloning baseline ``base`` (computed once and
    passed on with ``baseline_from``); the history remedy has its own baseline (side hidden,
    DART data), see :func:`history_input`.

    Parameters
    ----------
    corridor : Corridor
    seeds : sequence of int
        One demonstration set per seed (numpy's Generator), for baseline and remedy alike.
    horizon : int, default 100
        The common horizon ``T`` at which the gaps are compared.
    base : CloningProtocol, optional
        The plain behavioural-cloning protocol (default ``CloningProtocol()``).
    factor, noise, n_recovery, recovery_length
        Passed to :func:`more_demonstrations`, :func:`noise_injection` (and
        :func:`history_input`) and :func:`recovery_demonstrations` (as ``length``).
    classifier : optional
        Passed to :func:`companion.methods.compounding.clone_policy`.

    The single-remedy functions take the same arguments and ``baseline_from``, an earlier
    :class:`RemedyEffect` with the same ``base``, ``seeds`` and ``horizon`` whose baseline
    gaps are reused instead of recomputed.

    Returns
    -------
    list of RemedyEffect
        More demonstrations, noise injection, recovery demonstrations, previous-action input.
    """
    _check_corridor(corridor)
    base = _base(base)
    seeds = as_seeds(seeds)
    horizon = check_int(horizon, "horizon", low=1)
    more = more_demonstrations(corridor, seeds, horizon=horizon, factor=factor, base=base,
                               classifier=classifier)
    return [
        more,
        noise_injection(corridor, seeds, horizon=horizon, noise=noise, base=base,
                        classifier=classifier, baseline_from=more),
        recovery_demonstrations(corridor, seeds, horizon=horizon, n_recovery=n_recovery,
                                length=recovery_length, base=base, classifier=classifier,
                                baseline_from=more),
        history_input(corridor, seeds, horizon=horizon, noise=noise, base=base,
                      classifier=classifier),
    ]
