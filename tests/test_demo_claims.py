"""The claims the gridworld demo page makes about its seed sweep, re-checked on other seeds.

The page runs 200 seeds (0-199); here 40 different seeds (1000-1039) must lead to the same
conclusions, so that they are properties of the method and not of one lucky draw.
"""

import numpy as np
import pytest

from companion.studies.gridworld_demo import cloning_sweep
from companion.features import row_col_onehot
from companion.worlds.gridworld import source_gridworld
from companion.planning import value_iteration

BUDGETS = [5, 10, 20, 40, 80, 160]


# 40 seeds, not more: the sweep is this module's whole cost (240 clones). The tightest claims
# are the mean-accuracy spread (< 0.02) and the success gain from 10 to 160 episodes (> 0.05).
# On seeds 1000-1039 they are 0.013 and 0.084 (on 1000-1059: 0.009 and 0.089); every other
# window of 40 consecutive seeds of 1000-1059 we tried (1010-1049, 1020-1059) keeps them
# below 0.014 and above 0.063. Windows of 30 do not: on 1030-1059 the spread is 0.0199.
SEEDS = range(1000, 1040)


@pytest.fixture(scope="module")
def sweep():
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    return cloning_sweep(world, expert, row_col_onehot(world), BUDGETS, seeds=SEEDS,
                         epsilon=0.15, max_steps=50)


def test_more_data_raises_mean_success(sweep):
    mean = sweep.success.mean(axis=1)
    assert mean[BUDGETS.index(160)] > mean[BUDGETS.index(10)] + 0.05
    assert mean[BUDGETS.index(40)] > mean[BUDGETS.index(10)]


def test_more_data_removes_bad_draws(sweep):
    q10 = np.quantile(sweep.success, 0.1, axis=1)
    assert q10[BUDGETS.index(40)] > q10[BUDGETS.index(10)] + 0.1


def test_gap_does_not_close(sweep):
    # At the largest budget the clones stay below the expert and almost none matches it.
    big = sweep.success[BUDGETS.index(160)]
    assert sweep.expert_success == 1.0
    assert big.mean() < sweep.expert_success - 0.05
    assert np.mean(big == 1.0) <= 0.05
    assert np.mean(np.isclose(big, 21 / 23)) >= 0.9


def test_action_accuracy_is_blind_to_task_success(sweep):
    acc = sweep.accuracy.mean(axis=1)
    succ = sweep.success.mean(axis=1)
    assert acc.max() - acc.min() < 0.02              # the proxy barely moves ...
    assert succ.max() - succ.min() > 0.05            # ... while the task measure does
    assert np.all((acc > 0.85) & (acc < 0.92))


def test_sweep_validates_arguments():
    world = source_gridworld()
    expert = value_iteration(world).policy
    phi = row_col_onehot(world)
    with pytest.raises(ValueError, match="n_episodes"):
        cloning_sweep(world, expert, phi, [0, 5], seeds=[0])
    with pytest.raises(ValueError, match="seeds"):
        cloning_sweep(world, expert, phi, [5], seeds=[])
    with pytest.raises(ValueError, match="epsilon"):
        cloning_sweep(world, expert, phi, [5], seeds=[0], epsilon=2.0)
    with pytest.raises(TypeError, match="mdp"):
        cloning_sweep("world", expert, phi, [5], seeds=[0])
    with pytest.raises(ValueError, match="seeds must be non-negative"):
        cloning_sweep(world, expert, phi, [5], seeds=[0, -1])
    with pytest.raises(TypeError, match="instance"):
        cloning_sweep(world, expert, phi, [5], seeds=[0], classifier=type(phi))
    with pytest.raises(ValueError, match="expert"):
        cloning_sweep(world, expert[:5], phi, [5], seeds=[0])
