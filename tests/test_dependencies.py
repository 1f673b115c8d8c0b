"""Data flows one way: theory imports nothing of ours; sim imports nothing of validation or report;
validation (with its bench subpackage) nothing of report; report renders what validation returns,
so outside its command line it imports validation and theory but not sim; nothing outside the
command line imports the command line; only report imports matplotlib. Checked on the source (ast)."""
import ast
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
    (worker, run_jax, run_lammps, law) and their packages, whose __init__ imports nothing."""
    peers = ROOT / "validation" / "bench" / "peers"
    side = ("worker", "run_jax", "run_lammps", "law")
    for init in (ROOT / "validation", peers.parent, peers):
        assert not list(_imports(init / "__init__.py"))
    for f in [peers / f"{name}.py" for name in side]:
        for mod in _imports(f):
            if mod.split(".")[0] in OURS and mod not in ("validation.bench.peers",):
                own = [f"validation.bench.peers.{s}" for s in side]
                assert any(mod == o or mod.startswith(o + ".") for o in own), \
                    f"{f.relative_to(ROOT)} imports {mod}"
