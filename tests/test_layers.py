"""The package is layered: a module never imports one of a higher layer (README, 'What is here')."""

import ast
from pathlib import Path

import aircdpr

GROUND = {"params", "newton", "csmath", "paper_values", "decision"}
KERNELS = {"cable", "rod", "statics"}

LAYERS = [
    GROUND,
    {"cable", "rod"},
    {"statics"},
    {"cable_study", "workspace"},
    {"design", "mission"},
    {"optimizers"},
    {"sweep"},
    {"report"},
    {"paper_report"},
    {"cli", "__main__"},
]


def _ours(path, root):
    """(module name, line) of every module of the package that ``path`` imports, with the names
    it takes from it (empty for ``from . import x`` / ``import aircdpr.x``)."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                yield node.module.split(".")[0], node.lineno, [a.name for a in node.names]
            else:
                for a in node.names:
                    yield a.name, node.lineno, []
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "aircdpr":
            parts = node.module.split(".")
            if len(parts) > 1:
                yield parts[1], node.lineno, [a.name for a in node.names]
            else:
                for a in node.names:
                    yield a.name, node.lineno, []
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "aircdpr" and len(parts) > 1:
                    yield parts[1], node.lineno, []


def _modules():
    root = Path(aircdpr.__file__).parent
    return root, [p for p in sorted(root.glob("*.py")) if p.name != "__init__.py"]


def _layer(name):
    for i, group in enumerate(LAYERS):
        if name in group:
            return i
    raise AssertionError(f"module {name} is in no layer")


def test_no_module_imports_a_higher_layer():
    root = Path(aircdpr.__file__).parent
    for path in root.glob("*.py"):
        if path.name == "__init__.py":
            continue
        me = path.stem
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                targets = [node.module] if node.module else [a.name for a in node.names]
                for t in targets:
                    t = t.split(".")[0]
                    if not (root / f"{t}.py").exists():
                        continue  # a name from the package's __init__ (e.g. __version__)
                    assert _layer(t) <= _layer(me), f"{me} (layer {_layer(me)}) imports {t} (layer {_layer(t)})"


def test_kernels_import_only_ground():
    """The kernels (cable, rod, statics) take models built from the parameters and depend only on
    the ground (params, newton, csmath, paper_values) and on each other, never on an analysis."""
    root, modules = _modules()
    for path in modules:
        if path.stem not in KERNELS:
            continue
        for t, line, _ in _ours(path, root):
            if (root / f"{t}.py").exists():
                assert t in GROUND | KERNELS, f"{path.name}:{line}: kernel {path.stem} imports {t}"


def test_ground_imports_nothing_of_ours_but_ground():
    root, modules = _modules()
    for path in modules:
        if path.stem in GROUND:
            for t, line, _ in _ours(path, root):
                if (root / f"{t}.py").exists():
                    assert t in GROUND, f"{path.name}:{line}: ground module {path.stem} imports {t}"


# Private imports that other parts of issue 12 remove (the output wing moves report's CSV writer,
# the design split its table helper). Listed, not hidden: the test fails on any import not listed
# here and on a listed one that is gone, so the list can only shrink.
PENDING = {("cli", "report", "_write_csv"), ("paper_report", "report", "_write_csv")}


def test_no_module_imports_another_modules_underscore_name():
    """A name with a leading underscore is private to its module: importing it from elsewhere
    couples the two behind their public interface (the complex-step helpers live in csmath)."""
    root, modules = _modules()
    found = set()
    for path in modules:
        for t, line, names in _ours(path, root):
            if not (root / f"{t}.py").exists() or t == path.stem:
                continue
            found |= {(path.stem, t, n) for n in names
                      if n.startswith("_") and not (n.startswith("__") and n.endswith("__"))}
    assert not found - PENDING, f"private names imported across modules: {sorted(found - PENDING)}"
    assert not PENDING - found, f"no longer imported, remove from PENDING: {sorted(PENDING - found)}"


def test_the_import_scanner_sees_private_imports(tmp_path):
    """The scanner above is not vacuous: it reports each form of import it must catch."""
    f = tmp_path / "m.py"
    f.write_text("from .cable import _dot, solve_cable\nfrom aircdpr.design import _table\n"
                 "def g():\n    from .report import _write_csv as w\n    import aircdpr.rod\n")
    got = sorted((t, names) for t, _, names in _ours(f, tmp_path))
    assert got == [("cable", ["_dot", "solve_cable"]), ("design", ["_table"]), ("report", ["_write_csv"]), ("rod", [])]
