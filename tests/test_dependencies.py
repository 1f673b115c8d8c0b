"""Data flows one way: theory imports nothing of ours; sim imports nothing of validation or report;
validation (with its bench subpackage) nothing of report; report renders what validation returns,
so outside its command line it imports validation and theory but not sim; nothing outside the
command line imports the command line; only report imports matplotlib. Checked on the source (ast)."""
import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
OURS = {"theory", "sim", "validation", "report"}
ALLOWED = {"theory": {"theory"}, "sim": {"sim"}, "validation": {"validation", "sim", "theory"},
           "report": {"report", "validation", "theory"}, "report/cli": OURS}


def _imports(path, package=None):
    """Dotted names of the modules ``path`` imports, relative imports resolved against
    ``package`` (default: the package that holds ``path``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = package.split(".") if package else list(path.relative_to(ROOT).parts[:-1])
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            yield mod
            for a in node.names:          # ``from report import cli`` imports report.cli
                yield f"{mod}.{a.name}"


def _layer(path):
    rel = path.relative_to(ROOT).as_posix()
    return "report/cli" if rel.startswith("report/cli/") else rel.split("/")[0]


@pytest.mark.parametrize("pkg", sorted(OURS))
def test_layering(pkg):
    files = sorted((ROOT / pkg).rglob("*.py"))
    assert files
    for f in files:
        layer = _layer(f)
        for mod in _imports(f):
            top = mod.split(".")[0]
            if top in OURS:
                assert top in ALLOWED[layer], f"{f.relative_to(ROOT)} imports {mod}"
            if mod.startswith("report.cli") and layer != "report/cli":
                raise AssertionError(f"{f.relative_to(ROOT)} imports the command line ({mod})")
            if top == "matplotlib":
                assert pkg == "report", f"{f.relative_to(ROOT)} imports matplotlib"


def test_layering_check_resolves_relative_imports(tmp_path):
    """``from ..cli import x`` inside report/ is seen as an import of report.cli."""
    path = tmp_path / "probe.py"
    path.write_text("from .cli import main\nfrom . import figures\nfrom .. import sim\n")
    assert {"report.cli", "report.cli.main", "report.figures"} <= set(_imports(path, "report"))
    assert "report.cli" in set(_imports(path, "report.cli"))


def _from_imports(path):
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module:
            yield node.module, [a.name for a in node.names]


@pytest.mark.parametrize("pkg", sorted(OURS))
def test_no_private_names_across_packages(pkg):
    """A package uses only the public names of another (validation.bench only sim's public API)."""
    for f in sorted((ROOT / pkg).rglob("*.py")):
        for module, names in _from_imports(f):
            top = module.split(".")[0]
            if top in OURS and top != pkg:
                private = [n for n in names if n.startswith("_")]
                assert not private, f"{f.relative_to(ROOT)} imports {private} from {module}"


def test_peer_worker_imports_nothing_of_the_suite():
    """The peers' side runs in the peers' interpreter: of ours, only the modules of that side
    (worker, run_jax, run_lammps, law) and their packages, whose __init__ imports nothing but the
    standard library (validation's lists its public names, imported on first use by importlib)."""
    peers = ROOT / "validation" / "bench" / "peers"
    side = ("worker", "run_jax", "run_lammps", "law")
    for init in (ROOT / "validation", peers.parent, peers):
        assert not [m for m in _imports(init / "__init__.py")
                    if m.split(".")[0] not in sys.stdlib_module_names]
    for f in [peers / f"{name}.py" for name in side]:
        for mod in _imports(f):
            if mod.split(".")[0] in OURS and mod not in ("validation.bench.peers",):
                own = [f"validation.bench.peers.{s}" for s in side]
                assert any(mod == o or mod.startswith(o + ".") for o in own), \
                    f"{f.relative_to(ROOT)} imports {mod}"


# --- the order of validation's subpackages ------------------------------------------------------

#: validation's layers, lowest first: a module imports validation modules of its own layer or of
#: lower ones only. "shared" are the modules directly in validation/ that every layer uses (record,
#: vocabulary, failure, claim, cache, executor): they import no subpackage. "branches" holds the
#: continuation study of one scene (validation/branches/; the report's branch study and its claims
#: are in paper/); "accepted" the paper's unchecked relaxation's accepted states (issue 26).
VALIDATION_LAYERS = ("shared", "analysis", "stress", "branches", "layering", "accepted", "scans",
                     "paper", "bench")
#: known upward imports, each with its owner (none left: issue 25 moved the branch study into
#: validation/paper/, above the branches it computes)
UPWARD_KNOWN = set()


def _module(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _validation_layer(module, root=ROOT):
    """The layer of a dotted module name of validation (ValueError for a folder with no layer)."""
    parts = module.split(".")
    if len(parts) == 1:
        return "shared"
    if (root / "validation" / parts[1]).is_dir():
        if parts[1] not in VALIDATION_LAYERS:
            raise ValueError(f"validation/{parts[1]}/ has no place in VALIDATION_LAYERS")
        return parts[1]
    if parts[1].startswith("branch"):
        return "branches"
    if parts[1] == "accepted":
        return "accepted"
    return "shared"


def test_validation_subpackages_in_order():
    rank = {name: i for i, name in enumerate(VALIDATION_LAYERS)}
    wrong = []
    for f in sorted((ROOT / "validation").rglob("*.py")):
        me = _module(f)
        mine = _validation_layer(me)
        for mod in _imports(f):
            if not mod.startswith("validation.") or any(
                    me == a and (mod == b or mod.startswith(b + ".")) for a, b in UPWARD_KNOWN):
                continue
            theirs = _validation_layer(mod)
            if rank[theirs] > rank[mine] or (mine == "shared" and theirs != "shared"):
                wrong.append(f"{f.relative_to(ROOT)} ({mine}) imports {mod} ({theirs})")
    assert not wrong, "imports against validation's layer order:\n" + "\n".join(wrong)


def test_validation_layer_names_every_folder(tmp_path):
    assert _validation_layer("validation.analysis.order") == "analysis"
    assert _validation_layer("validation.branch_study") == "branches"
    assert _validation_layer("validation.record") == "shared"
    (tmp_path / "validation" / "nowhere").mkdir(parents=True)
    with pytest.raises(ValueError, match="nowhere/ has no place"):
        _validation_layer("validation.nowhere.module", tmp_path)


# --- the order of theory's subpackages ----------------------------------------------------------

#: theory's layers, lowest first: a module imports theory modules of its own layer or of lower ones
#: only; "top" are the modules directly in theory/ (closed forms, the compiled cache, the summaries)
THEORY_LAYERS = ("tools", "isotropic", "dislocation", "lattice", "top")


def _theory_layer(module):
    """The layer of a dotted module name of theory: its subpackage, or "top"."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in THEORY_LAYERS else "top"


def test_theory_subpackages_in_order():
    rank = {name: i for i, name in enumerate(THEORY_LAYERS)}
    folders = {p.name for p in (ROOT / "theory").iterdir() if (p / "__init__.py").is_file()}
    assert folders == set(THEORY_LAYERS) - {"top"}, f"theory/ subpackages {sorted(folders)}"
    wrong = [f"{f.relative_to(ROOT)} imports {mod}"
             for f in sorted((ROOT / "theory").rglob("*.py"))
             for mod in _imports(f) if mod.startswith("theory.")
             and rank[_theory_layer(mod)] > rank[_theory_layer(_module(f))]]
    assert not wrong, "imports against theory's layer order:\n" + "\n".join(wrong)


def test_theory_layer_names_the_subpackage():
    assert _theory_layer("theory.lattice.anisotropic") == "lattice"
    assert _theory_layer("theory.tools") == "tools"
    assert _theory_layer("theory.summary") == _theory_layer("theory") == "top"


# --- no import cycle, no import inside a function -----------------------------------------------

#: modules exempt from the two rules below (none left: issue 25's sim/continuation/ has no
#: continuation <-> singular cycle and its modules no in-function imports)
ISSUE_25 = set()


def _modules():
    return {_module(f): f for pkg in sorted(OURS) for f in sorted((ROOT / pkg).rglob("*.py"))}


def _graph():
    """Each module of ours -> the modules of ours it imports (anywhere in the file)."""
    mods = _modules()
    return {m: {i for i in _imports(f) if i in mods and i != m} for m, f in mods.items()}


def _cycles(graph):
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = set()
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.add(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_no_import_cycle():
    """No module of ours reaches itself through the imports of others (module-level or inside
    functions: both are a dependency); issue 25's continuation <-> singular aside."""
    cycles = [c for c in _cycles(_graph()) if not set(c) <= ISSUE_25]
    assert not cycles, f"import cycles: {cycles}"


def test_cycle_check_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


#: where an import of our own modules may stand inside a function, and why: the command line
#: imports each command's work in its run (``vacfrac theory`` loads no numba, only ``vacfrac
#: report`` matplotlib: tests/report/cli/test_main.py); theory.compiled derives with sympy only on
#: a cache miss (``vacfrac theory`` without sympy)
LAZY_ALLOWED = ("report/cli/", "theory/compiled.py")


def _function_imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and (node.level or
                                                         (node.module or "").split(".")[0] in OURS):
                    yield node.lineno, "." * node.level + (node.module or "")
                elif isinstance(node, ast.Import):
                    yield from ((node.lineno, a.name) for a in node.names
                                if a.name.split(".")[0] in OURS)


def test_no_import_of_our_modules_inside_functions():
    found = []
    for module, f in _modules().items():
        rel = f.relative_to(ROOT).as_posix()
        if module in ISSUE_25 or rel.startswith(LAZY_ALLOWED):
            continue
        found += [f"{rel}:{line} imports {mod}" for line, mod in _function_imports(f)]
    assert not found, "imports of our modules inside functions:\n" + "\n".join(found)


# --- sizes: modules and folders -------------------------------------------------------------------

#: the most lines a module of ours holds (a longer one is split by job)
MAX_MODULE_LINES = 400
#: the most modules (``__init__`` aside) a folder of ours holds, with the folders still above it:
#: report/cli/ (13: one module per command); sim/ holds 12 since issue 25's continuation and
#: singular modules moved into sim/continuation/ (sim/symmetry.py came in); theory/ is in subpackages
MAX_FOLDER_MODULES = 12
OVER_FOLDERS = {"report/cli": 13}


def test_no_module_over_400_lines():
    long = [f"{f.relative_to(ROOT)}: {n}" for f in sorted(ROOT.glob("*/**/*.py"))
            if f.relative_to(ROOT).parts[0] in OURS
            and (n := len(f.read_text().splitlines())) > MAX_MODULE_LINES]
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_no_folder_over_12_modules():
    over = {}
    for pkg in sorted(OURS):
        for folder in [ROOT / pkg, *sorted(p for p in (ROOT / pkg).rglob("*") if p.is_dir())]:
            n = len([f for f in folder.glob("*.py") if f.name != "__init__.py"])
            if n > MAX_FOLDER_MODULES:
                over[folder.relative_to(ROOT).as_posix()] = n
    grown = {k: n for k, n in over.items() if n > OVER_FOLDERS.get(k, MAX_FOLDER_MODULES)}
    assert not grown, f"folders over {MAX_FOLDER_MODULES} modules: {grown}"


# --- sizes: functions -----------------------------------------------------------------------------

#: the most lines a function spans (``def`` to its last line) and the most parameters it takes
#: (``self``/``cls`` aside), outside the jitted kernels, where numba wants plain arrays and scalars
MAX_FUNCTION_LINES = 80
MAX_PARAMETERS = 8
#: the functions still above them ("path:qualified name": why, or whose issue changes them); the
#: test fails on a new one and on one that is no longer above, so this list only shrinks
FUNCTION_EXEMPTIONS = {
    # issue 25's branch code: each states its reason in its docstring (the augmented system's and
    # the tine predictor's inputs are the located point's own; continue_branch's are keywords)
    "sim/continuation/singular.py:locate_singular": "issue 25, reason in the docstring",
    "sim/continuation/stepper.py:continue_branch": "issue 25, keyword options",
    "sim/continuation/switching.py:tine_start": "issue 25, reason in the docstring",
    "validation/branches/diagram.py:diagram": "issue 25, reason in the docstring",
    # the contact law as a record through evaluate / hessian / factorize crosses issue 25's files
    "sim/evaluation.py:_prepare": "contact law as a record (after issue 25)",
    "sim/evaluation.py:evaluate": "contact law as a record (after issue 25)",
    "sim/evaluation.py:hessian_csr": "contact law as a record (after issue 25)",
    "sim/linalg/factor.py:hessian": "contact law as a record (after issue 25)",
    "sim/linalg/factor.py:factorize": "contact law as a record (after issue 25)",
    "sim/linalg/factor.py:factorize_shifted": "contact law as a record (after issue 25)",
    "sim/linalg/factor.py:Factor.__init__": "contact law as a record (after issue 25)",
    "sim/minimizers/newton.py:_fire": "contact law as a record (after issue 25)",
    "sim/minimizers/newton.py:newton": "9 parameters: its caller relax (issue 26) passes them",
    # issue 26 (sim/scene.py, sim/protocol.py, sim/minimizers/minimize.py, validation/paper/claims.py)
    "sim/scene.py:Scene.__post_init__": "issue 26",
    "sim/protocol.py:relax_verified": "issue 26",
    "sim/minimizers/minimize.py:relax": "issue 26",
    "validation/paper/claims.py:claims_table": "issue 26",
    # issues 28/29 (report/build.py)
    "report/build.py:_render": "issues 28/29",
    # not yet split (issue 24's remainder)
    "validation/analysis/critical.py:bisect_event": "the bracket as a record",
    "validation/analysis/critical.py:_bisect": "the bracket as a record",
    # one body on purpose: the reason stands in the docstring
    "validation/bench/peers/run_jax.py:make_jax_relaxer": "docstring",
    "validation/bench/peers/run_jax.py:run_jax": "docstring",
    "validation/bench/peers/run_jax.py:run_jax.one": "docstring",
}


def _jitted(fn) -> bool:
    return any("jit" in ast.unparse(d) for d in fn.decorator_list)


def _function_sizes(path):
    """(qualified name, lines, parameters, jitted) of every function in ``path``."""
    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = child.args
                params = [*a.posonlyargs, *a.args, *a.kwonlyargs, *filter(None, (a.vararg, a.kwarg))]
                if isinstance(node, ast.ClassDef) and params and params[0].arg in ("self", "cls"):
                    params = params[1:]
                name = prefix + child.name
                yield name, child.end_lineno - child.lineno + 1, len(params), _jitted(child)
                yield from walk(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, prefix + child.name + ".")
            else:
                yield from walk(child, prefix)
    yield from walk(ast.parse(path.read_text(), filename=str(path)), "")


def test_function_sizes_measure_lines_and_parameters(tmp_path):
    f = tmp_path / "probe.py"
    f.write_text("class A:\n    def m(self, a, *b, c, **d):\n        def inner(x):\n            return x\n"
                 "        return inner\n\n@numba.njit(cache=True)\ndef k(a, b):\n    return a\n")
    assert list(_function_sizes(f)) == [("A.m", 4, 4, False), ("A.m.inner", 2, 1, False),
                                        ("k", 2, 2, True)]


def test_no_function_over_80_lines_or_8_parameters():
    over = {}
    for pkg in sorted(OURS):
        for f in sorted((ROOT / pkg).rglob("*.py")):
            for name, lines, params, jitted in _function_sizes(f):
                if not jitted and (lines > MAX_FUNCTION_LINES or params > MAX_PARAMETERS):
                    over[f"{f.relative_to(ROOT).as_posix()}:{name}"] = (lines, params)
    new = {k: v for k, v in over.items() if k not in FUNCTION_EXEMPTIONS}
    assert not new, (f"functions over {MAX_FUNCTION_LINES} lines or {MAX_PARAMETERS} parameters "
                     f"(lines, parameters): {new}")
    gone = sorted(set(FUNCTION_EXEMPTIONS) - set(over))
    assert not gone, f"no longer over the limits: take them out of FUNCTION_EXEMPTIONS: {gone}"
