"""Re-checks of the comparison page's exercise solutions on data sets the page does not use
(the exercises use gridworld seeds 0-2; these tests use 300 and 301). As on the page, GAIL is
fitted for 10 iterations and DAgger for one round, since no claim is about them.
"""

import pytest

from companion import one_blas_thread
from companion.studies.comparison import suboptimal_experts, transfer, transfer_worlds

SEEDS = [300, 301]
FAST = dict(gail_iter=10, dagger_rounds=1)


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    with one_blas_thread():
        yield


def test_exercise_2_noisier_demonstrator():
    hot = suboptimal_experts(SEEDS, temperature=4.0, n_episodes=20, **FAST)
    m = hot.mean()
    d = hot.demonstrator["success"]
    plan = hot.success[hot.methods.index("Apprenticeship: plan on its reward")]
    assert plan.min() > 0.999 > d
    assert d - 0.15 < m["Cloning, sampled"] < d


def test_exercise_3_more_slippery_floor():
    worlds = transfer_worlds(slip=0.4)
    steep = transfer(SEEDS, worlds={k: worlds[k] for k in ("source", "slip")}, **FAST)
    m = dict(zip(steep.methods, steep.mean()[steep.worlds.index("slip")]))
    assert m["MaxEnt, one-hot reward: plan"] < m["Cloning, sampled"] - 0.1
    assert m["Apprenticeship: plan on its reward"] > 0.99
