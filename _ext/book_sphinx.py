"""Sphinx settings for the book that `_config.yml` cannot express.

1. Bibliography labels in author-year form. The text cites with sphinxcontrib-bibtex's
   ``author_year`` reference style ("Abbeel and Ng [2004]"), but a pybtex formatting style
   labels bibliography entries with its own label style, alpha by default ("[AN04]"). The
   formatting style registered here, ``book_author_year`` (selected by ``bibtex_default_style``
   in `_config.yml`), labels entries "Abbeel and Ng, 2004" and sorts them by author and year.
2. No Thebe. Jupyter Book 1.x always loads sphinx-thebe, which adds an inline script declaring
   ``const THEBE_JS_URL`` after the builder is initialised; Sphinx 7.4 then writes that inline
   script into every page twice, and the second declaration is a console error
   ("Identifier 'THEBE_JS_URL' has already been declared"). The book has no live-code cells,
   so the extension's listeners are disconnected before they add anything.
3. Figures readable on a phone. At desktop width a figure is shown at its own width, where its
   smallest text is at least 9 CSS px (the browser check asserts it); a phone's column is
   about 390 px, which would shrink that text to 6-7 px. Each figure made under
   ``companion.support.plotting``'s style records its smallest font and dpi in the PNG, so the width
   at which its text stays at 9 px is known: the image gets the class ``phone-w-N``, N that
   width rounded up to 20 px, and ``book.css`` keeps it at least that wide on a narrow screen,
   inside a box that scrolls sideways (as wide equations and outputs do).
"""

import math
from collections import Counter
from pathlib import Path

import pybtex.plugin
from pybtex.style.formatting.unsrt import Style as UnsrtStyle
from pybtex.style.labels import BaseLabelStyle


def _surname(person):
    return " ".join(person.last_names).replace("{", "").replace("}", "")


class AuthorYearLabelStyle(BaseLabelStyle):
    """Labels "Ng and Russell, 2000", "Ross et al., 2011"; a, b, ... when two would collide."""

    def format_label(self, entry):
        people = entry.persons.get("author") or entry.persons.get("editor") or []
        names = [_surname(p) for p in people]
        if not names:
            who = entry.fields.get("organization") or entry.fields.get("title", entry.key)
        elif len(names) == 1:
            who = names[0]
        elif len(names) == 2:
            who = f"{names[0]} and {names[1]}"
        else:
            who = f"{names[0]} et al."
        year = entry.fields.get("year", "n.d.")
        return f"{who}, {year}"

    def format_labels(self, sorted_entries):
        labels = [self.format_label(e) for e in sorted_entries]
        count, seen = Counter(labels), Counter()
        for label in labels:
            if count[label] == 1:
                yield label
            else:
                yield label + chr(ord("a") + seen[label])
                seen[label] += 1


class AuthorYearStyle(UnsrtStyle):
    default_label_style = AuthorYearLabelStyle
    default_sorting_style = "author_year_title"


def _drop_thebe(app):
    listeners = app.events.listeners
    for event in ("env-before-read-docs", "doctree-resolved"):
        for listener in list(listeners.get(event, [])):
            if getattr(listener.handler, "__module__", "").startswith("sphinx_thebe"):
                app.disconnect(listener.id)


def _skip_metadata_setters(app, what, name, obj, skip, options):
    """Leave scikit-learn's generated ``set_*_request`` (metadata routing) methods out of the
    API reference: every estimator has them, none is the companion's."""
    if name.startswith("set_") and name.endswith("_request"):
        return True
    return None


PHONE_WIDTH_STEP = 20                    # px: book.css has a class per step, 300 to 700 px
PHONE_WIDTH_RANGE = (300, 700)


def phone_width_class(png):
    """``phone-w-N`` for a figure's PNG bytes (None without a text-size record)."""
    from companion.support.plotting import readable_width

    width = readable_width(png)
    if width is None:
        return None
    lo, hi = PHONE_WIDTH_RANGE
    n = min(max(math.ceil(width / PHONE_WIDTH_STEP) * PHONE_WIDTH_STEP, lo), hi)
    return f"phone-w-{n}"


def _phone_widths(app, doctree, docname):
    from docutils import nodes

    for node in doctree.findall(nodes.image):
        uri = node.get("candidates", {}).get("*") or node.get("uri", "")
        path = Path(app.srcdir) / uri
        if path.suffix.lower() != ".png" or not path.is_file():
            continue
        name = phone_width_class(path.read_bytes())
        if name:
            node["classes"].append(name)


def setup(app):
    pybtex.plugin.register_plugin("pybtex.style.formatting", "book_author_year", AuthorYearStyle)
    app.connect("builder-inited", _drop_thebe)
    app.connect("autodoc-skip-member", _skip_metadata_setters)
    app.connect("doctree-resolved", _phone_widths)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
