# Jupyter Book 1.x configuration (https://jupyterbook.org/en/stable/customize/config.html)
title: Imitation Learning and Inverse Reinforcement Learning
# No author line in the footer: the book is signed by no one in particular.
author: ""
copyright: "2026"
logo: ""

# Only the pages listed in _toc.yml are built (README, tests and .venv are not pages).
only_build_toc_files: true
exclude_patterns: [".venv/**", "_build/**", ".pytest_cache/**", "**/.ipynb_checkpoints", "tests/**", "companion/**", "benchmarks/**", "tools/**", "README.md", "*.egg-info/**"]

# Pages are rendered from their committed outputs. Those outputs are what the current code
# prints: `make test` re-executes every notebook and compares each cell (nbval), and
# `make notebooks` rewrites them. No execution cache keyed on cell text is involved.
execute:
  execute_notebooks: "off"

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - deflist

bibtex_bibfiles:
  - book/references.bib

latex:
  latex_documents:
    targetname: book.tex

html:
  use_repository_button: false
  use_issues_button: false
  home_page_in_navbar: true

sphinx:
  # _ext/book_sphinx.py: author-year bibliography labels, and sphinx-thebe switched off.
  local_extensions:
    book_sphinx: _ext
  extra_extensions:
    - sphinx_proof
    - sphinx_exercise
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
    - sphinx.ext.intersphinx
  config:
    # The API reference (book/reference) is generated from the numpy-style docstrings.
    autodoc_member_order: bysource
    autodoc_default_options:
      members: true
      show-inheritance: true
    autodoc_inherit_docstrings: false
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_rtype: false
    napoleon_use_param: false
    napoleon_use_keyword: false
    napoleon_custom_sections: [["Attributes", "params_style"]]
    autodoc_typehints: none
    napoleon_preprocess_types: false
    # Links into the Python, NumPy, SciPy and scikit-learn documentation come from inventories
    # shipped in book/_inventories (the build machines have no network to fetch them).
    intersphinx_mapping:
      python: ["https://docs.python.org/3/", "book/_inventories/python.inv"]
      numpy: ["https://numpy.org/doc/stable/", "book/_inventories/numpy.inv"]
      scipy: ["https://docs.scipy.org/doc/scipy/", "book/_inventories/scipy.inv"]
      sklearn: ["https://scikit-learn.org/stable/", "book/_inventories/sklearn.inv"]
      matplotlib: ["https://matplotlib.org/stable/", "book/_inventories/matplotlib.inv"]
      gymnasium: ["https://gymnasium.farama.org/", "book/_inventories/gymnasium.inv"]
    # No general index or module index pages: the reference pages are the index, and the
    # generated index tables do not fit a phone's width.
    html_use_index: false
    html_domain_indices: false
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
    numfig_secnum_depth: 1
    bibtex_reference_style: author_year
    bibtex_default_style: book_author_year
    nb_render_markdown_format: myst
    html_show_copyright: false
    suppress_warnings: []
    # MathJax is served from the book itself (see tools/vendor_mathjax.py), not from a CDN.
    # The book's CSS is in _ext/static (a root _static folder would make Jupyter Book add
    # every .js file of the static paths, MathJax's components included, to every page).
    html_static_path: ["_build/mathjax_static", "_ext/static"]
    html_css_files: ["book.css"]
    # book.js: marks figures wider than the column (on a phone) so the CSS can say they scroll.
    html_js_files: ["book.js"]
    # Light mode unless the reader picks another (an empty default logs a console error).
    html_context:
      default_mode: light
    mathjax_path: "mathjax/tex-mml-chtml.js"
