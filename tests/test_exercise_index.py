"""The exercises index page is the one tools/exercise_index.py writes from the pages."""

import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("exercise_index", ROOT / "tools" / "exercise_index.py")
index = importlib.util.module_from_spec(spec)
spec.loader.exec_module(index)


def test_the_committed_index_is_up_to_date():
    assert (ROOT / "book" / "exercises.md").read_text() == index.render()


def test_every_chapter_page_has_at_least_four_exercises():
    chapters = [p for p in index.pages() if p.endswith(".ipynb") or (ROOT / f"{p}.ipynb").exists()]
    counts = {p: len(index.exercises(index.page_text(p))) for p in chapters}
    assert counts and min(counts.values()) >= 4, counts


def test_labels_are_unique_and_name_their_page():
    seen = set()
    for stem in index.pages():
        page = pathlib.Path(stem).name
        for label, *_ in index.exercises(index.page_text(stem)):
            assert label.startswith(f"ex-{page}-"), label
            assert label not in seen
            seen.add(label)


def test_a_title_without_kind_and_difficulty_is_refused():
    import pytest
    with pytest.raises(ValueError, match="kind"):
        index.exercises("```{exercise} No kind here\n:label: ex-x-1\n```\n")
