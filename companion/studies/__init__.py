"""The pages' multi-seed experiments: one module per notebook, named after it.

A study imports only the library (``companion`` outside this package); no library module
imports a study. ``tests/test_layout.py`` checks both rules.
"""
