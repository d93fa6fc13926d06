"""The API reference (book/reference) documents every module of the package's module map."""

import pathlib
import re

import companion

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_every_module_has_a_reference_entry():
    documented = set()
    for page in (ROOT / "book" / "reference").glob("*.md"):
        documented.update(re.findall(r"^\.\. automodule:: (\S+)$", page.read_text(), re.M))
    listed = set(re.findall(r":mod:`(companion(?:\.\w+)+)`", companion.__doc__))
    assert listed - documented == set()
    assert documented - listed == set()


def test_every_reference_page_is_in_the_table_of_contents():
    toc = (ROOT / "_toc.yml").read_text()
    for page in (ROOT / "book" / "reference").glob("*.md"):
        assert f"book/reference/{page.stem}" in toc, page.name
