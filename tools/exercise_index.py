"""Write book/exercises.md, the index of every exercise in the book, from the pages themselves.

Each exercise on a page opens with a MyST directive whose title ends with its kind and
difficulty and whose label names the page::

    ```{exercise} The drift lemma (derivation, ★)
    :label: ex-behavioural_cloning-1

The index lists them page by page, in the order of the table of contents, with their kind and
difficulty, so a teacher can pick. ``tests/test_exercise_index.py`` fails if the committed
index is not what this script writes, so run it after adding an exercise:

    .venv/bin/python tools/exercise_index.py
"""

from __future__ import annotations

import json
import pathlib
import re

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "book" / "exercises.md"
DIRECTIVE = re.compile(r"^(`{3,}|:{3,})\{exercise\}\s*(?P<title>.*?)\s*$\n(?P<opts>(?::[^\n]*\n)*)", re.M)
KIND = re.compile(r"^(?P<text>.*?)\s*\((?P<kind>[^,()]+),\s*(?P<stars>★+)\)\s*$")

HEADER = """# Exercises

Every chapter page ends with exercises; this page lists them all, by page. **Derivations** ask
for a proof or a calculation on paper; their worked solutions are folded under each exercise.
**Computations** ask you to predict a result, then measure it in the page's notebook; their
solutions are code that runs with the page (and asserts what it claims), so opening the page as
a notebook lets you change the experiment and run it again. Difficulty runs from ★ (a few
minutes) to ★★★ (an afternoon).
"""


def pages():
    """The book's pages in table-of-contents order."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    out = []
    for part in toc.get("parts", []):
        for ch in part.get("chapters", []):
            out.append(ch["file"])
            out.extend(s["file"] for s in ch.get("sections", []))
    return out


def page_text(stem):
    """The markdown of a page (a notebook's markdown cells, or a MyST file)."""
    nb = ROOT / f"{stem}.ipynb"
    if nb.exists():
        cells = json.loads(nb.read_text())["cells"]
        return "\n".join("".join(c["source"]) + "\n" for c in cells if c["cell_type"] == "markdown")
    md = ROOT / f"{stem}.md"
    return md.read_text() if md.exists() else ""


def page_title(text, stem):
    m = re.search(r"^# (.+)$", text, re.M)
    return m.group(1).strip() if m else stem


def exercises(text):
    """(label, title, kind, stars) of every exercise in ``text``, in order."""
    found = []
    for m in DIRECTIVE.finditer(text):
        label = re.search(r"^:label:\s*(\S+)", m.group("opts"), re.M)
        if label is None:
            raise ValueError(f"exercise {m.group('title')!r} has no :label:")
        k = KIND.match(m.group("title"))
        if k is None:
            raise ValueError(f"exercise {label.group(1)} does not end with '(kind, ★...)'")
        found.append((label.group(1), k.group("text"), k.group("kind").strip(), k.group("stars")))
    return found


def render():
    lines = [HEADER]
    total = 0
    for stem in pages():
        text = page_text(stem)
        exs = exercises(text)
        if not exs:
            continue
        total += len(exs)
        lines.append(f"\n## {page_title(text, stem)}\n")
        lines.append("| Exercise | Kind | Difficulty |\n| --- | --- | --- |")
        for label, title, kind, stars in exs:
            # a Markdown link, not {ref}: its text is parsed, so a title keeps its math (a
            # {ref} with math in its title shows the bare "Exercise N" instead)
            link = f"[{title}](#{label})"
            lines.append(f"| {link} | {kind} | {stars} |")
    lines.append(f"\n{total} exercises in all.\n")
    return "\n".join(lines)


def main():
    OUT.write_text(render())
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
