"""The README's Python example runs as printed: its code block, run in an empty folder, prints
exactly the output block after it and writes nothing into the current folder (the library's
defaults cache nothing and write no file)."""
import os
import re
import subprocess
import sys

from tests import REPO


def _blocks():
    text = (REPO / "README.md").read_text()
    sec = text.split("## Python, sites and OVITO", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", sec, re.S).group(1)
    out = re.search(r"```text\n(.*?)```", sec, re.S).group(1)
    return code, out


def test_the_readme_example_prints_what_the_readme_says(tmp_path):
    code, expected = _blocks()
    got = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         env=os.environ | {"PYTHONPATH": str(REPO)}, timeout=900)
    assert got.returncode == 0, got.stderr
    assert got.stdout == expected
    assert list(tmp_path.iterdir()) == []  # the numba and theory caches go to the user's ~/.cache
