"""report.paths.DEFAULT_CACHE, the command line's result cache: $VACFRAC_CACHE when set (and not
empty: an empty one named the current folder), the checkout's .cache/vacfrac, and for an installed
package the user's cache folder, never the current folder or site-packages."""
from pathlib import Path

from report import paths


def test_the_cache_folder_is_never_the_current_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("VACFRAC_CACHE", str(tmp_path / "mine"))
    assert paths._default_cache() == tmp_path / "mine"
    monkeypatch.setenv("VACFRAC_CACHE", "")
    assert paths._default_cache() == paths.REPO_ROOT / ".cache" / "vacfrac"  # a checkout
    monkeypatch.setattr(paths, "REPO_ROOT", tmp_path / "site-packages")  # installed: no pyproject
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert paths._default_cache() == tmp_path / "xdg" / "vacfrac" / "results"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert paths._default_cache() == Path.home() / ".cache" / "vacfrac" / "results"
