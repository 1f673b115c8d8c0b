"""`make report` leaves the git tree clean: what a build writes on every run whatever the results
(the run times, report.build.TIMING_FILES) is ignored by git, never committed, so rebuilding
rewrites no committed file unless the results changed (REPORT.md holds no time stamp)."""
import shutil
import subprocess

import pytest

from report import paths
from report.build import TIMING_FILES
from tests import REPO

pytestmark = pytest.mark.skipif(shutil.which("git") is None or not (REPO / ".git").exists(),
                                reason="needs the git checkout")


def _git(*args):
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True)


@pytest.mark.parametrize("name", TIMING_FILES)
def test_the_timing_files_are_ignored_and_untracked(name):
    target = (paths.OUT_DIR / name).relative_to(REPO)
    assert _git("ls-files", "--error-unmatch", str(target)).returncode != 0, f"{target} is tracked"
    assert _git("check-ignore", "-q", str(target)).returncode == 0, f"{target} is not ignored"
