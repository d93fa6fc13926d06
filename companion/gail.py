"""Tabular generative adversarial imitation learning (GAIL).

GAIL (Ho & Ermon 2016) imitates by matching *occupancy measures*: where, and with which
actions, the learner spends its (discounted) time. It sets up the two-player game of a
generative adversarial net (Goodfellow et al. 2014),

    min_pi max_D  E_{rho_E}[log D(s, a)] + E_{rho_pi}[log(1 - D(s, a))] - lambda H(pi),

in which a discriminator ``D`` learns to tell expert state-action pairs from the learner's and
the learner, through reinforcement learning, chases the pairs ``D`` takes for the expert's.

On a :class:`~companion.mdp.TabularMDP` both players can be computed *exactly*, which removes the
sampling noise that usually obscures the method:

- the learner's occupancy is :func:`companion.occupancy.state_action_occupancy` (no rollouts),
  extended by the time spent absorbed in terminal states (:func:`absorbing_occupancy`);
- the expert's occupancy is either given exactly or counted from demonstrations
  (:func:`empirical_occupancy`), in the same convention;
- the discriminator is L2-regularised logistic regression on state-action features, fitted by
  weighted logistic loss on the two *normalised* occupancies (:class:`OccupancyDiscriminator`);
- the policy step is soft (maximum-entropy) value iteration on the discriminator's reward,
  mixed conservatively with the previous policy (:func:`soft_value_iteration`, :class:`GAIL`).

Reward. With ``z(s, a)`` the discriminator's logit, ``D = sigmoid(z)``, the default reward is
``r = log D - log(1 - D) = z`` (the form of Fu et al. 2018). For the optimal discriminator
``z = log rho_E / rho_pi``, so the reward is signed: positive where the expert spends more time
than the learner, negative where less. The original ``-log(1 - D)`` is always positive, a
"survival bonus" that, in episodic tasks with terminal states, rewards *not* ending the episode,
and ``log D`` is always negative, rewarding early termination (a trap is as good an exit as the
goal); both are available for comparison.

Episode ends. A discriminator that only sees the pairs before an episode ends cannot judge how
or when it ends, and the learner's reward for an ended episode is then implicitly zero, which
is what turns the sign of the reward into a bias. By default the time after the end counts as
time spent in an absorbing terminal state (Kostrikov et al. 2019): it gets a discriminator
reward of its own, and every policy's occupancy has the same total mass.

The policy step is the package's soft value iteration (:func:`companion.soft.soft_value_iteration`,
shared with maximum-entropy IRL) on the discriminator's (S, A) reward.

References
----------
Ho, J. & Ermon, S. (2016). Generative adversarial imitation learning. NeurIPS 29.
Goodfellow, I. et al. (2014). Generative adversarial nets. NeurIPS 27.
Fu, J., Luo, K. & Levine, S. (2018). Learning robust rewards with adversarial inverse
reinforcement learning. ICLR.
Kostrikov, I. et al. (2019). Discriminator-actor-critic: addressing sample inefficiency and
reward bias in adversarial imitation learning. ICLR.
"""

from __future__ import annotations


import numpy as np
from scipy.special import expit

from ._checks import as_float_array, check_int, check_real
# epsilon_greedy, episode_outcomes and the two occupancy estimators live in the general
# modules; they are re-exported here because the GAIL page introduced them.
from .demos import Demonstrations, Trajectory, epsilon_greedy
from .evaluation import episode_outcomes, evaluate_policy
from .mdp import as_policy_matrix, check_mdp
from .occupancy import absorbing_occupancy, empirical_occupancy, state_action_occupancy
from .soft import soft_value_iteration

__all__ = [
    "empirical_occupancy",
    "absorbing_occupancy",
    "normalise_occupancy",
    "occupancy_distance",
    "optimal_discriminator",
    "OccupancyDiscriminator",
    "GAIL",
    "REWARD_KINDS",
    "epsilon_greedy",
    "episode_outcomes",
]

#: Rewards a discriminator logit ``z`` can be turned into (see the module notes).
REWARD_KINDS = ("logit", "gail", "log_d")


def _log_sigmoid(z):
    """``log sigmoid(z) = -log(1 + exp(-z))`` without overflow."""
    return -np.logaddexp(0.0, -z)


# ---------------------------------------------------------------------------- occupancies
def normalise_occupancy(rho, name="rho"):
    """An occupancy measure scaled to a probability distribution over state-action pairs."""
    rho = as_float_array(rho, name, ndim=2)
    if np.any(rho < 0):
        raise ValueError(f"{name} must be non-negative")
    total = rho.sum()
    if total <= 0:
        raise ValueError(f"{name} must have positive total mass")
    return rho / total


def occupancy_distance(rho_a, rho_b, kind="tv"):
    """Distance between two normalised occupancies: total variation or Jensen-Shannon.

    ``"tv"`` is ``0.5 sum |p - q|`` in [0, 1]; ``"js"`` is the Jensen-Shannon divergence in
    nats, in [0, log 2], which the optimal GAIL discriminator's loss reveals
    (``loss* = log 4 - 2 JS``, Goodfellow et al. 2014, Theorem 1).

    Examples
    --------
    >>> p, q = np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])
    >>> occupancy_distance(p, q), round(occupancy_distance(p, q, "js"), 6) == round(float(np.log(2)), 6)
    (1.0, True)
    """
    p = normalise_occupancy(rho_a, "rho_a")
    q = normalise_occupancy(rho_b, "rho_b")
    if p.shape != q.shape:
        raise ValueError(f"rho_a and rho_b must have the same shape, got {p.shape} and {q.shape}")
    if kind == "tv":
        return float(0.5 * np.abs(p - q).sum())
    if kind == "js":
        m = 0.5 * (p + q)
        with np.errstate(divide="ignore", invalid="ignore"):
            kl_p = np.where(p > 0, p * np.log(p / m), 0.0).sum()
            kl_q = np.where(q > 0, q * np.log(q / m), 0.0).sum()
        return float(0.5 * (kl_p + kl_q))
    raise ValueError(f"kind must be 'tv' or 'js', got {kind!r}")


def optimal_discriminator(rho_expert, rho_learner):
    """The best discriminator for fixed occupancies, ``rho_E / (rho_E + rho_pi)`` (normalised).

    Pairs neither occupancy visits get ``1/2``. Goodfellow et al. (2014), Proposition 1.

    Examples
    --------
    >>> optimal_discriminator([[3.0, 1.0]], [[1.0, 3.0]]).tolist()
    [[0.75, 0.25]]
    """
    p = normalise_occupancy(rho_expert, "rho_expert")
    q = normalise_occupancy(rho_learner, "rho_learner")
    if p.shape != q.shape:
        raise ValueError("rho_expert and rho_learner must have the same shape")
    total = p + q
    return np.where(total > 0, p / np.where(total > 0, total, 1.0), 0.5)


# ---------------------------------------------------------------------------- the policy step
# ---------------------------------------------------------------------------- the discriminator
class OccupancyDiscriminator:
    """Logistic regression ``D(s, a) = sigmoid(w . f(s, a) + b)`` between two occupancies.

    Fitted by minimising the weighted logistic loss of the GAIL game on the normalised
    occupancies ``p = rho_E / |rho_E|`` and ``q = rho_pi / |rho_pi|``,

        L(w, b) = - sum_{s,a} [ p log D + q log(1 - D) ] + (l2 / 2) |w|^2,

    exactly (no sampled minibatches), with Newton steps (iteratively reweighted least squares)
    and a backtracking line search, so every step decreases ``L``. Log-sigmoids are computed
    stably. Without regularisation and with one-hot features the minimiser is the optimal
    discriminator ``p / (p + q)`` (:func:`optimal_discriminator`); ``L = log 4 - 2 JS(p, q)``
    there (Goodfellow et al. 2014).

    Parameters
    ----------
    features : array (S*A, k) or (S, A, k), optional
        State-action features; ``None`` means one-hot indicators of the pairs (a table).
    l2 : float >= 0, default 1e-3
        Ridge penalty on ``w`` (not on ``b``). It keeps the logits finite where one occupancy
        is zero; the occupancies are normalised, so ``l2`` is on the scale of a probability.
    max_iter : int >= 1, default 50
        Newton steps per call to :meth:`fit` (GAIL calls it once per iteration, warm-started,
        so a small number is "a few steps" of the usual alternating scheme).
    tol : float > 0, default 1e-10
        Stop when the gradient's largest entry falls below ``tol``.
    fit_intercept : bool, default False
        Learn ``b`` (redundant with one-hot features).

    Attributes
    ----------
    coef_ : ndarray (k,)
    intercept_ : float
    loss_ : float
        The (regularised) loss after the last :meth:`fit`.
    n_iter_ : int
        Newton steps taken by the last :meth:`fit`.

    References
    ----------
    Goodfellow, I. et al. (2014). Generative adversarial nets. NeurIPS 27.
    Ho, J. & Ermon, S. (2016). Generative adversarial imitation learning. NeurIPS 29.

    Examples
    --------
    >>> p = np.array([[0.6, 0.2], [0.2, 0.0]])
    >>> q = np.array([[0.2, 0.2], [0.2, 0.4]])
    >>> d = OccupancyDiscriminator(l2=1e-8).fit(p, q)
    >>> np.round(d.predict_proba(), 3).tolist()
    [[0.75, 0.5], [0.5, 0.0]]
    """

    def __init__(self, features=None, *, l2=1e-3, max_iter=50, tol=1e-10, fit_intercept=False):
        self.features = features
        self.l2 = l2
        self.max_iter = max_iter
        self.tol = tol
        self.fit_intercept = fit_intercept

    def _design(self, shape):
        n_states, n_actions = shape
        n = n_states * n_actions
        if self.features is None:
            return None                          # one-hot: the design matrix is the identity
        f = as_float_array(self.features, "features")
        if f.ndim == 3:
            if f.shape[:2] != shape:
                raise ValueError(f"features of shape (S, A, k) must have S, A = {shape}, got {f.shape}")
            f = f.reshape(n, -1)
        elif f.ndim != 2 or f.shape[0] != n:
            raise ValueError(f"features must have shape (S*A, k) = ({n}, k) or (S, A, k), "
                             f"got {f.shape}")
        return f

    def _logits(self, x, w, b):
        return (w if x is None else x @ w) + b

    def fit(self, rho_expert, rho_learner, *, warm_start=False):
        """Fit to two occupancy measures of shape (S, A); ``warm_start`` continues from the
        current coefficients (GAIL's alternating updates)."""
        p = normalise_occupancy(rho_expert, "rho_expert")
        q = normalise_occupancy(rho_learner, "rho_learner")
        if p.shape != q.shape:
            raise ValueError(f"rho_expert and rho_learner must have the same shape, "
                             f"got {p.shape} and {q.shape}")
        l2 = check_real(self.l2, "l2", low=0.0)
        max_iter = check_int(self.max_iter, "max_iter", low=1)
        tol = check_real(self.tol, "tol", low=0.0, low_open=True)
        if not isinstance(self.fit_intercept, (bool, np.bool_)):
            raise TypeError(f"fit_intercept must be a bool, got {type(self.fit_intercept).__name__}")
        shape = p.shape
        x = self._design(shape)
        k = p.size if x is None else x.shape[1]
        p, q = p.ravel(), q.ravel()
        w, b = np.zeros(k), 0.0
        if warm_start and getattr(self, "coef_", None) is not None and self.coef_.shape == (k,):
            w, b = self.coef_.copy(), float(self.intercept_)
        loss = self._loss(x, p, q, w, b, l2)
        n_iter = 0
        for n_iter in range(1, max_iter + 1):
            z = self._logits(x, w, b)
            d = expit(z)
            resid = (p + q) * d - p                  # dL/dz
            curv = (p + q) * d * (1.0 - d)           # d2L/dz2
            grad_w = (resid if x is None else x.T @ resid) + l2 * w
            grad_b = resid.sum() if self.fit_intercept else 0.0
            if max(np.max(np.abs(grad_w)), abs(grad_b)) < tol:
                n_iter -= 1
                break
            step_w, step_b = self._newton_step(x, curv, grad_w, grad_b, l2)
            # Backtracking: halve until the loss does not increase (Newton can overshoot
            # where the curvature is tiny, i.e. where one occupancy is almost zero).
            t = 1.0
            for _ in range(60):
                w_new, b_new = w - t * step_w, b - t * step_b
                new_loss = self._loss(x, p, q, w_new, b_new, l2)
                if new_loss <= loss + 1e-14:
                    break
                t *= 0.5
            else:
                break
            w, b, loss = w_new, b_new, new_loss
        self.coef_, self.intercept_ = w, float(b)
        self.loss_, self.n_iter_ = float(loss), n_iter
        self._shape = shape
        return self

    def _newton_step(self, x, curv, grad_w, grad_b, l2):
        ridge = max(l2, 1e-12)                   # keeps the system solvable where curv = 0
        if x is None and not self.fit_intercept:
            return grad_w / (curv + ridge), 0.0  # one-hot: the Hessian is diagonal
        xm = np.eye(curv.size) if x is None else x
        h = xm.T @ (curv[:, None] * xm) + ridge * np.eye(xm.shape[1])
        if not self.fit_intercept:
            return np.linalg.solve(h, grad_w), 0.0
        hb = xm.T @ curv
        full = np.block([[h, hb[:, None]], [hb[None, :], np.array([[curv.sum() + 1e-12]])]])
        sol = np.linalg.solve(full, np.append(grad_w, grad_b))
        return sol[:-1], float(sol[-1])

    def _loss(self, x, p, q, w, b, l2):
        z = self._logits(x, w, b)
        return float(-(p @ _log_sigmoid(z) + q @ _log_sigmoid(-z)) + 0.5 * l2 * w @ w)

    def _check_fitted(self):
        if not hasattr(self, "coef_"):
            raise RuntimeError("this OccupancyDiscriminator is not fitted yet; call fit() first")

    def decision_function(self):
        """The logit ``z(s, a)`` as an (S, A) array."""
        self._check_fitted()
        x = self._design(self._shape)
        return self._logits(x, self.coef_, self.intercept_).reshape(self._shape)

    def predict_proba(self):
        """``D(s, a)``, the probability that a pair is the expert's, as an (S, A) array."""
        return expit(self.decision_function())

    def reward(self, kind="logit"):
        """The learner's reward from ``D``: ``"logit"`` ``log D - log(1 - D)``, ``"gail"``
        ``-log(1 - D)``, or ``"log_d"`` ``log D``, computed from the logit stably."""
        z = self.decision_function()
        if kind == "logit":
            return z
        if kind == "gail":
            return -_log_sigmoid(-z)
        if kind == "log_d":
            return _log_sigmoid(z)
        raise ValueError(f"kind must be one of {REWARD_KINDS}, got {kind!r}")


# ---------------------------------------------------------------------------- the estimator
class GAIL:
    """Generative adversarial imitation learning on a tabular MDP, with exact occupancies.

    Each iteration ``k``:

    1. computes the learner's occupancy ``rho_k`` of ``pi_k`` exactly, over the same step cap
       as the demonstrations (:func:`absorbing_occupancy`, or
       :func:`~companion.occupancy.state_action_occupancy` when ``absorbing=False``);
    2. refits the discriminator against it (``disc_steps`` Newton steps, warm-started from the
       previous discriminator: the alternating updates of Goodfellow et al. 2014);
    3. turns the discriminator into a reward ``r_k`` (``reward``, default its logit);
    4. computes the soft-optimal policy for ``r_k`` with entropy weight ``entropy``
       (:func:`soft_value_iteration`) and moves part of the way to it,
       ``pi_{k+1} = (1 - eta_k) pi_k + eta_k * soft_opt(r_k)``, a conservative policy update
       (Kakade & Langford 2002) that damps the oscillations of the two-player game. With the
       default ``eta_k = 1 / (k + 2)`` the learner is the running average of the initial policy
       and all soft best responses so far, as in fictitious play; a constant ``eta`` keeps
       reacting to the latest discriminator and can cycle.

    Parameters
    ----------
    features : array (S*A, k) or (S, A, k), optional
        Discriminator features; ``None`` means one-hot state-action pairs.
    n_iter : int >= 1, default 100
        GAIL iterations (policy updates).
    entropy : float > 0, default 0.05
        Entropy weight ``lambda`` of the policy step (the temperature of the soft backup).
        Larger values smooth the game but bias the learner towards randomness.
    step_size : "harmonic" or float in (0, 1], default "harmonic"
        Weight ``eta_k`` of the new soft-optimal policy in the mixture: ``1 / (k + 2)`` for
        ``"harmonic"``, else constant (1 means the learner plays a full best response).
    reward : {"logit", "gail", "log_d"}, default "logit"
        How the discriminator becomes a reward (see the module notes).
    l2 : float >= 0, default 1e-3
        Ridge penalty of the discriminator.
    disc_steps : int >= 1, default 5
        Newton steps of the discriminator per iteration (its first fit gets ``10 *
        disc_steps``). A large value fits it to convergence every time.
    max_steps : int >= 1, default 50
        Episode step cap: occupancies count steps ``0..max_steps-1`` (the convention of
        :func:`empirical_occupancy` for demonstrations capped at ``max_steps``), and the task
        metrics run episodes of at most ``max_steps`` steps.
    absorbing : bool, default True
        Count the time spent absorbed in terminal states as occupancy, so the discriminator
        also judges *where and when episodes end*; the reward it gives a terminal state is
        then collected for ever after entering it (value ``r_T / (1 - gamma)``). With
        ``False`` an episode's end is worth zero, the implicit choice of plain GAIL.
    gamma : float in [0, 1), optional
        Discount of the occupancies and of the soft backup; defaults to ``mdp.gamma``.
    init_policy : array (S,) or (S, A), optional
        The first learner; uniform by default.

    Attributes
    ----------
    policy_ : ndarray (S, A)
        The final (stochastic) learner ``pi_K``.
    discriminator_ : OccupancyDiscriminator
        The discriminator refitted against the final learner.
    reward_ : ndarray (S, A)
        That discriminator's reward.
    expert_occupancy_, occupancy_ : ndarray (S, A)
        The expert's occupancy (as given or counted) and the final learner's (exact).
    history_ : dict of ndarray, each of length ``n_iter + 1``
        Entry ``k`` describes ``pi_k`` (``k = 0`` the initial policy, ``k = n_iter`` the final):
        ``"tv"`` and ``"js"`` (distance of its normalised occupancy to the expert's, see
        :func:`occupancy_distance`), ``"disc_loss"`` (loss of the discriminator fitted against
        it), ``"success"`` and ``"return"`` (exact task metrics over every non-terminal start,
        :func:`~companion.evaluation.evaluate_policy`) and ``"start_success"`` (success from
        the MDP's start distribution, where the demonstrations begin).

    References
    ----------
    Ho, J. & Ermon, S. (2016). Generative adversarial imitation learning. NeurIPS 29.
    Goodfellow, I. et al. (2014). Generative adversarial nets. NeurIPS 27.
    Fu, J., Luo, K. & Levine, S. (2018). Learning robust rewards with adversarial inverse
    reinforcement learning. ICLR.
    Kakade, S. & Langford, J. (2002). Approximately optimal approximate reinforcement learning.
    ICML.
    Kostrikov, I. et al. (2019). Discriminator-actor-critic: addressing sample inefficiency
    and reward bias in adversarial imitation learning. ICLR.

    Examples
    --------
    Imitating an expert given by its exact occupancy on a 3 x 3 grid:

    >>> from companion.worlds.gridworld import GridWorld
    >>> from companion.planning import value_iteration
    >>> world = GridWorld((3, 3), traps=[])
    >>> expert = value_iteration(world).policy
    >>> rho_e = absorbing_occupancy(world, expert, horizon=20)
    >>> gail = GAIL(n_iter=40, max_steps=20).fit(world, rho_e)
    >>> h = gail.history_
    >>> bool(h["tv"][-1] < 0.1 < h["tv"][0]), round(float(h["start_success"][-1]), 2)
    (True, 1.0)
    """

    def __init__(self, features=None, *, n_iter=100, entropy=0.05, step_size="harmonic",
                 reward="logit", l2=1e-3, disc_steps=5, max_steps=50, absorbing=True,
                 gamma=None, init_policy=None):
        self.features = features
        self.n_iter = n_iter
        self.entropy = entropy
        self.step_size = step_size
        self.reward = reward
        self.l2 = l2
        self.disc_steps = disc_steps
        self.max_steps = max_steps
        self.absorbing = absorbing
        self.gamma = gamma
        self.init_policy = init_policy

    def _occupancy(self, mdp, policy, max_steps, gamma):
        if self.absorbing:
            return absorbing_occupancy(mdp, policy, horizon=max_steps, gamma=gamma)
        return state_action_occupancy(mdp, policy, horizon=max_steps, gamma=gamma)

    def _expert_occupancy(self, mdp, expert, max_steps, gamma):
        is_trajs = isinstance(expert, (list, tuple)) and len(expert) > 0 and all(
            isinstance(t, Trajectory) for t in expert)
        if isinstance(expert, Demonstrations) or is_trajs:
            return empirical_occupancy(expert, mdp.n_states, mdp.n_actions, gamma,
                                       absorbing_horizon=max_steps if self.absorbing else None)
        rho = as_float_array(expert, "expert", shape=(mdp.n_states, mdp.n_actions))
        normalise_occupancy(rho, "expert")           # validates: non-negative, positive mass
        if not self.absorbing and np.any(rho[mdp.terminal] > 0):
            raise ValueError("expert occupancy must be zero on terminal states when "
                             "absorbing=False (no action is taken there)")
        return rho

    def fit(self, mdp, expert):
        """Run GAIL on ``mdp`` against ``expert``.

        ``expert`` is a :class:`~companion.demos.Demonstrations` set (or a list of
        trajectories), counted with :func:`empirical_occupancy`, or an exact expert occupancy
        of shape (S, A) in the same convention as the learner's (:func:`absorbing_occupancy`
        with ``horizon=max_steps``, or ``state_action_occupancy`` when ``absorbing=False``).
        Returns ``self``.
        """
        check_mdp(mdp)
        n_iter = check_int(self.n_iter, "n_iter", low=1)
        lam = check_real(self.entropy, "entropy", low=0.0, low_open=True)
        if isinstance(self.step_size, str):
            if self.step_size != "harmonic":
                raise ValueError(f"step_size must be 'harmonic' or a number in (0, 1], "
                                 f"got {self.step_size!r}")
            eta = None
        else:
            eta = check_real(self.step_size, "step_size", low=0.0, high=1.0, low_open=True)
        if self.reward not in REWARD_KINDS:
            raise ValueError(f"reward must be one of {REWARD_KINDS}, got {self.reward!r}")
        disc_steps = check_int(self.disc_steps, "disc_steps", low=1)
        max_steps = check_int(self.max_steps, "max_steps", low=1)
        if not isinstance(self.absorbing, (bool, np.bool_)):
            raise TypeError(f"absorbing must be a bool, got {type(self.absorbing).__name__}")
        gamma = mdp.gamma if self.gamma is None else check_real(self.gamma, "gamma", low=0.0,
                                                                high=1.0, high_open=True)
        model = mdp if gamma == mdp.gamma else _with_gamma(mdp, gamma)
        rho_e = self._expert_occupancy(mdp, expert, max_steps, gamma)
        pi = (np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions)
              if self.init_policy is None
              else as_policy_matrix(self.init_policy, mdp.n_states, mdp.n_actions).copy())
        disc = OccupancyDiscriminator(self.features, l2=self.l2, max_iter=10 * disc_steps)
        starts, every = mdp.nonterminal_states, np.arange(mdp.n_states)
        keys = ("tv", "js", "disc_loss", "success", "start_success", "return")
        hist = {key: np.zeros(n_iter + 1) for key in keys}
        values = None
        for k in range(n_iter + 1):
            rho = self._occupancy(mdp, pi, max_steps, gamma)
            disc.fit(rho_e, rho, warm_start=k > 0)
            disc.max_iter = disc_steps
            # One exact evaluation from every state serves both task metrics.
            ev = evaluate_policy(mdp, pi, starts=every, max_steps=max_steps)
            hist["tv"][k] = occupancy_distance(rho_e, rho, "tv")
            hist["js"][k] = occupancy_distance(rho_e, rho, "js")
            hist["disc_loss"][k] = disc.loss_
            hist["success"][k] = ev.success[starts].mean()
            hist["return"][k] = ev.returns[starts].mean()
            hist["start_success"][k] = mdp.start_dist @ ev.success
            if k == n_iter:
                break                       # the last fit describes the final learner
            r = disc.reward(self.reward)
            # An absorbed state collects its (action-independent) reward at every later step.
            v_term = r.mean(axis=1) / (1.0 - gamma) if self.absorbing else None
            best = soft_value_iteration(model, r, temperature=lam, tol=1e-8,
                                        terminal_values=v_term, initial_values=values)
            soft, values = best.policy, best.values
            eta_k = 1.0 / (k + 2) if eta is None else eta
            pi = (1.0 - eta_k) * pi + eta_k * soft
        self.policy_ = pi
        self.discriminator_ = disc
        self.reward_ = disc.reward(self.reward)
        self.expert_occupancy_ = rho_e
        self.occupancy_ = rho
        self.history_ = hist
        return self


def _with_gamma(mdp, gamma):
    """A shallow copy of ``mdp`` with another discount (same dynamics and rewards)."""
    new = mdp.with_rewards(mdp.reward)
    new.gamma = gamma
    return new
