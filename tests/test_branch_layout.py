"""The layout of the continuation and branch code (issue 24's rules for this area): no import
cycle among sim.continuation's modules, sim.continuation generic (it imports nothing else of ours),
no in-function import of our own modules and no module over 400 lines in sim/continuation,
sim/symmetry.py, validation/branches, the report's branch study and its figures and section; no
function there over 8 parameters or 80 lines unless its docstring says why ("Signature:" or
"Length:")."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
AREA = (sorted((ROOT / "sim" / "continuation").glob("*.py")) + [ROOT / "sim" / "symmetry.py"]
        + sorted((ROOT / "validation" / "branches").glob("*.py"))
        + [ROOT / "validation" / "paper" / f for f in ("branch_study.py", "branch_claims.py")]
        + [ROOT / "validation" / "bench" / "fold.py", ROOT / "report" / "figures" / "branches.py",
           ROOT / "report" / "sections" / "branches.py"])
OURS = ("theory", "sim", "validation", "report")
MAX_PARAMETERS, MAX_LINES = 8, 80


def _module(path):
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


def _imports(path, top_level_only=False):
    """(dotted module, line, at module level) of each import of ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text())
    pkg = _module(path).split(".")
    if path.name != "__init__.py":
        pkg = pkg[:-1]
    level0 = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = pkg[:len(pkg) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            yield mod, node.lineno, id(node) in level0
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno, id(node) in level0


def test_no_import_cycle_in_sim_continuation():
    mods = {_module(p): p for p in sorted((ROOT / "sim" / "continuation").glob("*.py"))}
    graph = {m: {i for i, _, _ in _imports(p) if i in mods and i != m} for m, p in mods.items()}
    graph["sim.continuation"] = set()  # the package's names are re-exports, imported by no module

    def visit(m, stack):
        assert m not in stack, f"import cycle: {' -> '.join(stack + [m])}"
        for n in graph[m]:
            visit(n, stack + [m])
    for m in graph:
        visit(m, [])


def test_continuation_is_generic():
    for p in sorted((ROOT / "sim" / "continuation").glob("*.py")):
        for mod, line, _ in _imports(p):
            if mod.split(".")[0] in OURS:
                assert mod.startswith("sim.continuation"), f"{p.name}:{line} imports {mod}"


def test_no_in_function_imports_of_our_modules_and_short_modules():
    for p in AREA:
        for mod, line, top in _imports(p):
            if mod.split(".")[0] in OURS:
                assert top, f"{p.relative_to(ROOT)}:{line} imports {mod} inside a function"
        n = len(p.read_text().splitlines())
        assert n <= 400, f"{p.relative_to(ROOT)} has {n} lines"


def test_short_signatures_and_bodies_or_a_stated_reason():
    long = []
    for p in AREA:
        for node in ast.walk(ast.parse(p.read_text())):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            a = node.args
            n_par = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
            n_lines = node.end_lineno - node.lineno + 1
            doc = ast.get_docstring(node) or ""
            if n_par > MAX_PARAMETERS and "Signature:" not in doc:
                long.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.name}: {n_par} parameters")
            if n_lines > MAX_LINES and "Length:" not in doc:
                long.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.name}: {n_lines} lines")
    assert not long, "\n".join(long)
