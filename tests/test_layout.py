"""The package's layout rule (see the :mod:`companion` docstring).

Five layers, one folder each: core < worlds < methods < support < studies. A module imports only
from its own layer or a lower one; the imports have no cycles; no private name crosses a module
boundary; a study builds only on the studies of earlier pages; the module map in the package
docstring matches the tree.
"""

import ast
import pathlib
import re

import companion

ROOT = pathlib.Path(companion.__file__).parent
LAYERS = ("core", "worlds", "methods", "support", "studies")


def _module(path):
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules():
    return sorted(p for p in ROOT.rglob("*.py") if "__pycache__" not in p.parts)


MODULES = {_module(p): p for p in _modules()}


def _import_froms(path):
    """``(target module, [imported names])`` for every ``from ... import`` of a companion module."""
    mod = _module(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.append((target, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out.extend((a.name, []) for a in node.names)
    return [(t, names) for t, names in out if t == "companion" or t.startswith("companion.")]


def _imports(path):
    """The companion modules that ``path`` imports (at any depth, as modules, not names)."""
    found = set()
    for target, names in _import_froms(path):
        found.add(target)
        found.update(f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES)
    return {name for name in found if name in MODULES} - {_module(path)}


def _layer(name):
    """The layer's rank of a module (the package root ranks above every layer but the studies)."""
    parts = name.split(".")
    if len(parts) == 1:
        return LAYERS.index("support") + 0.5
    return LAYERS.index(parts[1])


def test_every_module_sits_in_a_layer_folder():
    loose = [name for name in MODULES if name != "companion" and name.split(".")[1] not in LAYERS]
    assert loose == []


def test_imports_only_go_down():
    upward = [(me, other) for me, path in MODULES.items() for other in sorted(_imports(path))
              if _layer(other) > _layer(me)]
    assert upward == []


def test_the_imports_have_no_cycle():
    graph = {me: _imports(path) for me, path in MODULES.items()}
    state, cycles = {}, []

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                cycles.append(trail[trail.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert cycles == []


def test_no_private_name_crosses_a_module_boundary():
    crossings = [(me, f"{target}.{name}") for me, path in MODULES.items()
                 for target, names in _import_froms(path) for name in names
                 if target != me and (name.startswith("_") or any(
                     part.startswith("_") and part != "__init__" for part in target.split(".")))]
    assert crossings == []


def _page_order():
    toc = (ROOT.parent / "_toc.yml").read_text()
    return re.findall(r"file: book/(\w+)$", toc, re.M)


def test_a_study_builds_only_on_the_studies_of_earlier_pages():
    order = _page_order()
    later = []
    for me, path in MODULES.items():
        if me.startswith("companion.studies.") and path.name != "__init__.py":
            page = me.rsplit(".", 1)[1]
            assert page in order, f"{me} is named after no page of _toc.yml"
            for other in _imports(path):
                if other.startswith("companion.studies."):
                    if order.index(other.rsplit(".", 1)[1]) >= order.index(page):
                        later.append((me, other))
    assert later == []


def test_no_lower_layer_imports_a_study():
    offenders = [(me, other) for me, path in MODULES.items() if not me.startswith("companion.studies")
                 for other in _imports(path) if other.startswith("companion.studies")]
    assert offenders == []


def test_the_module_map_lists_every_module_and_only_those():
    listed = set(re.findall(r":mod:`(companion(?:\.\w+)+)`", companion.__doc__))
    on_disk = {name for name, p in MODULES.items()
               if (p.name == "__init__.py" or not p.name.startswith("_")) and name != "companion"}
    assert listed == on_disk
