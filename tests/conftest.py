"""Fixtures shared by the test modules: the source chapter's world and its expert."""

import pytest

from companion.worlds.gridworld import GridWorld
from companion.planning import value_iteration


@pytest.fixture(scope="session")
def world():
    """The source chapter's 5 x 5 gridworld."""
    return GridWorld()


@pytest.fixture(scope="session")
def expert(world):
    """Its optimal policy by value iteration (the source's terminal convention)."""
    return value_iteration(world, terminal_value="reward").policy
