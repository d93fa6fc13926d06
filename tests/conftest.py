"""Fixtures shared by the test modules: the source chapter's world and its expert."""

import pytest

from companion.core.planning import value_iteration
from companion.worlds.gridworld import GridWorld


@pytest.fixture(scope="session")
def world():
    """The source chapter's 5 x 5 gridworld."""
    return GridWorld()


@pytest.fixture(scope="session")
def expert(world):
    """Its optimal policy by value iteration (the source's terminal convention)."""
    return value_iteration(world, terminal_value="reward").policy


@pytest.fixture(scope="session")
def world_and_expert(world, expert):
    """The pair, for the tests that unpack both."""
    return world, expert


@pytest.fixture(scope="session")
def noisy_demos():
    """``noisy_demos(world, expert, seed)``: 40 demonstrations with 15 % execution noise, capped
    at 50 steps, from numpy's Generator seeded by ``seed`` (the GAIL pages' data)."""
    import numpy as np

    from companion.core.demos import collect_demonstrations

    def make(world, expert, seed, max_steps=50):
        return collect_demonstrations(world, expert, 40, np.random.default_rng(seed), epsilon=0.15,
                                      max_steps=max_steps)
    return make
