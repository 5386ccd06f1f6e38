"""The package is layered: a module never imports one of a higher layer (README, 'What is here')."""

import ast
from pathlib import Path

import aircdpr

LAYERS = [
    {"params", "newton", "paper_values", "decision"},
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


def test_no_module_imports_a_private_name_of_the_optimisation_modules():
    """design, optimizers and decision offer what others need publicly (report once took design._table).
    (The other modules follow when their own private imports are gone: issue 12.)"""
    root = Path(aircdpr.__file__).parent
    for path in root.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module in ("design", "optimizers",
                                                                                         "decision"):
                private = [a.name for a in node.names if a.name.startswith("_")]
                assert not private, f"{path.stem} imports {private} from {node.module}"
