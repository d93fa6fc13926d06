"""DAgger: dataset aggregation (Ross, Gordon & Bagnell 2011).

Behavioural cloning trains on the states the *expert* visits and is then used on the states
the *learner* visits. DAgger trains where the learner goes: it rolls out the current policy,
has the expert label every state the rollout passed through, adds those
labelled pairs to everything collected so far and refits. Early rounds may hand control to the
expert with probability ``beta_i`` at each step, so that a poor first learner does not wander
far from where the task happens.

The expert is anything that answers "what would you do in state ``s``?": an action table
(S,), a planner's policy, or any callable ``state -> action`` (a value-iteration lookup, a
slow search, a stub standing in for a human labeller such as :func:`noisy_labeller`). It is
asked exactly once per visited state, and the questions are counted, because expert time is
what DAgger spends.

The module also holds what the DAgger page measures: :func:`own_distribution_error` (the
supervised error measured where the *learner* spends its time (averaged over the horizon), the ``eps`` of the
linear bound), :func:`cloning_baseline` (behavioural cloning given the same number of expert
labels), :func:`tightrope_dagger` (DAgger against behavioural cloning on the tightrope of
:mod:`companion.worlds.corridor`, with the gap curves of :mod:`companion.compounding`) and
:func:`dagger_vs_cloning` (the same comparison on a gridworld, over seeds, with equal label
budgets).

References
----------
Ross, S., Gordon, G. J. & Bagnell, J. A. (2011). A reduction of imitation learning and
structured prediction to no-regret online learning. *AISTATS*, 627-635.
Ross, S. & Bagnell, J. A. (2010). Efficient reductions for imitation learning. *AISTATS*.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, replace

import numpy as np

from ._checks import as_float_array, as_index_array, check_int, check_probability, check_rng
from .cloning import BehaviouralCloning
from .demos import Demonstrations, make_actor, rollout
from .evaluation import evaluate_policy
from .mdp import as_policy_matrix, check_mdp
from .occupancy import state_visitation
from .compounding import CloningProtocol, default_classifier, fit_loglog_slope, gap_curve, run_protocol
from .worlds.corridor import Corridor

__all__ = [
    "as_expert",
    "noisy_labeller",
    "beta_schedule",
    "DaggerIteration",
    "DaggerResult",
    "dagger",
    "own_distribution_error",
    "TightropeDagger",
    "tightrope_dagger",
]


# ---------------------------------------------------------------------------- the expert
def _expert_table(expert, n_states, n_actions):
    """Validate a deterministic expert given as one action per state, shape (S,)."""
    if np.ndim(expert) != 1:
        raise ValueError("expert must be a callable or one action per state, shape (S,)")
    table = as_index_array(expert, "expert", n=n_actions, ndim=1)
    if table.size != n_states:
        raise ValueError(f"expert must have one action per state ({n_states}), got {table.size}")
    return table


def as_expert(expert, n_states, n_actions):
    """The expert as a validated callable ``state -> action``.

    ``expert`` is an int array (S,) (looked up) or any callable; a callable's answers are
    checked when it is asked (an action index in ``[0, n_actions)``).

    Examples
    --------
    >>> ask = as_expert([1, 3, 0], n_states=3, n_actions=4)
    >>> ask(1)
    3
    """
    n_states = check_int(n_states, "n_states", low=1)
    n_actions = check_int(n_actions, "n_actions", low=1)
    if callable(expert):
        def ask(s):
            return check_int(expert(int(s)), "action returned by expert", low=0, high=n_actions - 1)
        return ask
    table = _expert_table(expert, n_states, n_actions)
    return lambda s: int(table[s])


def noisy_labeller(expert, label_noise, n_actions, rng=None):
    """A stand-in for a fallible human: the expert's action, or a random one w.p. ``label_noise``.

    Each question draws one ``rng.random()``, plus one ``rng.integers(n_actions)`` when the
    answer is random (so two thirds of the noisy answers are wrong with three actions).

    Examples
    --------
    >>> ask = noisy_labeller([0, 1, 2], label_noise=0.0, n_actions=3)
    >>> [ask(s) for s in range(3)]
    [0, 1, 2]
    """
    table = as_index_array(expert, "expert", ndim=1)
    n_actions = check_int(n_actions, "n_actions", low=1)
    if table.size and table.max() >= n_actions:
        raise ValueError(f"expert must hold actions in [0, {n_actions}), got {int(table.max())}")
    label_noise = check_probability(label_noise, "label_noise")
    rng = check_rng(rng)

    def ask(s):
        if rng.random() < label_noise:
            return int(rng.integers(n_actions))
        return int(table[s])
    return ask


def beta_schedule(beta):
    """The mixing schedule as a function ``i -> beta_i`` of the round ``i >= 0``.

    Round 0 (behavioural cloning on expert episodes) has ``beta_0 = 1`` in every built-in
    schedule.

    Parameters
    ----------
    beta : float p in [0, 1], "pure", or callable
        ``p`` gives ``beta_i = p**i`` (``p = 0.5`` halves the expert's share every round).
        ``"pure"`` is ``beta_0 = 1`` and ``beta_i = 0`` afterwards (the same as ``p = 0``):
        after the cloning round only the learner acts. A callable ``i -> beta_i`` is used as
        it is; its values are checked to be probabilities when they are used.

    Examples
    --------
    >>> [round(beta_schedule(0.5)(i), 3) for i in range(4)]
    [1.0, 0.5, 0.25, 0.125]
    >>> [beta_schedule("pure")(i) for i in range(3)]
    [1.0, 0.0, 0.0]
    """
    if isinstance(beta, str):
        if beta != "pure":
            raise ValueError(f"beta must be a probability p, 'pure' or a callable, got {beta!r}")
        return lambda i: 1.0 if i == 0 else 0.0
    if callable(beta):
        return lambda i: check_probability(beta(i), f"beta({i})")
    if isinstance(beta, bool) or not isinstance(beta, numbers.Real):
        raise TypeError(f"beta must be a probability p, 'pure' or a callable, got {type(beta).__name__}")
    p = check_probability(beta, "beta")
    return lambda i: p ** i


# ---------------------------------------------------------------------------- DAgger
@dataclass(frozen=True)
class DaggerIteration:
    """What one DAgger round produced.

    Attributes
    ----------
    iteration : int
        0 for the initial behavioural-cloning round, then 1, 2, ...
    beta : float
        Probability of the expert's action at each step of this round's rollouts (1 in round
        0; ``nan`` when round 0 cloned a given data set instead of rolling out).
    policy : ndarray (S,) of int, or (S, A) when the learner is stochastic
        The policy fitted on the data aggregated up to and including this round.
    n_new : int
        Pairs added this round (the summed length of its rollouts).
    n_pairs : int
        Size of the aggregated data set after this round: every expert label used so far.
    n_queries : int
        Questions put to the expert so far (``n_pairs`` minus the labels of a given data set).
    learner_error : float
        Among this round's visited states, the fraction on which the policy that was rolled
        out (the previous round's) disagrees with the expert's label (for a stochastic
        learner, its mean probability of another action): its supervised error on the
        states it helped to reach. ``nan`` in round 0, where no learner acted.
    success_rate, mean_return : float
        Task performance of ``policy``, exact, from :func:`companion.evaluation.evaluate_policy`.
    """

    iteration: int
    beta: float
    policy: np.ndarray
    n_new: int
    n_pairs: int
    n_queries: int
    learner_error: float
    success_rate: float
    mean_return: float


@dataclass(frozen=True)
class DaggerResult:
    """Output of :func:`dagger`.

    Attributes
    ----------
    records : list of DaggerIteration
        One per round, round 0 (behavioural cloning) first.
    best_index : int
        Index into ``records`` of the best policy of the sequence by ``criterion``.
    criterion : str or callable
        The criterion used to pick it.
    data : Demonstrations
        The aggregated data set: visited states paired with the expert's labels; its
        ``trajectories`` are the episodes as executed (actions of the rollout policy).
    learner : BehaviouralCloning
        The last fitted learner.
    """

    records: list
    best_index: int
    criterion: object
    data: Demonstrations
    learner: BehaviouralCloning

    @property
    def best(self):
        """The record of the best policy in the sequence."""
        return self.records[self.best_index]

    @property
    def best_policy(self):
        """The best policy in the sequence (what the no-regret analysis guarantees)."""
        return self.best.policy

    @property
    def final_policy(self):
        """The policy of the last round."""
        return self.records[-1].policy

    def column(self, name):
        """One scalar field of every record as an array, e.g. ``column("success_rate")``."""
        if name not in DaggerIteration.__dataclass_fields__ or name == "policy":
            raise ValueError(f"name must be a scalar field of DaggerIteration, got {name!r}")
        return np.array([getattr(r, name) for r in self.records])


_CRITERIA = {"return": lambda r: (r.mean_return, r.success_rate),
             "success": lambda r: (r.success_rate, r.mean_return)}


def dagger(mdp, expert, features, classifier=None, *, n_iter=10, episodes_per_iter=5,
           beta="pure", n_initial=None, initial_demos=None, max_steps=50, epsilon=0.0,
           starts=None, stochastic=False, rng=None, eval_starts=None, eval_max_steps=None,
           gamma=None, criterion="return"):
    """Dataset aggregation: behavioural cloning, then ``n_iter`` rounds on the learner's states.

    Round 0 fits :class:`~companion.cloning.BehaviouralCloning` on ``n_initial`` expert
    episodes (``beta_0 = 1``), or on a given data set ``initial_demos``. Round
    ``i = 1, ..., n_iter`` then

    1. rolls out ``episodes_per_iter`` episodes of the mixture
       ``pi_i = beta_i * expert + (1 - beta_i) * learner_{i-1}``: at every step the expert's
       action is taken with probability ``beta_i``, the current learner's otherwise;
    2. asks the expert for its action in every state the episodes visited;
    3. adds these (state, expert action) pairs to the data set
       (:meth:`Demonstrations.__add__`) and refits the learner on all of it.

    Parameters
    ----------
    mdp : TabularMDP
        Episodes start from ``mdp.start_dist`` (or ``starts``) and stop at a terminal state or
        after ``max_steps``.
    expert : int array (S,) or callable ``state -> action``
        The queryable expert: a planner's table, a value-iteration policy, a function that
        runs a search, or a stub for a human labeller (:func:`noisy_labeller`). It is called
        once per visited state and should answer for any state, including the odd ones the
        learner reaches.
    features : array (S, k)
        State features for the classifier (see :mod:`companion.features`).
    classifier : object with ``fit`` and ``predict``, optional
        Any classifier (copied before every fit); default as in :class:`BehaviouralCloning`.
    n_iter : int >= 0, default 10
        DAgger rounds after the cloning round.
    episodes_per_iter : int >= 1, default 5
        Episodes rolled out per DAgger round.
    beta : float p in [0, 1], "pure" or callable, default "pure"
        Mixing schedule, see :func:`beta_schedule`: ``beta_i = p**i``, or the expert only in
        round 0, or any ``i -> beta_i``.
    n_initial : int >= 1, optional
        Expert episodes of round 0; defaults to ``episodes_per_iter``.
    initial_demos : Demonstrations, optional
        A logged data set to clone in round 0 instead (its labels are not counted as queries).
    max_steps : int >= 1, default 50
        Step cap of every rollout.
    epsilon : float in [0, 1], default 0
        Exploration noise of the rollouts: a uniformly random action is executed with this
        probability (the label is still the expert's answer for the state).
    starts : array of int, optional
        Start every rollout in a state drawn uniformly from these (one ``rng.integers``);
        default ``mdp.start_dist``.
    stochastic : bool, default False
        Let the learner act by its classifier's predicted probabilities
        (:meth:`BehaviouralCloning.policy_matrix`) instead of its most probable action; the
        recorded policies are then (S, A).
    rng : None, int, numpy Generator or RRandom
        Random stream for start states, transitions, exploration and the mixture's coin flips.
        A coin is flipped only when ``0 < beta_i < 1``, so rounds with ``beta_i = 1`` consume
        the stream exactly as :func:`~companion.demos.collect_demonstrations` of the expert.
    eval_starts : array of int, optional
        Start states of the evaluation (default: every non-terminal state).
    eval_max_steps : int, optional
        Step cap of the evaluation (default ``max_steps``).
    gamma : float in [0, 1], optional
        Discount of the evaluated return (default ``mdp.gamma``).
    criterion : "return", "success" or callable, default "return"
        How the best policy in the sequence is chosen: the largest mean return (ties by
        success), the largest success rate (ties by return), or the largest
        ``criterion(record)``. Remaining ties go to the earliest round, which cost fewer
        queries.

    Returns
    -------
    DaggerResult

    Notes
    -----
    Ross et al. (2011) number the rounds from 1 and write ``beta_i = p^(i-1)``; here the
    cloning round is round 0, so the same schedule reads ``beta_i = p^i``. Their guarantee is
    for the best policy of the sequence (or for the uniform mixture of all of them), which
    ``best_policy`` returns, judged here by ``criterion`` on exact task performance rather
    than by a held-out loss.

    Examples
    --------
    >>> from sklearn.tree import DecisionTreeClassifier
    >>> from companion.worlds.gridworld import source_gridworld
    >>> from companion.planning import value_iteration
    >>> from companion.features import onehot_states
    >>> world = source_gridworld()
    >>> expert = value_iteration(world, terminal_value="reward").policy
    >>> res = dagger(world, expert, onehot_states(world), DecisionTreeClassifier(random_state=0),
    ...              n_iter=6, episodes_per_iter=4, starts=world.nonterminal_states, rng=1)
    >>> [round(r.success_rate, 3) for r in res.records][::2], res.records[-1].n_queries
    ([0.913, 1.0, 1.0, 1.0], 115)
    """
    check_mdp(mdp)
    phi = as_float_array(features, "features", ndim=2)
    if phi.shape[0] != mdp.n_states:
        raise ValueError(f"features must have one row per state ({mdp.n_states}), got {phi.shape[0]}")
    if classifier is not None:
        for method in ("fit", "predict"):
            if not callable(getattr(classifier, method, None)):
                raise TypeError(f"classifier must have a {method}() method, got {type(classifier).__name__}")
    n_iter = check_int(n_iter, "n_iter", low=0)
    episodes_per_iter = check_int(episodes_per_iter, "episodes_per_iter", low=1)
    schedule = beta_schedule(beta)
    max_steps = check_int(max_steps, "max_steps", low=1)
    epsilon = check_probability(epsilon, "epsilon")
    if starts is not None:
        starts = as_index_array(starts, "starts", n=mdp.n_states, ndim=1, allow_empty=False)
    if not isinstance(stochastic, (bool, np.bool_)):
        raise TypeError(f"stochastic must be a bool, got {type(stochastic).__name__}")
    eval_max_steps = max_steps if eval_max_steps is None else check_int(eval_max_steps, "eval_max_steps", low=0)
    if eval_starts is not None:
        eval_starts = as_index_array(eval_starts, "eval_starts", n=mdp.n_states, ndim=1, allow_empty=False)
    if gamma is not None:
        gamma = check_probability(gamma, "gamma")
    if not (callable(criterion) or (isinstance(criterion, str) and criterion in _CRITERIA)):
        raise ValueError(f"criterion must be 'return', 'success' or a callable, got {criterion!r}")
    if initial_demos is not None:
        if n_initial is not None:
            raise ValueError("n_initial must be omitted when initial_demos is given")
        if not isinstance(initial_demos, Demonstrations):
            raise TypeError(f"initial_demos must be a Demonstrations set, got {type(initial_demos).__name__}")
        if initial_demos.n_pairs == 0:
            raise ValueError("initial_demos must contain at least one state-action pair")
    else:
        n_initial = episodes_per_iter if n_initial is None else check_int(n_initial, "n_initial", low=1)
    rng = check_rng(rng)
    counter = _CountingExpert(as_expert(expert, mdp.n_states, mdp.n_actions))

    def fit(data):
        bc = BehaviouralCloning(phi, classifier).fit(data)
        return bc, (bc.policy_matrix(mdp.n_actions) if stochastic else bc.policy_)

    def record(i, b, policy, n_new, data, error):
        ev = evaluate_policy(mdp, policy, starts=eval_starts, max_steps=eval_max_steps, gamma=gamma)
        return DaggerIteration(i, b, policy, n_new, data.n_pairs, counter.calls, error,
                               ev.success_rate, ev.mean_return)

    # Round 0: behavioural cloning on expert episodes (beta_0 = 1) or on the given log.
    if initial_demos is None:
        data = _mixture_rollouts(mdp, counter, None, 1.0, n_initial, rng, max_steps, epsilon, starts)
        beta0 = 1.0
    else:
        data, beta0 = initial_demos, float("nan")
    learner, policy = fit(data)
    records = [record(0, beta0, policy, data.n_pairs, data, float("nan"))]

    for i in range(1, n_iter + 1):
        b = schedule(i)
        new = _mixture_rollouts(mdp, counter, policy, b, episodes_per_iter, rng, max_steps,
                                epsilon, starts)
        error = _disagreement(policy, new, mdp.n_actions)
        data = data + new
        learner, policy = fit(data)
        records.append(record(i, b, policy, new.n_pairs, data, error))

    key = _CRITERIA[criterion] if isinstance(criterion, str) else criterion
    scores = [key(r) for r in records]
    best = max(range(len(records)), key=lambda k: (scores[k], -k))
    return DaggerResult(records, best, criterion, data, learner)


class _CountingExpert:
    """Wraps the expert and counts the questions (expert access is what DAgger spends)."""

    def __init__(self, ask):
        self.ask, self.calls = ask, 0

    def __call__(self, s):
        self.calls += 1
        return self.ask(s)


def _disagreement(policy, data, n_actions):
    """Mean probability that ``policy`` picks another action than the label, over ``data``."""
    if data.n_pairs == 0:
        return float("nan")
    pi = as_policy_matrix(policy, policy.shape[0], n_actions)
    return float(np.mean(1.0 - pi[data.states, data.actions]))


def _mixture_rollouts(mdp, expert, learner, beta, n_episodes, rng, max_steps, epsilon, starts):
    """Episodes of ``beta * expert + (1 - beta) * learner``, labelled by the expert.

    The actor asks the expert in every state it acts in; that answer is the step's label and,
    when the coin says so, its action. A step where exploration noise acted instead has not
    asked, so it is asked afterwards. Either way each visited state costs exactly one query.
    """
    learner_act = None if learner is None else make_actor(learner, mdp.n_states, mdp.n_actions)
    trajectories, labels = [], []
    for _ in range(n_episodes):
        asked = {}

        def act(s):
            a_expert = expert(s)
            asked.setdefault(s, []).append(a_expert)
            # Flip a coin only when the choice is random, so beta in {0, 1} draws no numbers.
            if beta >= 1.0 or (beta > 0.0 and rng.random() < beta):
                return a_expert
            return learner_act(s, rng)

        start = None if starts is None else int(starts[rng.integers(starts.size)])
        traj = rollout(mdp, act, rng, start=start, epsilon=epsilon, max_steps=max_steps)
        # act() saw a subsequence of the visited states, in order; each of its answers
        # labels the first visit of its state not yet labelled, the rest are asked now.
        for s in traj.states.tolist():
            pending = asked.get(s)
            labels.append(pending.pop(0) if pending else expert(s))
        trajectories.append(traj)
    executed = Demonstrations.from_trajectories(trajectories)
    return Demonstrations(executed.states, np.array(labels, dtype=np.int64), executed.episode,
                          executed.trajectories)


# ---------------------------------------------------------------------------- measurements
def own_distribution_error(mdp, policy, expert, horizons, *, start=None):
    """The learner's error on its *own* states, ``eps_T``, for each horizon ``T >= 1``.

    ``eps_T = (1/T) sum_{t=1}^T E_{s ~ d_t^pi}[pi(a != pi_E(s) | s)]``, where ``d_t^pi`` is the
    exact distribution of the state at step ``t`` when ``policy`` itself acts (from
    :func:`companion.occupancy.state_visitation`), and terminal states count as no error.
    This is the ``eps`` of DAgger's linear bound; the behavioural-cloning bound measures the
    same error on the expert's states instead (:func:`companion.compounding.expert_error`).

    Parameters
    ----------
    mdp : TabularMDP
    policy : array (S,) or (S, A)
    expert : int array (S,)
    horizons : int or sequence of int >= 1
    start : None, int or array (S,), optional
        Start state or distribution (default ``mdp.start_dist``).

    Examples
    --------
    A walker that leaves the rope with probability 0.01 and then never climbs back errs at
    every later step:

    >>> from companion.worlds.corridor import Corridor
    >>> c = Corridor(length=2)
    >>> pi = np.zeros((c.n_states, 3))
    >>> pi[:, 0] = 1.0
    >>> pi[c.rope_states] = [0.99, 0.005, 0.005]
    >>> np.round(own_distribution_error(c, pi, c.expert_policy(), [1, 2]), 6).tolist()
    [0.01, 0.01495]
    """
    check_mdp(mdp)
    hs = as_index_array(np.atleast_1d(horizons), "horizons", ndim=1, allow_empty=False)
    if hs.min() < 1:
        raise ValueError(f"horizons must be >= 1, got {int(hs.min())}")
    exp = _expert_table(expert, mdp.n_states, mdp.n_actions)
    pi = as_policy_matrix(policy, mdp.n_states, mdp.n_actions)
    err = np.where(mdp.terminal, 0.0, 1.0 - pi[np.arange(mdp.n_states), exp])
    # Steps t = 1..T are the states s_1..s_T, i.e. time indices 0..T-1 of the forward pass.
    _, per_step = state_visitation(mdp, pi, horizon=int(hs.max()) - 1, gamma=1.0, start=start,
                                   per_step=True)
    return np.cumsum(per_step @ err)[hs - 1] / hs


# ---------------------------------------------------------------------------- the tightrope
@dataclass(frozen=True)
class TightropeDagger:
    """DAgger against behavioural cloning on the tightrope, over a range of horizons.

    Attributes
    ----------
    result : DaggerResult
        The DAgger run (round 0 is the behavioural clone).
    bc_curve, dagger_curve : companion.compounding.GapCurve
        Exact cost gaps ``J_T(pi) - J_T(pi_E)`` of the clone and of DAgger's final policy, with
        the error on the expert's states and the bounds ``T eps``, ``T^2 eps``. The clone's
        log-log slope is fitted in its pre-saturation range (``T eps <= saturation``), and
        DAgger's on the same horizons.
    bc_own_error, dagger_own_error : ndarray
        :func:`own_distribution_error` of both policies at each horizon.
    """

    result: DaggerResult
    bc_curve: object
    dagger_curve: object
    bc_own_error: np.ndarray
    dagger_own_error: np.ndarray

    @property
    def horizons(self):
        return self.bc_curve.horizons


def tightrope_dagger(corridor, horizons, seed=0, *, protocol=None, n_iter=4,
                     episodes_per_iter=None, beta="pure", classifier=None, saturation=0.1):
    """DAgger on :class:`companion.worlds.corridor.Corridor`, started from the cloning page's clone.

    Round 0 is the behavioural clone of :func:`companion.compounding.run_protocol` (same
    protocol, seed and classifier, so the same clone as the cloning page). The DAgger rounds
    roll out the learner, which acts by its predicted probabilities, for episodes of the
    protocol's length, and put their questions to a labeller with the protocol's label noise
    (:func:`noisy_labeller`), so the expert is no better than the demonstrator was. Both
    the clone and DAgger's final policy are then measured with
    :func:`companion.compounding.gap_curve` on the same horizons.

    Parameters
    ----------
    corridor : Corridor
    horizons : sequence of int >= 1
    seed : int, default 0
        Seeds the demonstrations (as in ``run_protocol``) and, through
        ``numpy.random.default_rng([seed, 1])``, the DAgger rounds and the labeller.
    protocol : CloningProtocol, optional
        The cloning page's protocol (default ``CloningProtocol()``). Only the plain protocol
        (no history input) is supported.
    n_iter : int, default 4
        DAgger rounds after the cloning round.
    episodes_per_iter : int, optional
        Default: the protocol's number of demonstration takes.
    beta : float, "pure" or callable, default "pure"
    classifier : optional
        Default: the cloning page's, :func:`companion.compounding.default_classifier`.
    saturation : float, default 0.1
        Slope fit range, as in :func:`companion.compounding.gap_curve`.

    Returns
    -------
    TightropeDagger

    Examples
    --------
    >>> from companion.worlds.corridor import Corridor
    >>> run = tightrope_dagger(Corridor(), [5, 10, 20, 40], seed=2, n_iter=2)
    >>> round(run.bc_curve.slope, 1), round(run.dagger_curve.slope, 1)
    (1.9, 1.0)
    """

    if not isinstance(corridor, Corridor):
        raise TypeError(f"corridor must be a Corridor, got {type(corridor).__name__}")
    protocol = CloningProtocol() if protocol is None else protocol
    if not isinstance(protocol, CloningProtocol):
        raise TypeError(f"protocol must be a CloningProtocol, got {type(protocol).__name__}")
    if protocol.previous_action:
        raise ValueError("protocol must not use previous_action: DAgger here runs on the corridor itself")
    seed = check_int(seed, "seed", low=0)
    episodes_per_iter = (protocol.n_episodes if episodes_per_iter is None
                         else check_int(episodes_per_iter, "episodes_per_iter", low=1))
    clf = default_classifier() if classifier is None else classifier
    run = run_protocol(corridor, protocol, seed, classifier=clf)
    phi = (corridor.lateral_features() if protocol.observation == "lateral"
           else corridor.contact_features())
    rng = np.random.default_rng([seed, 1])
    labeller = noisy_labeller(run.expert, protocol.label_noise, corridor.n_actions, rng)
    res = dagger(corridor, labeller, phi, clf, n_iter=n_iter, episodes_per_iter=episodes_per_iter,
                 beta=beta, initial_demos=run.demos, max_steps=protocol.episode_length,
                 stochastic=True, rng=rng, eval_starts=corridor.rope_states, gamma=1.0)
    bc_pi, dagger_pi = res.records[0].policy, res.final_policy
    bc_curve = gap_curve(corridor, bc_pi, run.expert, horizons, saturation=saturation)
    dagger_curve = gap_curve(corridor, dagger_pi, run.expert, horizons, saturation=saturation)
    # Fit DAgger's slope on the clone's horizons, so that the two exponents are comparable.
    lo, hi = bc_curve.fit.t_range
    dagger_curve = replace(dagger_curve, fit=fit_loglog_slope(dagger_curve.horizons, dagger_curve.gaps,
                                                              t_min=lo, t_max=hi))
    return TightropeDagger(res, bc_curve, dagger_curve,
                           own_distribution_error(corridor, bc_pi, run.expert, horizons),
                           own_distribution_error(corridor, dagger_pi, run.expert, horizons))
