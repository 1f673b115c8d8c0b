"""sim.version: the code version hashes every .py file of theory, sim and validation, their
subpackages included, and nothing else; $VACFRAC_CODE_VERSION pins it (bad values refused)."""
import pytest

from sim import version


def _tree(root, files):
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


def test_the_hash_covers_subpackages_and_only_python(tmp_path):
    _tree(tmp_path, {"validation/__init__.py": "", "validation/bench/suite/sweep.py": "a = 1\n",
                     "validation/notes.md": "x", "validation/__pycache__/x.py": "junk"})
    assert version.source_files(("validation",), tmp_path) == [
        "validation/__init__.py", "validation/bench/suite/sweep.py"]
    before = version.source_hash(("validation",), tmp_path)
    (tmp_path / "validation/notes.md").write_text("y")  # not source: same hash
    assert version.source_hash.__wrapped__(("validation",), tmp_path) == before
    (tmp_path / "validation/bench/suite/sweep.py").write_text("a = 2\n")  # two levels down
    assert version.source_hash.__wrapped__(("validation",), tmp_path) != before


def test_a_move_changes_the_hash(tmp_path):
    """The path is hashed with the contents: the same file in another subpackage is other code."""
    _tree(tmp_path, {"sim/a/x.py": "a = 1\n"})
    h = version.source_hash.__wrapped__(("sim",), tmp_path)
    (tmp_path / "sim/a/x.py").rename(tmp_path / "sim/x.py")
    assert version.source_hash.__wrapped__(("sim",), tmp_path) != h


def test_the_repository_hash_reads_every_subpackage():
    files = version.source_files()
    assert "validation/bench/suite/sweep.py" in files and "sim/version.py" in files
    assert not [f for f in files if f.startswith(("report/", "tests/"))]


@pytest.mark.parametrize("pin,ok", [("0.1.0+0123456789ab", True), ("0.1.0", False),
                                    ("0.1.0+0123456789AB", False), ("", False)])
def test_the_pin(monkeypatch, pin, ok):
    monkeypatch.setenv(version.PIN, pin)
    version.code_version.cache_clear()
    try:
        if ok:
            assert version.code_version() == pin
        else:
            with pytest.raises(ValueError, match=version.PIN):
                version.code_version()
    finally:
        monkeypatch.delenv(version.PIN)
        version.code_version.cache_clear()
    assert version.code_version().endswith("+" + version.source_hash())
