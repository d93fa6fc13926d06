"""Tests of the compounding-error machinery and re-runs of the cloning page's claims.

Known answers and oracles first (closed forms, hand computations, a dense brute force); then
the claims of book/behavioural_cloning on seeds other than the page's.
"""

import numpy as np
import pytest

from companion import one_blas_thread
from companion.core.demos import Demonstrations
from companion.methods.compounding import (
    clone_policy,
    cost_gap,
    expected_cost,
    expert_error,
    fit_loglog_slope,
    gap_curve,
    history_features,
    lift_to_history,
    with_previous_action,
)
from companion.studies.behavioural_cloning import (
    CloningProtocol,
    compounding_experiment,
    history_input,
    more_demonstrations,
    noise_injection,
    recovery_demonstrations,
    run_protocol,
)
from companion.worlds.corridor import FORWARD, LEFT, RIGHT, Corridor
from companion.worlds.gridworld import GridWorld

# Seeds the page does not use (it uses 0..19).
CLAIM_SEEDS = [101, 102, 103, 104]
HORIZONS = np.unique(np.round(np.geomspace(5, 500, 21)).astype(int))


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    # Tiny problems: BLAS threads only add overhead on a shared machine.
    with one_blas_thread():
        yield


def slip_policy(c, e, recover=0.0):
    """Slip with probability e on the rope; climb back with probability ``recover``."""
    pi = np.zeros((c.n_states, 3))
    pi[:, FORWARD] = 1.0 - recover
    pi[c.offset < 0, RIGHT] = recover
    pi[c.offset > 0, LEFT] = recover
    pi[c.rope_states] = [1 - e, e / 2, e / 2]
    return pi


# --------------------------------------------------------------------------- exact measures
def test_expected_cost_known_answers():
    c = Corridor(length=4)
    assert expected_cost(c, c.expert_policy(), [0, 3, 100]).tolist() == [0.0, 0.0, 0.0]
    assert expected_cost(c, np.full(c.n_states, LEFT), [0, 3, 100]).tolist() == [0.0, 3.0, 100.0]
    # One slip at most: from the rope, left then (held at the edge) forward.
    assert expected_cost(c, np.full(c.n_states, LEFT), 2, start=c.to_state(0, 0)).tolist() == [2.0]


def test_expected_cost_on_a_general_mdp_matches_dense_recursion():
    world = GridWorld((3, 3), traps=[(1, 1)])          # terminal states and entering rewards
    mdp = world.with_rewards(np.clip(-world.state_reward, 0, 1))   # a cost in [0, 1] as -reward
    rng = np.random.default_rng(3)
    pi = rng.dirichlet(np.ones(4), size=mdp.n_states)
    P, cost = mdp.to_dense(), 0.0 - mdp.reward
    d, total = mdp.start_dist.copy(), 0.0
    for _ in range(7):
        d = d * ~mdp.terminal
        total += np.sum(d[:, None] * pi * cost)
        d = np.einsum("s,sa,sat->t", d, pi, P)
    assert np.isclose(expected_cost(mdp, pi, [7])[0], total, rtol=1e-12)


def test_expert_error_constant_and_state_dependent():
    c = Corridor(length=2, start=0)
    expert = c.expert_policy()
    pi = np.eye(3)[expert].copy()
    # Errors 0.1 at rope position 0 and 0.3 at position 1; the expert alternates 0, 1, 0, ...
    for pos, e in [(0, 0.1), (1, 0.3)]:
        pi[c.to_state(pos, 0)] = [1 - e, e, 0.0]
    pi[c.ground_states] = [1.0, 0.0, 0.0]             # wrong everywhere the expert never goes
    assert np.allclose(expert_error(c, pi, expert, [1, 2, 3, 4]), [0.1, 0.2, 0.5 / 3, 0.2])


def test_cost_gap_of_a_never_recovering_slip_and_its_bounds():
    c = Corridor(length=3)
    e = 0.002
    curve = gap_curve(c, slip_policy(c, e), c.expert_policy(), HORIZONS)
    T = HORIZONS.astype(float)
    assert np.allclose(curve.gaps, T - (1 - e) * (1 - (1 - e) ** T) / e, rtol=1e-10)
    assert np.allclose(curve.epsilons, e) and curve.epsilon == pytest.approx(e)
    assert np.allclose(curve.linear_bound, T * e)
    assert np.allclose(curve.quadratic_bound, T ** 2 * e)
    assert np.allclose(curve.sharp_bound, T * (T + 1) / 2 * e)       # constant eps_t
    assert np.all(curve.gaps <= curve.sharp_bound + 1e-12) and curve.under_bound
    assert 1.85 < curve.slope < 2.0


def test_sharp_bound_with_time_varying_error():
    c = Corridor(length=2, start=0)
    pi = np.eye(3)[c.expert_policy()].copy()
    pi[c.to_state(0, 0)] = [0.9, 0.1, 0.0]          # errs only at even steps
    curve = gap_curve(c, pi, c.expert_policy(), [1, 2, 3], saturation=10.0)
    eps_t = np.array([0.1, 0.0, 0.1])
    want = [sum((T - t) * eps_t[t] for t in range(T)) for T in (1, 2, 3)]
    assert np.allclose(curve.sharp_bound, want)
    assert np.all(curve.gaps <= curve.sharp_bound + 1e-12)


def test_gap_curve_rejects_costs_outside_unit_interval():
    c = Corridor(length=2)
    big = c.with_rewards(-2.0 * c.cost)
    with pytest.raises(ValueError, match="costs"):
        gap_curve(big, c.expert_policy(), c.expert_policy(), [5, 10])


def test_cost_gap_accepts_any_policy_and_stochastic_expert():
    c = Corridor(length=3)
    pi = slip_policy(c, 0.1, recover=0.5)
    assert np.allclose(cost_gap(c, pi, np.eye(3)[c.expert_policy()], [4]),
                       expected_cost(c, pi, [4]))


# --------------------------------------------------------------------------- slope fit
def test_fit_loglog_slope_exact_power_law_and_ranges():
    T = np.array([2, 4, 8, 16, 32, 64])
    fit = fit_loglog_slope(T, 3.0 * T ** 1.5)
    assert fit.slope == pytest.approx(1.5) and fit.intercept == pytest.approx(np.log(3.0))
    assert fit.n_points == 6 and fit.t_range == (2, 64)
    assert np.allclose(fit.predict(T), 3.0 * T ** 1.5)
    fit = fit_loglog_slope(T, 3.0 * T ** 1.5, epsilon=0.01, saturation=0.2)
    assert fit.t_range == (2, 16)
    fit = fit_loglog_slope(T, 3.0 * T ** 1.5, t_min=4, t_max=32)
    assert fit.t_range == (4, 32)
    gaps = T ** 2.0
    gaps[0] = 0.0                                   # a zero gap cannot go on log axes
    assert fit_loglog_slope(T, gaps).t_range == (4, 64)


def test_fit_loglog_slope_validation():
    T = [5, 10, 20]
    with pytest.raises(ValueError, match="gaps"):
        fit_loglog_slope(T, [1.0, 2.0])
    with pytest.raises(ValueError, match="saturation"):
        fit_loglog_slope(T, [1.0, 2.0, 4.0], saturation=0.0)
    with pytest.raises(ValueError, match="epsilon"):
        fit_loglog_slope(T, [1.0, 2.0, 4.0], epsilon=[0.1, 0.1])
    with pytest.raises(ValueError, match="epsilon"):
        fit_loglog_slope(T, [1.0, 2.0, 4.0], epsilon=-0.1)
    with pytest.raises(ValueError, match="fewer than two"):
        fit_loglog_slope(T, [1.0, 2.0, 4.0], epsilon=0.05)
    with pytest.raises(ValueError, match="horizons"):
        fit_loglog_slope([0, 5, 10], [1.0, 2.0, 4.0])


def test_measure_validation():
    c = Corridor(length=2)
    expert = c.expert_policy()
    with pytest.raises(TypeError, match="mdp"):
        expected_cost("corridor", expert, [5])
    with pytest.raises(ValueError, match="horizons"):
        expected_cost(c, expert, [-1])
    with pytest.raises(ValueError, match="horizons"):
        expert_error(c, expert, expert, [0])
    with pytest.raises(ValueError, match="expert"):
        expert_error(c, expert, np.eye(3)[expert], [5])
    with pytest.raises(ValueError, match="expert"):
        expert_error(c, expert, expert[:3], [5])
    with pytest.raises(ValueError, match="policy"):
        expected_cost(c, np.ones((c.n_states, 3)), [5])
    with pytest.raises(ValueError, match="start"):
        expected_cost(c, expert, [5], start=99)


# --------------------------------------------------------------------------- history
def test_previous_action_mdp_preserves_costs_of_history_free_policies():
    c = Corridor(length=3, width=2)
    h = with_previous_action(c)
    assert h.n_states == c.n_states * 4 and h.n_actions == 3
    pi = np.random.default_rng(0).dirichlet(np.ones(3), size=c.n_states)
    assert np.allclose(expected_cost(h, lift_to_history(pi, 3), [1, 6, 40]),
                       expected_cost(c, pi, [1, 6, 40]))
    # Every successor remembers the action that led to it.
    assert np.all(h.next_states[:, :, 0] % 4 == np.arange(3)[None, :])
    assert np.allclose(h.start_dist[3::4], c.start_dist)


def test_history_features_are_a_one_hot_of_the_pair():
    phi = np.eye(2)                                  # two observations
    feats = history_features(phi, n_actions=2)
    assert feats.shape == (6, 6)
    assert np.array_equal(feats, np.eye(6))
    with pytest.raises(ValueError, match="features"):
        history_features(np.ones(3), 2)


def test_clone_policy_validation():
    c = Corridor(length=3)
    one_class = Demonstrations.from_pairs([1, 4], [0, 0])
    with pytest.raises(ValueError, match="single action"):
        clone_policy(one_class, c.lateral_features(), 3)
    with pytest.raises(TypeError, match="demos"):
        clone_policy([1, 4], c.lateral_features(), 3)


def test_protocol_validation():
    with pytest.raises(ValueError, match="observation"):
        CloningProtocol(observation="camera")
    with pytest.raises(ValueError, match="n_episodes"):
        CloningProtocol(n_episodes=0)
    with pytest.raises(ValueError, match="label_noise"):
        CloningProtocol(label_noise=2.0)
    with pytest.raises(ValueError, match="recovery_episodes"):
        CloningProtocol(previous_action=True, recovery_episodes=3)
    with pytest.raises(TypeError, match="corridor"):
        run_protocol(GridWorld(), CloningProtocol())
    with pytest.raises(TypeError, match="protocol"):
        run_protocol(Corridor(), {"n_episodes": 3})
    with pytest.raises(ValueError, match="factor"):
        more_demonstrations(Corridor(), [0], factor=0)
    with pytest.raises(ValueError, match="horizon"):
        noise_injection(Corridor(), [0], horizon=0)
    with pytest.raises(TypeError, match="baseline_from"):
        noise_injection(Corridor(), [0], baseline_from=(1.0, 0.1))
    earlier = more_demonstrations(Corridor(length=3), [0], horizon=5, factor=1)
    with pytest.raises(ValueError, match="baseline_from"):
        noise_injection(Corridor(length=3), [1], horizon=5, baseline_from=earlier)


# --------------------------------------------------------------------------- the page's claims
def test_clone_does_on_the_ground_what_it_does_on_the_rope():
    for seed in CLAIM_SEEDS[:2]:
        run = run_protocol(Corridor(), CloningProtocol(), seed)
        assert run.n_ground_pairs == 0
        rope = run.policy[run.mdp.rope_states[0]]
        assert np.allclose(run.policy, rope, atol=1e-6)
        assert rope[FORWARD] > 0.99


@pytest.mark.parametrize("seed", CLAIM_SEEDS)
def test_cloning_gap_grows_quadratically_and_respects_the_bound(seed):
    curve = compounding_experiment(Corridor(), HORIZONS, seed=seed)
    assert 1.7 <= curve.slope <= 2.3
    assert curve.slope < 2.0                                      # "just under 2"
    assert curve.fit.n_points >= 5
    assert curve.under_bound                                      # gap <= T^2 eps
    assert np.all(curve.gaps <= curve.sharp_bound + 1e-9)         # gap <= sum_t (T-t+1) eps_t
    assert np.all(curve.gaps > curve.linear_bound)                # and above T eps
    # Before saturation the tightrope nearly attains the sharp bound (the page: at least 0.95
    # of it up to the bend), while the gap stays below 0.6 T^2 eps (T(T+1)/2 <= 0.6 T^2, T >= 5).
    assert np.all(curve.gaps[curve.fit.mask] >= 0.95 * curve.sharp_bound[curve.fit.mask])
    assert np.max(curve.gaps / curve.quadratic_bound) < 0.6
    assert 0.0005 < curve.epsilon < 0.005


def test_remedies_on_other_seeds():
    c = Corridor()
    seeds = CLAIM_SEEDS[:3]
    more = more_demonstrations(c, seeds, horizon=100, factor=10)
    assert 0.7 <= more.ratio <= 1.5 and np.all(more.ground_pairs == 0)
    assert np.std(more.gaps) < np.std(more.baseline_gaps)
    dart = noise_injection(c, seeds, horizon=100, noise=0.2, baseline_from=more)
    assert dart.ratio < 0.1 and np.all(dart.ground_pairs > 0)
    rec = recovery_demonstrations(c, seeds, horizon=100, n_recovery=20, baseline_from=more)
    assert rec.ratio < 0.1 and np.all(rec.gaps < rec.baseline_gaps)
    hist = history_input(c, seeds, horizon=100, noise=0.2)
    assert 0.35 <= hist.ratio <= 0.7 and np.all(hist.gaps < hist.baseline_gaps)


def test_remedied_clones_grow_linearly_and_history_alone_does_not_help():
    c = Corridor()
    seed = CLAIM_SEEDS[-1]
    for protocol in (CloningProtocol(injected_noise=0.2), CloningProtocol(recovery_episodes=20)):
        curve = compounding_experiment(c, HORIZONS, seed=seed, protocol=protocol)
        assert 0.9 <= curve.slope <= 1.1
        assert np.all(curve.gaps <= 1.2 * curve.linear_bound)     # one step per slip
        assert np.all(curve.gaps >= 0.8 * curve.linear_bound)
    alone = compounding_experiment(c, HORIZONS, seed=seed,
                                   protocol=CloningProtocol(observation="contact", previous_action=True))
    assert 1.7 <= alone.slope <= 2.3


def test_gridworld_accuracy_does_not_predict_success():
    """The page's gridworld claims, re-run on seeds 200..219 (the page uses 0..49)."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.tree import DecisionTreeClassifier

    from companion.core.demos import collect_demonstrations
    from companion.core.evaluation import action_accuracy
    from companion.core.planning import value_iteration
    from companion.methods.cloning import PenalisedOneVsRest, TiedKNeighborsClassifier
    from companion.studies.gridworld_demo import cloning_sweep
    from companion.worlds.features import onehot_states, row_col_onehot
    from companion.worlds.gridworld import source_gridworld

    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    seeds = range(200, 220)
    data = [collect_demonstrations(world, expert, 40, np.random.default_rng([s, 40]),
                                   epsilon=0.15, max_steps=50) for s in seeds]
    ceiling = np.array([action_accuracy(expert, d.states, d.actions) for d in data])
    counts = [np.bincount(d.states * 4 + d.actions, minlength=100).reshape(25, 4) for d in data]
    most = np.array([c.max(axis=1).sum() / c.sum() for c in counts])
    classifiers = {"lr": LogisticRegression(), "tree": DecisionTreeClassifier(random_state=0),
                   "knn": TiedKNeighborsClassifier(n_neighbors=5),
                   "ovr": PenalisedOneVsRest(alpha=0.01)}
    features = {"rc": row_col_onehot(world), "hot": onehot_states(world)}
    acc, succ = {}, {}
    for fname, phi in features.items():
        for cname, clf in classifiers.items():
            sw = cloning_sweep(world, expert, phi, [40], seeds, epsilon=0.15, max_steps=50,
                               classifier=clf)
            acc[cname, fname], succ[cname, fname] = sw.accuracy[0], sw.success[0]
    acc_means = np.array([a.mean() for a in acc.values()])
    full = {k: np.mean(np.isclose(s, 1.0)) for k, s in succ.items()}
    # Accuracy hardly moves between policy classes, within a point of the expert's own ...
    assert acc_means.max() - acc_means.min() < 0.015
    assert np.all(np.abs(acc_means - ceiling.mean()) < 0.012)
    # ... while whether a clone is as good as the expert moves a lot.
    assert max(full.values()) - min(full.values()) > 0.2
    # One-hot cells, penalised one-vs-rest: each cell's most frequent label, so at least the
    # expert's accuracy on every seed, yet as good as the expert on few seeds.
    np.testing.assert_allclose(acc["ovr", "hot"], most)
    assert np.all(acc["ovr", "hot"] >= ceiling - 1e-12)
    assert full["ovr", "hot"] < 0.5
    # scikit-learn's logistic regression on rows and columns never matches the expert, and the
    # two linear classes match it on fewer seeds there than the tree and the neighbour vote.
    assert full["lr", "rc"] == 0.0
    assert full["ovr", "rc"] < min(full["tree", "rc"], full["knn", "rc"])
    # On rows and columns the neighbour vote does best; the runner-up there (the tree on the
    # page, within 0.009) is compared on 100 fresh seeds (0.930 against 0.921).
    more = range(300, 400)
    best = cloning_sweep(world, expert, features["rc"], [40], more, epsilon=0.15, max_steps=50,
                         classifier=classifiers["knn"]).success[0].mean()
    runner_up = cloning_sweep(world, expert, features["rc"], [40], more, epsilon=0.15,
                              max_steps=50, classifier=classifiers["tree"]).success[0].mean()
    assert best > runner_up + 0.005
