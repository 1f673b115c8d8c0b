"""Data flows one way: theory imports nothing of ours; sim imports nothing of validation or report;
validation nothing of report; only report imports matplotlib. Checked on the source (ast)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
OURS = {"theory", "sim", "validation", "report"}
ALLOWED = {"theory": {"theory"}, "sim": {"sim"}, "validation": {"validation", "sim", "theory"},
           "report": OURS}


def _imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: stays inside its own package
                continue
            yield (node.module or "").split(".")[0]


@pytest.mark.parametrize("pkg", sorted(OURS))
def test_layering(pkg):
    files = sorted((ROOT / pkg).rglob("*.py"))
    assert files
    for f in files:
        for mod in _imports(f):
            if mod in OURS:
                assert mod in ALLOWED[pkg], f"{f.relative_to(ROOT)} imports {mod}"
            if mod == "matplotlib":
                assert pkg == "report", f"{f.relative_to(ROOT)} imports matplotlib"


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


def test_peer_worker_imports_nothing_of_ours():
    """The peers' side runs in the peers' interpreter: nothing of the suite but its own modules."""
    for f in sorted((ROOT / "validation" / "bench").glob("peer_*.py")):
        assert not set(_imports(f)) & OURS, f"{f.relative_to(ROOT)} imports the suite"
