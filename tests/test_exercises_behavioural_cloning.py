"""The claims of the behavioural cloning page's exercise solutions, re-checked on other seeds.

The page's solutions use seed 0 of the tightrope protocol; here seeds 1 and 2 must lead to the
same conclusions, and the algebra of the derivations is checked numerically.
"""

import numpy as np
import pytest
from sklearn.tree import DecisionTreeClassifier

from companion.methods.compounding import gap_curve
from companion.studies.behavioural_cloning import CloningProtocol, compounding_experiment, run_protocol
from companion.worlds.corridor import Corridor

HORIZONS = np.unique(np.round(np.geomspace(5, 500, 21)).astype(int))
SHORT = np.unique(np.round(np.geomspace(1, 500, 31)).astype(int))
SEEDS = (1, 2)


@pytest.fixture(scope="module")
def corridor():
    return Corridor(length=10, width=1)


def test_ex1_slip_probability_at_t_eps_one_tenth_is_about_one_tenth(corridor):
    for seed in SEEDS:
        eps = compounding_experiment(corridor, HORIZONS, seed=seed).epsilon
        t_bend = 0.1 / eps
        slip = 1 - (1 - eps) ** t_bend
        assert 0.09 < slip < 0.1
        assert np.log(2) / -np.log1p(-eps) > 5 * t_bend      # one half only much later


def test_ex2_constants():
    rng = np.random.default_rng(0)
    for T in (1, 7, 50):
        eps = rng.uniform(0, 0.01)
        l1_route = sum(eps + 2 * (t - 1) * eps for t in range(1, T + 1))
        tv_route = sum(eps + (t - 1) * eps for t in range(1, T + 1))
        assert np.isclose(l1_route, T ** 2 * eps)
        assert np.isclose(tv_route, T * (T + 1) * eps / 2)
        eps_t = np.zeros(T)
        eps_t[0] = T * eps                         # all the error on the first step
        middle = sum((T - t + 1) * eps_t[t - 1] for t in range(1, T + 1))
        assert np.isclose(eps_t.mean(), eps) and np.isclose(middle, T ** 2 * eps)


def test_ex3_a_tree_also_answers_on_the_ground_as_on_the_rope(corridor):
    rope, ground = corridor.to_state(0, 0), corridor.to_state(0, -1)
    for seed in SEEDS:
        run = run_protocol(corridor, CloningProtocol(), seed=seed,
                           classifier=DecisionTreeClassifier(random_state=0))
        curve = gap_curve(run.mdp, run.policy, run.expert, HORIZONS, saturation=0.1)
        assert np.allclose(run.policy[ground], run.policy[rope])
        assert curve.slope > 1.8 and curve.under_bound


def test_ex4_ten_times_the_label_noise(corridor):
    rope = corridor.to_state(0, 0)
    late = SHORT >= 250
    for seed in SEEDS:
        run = run_protocol(corridor, CloningProtocol(label_noise=0.03), seed=seed)
        curve = gap_curve(run.mdp, run.policy, run.expert, SHORT, saturation=0.1)
        assert abs(curve.epsilon - 0.02) < 0.005
        assert curve.under_bound
        assert curve.gaps[-1] > 500 * curve.epsilon
        # long after the bend each step costs about two thirds: the long-run share of steps
        # on the ground, (r + 1/r) / (1 + r + 1/r) with r = p_left / p_right
        per_step = np.polyfit(SHORT[late], curve.gaps[late], 1)[0]
        r = run.policy[rope, 1] / run.policy[rope, 2]
        share = (r + 1 / r) / (1 + r + 1 / r)
        assert abs(per_step - 2 / 3) < 0.05 and abs(per_step - share) < 0.005
        assert share >= 2 / 3 - 1e-12
