# One set-up for everything: a virtual environment in .venv with the pinned requirements and
# the companion package installed in editable mode. The stamp file makes a second `make book`
# or `make test` skip the installation; it is redone only when the requirements change.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
NBVAL  := --nbval --nbval-current-env --nbval-sanitize-with book/nbval_sanitize.cfg

# One BLAS thread: small problems run faster without thread contention, and the floating-point
# summation order (hence every printed digit) is the same on every machine and in every run.
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: setup book test notebooks lab bench clean

setup: $(STAMP)

$(STAMP): requirements.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

# The HTML book in _build/html. Notebooks are rendered from their committed outputs, which
# `make test` re-executes and compares (nbval), so the pages show what the current code prints.
book: $(STAMP)
	rm -rf _build/html _build/.doctrees
	$(BIN)/python tools/vendor_mathjax.py _build/mathjax_static/mathjax
	$(BIN)/jupyter-book build . -W -n --keep-going

# Unit tests, then every notebook re-executed and compared cell by cell with its stored output.
# Both cores (pytest-xdist); --dist loadfile keeps each notebook, and each test module's shared
# fixtures, on one worker.
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile $(NBVAL) --doctest-modules companion tests book

# Re-execute every notebook in place (run this after any change a page depends on).
notebooks: $(STAMP)
	$(BIN)/python tools/run_notebooks.py book/*.ipynb

lab: $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements-lab.txt
	$(BIN)/jupyter lab book $(if $(filter 0,$(shell id -u)),--allow-root,)

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_planning.py
	$(BIN)/python benchmarks/bench_maxent.py

clean:
	rm -rf _build .pytest_cache
	find . -name __pycache__ -not -path './$(VENV)/*' -prune -exec rm -rf {} +
	rm -rf $(VENV)
