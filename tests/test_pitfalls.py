"""Tests of companion.studies.pitfalls: hand-built transition tables, exact oracles, input checks, and
re-runs of the practical-guidance page's claims on seeds the page does not use.

The page (book/pitfalls) uses seeds 0-19 for all three studies; these tests use 100 and up.
"""

import itertools

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.tree import DecisionTreeClassifier

from companion import one_blas_thread
from companion.core.demos import collect_demonstrations, rollout
from companion.core.evaluation import evaluate_policy
from companion.core.occupancy import state_visitation
from companion.core.planning import value_iteration
from companion.methods.cloning import TieBreakingLogisticRegression, TiedKNeighborsClassifier
from companion.studies.gridworld_demo import cloning_sweep
from companion.studies.pitfalls import causal_confusion_study, clone_ceiling_study, hidden_state_study
from companion.worlds.braking_road import BRAKE, DRIVE, BrakingRoad
from companion.worlds.cue_maze import CueMaze
from companion.worlds.features import row_col_onehot
from companion.worlds.gridworld import source_gridworld
from companion.worlds.shortcut import shortcut_worlds

SEEDS = list(range(100, 110))


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    with one_blas_thread():
        yield


# ============================================================================ policy classes
def test_tied_neighbours_do_not_depend_on_order_or_rounding():
    """Ten pairs in one cell, six labelled 1 and four 0: the five nearest of scikit-learn's rule
    are five of the ten, picked by the order of the data and the last bits of the features;
    counting every pair tied with the fifth, the vote is 6 to 4 whatever the order."""
    from sklearn.neighbors import KNeighborsClassifier
    x = np.r_[np.zeros((10, 2)), np.ones((3, 2))]
    y = np.r_[[1] * 6 + [0] * 4, [2] * 3]
    rng = np.random.default_rng(0)
    plain = set()
    for _ in range(20):
        order = rng.permutation(len(y))
        moved = x[order] * (1 + 1e-12 * rng.uniform(-1, 1, x.shape))
        tied = TiedKNeighborsClassifier(n_neighbors=5).fit(moved, y[order])
        assert tied.predict([[0.0, 0.0]]).tolist() == [1]
        np.testing.assert_allclose(tied.predict_proba([[0.0, 0.0]]), [[0.4, 0.6, 0.0]])
        plain.add(float(KNeighborsClassifier(n_neighbors=5).fit(moved, y[order])
                        .predict_proba([[0.0, 0.0]])[0, 1]))
    assert len(plain) > 1                        # the plain rule's vote depends on the order
    # a tied vote goes to the lowest class
    two = TiedKNeighborsClassifier(n_neighbors=2).fit([[0.0], [0.0]], [3, 1])
    assert two.predict([[0.0]]).tolist() == [1]
    with pytest.raises(NotFittedError, match="not fitted"):
        TiedKNeighborsClassifier().predict([[0.0]])
    with pytest.raises(ValueError, match="one label per row"):
        TiedKNeighborsClassifier().fit(np.zeros((3, 1)), [0, 1])


def test_page_claims_policy_classes_on_other_seeds():
    """Lesson 1: on the same row and column indicators the neighbour rule has the lowest label
    accuracy of the three classes and the highest success rate; and none of the three depends
    on the last bits of the features."""
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    phi = row_col_onehot(world)
    seeds = range(100, 120)
    acc, succ = [], []
    for clf in (TieBreakingLogisticRegression(C=100.0, solver="newton-cg", tol=1e-8),
                DecisionTreeClassifier(random_state=0), TiedKNeighborsClassifier(n_neighbors=5)):
        sw = cloning_sweep(world, expert, phi, [40], seeds, epsilon=0.15, max_steps=50,
                           classifier=clf)
        u = np.random.default_rng(1).uniform(-1, 1, phi.shape)
        again = cloning_sweep(world, expert, phi * (1 + 1e-12 * u), [40], seeds, epsilon=0.15,
                              max_steps=50, classifier=clf)
        np.testing.assert_array_equal(again.accuracy, sw.accuracy)
        np.testing.assert_allclose(again.success, sw.success, atol=1e-9)
        acc.append(sw.accuracy.mean())
        succ.append(sw.success.mean())
    assert acc[2] < min(acc[:2]) and succ[2] > max(succ[:2]) + 0.01


# ============================================================================ the cue maze
def test_cue_maze_transition_table_by_hand():
    maze = CueMaze(length=1)
    # States: (left, 0), (left, 1), (right, 0), (right, 1), correct, wrong, dead end.
    expected = [[1, 1, 1], [6, 4, 5], [3, 3, 3], [6, 5, 4], [4, 4, 4], [5, 5, 5], [6, 6, 6]]
    assert maze.next_states[:, :, 0].tolist() == expected
    assert maze.is_deterministic
    assert maze.terminal.tolist() == [False] * 4 + [True] * 3
    assert np.flatnonzero(maze.goals).tolist() == [maze.CORRECT] == [4]
    assert maze.start_dist.tolist() == [0.5, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0]
    assert maze.state_reward.tolist() == [0.0, 0.0, 0.0, 0.0, 1.0, -1.0, -1.0]
    assert maze.cue.tolist() == [0, 0, 1, 1, -1, -1, -1]
    assert maze.cell.tolist() == [0, 1, 0, 1, -1, -1, -1]


def test_cue_maze_corridor_is_one_way_and_junction_exits():
    maze = CueMaze(length=3)
    for cue in (0, 1):
        for cell in range(3):
            s = maze.to_state(cue, cell)
            assert set(maze.next_states[s, :, 0].tolist()) == {maze.to_state(cue, cell + 1)}
    left, right = maze.junction_states
    assert maze.next_states[left, :, 0].tolist() == [maze.DEAD_END, maze.CORRECT, maze.WRONG]
    assert maze.next_states[right, :, 0].tolist() == [maze.DEAD_END, maze.WRONG, maze.CORRECT]


@pytest.mark.parametrize("length", [1, 2, 5])
def test_cue_maze_expert_always_succeeds(length):
    maze = CueMaze(length=length)
    ev = evaluate_policy(maze, maze.expert_policy(), starts=maze.start_states, max_steps=length + 2)
    assert ev.success.tolist() == [1.0, 1.0]


def test_observation_hides_the_cue_after_the_first_cell():
    maze = CueMaze(length=4)
    obs = maze.observation_features()
    assert not np.array_equal(obs[maze.to_state(0, 0)], obs[maze.to_state(1, 0)])
    for cell in range(1, 5):
        np.testing.assert_array_equal(obs[maze.to_state(0, cell)], obs[maze.to_state(1, cell)])
    mem = maze.memory_features()
    assert not np.array_equal(mem[maze.junction_states[0]], mem[maze.junction_states[1]])


@pytest.mark.parametrize("lags", range(0, 6))
def test_window_contains_the_cue_at_the_fork_iff_long_enough(lags):
    maze = CueMaze(length=4)
    w = maze.window_features(lags)
    assert w.shape == (maze.n_states, (lags + 1) * 7)
    left, right = maze.junction_states
    assert np.array_equal(w[left], w[right]) == (lags < 4)
    # Block j of a corridor state is the observation j cells back, zeros before the start.
    obs = maze.observation_features()
    s = maze.to_state(1, 2)
    for j in range(lags + 1):
        block = w[s, 7 * j: 7 * (j + 1)]
        expected = obs[s - j] if j <= 2 else np.zeros(7)
        np.testing.assert_array_equal(block, expected)


def _best_success_over_all_policies(maze, phi):
    """Brute force: every deterministic policy that is a function of the feature row."""
    live = maze.nonterminal_states
    rows, inverse = np.unique(phi[live], axis=0, return_inverse=True)
    best = 0.0
    for choice in itertools.product(range(maze.n_actions), repeat=len(rows)):
        pol = np.zeros(maze.n_states, dtype=int)
        pol[live] = np.asarray(choice)[inverse.ravel()]
        ev = evaluate_policy(maze, pol, starts=maze.start_states, max_steps=maze.length + 2)
        best = max(best, ev.success_rate)
    return best


def test_no_policy_of_the_present_observation_beats_chance():
    maze = CueMaze(length=2)
    assert _best_success_over_all_policies(maze, maze.observation_features()) == 0.5
    assert _best_success_over_all_policies(maze, maze.window_features(1)) == 0.5
    assert _best_success_over_all_policies(maze, maze.window_features(2)) == 1.0
    assert _best_success_over_all_policies(maze, maze.memory_features()) == 1.0


def test_page_claims_hidden_state_on_other_seeds():
    maze = CueMaze(length=4)
    maps = {"now": maze.observation_features(), "previous": maze.window_features(1),
            "three back": maze.window_features(3), "four back": maze.window_features(4),
            "memory": maze.memory_features()}
    study = hidden_state_study(maze, maps, [20, 100], SEEDS)
    assert study.expert_success == 1.0
    for name in ("now", "previous", "three back"):
        m = study.index(name)
        assert np.all(study.success[m] == 0.5)              # exactly chance at the fork
        np.testing.assert_allclose(study.stochastic_success[m], 0.5, atol=1e-12)
        # The fork's two states are indistinguishable: same predicted probabilities.
        np.testing.assert_allclose(study.fork_probs[m, :, :, 0], study.fork_probs[m, :, :, 1])
    for name in ("four back", "memory"):
        assert np.all(study.success[study.index(name)] == 1.0)
    with pytest.raises(ValueError, match="name"):
        study.index("nope")


# ============================================================================ the braking road
def test_braking_road_transition_table_by_hand():
    road = BrakingRoad(length=3, brake_steps=2, reaction=(2, 3), stretch=1)
    # Rows (d, k): (1,0) (1,1) (2,0) (2,1) (3,0) (3,1), crash, halt; columns drive, brake.
    expected = [[6, 6], [6, 7], [0, 1], [0, 7], [2, 3], [2, 7], [6, 6], [7, 7]]
    assert road.next_states[:, :, 0].tolist() == expected
    assert road.start_state == road.to_state(3, 0) == 4
    assert road.distance.tolist() == [1, 1, 2, 2, 3, 3, 0, 0]
    assert road.light.tolist() == [False, True] * 3 + [False, False]
    assert road.state_reward.tolist() == [0.0] * 6 + [-1.0, 1.0]
    assert np.flatnonzero(road.goals).tolist() == [road.HALT]


def test_brake_light_is_the_previous_action():
    road = BrakingRoad()
    live = road.nonterminal_states
    for a in (DRIVE, BRAKE):
        nxt = road.next_states[live, a, 0]
        keep = ~road.terminal[nxt]
        assert np.all(road.light[nxt[keep]] == (a == BRAKE))
    traj = rollout(road, road.expert_policy(), rng=3, max_steps=road.length + 1)
    assert not road.light[traj.states[0]]
    np.testing.assert_array_equal(road.light[traj.states[1:]], traj.actions[:-1] == BRAKE)


@pytest.mark.parametrize("kwargs", [{}, dict(length=10, brake_steps=3, reaction=(3, 7)),
                                    dict(length=5, brake_steps=5, reaction=(5, 5))])
def test_expert_always_halts_and_reacts_uniformly(kwargs):
    road = BrakingRoad(**kwargs)
    pi = road.expert_policy()
    ev = evaluate_policy(road, pi, starts=[road.start_state], max_steps=road.length + 1)
    assert ev.success_rate == pytest.approx(1.0, abs=1e-12)
    # Braking starts at distance d exactly when the state (d - 1, 1) is visited (or the car
    # halts at once when one brake suffices); each reaction distance has probability 1/R.
    low, high = road.reaction
    if road.brake_steps > 1:
        visits = state_visitation(road, pi, horizon=road.length + 1, gamma=1.0)
        onset = np.array([visits[road.to_state(d - 1, 1)] for d in range(2, road.length + 1)])
        expected = np.array([1.0 / (high - low + 1) if low <= d <= high else 0.0
                             for d in range(2, road.length + 1)])
        np.testing.assert_allclose(onset, expected, atol=1e-12)


def test_copying_the_light_never_brakes():
    road = BrakingRoad()
    copycat = road.light.astype(int)                    # brake iff the light is on
    ev = evaluate_policy(road, copycat, starts=[road.start_state], max_steps=road.length + 1)
    assert ev.success_rate == 0.0
    # ... while braking on a stretch the expert brakes in always halts in time.
    on_stretch = np.where(road.distance <= 12, BRAKE, DRIVE)
    assert evaluate_policy(road, on_stretch, starts=[road.start_state]).success_rate == 1.0


def test_features_and_stretch_table():
    road = BrakingRoad()
    phi = road.features()
    assert phi.shape == (road.n_states, 5)
    assert road.feature_names() == ["distance 1-4", "distance 5-8", "distance 9-12",
                                    "distance 13-16", "light"]
    assert road.features(stretch=1, light=False).shape == (road.n_states, 16)
    np.testing.assert_array_equal(phi[road.terminal], 0.0)
    demos = collect_demonstrations(road, road.expert_policy(), 50, rng=7, max_steps=17)
    counts, share = road.stretch_table(demos=demos)
    # The expert never drives with the light off in the two near stretches ...
    assert counts[0, 0] == counts[1, 0] == 0 and np.isnan(share[1, 0])
    # ... and in the data the light on always comes with a brake.
    assert np.all(share[:, 1][counts[:, 1] > 0] == 1.0)
    assert counts.sum() == demos.n_pairs
    table = road.stretch_table(policy=road.light.astype(int))
    assert table.tolist() == [[0, 1]] * 4


def test_page_claims_causal_confusion_on_other_seeds():
    # Five seeds: on all ten (100-109) every equality below holds on every seed, and the
    # light's importance at 100 and 500 pairs is at least 0.837 (bound 0.5), on 100-104 too.
    study = causal_confusion_study(BrakingRoad(), [20, 100, 500], SEEDS[:5])
    assert study.expert_success == pytest.approx(1.0)
    assert np.all(study.confused == 0.0)                # fails at every data size
    assert np.all(study.no_light == 1.0)                # removing the nuisance repairs it
    assert np.all(study.exact == 1.0)                   # so does a legible cause
    assert np.all(study.dagger == 1.0)                  # and on-policy labels
    assert np.all(study.copy_light[1:] == 1.0)          # the clone is the copycat rule
    assert np.all(study.light_importance[1:] > 0.5)
    assert np.all(study.dagger_queries > 0)


# ============================================================================ the ceiling
def test_page_claims_ceiling_on_other_seeds():
    maze, believed = shortcut_worlds()
    teacher = value_iteration(believed).policy
    psi = np.c_[maze.goals, ~maze.terminal & ~maze.walls].astype(float)
    # Three seeds: on six (100-105) the plans on the learned reward beat the teacher by 0.71
    # on every seed and size (bound 0.5) and the goal's weight leads by at least 1.7, the same
    # on the first three; the clones' claims are exact.
    study = clone_ceiling_study(maze, teacher, [2, 10, 50, 200], SEEDS[:3], irl_features=psi)
    assert study.optimal_return > study.teacher_return + 0.5
    assert np.all(study.clone_returns <= study.teacher_return + 1e-9)   # never above the teacher
    np.testing.assert_allclose(study.clone_returns[-1], study.teacher_return)
    assert np.all(study.irl_returns > study.teacher_return + 0.5)       # planning goes past it
    assert np.all(study.irl_weights[..., 0] > study.irl_weights[..., 1])   # goal over a step


def test_ceiling_without_irl():
    maze, believed = shortcut_worlds()
    study = clone_ceiling_study(maze, value_iteration(believed).policy, [5], [100],
                                classifier=DecisionTreeClassifier(random_state=1))
    assert study.irl_returns is None and study.irl_weights is None
    assert study.clone_returns.shape == (1, 1)


# ============================================================================ input checks
@pytest.mark.parametrize("kwargs, match", [
    (dict(length=0), "length"),
    (dict(length=2.0), "length"),
    (dict(gamma=1.0), "gamma"),
])
def test_cue_maze_input_checks(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        CueMaze(**kwargs)


def test_cue_maze_method_checks():
    maze = CueMaze(length=2)
    with pytest.raises(ValueError, match="lags"):
        maze.window_features(-1)
    with pytest.raises(ValueError, match="cue"):
        maze.to_state(2, 0)
    with pytest.raises(ValueError, match="cell"):
        maze.to_state(0, 3)


@pytest.mark.parametrize("kwargs, match", [
    (dict(length=0), "length"),
    (dict(brake_steps=0), "brake_steps"),
    (dict(reaction=(3, 12)), r"reaction\[0\]"),          # below brake_steps: the expert would crash
    (dict(reaction=(10, 9)), r"reaction\[1\]"),
    (dict(reaction=(9, 17)), r"reaction\[1\]"),
    (dict(reaction=9), "reaction"),
    (dict(stretch=0), "stretch"),
])
def test_braking_road_input_checks(kwargs, match):
    with pytest.raises(ValueError, match=match):
        BrakingRoad(**kwargs)


def test_braking_road_method_checks():
    road = BrakingRoad()
    with pytest.raises(ValueError, match="distance"):
        road.to_state(0, 0)
    with pytest.raises(ValueError, match="progress"):
        road.to_state(3, 4)
    with pytest.raises(ValueError, match="stretch"):
        road.features(stretch=0)
    with pytest.raises(ValueError, match="policy"):
        road.stretch_table()
    with pytest.raises(ValueError, match="policy"):
        road.stretch_table(policy=np.zeros(3, dtype=int))
    with pytest.raises(TypeError, match="demos"):
        road.stretch_table(demos=[1, 2])
    with pytest.raises(TypeError, match="rng"):
        road.labeller(rng="seed")


def test_study_input_checks():
    maze, road = CueMaze(length=2), BrakingRoad()
    phi = {"now": maze.observation_features()}
    with pytest.raises(TypeError, match="maze"):
        hidden_state_study(road, phi, [5], [0])
    with pytest.raises(ValueError, match="feature_maps"):
        hidden_state_study(maze, {}, [5], [0])
    with pytest.raises(ValueError, match="feature_maps"):
        hidden_state_study(maze, {"bad": np.zeros((3, 2))}, [5], [0])
    with pytest.raises(ValueError, match="sizes"):
        hidden_state_study(maze, phi, [0], [0])
    with pytest.raises(ValueError, match="seeds must be non-negative"):
        hidden_state_study(maze, phi, [5], [-3])
    from sklearn.tree import DecisionTreeClassifier
    with pytest.raises(TypeError, match="classifier must be a classifier instance"):
        causal_confusion_study(road, [5], [0], classifier=DecisionTreeClassifier)
    with pytest.raises(ValueError, match="seeds"):
        hidden_state_study(maze, phi, [5], [])
    with pytest.raises(TypeError, match="classifier"):
        hidden_state_study(maze, phi, [5], [0], classifier=object())
    with pytest.raises(TypeError, match="road"):
        causal_confusion_study(maze, [5], [0])
    with pytest.raises(ValueError, match="n_rounds"):
        causal_confusion_study(road, [5], [0], n_rounds=0)
    with pytest.raises(ValueError, match="episodes_per_round"):
        causal_confusion_study(road, [5], [0], episodes_per_round=0)
    world, believed = shortcut_worlds()
    teacher = value_iteration(believed).policy
    with pytest.raises(ValueError, match="teacher"):
        clone_ceiling_study(world, teacher[:3], [5], [0])
    with pytest.raises(ValueError, match="teacher"):
        clone_ceiling_study(world, np.ones((world.n_states, 4)) / 4, [5], [0])
    with pytest.raises(ValueError, match="features"):
        clone_ceiling_study(world, teacher, [5], [0], features=np.eye(3))
    with pytest.raises(ValueError, match="irl_features"):
        clone_ceiling_study(world, teacher, [5], [0], irl_features=np.eye(3))
    with pytest.raises(ValueError, match="noise"):
        clone_ceiling_study(world, teacher, [5], [0], noise=1.5)
    with pytest.raises(TypeError, match="mdp"):
        clone_ceiling_study("maze", teacher, [5], [0])
