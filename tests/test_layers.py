"""The package is layered: a module never imports one of a higher layer (README, 'What is here')."""

import ast
import subprocess
import sys
from pathlib import Path

import aircdpr

# The layers are the package's folders, lowest first (README, 'What is here'); within a folder, the
# order in which its modules may import one another. A module in no folder is refused.
FOLDERS = {
    "ground": [{"params", "newton", "csmath", "paper_values", "decision", "files", "progress", "atmosphere", "door", "results", "names",
                "plotting"}],
    "kernels": [{"cable", "cable_rk", "rod", "load", "capacity"}, {"statics"}],
    "analyses": [{"cable_study", "workspace", "reference", "dynamics"}, {"design", "mission"}, {"optimizers"},
                 {"approximation", "holding"}, {"sweep"}],  # dynamics: a package, every module of it
    "output": [None],  # the output wing: its modules import one another freely
    "app": [{"paper"}, {"cli"}],  # the main job (runs the analyses, hands results to the wing), the CLI
}
TOP = {"__main__": ("app", 1)}  # `python -m aircdpr`: the CLI's entry point beside the folders
GROUND = {f"ground.{m}" for m in FOLDERS["ground"][0]}
KERNELS = {f"kernels.{m}" for g in FOLDERS["kernels"] for m in g}
ANALYSES = {f"analyses.{m}" for g in FOLDERS["analyses"] for m in g}
MAIN_JOB = {"app.paper"}

LAYERS = [(folder, i) for folder, groups in FOLDERS.items() for i in range(len(groups))]


def _name(path, root):
    """Dotted module name below aircdpr: 'cable', 'output.maps'."""
    return ".".join(path.relative_to(root).with_suffix("").parts)


def _ours_raw(path, root):
    """(module name, line) of every module of the package that ``path`` imports, with the names
    it takes from it (empty for ``from . import x`` / ``import aircdpr.x``). Names are dotted
    below aircdpr ('output.maps'); relative imports are resolved from ``path``'s package."""
    package = list(path.parent.relative_to(root).parts) if path.is_relative_to(root) else []
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level >= 1:
            base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
            if node.module:
                yield ".".join(base + [node.module]), node.lineno, [a.name for a in node.names]
            else:
                for a in node.names:
                    yield ".".join(base + [a.name]), node.lineno, []
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "aircdpr":
            parts = node.module.split(".")
            if len(parts) > 1:
                yield ".".join(parts[1:]), node.lineno, [a.name for a in node.names]
            else:
                for a in node.names:
                    yield a.name, node.lineno, []
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "aircdpr" and len(parts) > 1:
                    yield ".".join(parts[1:]), node.lineno, []


def _ours(path, root):
    """As _ours_raw, with ``from .ground import params`` (a folder, a module of it) read as the module
    ``ground.params``: the layer of what is imported, not of the folder's __init__."""
    for t, line, names in _ours_raw(path, root):
        if (root.joinpath(*t.split(".")) / "__init__.py").exists():
            subs = [n for n in names if _exists(root, f"{t}.{n}")]
            for n in subs:
                yield f"{t}.{n}", line, []
            rest = [n for n in names if n not in subs]
            if rest or not names:
                yield t, line, rest
        else:
            yield t, line, names


def _exists(root, name):
    """Is ``name`` a module or package of ours (not a name from a package's __init__)?"""
    p = root.joinpath(*name.split("."))
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def _modules():
    root = Path(aircdpr.__file__).parent
    return root, [p for p in sorted(root.rglob("*.py")) if p.name != "__init__.py"]


def _layer(name):
    """Rank of a dotted module name below aircdpr: its folder, then its group within the folder."""
    parts = name.split(".")
    if len(parts) == 1 and parts[0] in FOLDERS:  # a folder's __init__: the folder's lowest layer
        return LAYERS.index((parts[0], 0))
    if parts[0] in TOP:
        return LAYERS.index(TOP[parts[0]])
    assert parts[0] in FOLDERS and len(parts) > 1, f"module {name} is in no layer folder"
    for i, group in enumerate(FOLDERS[parts[0]]):
        if group is None or parts[1] in group:
            return LAYERS.index((parts[0], i))
    raise AssertionError(f"module {name} is in no layer of {parts[0]}/")


def _top(name):
    """'kernels.cable' for 'kernels.cable' and 'analyses.dynamics' for 'analyses.dynamics.loop'."""
    return ".".join(name.split(".")[:2])


def test_every_module_is_in_a_layer_folder():
    root, modules = _modules()
    for path in modules:
        _layer(_name(path, root))
    assert {p.name for p in root.iterdir() if p.is_dir() and (p / "__init__.py").exists()} >= set(FOLDERS)


def test_no_module_imports_a_higher_layer():
    root, modules = _modules()
    for path in modules:
        me = _name(path, root)
        for t, line, _ in _ours(path, root):
            if _exists(root, t):
                assert _layer(t) <= _layer(me), f"{me}:{line} (layer {_layer(me)}) imports {t} (layer {_layer(t)})"


def test_kernels_import_only_ground():
    """The kernels (cable, rod, statics) take models built from the parameters and depend only on
    the ground (params, newton, csmath, paper_values) and on each other, never on an analysis."""
    root, modules = _modules()
    for path in modules:
        if _name(path, root) not in KERNELS:
            continue
        for t, line, _ in _ours(path, root):
            if _exists(root, t):
                assert t in GROUND | KERNELS, f"{path.name}:{line}: kernel {path.stem} imports {t}"


def test_ground_imports_nothing_of_ours_but_ground():
    root, modules = _modules()
    for path in modules:
        if _name(path, root) in GROUND:
            for t, line, _ in _ours(path, root):
                if _exists(root, t):
                    assert t in GROUND, f"{path.name}:{line}: ground module {path.stem} imports {t}"


def test_no_module_imports_another_modules_underscore_name():
    """A name with a leading underscore is private to its module: importing it from elsewhere
    couples the two behind their public interface (the complex-step helpers live in csmath)."""
    root, modules = _modules()
    found = set()
    for path in modules:
        for t, line, names in _ours(path, root):
            if not _exists(root, t) or t == _name(path, root):
                continue
            found |= {(_name(path, root), t, n) for n in names
                      if n.startswith("_") and not (n.startswith("__") and n.endswith("__"))}
    assert not found, f"private names imported across modules: {sorted(found)}"


def test_the_import_scanner_sees_private_imports(tmp_path):
    """The scanner above is not vacuous: it reports each form of import it must catch."""
    f = tmp_path / "m.py"
    f.write_text("from .cable import _dot, solve_cable\nfrom aircdpr.design import _table\n"
                 "def g():\n    from .report import _write_csv as w\n    import aircdpr.rod\n")
    got = sorted((t, names) for t, _, names in _ours(f, tmp_path))
    assert got == [("cable", ["_dot", "solve_cable"]), ("design", ["_table"]), ("report", ["_write_csv"]), ("rod", [])]
    # inside a subpackage: '.' is the subpackage, '..' the package
    (tmp_path / "output").mkdir()
    g = tmp_path / "output" / "maps.py"
    g.write_text("from .figures import _x\nfrom ..files import write_csv\nfrom . import html\n")
    got = sorted((t, names) for t, _, names in _ours(g, tmp_path))
    assert got == [("files", ["write_csv"]), ("output.figures", ["_x"]), ("output.html", [])]
    assert _layer("output.figures") == _layer("output.maps") > _layer("analyses.sweep")


def _run_time_nodes(tree):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (annotation names, never run)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _imports_matplotlib(path):
    for node in _run_time_nodes(ast.parse(path.read_text())):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "matplotlib" for a in node.names):
            return node.lineno
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "matplotlib":
            return node.lineno
    return None


def test_analyses_never_import_matplotlib_or_the_output_wing():
    """An analysis returns results; drawing and files are the output wing's (and the ground's files)."""
    root, modules = _modules()
    seen = set()
    for path in modules:
        me = _name(path, root)
        top = _top(me)  # a subpackage's modules ('analyses.dynamics.loop') are its layer's
        if top not in ANALYSES | KERNELS | GROUND:
            continue
        seen.add(top)
        assert _imports_matplotlib(path) is None, f"{path.name}:{_imports_matplotlib(path)}: {me} imports matplotlib"
        for t, line, _ in _ours(path, root):
            assert t.split(".")[0] != "output", f"{path.name}:{line}: analysis {me} imports the output wing ({t})"
    assert ANALYSES <= seen


def test_the_output_wing_never_imports_a_kernel():
    """The output wing is handed results; it evaluates no cable, rod or statics itself."""
    root, modules = _modules()
    wing = [p for p in modules if _name(p, root).startswith("output.")]
    assert {_name(p, root) for p in wing} >= {f"output.{m}" for m in ("cable", "maps", "design", "mission", "sweep", "html")}
    for path in wing:
        for t, line, _ in _ours(path, root):
            assert t not in KERNELS, f"output/{path.name}:{line}: the output wing imports the kernel {t}"


def test_importing_a_non_output_module_leaves_matplotlib_out():
    """Importing any module but the output wing and the main job (paper, which hands results to the
    wing) imports no matplotlib; and the wing itself selects no backend (pyplot stays out)."""
    root, modules = _modules()
    plain = [_name(p, root) for p in modules
             if not _name(p, root).startswith("output.") and _name(p, root) not in MAIN_JOB | {"__main__"}]
    assert "app.cli.root" in plain and "analyses.workspace" in plain
    code = ("import sys, importlib\n"
            f"for m in {plain!r}:\n"
            "    importlib.import_module('aircdpr.' + m)\n"
            "    if 'matplotlib' in sys.modules:\n"
            "        sys.exit('importing aircdpr.' + m + ' imported matplotlib')\n"
            "import aircdpr.app.paper\n"
            "assert 'matplotlib' in sys.modules\n"  # not vacuous: the wing does use it
            "if 'matplotlib.pyplot' in sys.modules:\n"
            "    sys.exit('the output wing imported matplotlib.pyplot (selects a backend)')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr or r.stdout


# The one import by name at run time that goes upward: the plotting registry loads the output wing's
# plotters on the first ``result.plot()`` (ground/plotting.py says why). Exactly this call, nowhere else.
RUNTIME_IMPORTS = {("ground.plotting", "PLOTTERS_MODULE"),
                   # the CLI imports a command's module (its own package's) only when the command runs
                   ("app.cli.root", "f'{__package__}.{COMMANDS[name][0]}'")}


def _runtime_imports(path):
    """(argument, line) of every importlib.import_module / __import__ call in ``path``: the argument's
    source text (a name, a string or an expression)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            if name in ("import_module", "__import__") and node.args:
                yield ast.unparse(node.args[0]), node.lineno


def test_runtime_imports_are_only_the_plotting_registrys():
    """No module imports another of the package by name at run time (which the scanner above cannot
    see), except the plotting registry's one call, and that names the output wing's plotters module."""
    root, modules = _modules()
    found = {(_name(p, root), arg) for p in modules for arg, _ in _runtime_imports(p)}
    assert found == RUNTIME_IMPORTS, found
    from aircdpr.ground import plotting
    assert plotting.PLOTTERS_MODULE == "aircdpr.output.plots" and _exists(root, "output.plots")


def test_the_runtime_import_scanner_sees_each_form(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("import importlib\nfrom importlib import import_module\n"
                 "importlib.import_module('aircdpr.output')\nimport_module(NAME)\n__import__('x')\n")
    assert sorted(a for a, _ in _runtime_imports(f)) == ["'aircdpr.output'", "'x'", "NAME"]
