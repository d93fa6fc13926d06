"""Every page's main text fits one sitting: tools/word_count.py on every notebook of the book."""

import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("word_count", ROOT / "tools" / "word_count.py")
word_count = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(word_count)

PAGES = sorted((ROOT / "book").glob("*.ipynb"))


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_main_text_is_within_the_limit(page):
    n = word_count.count_words(page)
    assert 1000 < n <= word_count.LIMIT, f"{page.name}: {n} words of main text"


def _nb(*sources):
    return {"cells": [{"cell_type": "markdown", "source": s} for s in sources]}


def test_folded_blocks_are_not_counted():
    nb = _nb(
        "one two three\n\n```{admonition} A title of four\n:class: tip\nfive six\n```",
        "```{admonition} Folded\n:class: dropdown\nnot counted at all\n```",
        "````{solution} ex-1\n:class: dropdown\nhidden\n```python\ncode\n```\n````",
        "```{solution-start} ex-2\n:class: dropdown\n```\nsolution text\n```{solution-end}\n```",
        ":::{dropdown} Folded\nnot counted\n:::\n\nseven",
    )
    # three + the tip's title (four words) + two + "seven"
    assert word_count.count_words(nb) == 3 + 4 + 2 + 1


def test_code_blocks_and_code_cells_are_not_counted():
    nb = _nb("prose\n\n```python\nx = 1  # words in code\n```")
    nb["cells"].append({"cell_type": "code", "source": "print('many words here')"})
    assert word_count.count_words(nb) == 1


def test_a_solution_spanning_cells_is_folded_until_its_end():
    nb = _nb("```{solution-start} ex\n:class: dropdown\n```\nhidden words", "still hidden",
             "```{solution-end}\n```\nvisible")
    assert word_count.count_words(nb) == 1


def test_the_command_fails_on_a_page_over_the_limit(tmp_path, capsys):
    import json
    page = tmp_path / "long.ipynb"
    page.write_text(json.dumps(_nb("word " * 30)))
    assert word_count.main([str(page), "--limit", "20"]) == 1
    assert "over the limit" in capsys.readouterr().out
    assert word_count.main([str(page), "--limit", "30"]) == 0
