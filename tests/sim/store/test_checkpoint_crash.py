"""Crash safety: a real ``vacfrac run`` killed (SIGKILL) inside a checkpoint write, at its first
save and at a later one, leaves a folder the next ``vacfrac run`` resumes or starts afresh in,
its temporary files removed, and ends with the outputs of an uninterrupted run, bit for bit
(wall times aside). The pause at the write is tests/crash_hook.py's, which only this test sets."""
import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sim.store.files import is_temp_file
from sim.store.journal import read_records
from sim.store.checkpoint import JOURNAL
from tests import REPO

HOOK = REPO / "tests" / "crash_hook.py"
SCENE = """m = 5
n = 4
vacancies = [[1, 1]]
strain_step = 0.005
strain_max = 0.02
observables = ["positions", "energy_per_particle", "virial"]
"""

pytestmark = pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc (Linux)")


def _vacfrac(*args, check=True):
    r = subprocess.run([sys.executable, "-m", "report.cli", *map(str, args)], capture_output=True,
                       text=True, timeout=600)
    assert not check or r.returncode == 0, r.stderr
    return r


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "s.toml"
    path.write_text(SCENE)
    return path


@pytest.fixture(scope="module")
def reference(scene_file, tmp_path_factory):
    """The outputs of an uninterrupted run."""
    out = tmp_path_factory.mktemp("ref") / "run"
    _vacfrac("run", scene_file, "--out", out, "--quiet")
    return _outputs(out)


def _outputs(folder):
    """The run's outputs without what differs between two runs of one scene: the wall times."""
    rows = list(csv.DictReader(io.StringIO((folder / "steps.csv").read_text())))
    for row in rows:
        row.pop("wall_s")
    summ = json.loads((folder / "summary.json").read_text())
    summ.pop("wall_s_total")
    summ.pop("files")  # the sha256 of steps.csv, which holds the wall times
    for row in summ["steps"]:
        row.pop("wall_s")
    return {"steps.csv": rows, "summary.json": summ,
            "trajectory.xyz": (folder / "trajectory.xyz").read_bytes()}


def _killed_in_save(scene_file, out, marker, save, where):
    """Start ``vacfrac run`` paused inside its ``save``-th checkpoint save (tests/crash_hook.py),
    wait for the pause, SIGKILL it there."""
    p = subprocess.Popen([sys.executable, str(HOOK), str(save), where, str(marker), "--", "run",
                          str(scene_file), "--out", str(out), "--quiet"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not marker.exists():
        if p.poll() is not None:
            raise AssertionError(f"vacfrac ended (rc {p.returncode}) without reaching save {save}'s "
                                 f"{where}: {p.communicate()[1]}")
        assert time.monotonic() - t0 < 300, "no pause within 300 s"
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.communicate()
    assert p.returncode == -signal.SIGKILL


@pytest.mark.parametrize("save, where", [(1, "write"), (1, "replace"), (3, "write")],
                         ids=["first save, half written", "first save, before its rename",
                              "third save, half appended"])
def test_a_run_killed_in_a_checkpoint_write_resumes_to_the_same_outputs(scene_file, reference,
                                                                        tmp_path, save, where):
    out = tmp_path / "run"
    _killed_in_save(scene_file, out, tmp_path / "paused", save, where)
    left = sorted(p.name for p in out.iterdir())
    temps = [n for n in left if is_temp_file(n)]
    if save == 1:  # the first save writes the journal whole, atomically: only its temporary file
        assert JOURNAL not in left and len(temps) == 1 and temps[0].startswith(f".{JOURNAL}."), left
    else:  # a later one appends: the journal ends in half a record
        records, torn = read_records((out / JOURNAL).read_bytes(), out / JOURNAL, 2 ** 30)
        assert not temps and torn is not None and len(records) == save, (left, torn)
    r = _vacfrac("run", scene_file, "--out", out, "--quiet")
    assert "wrote" in r.stdout and r.stderr == ""
    assert not [p.name for p in out.iterdir() if is_temp_file(p.name)]
    assert _outputs(out) == reference
    assert read_records((out / JOURNAL).read_bytes(), out / JOURNAL, 2 ** 30)[1] is None
