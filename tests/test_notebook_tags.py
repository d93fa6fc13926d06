"""Cells whose output nbval does not compare, and what they must do instead.

A value that rounding decides by nature (a timing, a long stochastic training run) cannot be
stored and compared digit for digit. Such a cell carries nbval's ``nbval-ignore-output`` tag,
and then it must check its claim itself: the cell holds an ``assert`` within a stated
tolerance. Nothing else is exempt: every other cell's output is compared (``make test``) and
must survive the robustness check (``make robustness``). The list below is every tagged cell
of the book; tagging another cell means adding it here, with its reason.
"""

import ast
from pathlib import Path

import nbformat
import pytest

BOOK = Path(__file__).resolve().parents[1] / "book"
SKIP_TAGS = {"nbval-ignore-output", "nbval-skip", "nbval-raises-exception"}

#: (notebook, index among its code cells) -> why its output is not compared
TAGGED = {
    ("gridworld_demo.ipynb", 10): "exercise 6: how many separable glm fits keep an aliased column "
                                  "is decided by rounding, which is the exercise's point",
}


def _code_cells():
    for path in sorted(BOOK.glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        cells = [c for c in nb.cells if c.cell_type == "code"]
        for i, cell in enumerate(cells):
            yield path.name, i, cell


def _has_assert(source):
    lines = [ln for ln in source.splitlines() if not ln.lstrip().startswith(("%", "!"))]
    tree = ast.parse("\n".join(lines))
    return any(isinstance(node, ast.Assert) for node in ast.walk(tree))


def test_the_tagged_cells_are_the_listed_ones():
    found = {(name, i): sorted(set(cell.metadata.get("tags", [])) & SKIP_TAGS)
             for name, i, cell in _code_cells() if set(cell.metadata.get("tags", [])) & SKIP_TAGS}
    assert set(found) == set(TAGGED), f"tagged cells {sorted(found)} != listed {sorted(TAGGED)}"
    # only the output may go uncompared: a cell is never skipped or allowed to raise
    assert all(tags == ["nbval-ignore-output"] for tags in found.values()), found


@pytest.mark.parametrize("name,index", sorted(TAGGED) or [
    pytest.param(None, None, marks=pytest.mark.skip(reason="no tagged cell"))])
def test_a_tagged_cell_asserts_its_claim(name, index):
    cell = next(c for n, i, c in _code_cells() if (n, i) == (name, index))
    assert _has_assert(cell.source), (f"{name} code cell {index} is tagged nbval-ignore-output "
                                      "but asserts nothing")


def test_the_assertion_check_sees_an_assert_and_its_absence():
    assert _has_assert("x = 1\nassert abs(x - 1) < 0.1, 'claim'")
    assert not _has_assert("x = 1\nprint(x)")
    assert _has_assert("%matplotlib inline\nfor k in range(2):\n    assert k < 2")
