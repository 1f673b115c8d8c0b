"""``vacfrac sweep`` refuses hostile and careless input before any work, in one line with exit
code 2 naming the flag, field or path (issue 23): SWEEP.toml files that are nested without end,
hold dates, have too many points, are not regular files or are too large; claims ``by`` a field
that does not exist; ``--workers`` out of range; empty paths and addresses; addresses that answer
but are not a dask scheduler (real sockets on 127.0.0.1); an ``--out`` that holds a run or
another sweep's table. Ctrl-C of a real sweep is one line and exit code 130 naming the command
that resumes. Every JSON the sweep writes is valid JSON."""
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from report.cli import main
from validation.scans.files import MAX_DEPTH, MAX_POINTS, scan_from_dict
from validation.scans.table import table_folder_conflict
from tests import REPO

ROOT = REPO
BASE = 'name = "t"\nbase = {base = "one-point", m = 8, strain_step = 0.005}\nresolution = 1e-3\n'


class _Work(Exception):
    """Raised if a refused sweep starts any work."""


@pytest.fixture
def no_work(monkeypatch):
    """Any cluster start or point computation fails the test."""
    import report.cli.sweep
    import validation.scans.runner

    def boom(*a, **k):
        raise _Work
    monkeypatch.setattr(validation.scans.runner, "run_scan", boom)
    monkeypatch.setattr(report.cli.sweep, "_local_cluster", boom)


def _refused(capsys, argv, *words):
    rc = main(argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, (rc, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def _sweep_file(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# -- the SWEEP.toml --------------------------------------------------------------------------------
@pytest.mark.parametrize("text, words", [
    ("[grid]\nm = " + "[" * 5000 + "]" * 5000 + "\n", ["nested too deeply"]),
    ("base = " + "{a = " * 5000 + "1" + "}" * 5000 + "\n", ["nested too deeply"]),
    (BASE + "[grid]\nvacancies = " + "[" * 200 + "]" * 200 + "\n",
     ["grid.vacancies", f"nested more than {MAX_DEPTH} deep"]),
    (BASE + "[grid]\nm = [1979-05-27, 1980-01-01]\n", ["grid.m[0]", "1979-05-27", "date or time"]),
    (BASE + "[grid]\nseed = [07:32:00]\n", ["grid.seed[0]", "07:32:00"]),
    (BASE.replace("m = 8", "m = 1979-05-27T07:32:00Z"), ["base.m", "1979-05-27T07:32:00"]),
    (BASE + "[grid]\nseed = " + str(list(range(1000))) + "\nalpha = "
     + str([2.5 + i * 1e-4 for i in range(100)]) + "\n",
     ["100000 points", f"at most {MAX_POINTS} points", "1000 seed x 100 alpha"]),
    (BASE + "[grid]\nseed = " + str(list(range(1000))) + "\nalpha = "
     + str([2.5 + i * 1e-4 for i in range(1000)]) + "\n", ["1000000 points"]),
    (BASE + "[description]\ntext = 'x'\n", ["description must be a string", "a table"]),
    (BASE + "[grid]\nseed = [0, 1]\n[claim]\nclaim = 'x'\nby = 'sed'\n",
     ["claim.by = \"sed\"", "valid: ['name', 'seed']"]),
    (BASE + "[claim]\nclaim = 'x'\nby = 'seed'\n", ["claim.by = \"seed\"", "valid: ['name']"]),
    (BASE + "[grid]\nm = [8, 8, 8.0]\n", ["grid.m gives 8 twice", "entries 1 and 2"]),
    (BASE + "[[scenes]]\nseed = 1\n[[scenes]]\nseed = 1\n", ["[[scenes]] gives", "twice"]),
])
def test_bad_sweep_files_are_one_line(no_work, capsys, tmp_path, text, words):
    path = _sweep_file(tmp_path, text)
    line = _refused(capsys, ["sweep", str(path), "--store", str(tmp_path / "store")], str(path), *words)
    assert line.startswith("error: ")
    assert not (tmp_path / "store").exists()


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "folder", "big", "missing"])
def test_sweep_file_must_be_a_small_regular_file(no_work, capsys, tmp_path, kind):
    """Never read in full unless it is a regular file under 1 MB: a FIFO (which would block), a
    symlink to /dev/zero (which never ends), a folder, a 2 MB file."""
    path = tmp_path / "s.toml"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev-zero":
        path.symlink_to("/dev/zero")
    elif kind == "folder":
        path.mkdir()
    elif kind == "big":
        path.write_text(BASE + "#" * (2 << 20))
    words = {"fifo": "not a regular file", "dev-zero": "not a regular file", "folder": "is a folder",
             "big": "over 1 MB", "missing": "does not exist"}[kind]
    _refused(capsys, ["sweep", str(path), "--store", str(tmp_path / "store")],
             f"sweep file {path}", words)


def test_a_symlink_to_a_sweep_file_is_followed(tmp_path):
    real = _sweep_file(tmp_path, BASE + "[grid]\nseed = [0, 1]\n", "real.toml")
    (tmp_path / "link.toml").symlink_to(real)
    from validation.scans.files import load_scan
    assert [p.params for p in load_scan(tmp_path / "link.toml").points] == [{"seed": 0}, {"seed": 1}]


def test_points_of_one_scene_keep_their_own_params():
    """m = 8 and m = 8.0 spell one scene: two points, one scene key, each its own params (the
    table then has two rows computed once)."""
    sw = scan_from_dict({"base": "one-point", "grid": {"m": [8, 8.0], "seed": [0, 1]}})
    assert [p.params for p in sw.points] == [{"m": 8, "seed": 0}, {"m": 8, "seed": 1},
                                             {"m": 8.0, "seed": 0}, {"m": 8.0, "seed": 1}]
    assert [p.scene.key() for p in sw.points[:2]] == [p.scene.key() for p in sw.points[2:]]
    assert isinstance(sw.points[2].params["m"], float)


def test_the_cap_is_checked_before_any_point_is_built(monkeypatch):
    """10^6 points are refused without building one Scene (before: 35 s and 840 MB to load)."""
    import validation.scans.files
    built = []
    monkeypatch.setattr(validation.scans.files, "scene_from_dict", lambda d: built.append(d))
    with pytest.raises(ValueError, match="1000000 points"):
        scan_from_dict({"base": "one-point", "grid": {"seed": list(range(1000)),
                                                       "m": list(range(8, 1008))}})
    assert built == []
    monkeypatch.undo()
    assert len(scan_from_dict({"base": "one-point", "grid": {"seed": list(range(100)), "alpha": [
        2.5 + i * 1e-3 for i in range(100)]}}).points) == MAX_POINTS   # the cap itself is allowed


# -- the flags -------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, words", [
    (["--workers", "100000"], ["argument --workers", f"in [1, {4 * (os.cpu_count() or 1)}]"]),
    (["--workers", "0"], ["argument --workers"]),
    (["--scheduler", ""], ["argument --scheduler", "is empty"]),
    (["--store", ""], ["argument --store", "is empty"]),
    (["--out", ""], ["argument --out", "is empty"]),
    (["--out", "  "], ["argument --out", "is empty"]),
    (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], ["--workers", "--scheduler"]),
])
def test_bad_flags_are_one_line(no_work, capsys, tmp_path, argv, words):
    path = _sweep_file(tmp_path, BASE)
    _refused(capsys, ["sweep", str(path), *argv], *words)


# -- the scheduler: real sockets on 127.0.0.1 -------------------------------------------------------
def _serve(handle):
    """A TCP server on an ephemeral loopback port that runs ``handle(conn)`` for each connection
    in a thread; returns (address, stop)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    conns = []

    def loop():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            conns.append(conn)
            threading.Thread(target=handle, args=(conn,), daemon=True).start()
    threading.Thread(target=loop, daemon=True).start()

    def stop():
        srv.close()
        for c in conns:
            c.close()
    return f"tcp://127.0.0.1:{srv.getsockname()[1]}", stop


def _silent(conn):
    pass  # accepts and says nothing, the connection left open


def _garbage(conn):
    try:
        conn.sendall(bytes(range(256)) * 8 + b"\xff" * 64)
    except OSError:
        pass


@pytest.fixture
def http_server():
    class Quiet(BaseHTTPRequestHandler):
        def log_message(self, *a):
            pass
    srv = ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"tcp://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


@pytest.mark.parametrize("peer", ["http", "silent", "garbage"])
def test_an_address_that_is_not_a_dask_scheduler_is_refused(no_work, capsys, tmp_path, peer,
                                                            http_server):
    """Before: an HTTP server gave no output for 60 s, a silent peer 31 s, garbage "out of
    memory" with rc 1. Now each is refused within about --timeout (1 s here; the bound below
    only guards against the hang) with rc 2 and one line naming --scheduler."""
    if peer == "http":
        address, stop = http_server, lambda: None
    else:
        address, stop = _serve({"silent": _silent, "garbage": _garbage}[peer])
    path = _sweep_file(tmp_path, BASE)
    try:
        t0 = time.monotonic()
        line = _refused(capsys, ["sweep", str(path), "--scheduler", address, "--timeout", "1",
                                 "--store", str(tmp_path / "store")], f"--scheduler {address}")
        assert time.monotonic() - t0 < 20
    finally:
        stop()
    assert line.startswith(f"error: --scheduler {address}: ")
    assert ("not as a dask scheduler" in line) or ("no dask scheduler answered within 1 s" in line)
    assert not (tmp_path / "store").exists() or not list((tmp_path / "store").rglob("*.json"))


# -- --out -----------------------------------------------------------------------------------------
def _run_folder(folder):
    """A finished run's folder (as `vacfrac run` leaves it, its files' contents abridged)."""
    folder.mkdir()
    files = {"summary.json": '{"scene_key": "abc"}\n', "steps.csv": "step\n1\n",
             "trajectory.xyz": "1\n\nX 0 0 0\n"}
    for name, text in files.items():
        (folder / name).write_text(text)
    return files


def test_out_never_overwrites_a_run_folder(no_work, capsys, tmp_path):
    """A sweep named "summary" with --out at a finished run folder: refused before any work
    (before: its summary.json was replaced)."""
    out = tmp_path / "run"
    files = _run_folder(out)
    path = _sweep_file(tmp_path, BASE.replace('name = "t"', 'name = "summary"'))
    _refused(capsys, ["sweep", str(path), "--out", str(out), "--store", str(tmp_path / "st")],
             "--out", "holds a vacfrac run's files (steps.csv, trajectory.xyz, summary.json)", "--force")
    assert {n: (out / n).read_text() for n in files} == files
    path = _sweep_file(tmp_path, BASE.replace('name = "t"', 'name = "other"'))   # any name
    _refused(capsys, ["sweep", str(path), "--out", str(out), "--store", str(tmp_path / "st")],
             "holds a vacfrac run's files")


def test_out_never_overwrites_another_sweeps_table(no_work, capsys, tmp_path):
    """--out holding NAME.json of another sweep named NAME (other points), or a NAME.csv that is
    no sweep's: refused before any work, the files unchanged."""
    from validation.scans.files import load_scan
    from validation.scans.store import PointStore
    from validation.scans.table import PointResult, ScanTable
    out = tmp_path / "out"
    out.mkdir()
    other = load_scan(_sweep_file(tmp_path, BASE + "[grid]\nseed = [5, 6]\n", "other.toml"))
    rows = tuple(PointResult(params=p.params, name=p.scene.name, scene_key=p.scene.key(),
                             code_version="v", resolution=other.resolution, eps_symmetry_break=None,
                             eps_split=None, eps_vanish=None, wall_s=1.0) for p in other.points)
    PointStore(tmp_path / "st").write_table(ScanTable("t", rows, 2, 0), folder=out)
    assert table_folder_conflict(out, other) is None            # the sweep's own table
    def files():  # the lock file (.vacfrac.lock, empty) aside
        return {p.name: p.read_bytes() for p in out.iterdir() if p.name != ".vacfrac.lock"}
    before = files()
    path = _sweep_file(tmp_path, BASE + "[grid]\nseed = [0, 1]\n")
    _refused(capsys, ["sweep", str(path), "--out", str(out), "--store", str(tmp_path / "st")],
             "--out", "t.csv, t.json", "not a table of this sweep")
    assert files() == before
    (out / "t.json").unlink()
    (out / "t.csv").write_text("my own notes\n")
    _refused(capsys, ["sweep", str(path), "--out", str(out), "--store", str(tmp_path / "st")],
             "t.csv")
    assert (out / "t.csv").read_text() == "my own notes\n"


def test_a_sweep_named_like_a_run_file_owns_its_table(tmp_path):
    """A sweep named "summary" writes summary.json, a run's file name: its own rerun is still its
    own (not refused as a run folder), another sweep named "summary" is refused."""
    from validation.scans.files import load_scan
    from validation.scans.store import PointStore
    from validation.scans.table import PointResult, ScanTable
    mine = load_scan(_sweep_file(tmp_path, BASE.replace('"t"', '"summary"')))
    other = load_scan(_sweep_file(tmp_path, BASE.replace('"t"', '"summary"') + "[grid]\nseed = [1]\n"))
    p = mine.points[0]
    row = PointResult(params=p.params, name=p.scene.name, scene_key=p.scene.key(), code_version="v",
                      resolution=mine.resolution, eps_symmetry_break=None, eps_split=None,
                      eps_vanish=None, wall_s=1.0)
    PointStore(tmp_path).write_table(ScanTable("summary", (row,), 1, 0), folder=tmp_path / "out")
    assert table_folder_conflict(tmp_path / "out", mine) is None
    assert "summary.json" in table_folder_conflict(tmp_path / "out", other)


def test_out_takes_the_run_lock(no_work, capsys, tmp_path):
    """--out in use by a `vacfrac run` (its lock held) is refused before any work."""
    from sim.store.run_folder import FolderLock
    out = tmp_path / "out"
    path = _sweep_file(tmp_path, BASE)
    with FolderLock(out):
        _refused(capsys, ["sweep", str(path), "--out", str(out), "--store", str(tmp_path / "st")],
                 "--out", "in use by another vacfrac run")


def test_committed_tables_are_their_sweeps_own():
    """`make sizes` reruns a committed scan into scans/results: each committed table is its own
    sweep's (same name, scenes, resolution), so the rerun replaces it without --force (also
    stiff.json and vacancy-count.json, whose rows 9, and 1 and 3, hold pushes.toml's params: they
    were written before a row's params were its own point's)."""
    from validation.scans.files import load_scan
    for toml in sorted((ROOT / "scans").glob("*.toml")):
        sweep = load_scan(toml)
        if (ROOT / "scans" / "results" / f"{sweep.name}.json").exists():
            assert table_folder_conflict(ROOT / "scans" / "results", sweep) is None, toml


# -- JSON ------------------------------------------------------------------------------------------
def _strict(text):
    def bad(token):
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=bad)


def test_tables_with_non_finite_numbers_are_valid_json(tmp_path):
    """A non-finite number (none is ever stored: entries are checked) would be written as null,
    never as NaN or Infinity."""
    from validation.record import json_text
    from validation.scans.store import PointStore
    from validation.scans.table import PointResult, ScanTable
    from validation.analysis.records import EventValue
    row = PointResult(params={"seed": 0}, name="one-point", scene_key="k", code_version="v",
                      resolution=1e-3, eps_symmetry_break=None,
                      eps_split=EventValue(float("nan"), (0.01, float("inf"))), eps_vanish=None,
                      wall_s=float("inf"))
    table = ScanTable("t", (row,), 1, 0)
    PointStore(tmp_path).write_table(table, claims=[{"claim": "x", "paper": float("nan")}])
    rec = _strict((tmp_path / "scan" / "t.json").read_text())
    assert rec["rows"][0]["eps_split"] == {"value": None, "bracket": [0.01, None]}
    assert rec["rows"][0]["wall_s"] is None
    assert _strict((tmp_path / "scan" / "t-claims.json").read_text())[0]["paper"] is None
    assert _strict(json_text(table.to_json()))["rows"][0]["wall_s"] is None


def test_a_resealed_entry_with_a_nan_is_recomputed(tmp_path):
    """A point entry with the right checksum but a NaN strain, a value outside its bracket or a
    malformed event is not a point entry: refused (so the scan recomputes it and no NaN reaches a
    table); an entry's params (an older version wrote the asking scan's) are never read."""
    from sim.store.entry import write_json_entry
    from sim.store.files import EntryError
    from sim.version import code_version
    from validation.scans.store import PointStore
    sw = scan_from_dict({"base": {"base": "one-point", "m": 8}})
    scene, ps = sw.points[0].scene, PointStore(tmp_path)
    good = {"params": {"m": 99}, "name": scene.name, "scene_key": scene.key(),
            "code_version": code_version(), "resolution": 1e-4, "eps_symmetry_break": None,
            "eps_vanish": None, "wall_s": 1.0, "eps_split": {"value": 0.05, "bracket": [0.049, 0.051]}}

    def seal(data):
        write_json_entry(ps.path(scene, 1e-4), data, key=ps.key(scene, 1e-4), version=code_version())
    seal(good)
    row = ps.load(scene, 1e-4)
    assert row.params == {} and row.eps_split.value == 0.05
    for bad in ({"value": float("nan"), "bracket": [0.049, 0.051]},
                {"value": 0.05, "bracket": [0.049, float("inf")]},
                {"value": 0.06, "bracket": [0.049, 0.051]}, {"value": 0.05}, [0.05], "0.05"):
        seal(dict(good, eps_split=bad))
        with pytest.raises(EntryError, match="not a scan point entry"):
            ps.load(scene, 1e-4)
    seal(dict(good, wall_s=float("nan")))
    with pytest.raises(EntryError, match="wall_s"):
        ps.load(scene, 1e-4)


# -- Ctrl-C ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("twice", [False, True])
def test_ctrl_c_during_a_sweep_is_one_line_and_resumable(tmp_path, twice):
    """SIGINT to the process group of a real `vacfrac sweep` on a LocalCluster (as a terminal's
    Ctrl-C), once or twice: exit code 130, no traceback from it or its workers, one line naming
    the same `vacfrac sweep` command as the one that resumes; the points it finished are in the
    store; the workers are gone."""
    path = _sweep_file(tmp_path, BASE + "[grid]\nseed = " + str(list(range(40))) + "\n")
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "report.cli", "sweep", str(path), "--workers", "1",
           "--store", str(store)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    err = []
    for line in proc.stderr:  # wait until the scan is under way: the bar shows a point done
        err.append(line)
        if re.search(r"\b([1-9]\d*)/40\b", line):
            break
    os.killpg(proc.pid, signal.SIGINT)
    if twice:
        time.sleep(0.3)
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:
            pass
    out, rest = proc.communicate(timeout=120)
    text = "".join(err) + rest
    assert proc.returncode == 130, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    last = [ln for ln in text.replace("\r", "\n").splitlines() if ln.strip()][-1]
    assert last.startswith("error: interrupted"), last
    assert f"`vacfrac sweep {path} --workers 1 --store {store}` resumes" in last
    assert "vacfrac run" not in last
    done = int(re.search(r"\((\d+) of 40 points done\)", last).group(1))
    assert done >= 1 and len(list((store / "scan" / "points").glob("*.json"))) >= done
    for _ in range(100):  # the workers (same process group) exit with it
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("worker processes outlived the interrupted sweep")


@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
def test_the_scene_files_reader_is_the_same(tmp_path, kind):
    """The sweep file's reader is the scene file's (sim.scene_file.read_toml): a scene file that is a
    FIFO (before: `vacfrac run` blocked on it) or a symlink to /dev/zero is refused unread."""
    from sim.scene_file import load_scene_toml
    path = tmp_path / "scene.toml"
    if kind == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to("/dev/zero")
    with pytest.raises(ValueError, match=re.escape(f"scene file {path} is a ") + ".*, not a regular file"):
        load_scene_toml(path)
