"""Re-execute notebooks in place so that their stored outputs are what the code prints now.

Usage: python tools/run_notebooks.py book/*.ipynb   (this is `make notebooks`)

Each notebook runs top to bottom in a fresh kernel of the current environment, with the
working directory set to the notebook's folder, as nbval will run it. A cell that raises
stops the run with a non-zero exit code and the notebook is left unchanged.
"""

import os
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient


def run(path):
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=1800, kernel_name="python3",
                            resources={"metadata": {"path": str(Path(path).parent)}})
    t0 = time.perf_counter()
    client.execute()
    nbformat.write(nb, path)
    print(f"{path}: executed in {time.perf_counter() - t0:.1f} s")


def main(paths):
    if not paths:
        print(__doc__)
        return 2
    os.environ.setdefault("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    for p in paths:
        run(p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
