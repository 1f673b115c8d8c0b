"""theory imports nothing of ours: only the standard library, numpy, sympy and theory itself."""
import ast
import sys
from tests import REPO

THEORY = REPO / "theory"
ALLOWED = {"numpy", "sympy", "theory"}


def _imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node.module.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            yield "theory"          # relative import stays inside the package


def test_theory_imports_only_stdlib_numpy_sympy():
    files = sorted(THEORY.rglob("*.py"))
    assert len(files) > 5
    for path in files:
        for name in _imports(path):
            assert name in ALLOWED or name in sys.stdlib_module_names, f"{path.relative_to(THEORY)} imports {name}"


def test_layering_check_would_catch_a_bad_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import sim.lattice\nfrom validation import defects\n")
    assert {"sim", "validation"} <= set(_imports(bad))
