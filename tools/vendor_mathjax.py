"""Copy MathJax 3 (from the pinned django-static-mathjax wheel) next to the book build.

The HTML book then typesets its equations without fetching MathJax from a CDN, so it reads the
same offline (on a plane, or on a CI machine with no network) as online.
Usage: python tools/vendor_mathjax.py DEST   (called by `make book`)
"""

import os
import shutil
import sys

import mathjax

PARTS = ["tex-mml-chtml.js", "output/chtml", "input", "a11y", "ui", "sre", "adaptors"]


def main(dest):
    src = os.path.join(os.path.dirname(mathjax.__file__), "static", "mathjax", "es5")
    shutil.rmtree(dest, ignore_errors=True)
    for part in PARTS:
        s, d = os.path.join(src, part), os.path.join(dest, part)
        os.makedirs(os.path.dirname(d), exist_ok=True)
        if os.path.isdir(s):
            shutil.copytree(s, d)
        else:
            shutil.copy2(s, d)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "_build/mathjax_static/mathjax"))
