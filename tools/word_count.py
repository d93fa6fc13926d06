"""Count the words of each page's main text: the markdown a student reads in one sitting.

Usage::

    python tools/word_count.py [PAGE.ipynb ...] [--limit N]

With no pages, every notebook in ``book/`` is counted. A page's *main text* is the markdown of
its cells outside folded blocks. Folded are the blocks a reader opens only on demand:

* a directive whose options include ``:class: dropdown`` (a folded admonition or solution),
  or a ``{dropdown}`` / ``{toggle}`` directive;
* everything between ``{solution-start}`` and ``{solution-end}`` (a solution that spans cells).

Code cells and their outputs are not counted; neither are the fence lines and the directive
options (``:label:``, ``:class:``) themselves. A word is a run of characters between white
space, so an inline formula counts as the words it is written with. The exit status is 1 when
a page is over ``--limit`` (default :data:`LIMIT`), so the test suite can run this on every page.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

LIMIT = 5000
FOLDING_DIRECTIVES = {"dropdown", "toggle"}
_FENCE = re.compile(r"^\s*(?P<fence>`{3,}|:{3,})\s*(?:\{(?P<name>[\w:-]+)\})?(?P<rest>.*)$")
_OPTION = re.compile(r"^\s*:[\w-]+:")


def markdown_of(notebook):
    """The markdown cells of a notebook (a path or a loaded dict), joined by blank lines."""
    nb = notebook if isinstance(notebook, dict) else json.loads(Path(notebook).read_text())
    return "\n\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


def main_text(markdown):
    """The lines of ``markdown`` outside folded blocks, without fences and directive options.

    >>> text = '''Intro words here.
    ... ```{admonition} Folded
    ... :class: dropdown
    ... hidden words
    ... ```
    ... ```{solution-start} ex-1
    ... :class: dropdown
    ... ```
    ... hidden solution
    ... ```{solution-end}
    ... ```
    ... Outro.'''
    >>> main_text(text)
    ['Intro words here.', 'Outro.']
    """
    lines = markdown.splitlines()
    stack = []            # open blocks, innermost last: (character, length, folded, code)
    in_solution = False
    kept = []
    i = 0
    while i < len(lines):
        line = lines[i]
        m = _FENCE.match(line)
        top = stack[-1] if stack else None
        if m and top and m["fence"][0] == top[0] and len(m["fence"]) >= top[1] \
                and not m["name"] and not m["rest"].strip():
            stack.pop()                                   # the innermost block closes
            i += 1
            continue
        if m and not (top and top[3]):                    # a block opens (not inside code)
            name = m["name"] or ""
            j = i + 1                                     # its options follow the fence
            while j < len(lines) and _OPTION.match(lines[j]):
                j += 1
            options = lines[i + 1:j]
            folded = (name in FOLDING_DIRECTIVES
                      or any(re.match(r"^\s*:class:.*\bdropdown\b", o) for o in options))
            if name == "solution-start":
                in_solution = True
            elif name == "solution-end":
                in_solution = False
            is_code = name in {"", "code", "code-block", "code-cell", "literalinclude"}
            stack.append((m["fence"][0], len(m["fence"]), folded, is_code))
            if not (is_code or in_solution or any(s[2] for s in stack)) and m["rest"].strip():
                kept.append(m["rest"].strip())            # a directive's title is read
            i = j
            continue
        if line.strip() and not (in_solution or any(s[2] or s[3] for s in stack)):
            kept.append(line.strip())
        i += 1
    return kept


def count_words(notebook):
    """The number of words in a notebook's main text (see the module docstring)."""
    return sum(len(line.split()) for line in main_text(markdown_of(notebook)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("pages", nargs="*", type=Path)
    parser.add_argument("--limit", type=int, default=LIMIT)
    args = parser.parse_args(argv)
    pages = args.pages or sorted((Path(__file__).resolve().parents[1] / "book").glob("*.ipynb"))
    over = []
    for page in pages:
        n = count_words(page)
        flag = "  over the limit" if n > args.limit else ""
        print(f"{page.name:32s} {n:6d}{flag}")
        if n > args.limit:
            over.append(page.name)
    if over:
        print(f"{len(over)} page(s) over {args.limit} words of main text: {', '.join(over)}",
              file=sys.stderr)
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
