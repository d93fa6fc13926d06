"""The book's Sphinx extension (_ext/book_sphinx.py): author-year bibliography labels, and
the phone widths of figures."""

import importlib.util
from pathlib import Path

import pybtex.plugin
from pybtex.database import parse_string

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("book_sphinx", ROOT / "_ext" / "book_sphinx.py")
book_sphinx = importlib.util.module_from_spec(spec)
spec.loader.exec_module(book_sphinx)

BIB = r"""
@article{one, author = {Pomerleau, Dean A.}, title = {ALVINN}, journal = {NIPS}, year = {1989}}
@inproceedings{two, author = {Abbeel, Pieter and Ng, Andrew Y.}, title = {A}, booktitle = {ICML},
               year = {2004}}
@inproceedings{three, author = {Ross, St{\'e}phane and Gordon, Geoffrey and Bagnell, J. Andrew},
               title = {B}, year = {2011}}
@inproceedings{threeb, author = {Ross, St{\'e}phane and Gordon, Geoffrey and Bagnell, J. Andrew},
               title = {C}, year = {2011}}
@book{edited, editor = {{van der Berg}, Jan}, title = {D}, year = {2000}}
@misc{noyear, author = {Ng, Andrew Y.}, title = {E}}
"""


def labels(entries):
    return list(book_sphinx.AuthorYearLabelStyle().format_labels(entries))


def test_labels_are_author_year_and_match_the_text_citations():
    bib = parse_string(BIB, "bibtex")
    e = bib.entries
    got = labels([e["one"], e["two"], e["edited"], e["noyear"]])
    assert got == ["Pomerleau, 1989", "Abbeel and Ng, 2004", "van der Berg, 2000", "Ng, n.d."]


def test_colliding_labels_get_letters():
    e = parse_string(BIB, "bibtex").entries
    assert labels([e["three"], e["threeb"]]) == ["Ross et al., 2011a", "Ross et al., 2011b"]


def test_every_entry_of_the_books_bibliography_gets_a_distinct_label():
    bib = parse_string((ROOT / "book" / "references.bib").read_text(encoding="utf-8"), "bibtex")
    got = labels(list(bib.entries.values()))
    assert len(got) == len(bib.entries) == len(set(got))
    assert all(", " in g and not g.startswith("[") for g in got)
    assert "Abbeel and Ng, 2004" in got


def test_style_is_registered_as_a_pybtex_plugin():
    pybtex.plugin.register_plugin("pybtex.style.formatting", "book_author_year",
                                  book_sphinx.AuthorYearStyle)
    style_cls = pybtex.plugin.find_plugin("pybtex.style.formatting", "book_author_year")
    style = style_cls()
    assert isinstance(style.label_style, book_sphinx.AuthorYearLabelStyle)
    e = parse_string(BIB, "bibtex")
    formatted = list(style.format_entries([e.entries["two"], e.entries["one"]]))
    assert [f.label for f in formatted] == ["Abbeel and Ng, 2004", "Pomerleau, 1989"]


def test_the_config_selects_the_style_and_the_extension():
    cfg = (ROOT / "_config.yml").read_text()
    assert "bibtex_default_style: book_author_year" in cfg
    assert "book_sphinx: _ext" in cfg


def test_phone_width_class_keeps_the_smallest_text_at_9_px():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from companion.support import plotting

    fig, ax = plt.subplots(figsize=(6.72, 3))
    ax.plot([0, 1])
    ax.tick_params(labelsize=9)
    png, info = plotting.figure_png(fig)                    # 150 dpi: 9 pt is 18.75 image px
    plt.close(fig)
    need = info["width_px"] * 9 / 18.75
    name = book_sphinx.phone_width_class(png)
    n = int(name.rsplit("-", 1)[1])
    assert n % book_sphinx.PHONE_WIDTH_STEP == 0 and need <= n < need + book_sphinx.PHONE_WIDTH_STEP
    # every class the extension can give has its rule in book.css
    css = (ROOT / "_ext" / "static" / "book.css").read_text()
    lo, hi = book_sphinx.PHONE_WIDTH_RANGE
    for k in range(lo, hi + 1, book_sphinx.PHONE_WIDTH_STEP):
        assert f"img.phone-w-{k} {{ min-width: {k}px; }}" in css
    assert book_sphinx.phone_width_class(b"\x89PNG\r\n\x1a\n" + b"\0" * 30) is None
