"""Write the small Sphinx inventories the API reference links through (book/_inventories).

Intersphinx normally downloads each project's ``objects.inv``; the machines that build this
book have no network. The reference needs only the few outside names its docstrings mention,
so this script writes those entries, with the real documentation addresses, into one small
inventory per project. Run it after adding a name, then commit the ``.inv`` files:

    .venv/bin/python tools/make_inventories.py

It needs ``sphobjinv`` (``pip install sphobjinv``), which the book itself does not.
"""

import pathlib

import sphobjinv as soi

OUT = pathlib.Path(__file__).resolve().parent.parent / "book" / "_inventories"

# project -> (display name, version, [(name, domain:role, uri), ...]); "$" stands for the name
ENTRIES = {
    "python": ("Python", "3.11", [
        *[(t, "py:class", "library/functions.html#$") for t in ("int", "float", "str", "bool")],
        *[(t, "py:class", "library/stdtypes.html#$") for t in ("dict", "list", "tuple")],
        *[(e, "py:exception", "library/exceptions.html#$")
          for e in ("ValueError", "TypeError", "RuntimeWarning", "UserWarning")],
        ("dataclasses.dataclass", "py:function", "library/dataclasses.html#$"),
        ("contextlib.contextmanager", "py:function", "library/contextlib.html#$"),
        ("collections.abc.Callable", "py:class", "library/collections.abc.html#$"),
    ]),
    "numpy": ("NumPy", "2.4", [
        ("numpy.ndarray", "py:class", "reference/generated/numpy.ndarray.html#$"),
        ("numpy.random.Generator", "py:class", "reference/random/generator.html#$"),
        ("numpy.random.default_rng", "py:function", "reference/random/generator.html#$"),
        ("numpy.random.SeedSequence", "py:class", "reference/random/bit_generators/generated/$.html#$"),
    ]),
    "scipy": ("SciPy", "1.17", [
        ("scipy.sparse.csr_matrix", "py:class", "reference/generated/$.html#$"),
        ("scipy.sparse.csr_array", "py:class", "reference/generated/$.html#$"),
        ("scipy.sparse.linalg.spsolve", "py:function", "reference/generated/$.html#$"),
        ("scipy.optimize.minimize", "py:function", "reference/generated/$.html#$"),
        ("scipy.special.expit", "py:data", "reference/generated/$.html#$"),
        ("scipy.special.logsumexp", "py:function", "reference/generated/$.html#$"),
    ]),
    "sklearn": ("scikit-learn", "1.8", [
        ("sklearn.base.BaseEstimator", "py:class", "modules/generated/$.html#$"),
        ("sklearn.base.ClassifierMixin", "py:class", "modules/generated/$.html#$"),
        ("sklearn.base.clone", "py:function", "modules/generated/$.html#$"),
        ("sklearn.exceptions.ConvergenceWarning", "py:class", "modules/generated/$.html#$"),
        ("sklearn.linear_model.LogisticRegression", "py:class", "modules/generated/$.html#$"),
        # autodoc names a subclass's base by its defining module
        ("sklearn.linear_model._logistic.LogisticRegression", "py:class",
         "modules/generated/sklearn.linear_model.LogisticRegression.html"
         "#sklearn.linear_model.LogisticRegression"),
        ("sklearn.tree.DecisionTreeClassifier", "py:class", "modules/generated/$.html#$"),
        ("sklearn.neighbors.KNeighborsClassifier", "py:class", "modules/generated/$.html#$"),
    ]),
    "gymnasium": ("Gymnasium", "1.4", [
        ("gymnasium.Env", "py:class", "api/env/#$"),
        ("gymnasium.core.Env", "py:class", "api/env/#gymnasium.Env"),
        ("gymnasium.utils.env_checker.check_env", "py:function", "api/utils/#$"),
        ("gymnasium.spaces.Discrete", "py:class", "api/spaces/fundamental/#$"),
    ]),
    "matplotlib": ("Matplotlib", "3.11", [
        ("matplotlib.axes.Axes", "py:class", "api/_as_gen/$.html#$"),
        ("matplotlib.figure.Figure", "py:class", "api/_as_gen/$.html#$"),
        ("matplotlib.pyplot.subplots", "py:function", "api/_as_gen/$.html#$"),
        ("matplotlib.colors.Colormap", "py:class", "api/_as_gen/$.html#$"),
    ]),
}


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    for key, (project, version, entries) in ENTRIES.items():
        inv = soi.Inventory()
        inv.project, inv.version = project, version
        for name, role, uri in entries:
            domain, role = role.split(":")
            inv.objects.append(soi.DataObjStr(name=name, domain=domain, role=role, priority="1",
                                              uri=uri, dispname="-"))
        soi.writebytes(OUT / f"{key}.inv", soi.compress(inv.data_file(contract=True)))
        print(f"{key}.inv: {len(entries)} names")


if __name__ == "__main__":
    main()
