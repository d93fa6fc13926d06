"""Numbers of the correctness review (issue 13) on the IRL pages, asserted."""

import pytest

from companion.planning import value_iteration
from companion.studies.irl_ambiguity import constant_window, exit_constant, loiter_constant
from companion.worlds.gridworld import source_gridworld


def test_item7_exact_window_of_harmless_constants():
    # irl_ambiguity: the window is [-5.043, 12/19], not the 0.05 grid's [-5.00, 0.60].
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    window = constant_window(world, expert)
    assert window.upper == pytest.approx(12 / 19, abs=1e-6)
    assert window.lower == pytest.approx(-5.043, abs=5e-4)
    assert window.lower == pytest.approx(exit_constant(10.0, -10.0, -0.1, 0.95, 5), abs=1e-6)
    # the upper end solves 10 + c = (c - 0.1) / (1 - gamma)
    c = loiter_constant(10.0, -0.1, 0.95)
    assert 10 + c == pytest.approx((c - 0.1) / (1 - 0.95))
