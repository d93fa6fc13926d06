"""The pages' multi-seed experiments: one module per notebook, named after it.

A study imports the layers below it and, where a page builds on an earlier one, that earlier
page's study; never a later page's. No lower layer imports a study. ``tests/test_layout.py``
checks both rules.
"""
