"""The package's layout rule: library and worlds never import a study; a study imports only the
library and the worlds; the module map in the package docstring matches the tree."""

import ast
import pathlib
import re

import companion

ROOT = pathlib.Path(companion.__file__).parent


def _module(path):
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path):
    """Absolute names of the companion modules that ``path`` imports (at any depth)."""
    mod = _module(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            found.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {name for name in found if name == "companion" or name.startswith("companion.")}


def _modules():
    return sorted(p for p in ROOT.rglob("*.py") if "__pycache__" not in p.parts)


def _is_study(name):
    return name == "companion.studies" or name.startswith("companion.studies.")


def test_library_and_worlds_never_import_a_study():
    offenders = [(str(p.relative_to(ROOT)), sorted(n for n in _imports(p) if _is_study(n)))
                 for p in _modules() if not _is_study(_module(p))]
    assert [o for o in offenders if o[1]] == []


def test_a_study_imports_no_other_study():
    offenders = []
    for p in _modules():
        me = _module(p)
        if _is_study(me) and p.name != "__init__.py":
            others = sorted(n for n in _imports(p)
                            if _is_study(n) and n not in (me, "companion.studies")
                            and not n.startswith(me + "."))
            if others:
                offenders.append((me, others))
    assert offenders == []


def test_the_module_map_lists_every_module_and_only_those():
    listed = set(re.findall(r":mod:`(companion(?:\.\w+)+)`", companion.__doc__))
    on_disk = {_module(p) for p in _modules()
               if (p.name == "__init__.py" or not p.name.startswith("_")) and _module(p) != "companion"}
    assert listed == on_disk
