"""Scans (validation.scans.runner, vacfrac sweep): a two-worker LocalCluster on loopback gives the serial
table bit for bit, a rerun computes nothing, a damaged store entry is recomputed, a worker killed
mid-scan costs only its task, and a bad SWEEP.toml or scheduler is refused before any work.

Small scenes (m = 8, 0.5 % pushes, bisection to 1e-3) keep the whole module near half a minute."""
import json
import os
import signal
import socket
import time

import pytest

from report.cli import main
from sim import lattice
from validation.scans.files import load_scan, scan_from_dict
from validation.scans.runner import run_scan
from validation.scans.store import PointStore
from validation.scans.table import ScanTable
from validation.scans.claims import scan_claims
from tests import REPO

distributed = pytest.importorskip("distributed")

ROOT = REPO
GRID = """
name = "grid"
base = {strain_step = 0.005}
resolution = 1e-3
[grid]
base = ["one-point", "two-point"]
m = [8]
seed = [0, 1]
"""


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "grid.toml"
    path.write_text(GRID)
    return load_scan(path)


@pytest.fixture(scope="module")
def serial(sweep, tmp_path_factory):
    store = tmp_path_factory.mktemp("serial")
    return store, run_scan(sweep, store)


@pytest.fixture(scope="module")
def client(serial):  # after the serial run, so the workers find the numba cache warm
    import logging
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None, memory_limit=0,
                                       silence_logs=logging.ERROR)
    cl = distributed.Client(cluster)
    from sim.version import code_version
    if set(cl.run(code_version).values()) != {code_version()}:  # the guard of compute_point
        cl.close()
        cluster.close()
        pytest.skip("the source changed on disk during this session: new workers run other code")
    yield cl
    cl.close()
    cluster.close()


def _physics(table: ScanTable):
    return [r.physics() for r in table.rows]


def _csv_without_wall(table: ScanTable):
    lines = [line.split(",") for line in table.to_csv().splitlines()]
    k = lines[0].index("wall_s")
    return [line[:k] + line[k + 1:] for line in lines]


def test_grid_points(sweep):
    """2 x 2 points in file order, the grid's fields in params, the later table overriding."""
    assert [p.params for p in sweep.points] == [
        {"base": b, "m": 8, "seed": s} for b in ("one-point", "two-point") for s in (0, 1)]
    assert all(p.scene.strain_step == 0.005 and p.scene.n == 7 for p in sweep.points)
    assert sweep.resolution == 1e-3
    assert len(sweep.points[2].scene.vacancies) == 2


def test_cluster_equals_serial_and_rerun_computes_nothing(sweep, serial, client, tmp_path):
    store_s, table_s = serial
    assert (table_s.n_computed, table_s.n_reused) == (4, 0)
    assert all(r.eps_vanish is not None for r in table_s.rows)
    table_c = run_scan(sweep, tmp_path, client=client)
    assert (table_c.n_computed, table_c.n_reused) == (4, 0)
    assert _physics(table_c) == _physics(table_s)             # floats compared exactly
    assert _csv_without_wall(table_c) == _csv_without_wall(table_s)
    again = run_scan(sweep, tmp_path, client=client)
    assert (again.n_computed, again.n_reused) == (0, 4)
    assert again.rows == table_c.rows                          # wall_s too: the stored rows


def test_damaged_entries_are_recomputed(sweep, serial, tmp_path):
    import shutil
    store_s, table_s = serial
    shutil.copytree(store_s, tmp_path / "s")
    ps = PointStore(tmp_path / "s")
    truncated = ps.path(sweep.points[0].scene, sweep.resolution)
    truncated.write_bytes(truncated.read_bytes()[:40])
    edited = ps.path(sweep.points[3].scene, sweep.resolution)
    edited.write_text(edited.read_text().replace('"value":0.', '"value":1.', 1))
    said = []
    table = run_scan(sweep, tmp_path / "s", warn=said.append)
    assert (table.n_computed, table.n_reused) == (2, 2)
    assert len(said) == 2 and str(truncated) in said[0] and "sha256" in said[1]
    assert _physics(table) == _physics(table_s)
    assert run_scan(sweep, tmp_path / "s").n_computed == 0      # the entries are whole again


def test_killed_worker_costs_only_its_task(sweep, serial, client, tmp_path):
    pids = client.run(os.getpid)
    killed = []

    def kill_a_busy_worker(done, total, point):
        if point is None or killed:
            return
        busy = [w for w, keys in client.processing().items() if keys and w in pids]
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(pids[busy[0]])

    table = run_scan(sweep, tmp_path, client=client, progress=kill_a_busy_worker)
    assert killed, "no worker was busy after the first point"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    # the killed worker's point ran again elsewhere: from scratch, or from the analysis it had
    # stored just before it died (then counted as reused)
    assert table.n_computed + table.n_reused == 4 and table.n_computed >= 3
    assert _physics(table) == _physics(serial[1])


def test_cli_joins_a_scheduler_and_prints_json(sweep, serial, client, tmp_path, capsys):
    store_s, _ = serial
    path = tmp_path / "grid.toml"
    path.write_text(GRID)
    rc = main(["sweep", str(path), "--scheduler", client.scheduler.address, "--store", str(store_s),
               "--json"])
    out = json.loads(capsys.readouterr().out, parse_constant=lambda t: pytest.fail(f"not JSON: {t}"))
    assert rc == 0 and (out["n_computed"], out["n_reused"]) == (0, 4)
    assert set(out["rows"][0]) == {"params", "scene_key", "eps_symmetry_break", "eps_split",
                                   "eps_vanish", "wall_s"}
    assert set(out["rows"][0]["eps_vanish"]) == {"value", "bracket"}
    assert (store_s / "scan" / "grid.csv").read_text().startswith("name,base,m,seed,scene_key,")
    record = json.loads((store_s / "scan" / "grid.json").read_text())
    assert [r.physics() for r in ScanTable.from_json(record).rows] == _physics(serial[1])


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("text, named", [
    (GRID + "colour = 'red'\n", "colour"),
    (GRID.replace("seed = [0, 1]", "sead = [0, 1]"), "sead"),
    (GRID.replace("seed = [0, 1]", "seed = []"), "grid.seed"),
    (GRID.replace("seed = [0, 1]", "seed = [0, -1]"), "seed"),
    (GRID.replace("m = [8]", "m = [8, 1]"), "m"),
    (GRID.replace("resolution = 1e-3", "resolution = 0"), "resolution"),
    (GRID.replace("[grid]", "[grid"), "TOML"),
    ("", "nothing to scan"),
    (GRID.replace('name = "grid"', 'name = "../grid"'), "name"),
    (GRID + "[claim]\nclaim = 'x'\nkey = 'eps_foo'\n", "claim.key"),
])
def test_bad_sweep_file_refused_before_work(text, named, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["sweep", str(path), "--store", str(tmp_path / "store")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and named in err and "\n" not in err
    assert not (tmp_path / "store").exists()


def test_unreachable_scheduler_refused_quickly(tmp_path, capsys):
    path = tmp_path / "grid.toml"
    path.write_text(GRID)
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    assert main(["sweep", str(path), "--scheduler", address, "--timeout", "1",
                 "--store", str(tmp_path / "store")]) == 2
    assert time.monotonic() - t0 < 20
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: --scheduler {address}") and "\n" not in err
    assert not list((tmp_path / "store").rglob("*.json"))
    assert main(["report", "--quick", "--scheduler", address, "--out", str(tmp_path / "out"),
                 "--cache-dir", str(tmp_path / "cache")]) == 2               # report: the same refusal
    assert capsys.readouterr().err.strip().startswith(f"error: --scheduler {address}")


def test_scan_files_in_the_repository():
    """The scans/ sweeps load (every point a valid Scene); the two-point vacancies are the
    three bond directions of the centre site, the three-point ones the 11 connected trimers
    (triangles, bent and straight chains) containing it, the layers every short row."""
    sweeps = {p.stem: load_scan(p) for p in sorted((ROOT / "scans").glob("*.toml"))}
    assert {"orientations", "morphologies", "layers", "sizes"} <= set(sweeps)

    def xy(k, j):
        x, y = lattice.site_position(k, j, 20)
        return round(x, 9), round(y, 9)

    def bonds(sites):  # pairs of touching sites (distance 2 R)
        pts = [xy(*s) for s in sites]
        return sum(1 for a in range(len(pts)) for b in range(a) if
                   abs(((pts[a][0] - pts[b][0]) ** 2 + (pts[a][1] - pts[b][1]) ** 2) ** 0.5 - 2) < 1e-9)
    two = {p.scene.vacancies for p in sweeps["orientations"].points}
    assert len(two) == 3 and all(bonds(v) == 1 and (9, 9) in v for v in two)
    three = {p.scene.vacancies for p in sweeps["morphologies"].points}
    assert len(three) == 11 and all((9, 9) in v for v in three)
    shapes = sorted(bonds(v) for v in three)
    assert shapes == [2] * 9 + [3] * 2        # 9 chains (3 straight, 6 bent), 2 triangles
    layers = sorted({p.scene.vacancies for p in sweeps["layers"].points})
    assert layers == [((k, 9),) for k in range(1, 18, 2)]
    assert all(xy(k, 9)[0] == 20.0 for ((k, _),) in layers)
    for name in ("orientations", "morphologies", "layers"):
        assert all(p.scene.m == 20 and p.scene.n == 19 for p in sweeps[name].points)
        assert {p.scene.seed for p in sweeps[name].points} == {0, 1, 2, 3}
    # the size study: m = 10..80 x 4 seeds in sizes.toml, m = 113 (4 seeds) and 160 (3) apart
    sizes = sweeps["sizes"].points + sweeps["sizes-large"].points
    assert {p.scene.m for p in sizes} == {10, 14, 20, 28, 40, 57, 80, 113, 160}
    assert all(p.scene.n == p.scene.m - 1 for p in sizes)
    assert {p.scene.name for p in sizes} == {"one-point", "perfect"}
    assert len(sweeps["sizes"].points) == 7 * 4 * 2 and len(sweeps["sizes-large"].points) == 7 * 2


def test_scan_claims_spread_and_paper_value():
    """Claims rows from a table: the spread over the seeds per group, and whether any group
    gives the paper's value (within the claims' 10 %)."""
    from validation.scans.table import PointResult
    from validation.analysis.records import EventValue

    def row(name, seed, split):
        ev = EventValue(split, (split - 1e-4, split + 1e-4))
        return PointResult(params={"name": name, "seed": seed}, name=name, scene_key=f"{name}{seed}",
                           code_version="v", resolution=1e-4, eps_symmetry_break=None,
                           eps_split=ev, eps_vanish=ev, wall_s=1.0)
    table = ScanTable("t", (row("a", 0, 0.047), row("a", 1, 0.049), row("b", 0, 0.07),
                            row("b", 1, 0.072)), 4, 0)
    rows = scan_claims(table, "eps_c, two-point vacancy", paper=0.048)
    by = {r["claim"]: r for r in rows}
    a = next(r for c, r in by.items() if c.endswith("a"))
    assert a["verdict"] == "agrees" and "4.700 .. 4.900 %" in a["suite"]
    b = next(r for c, r in by.items() if c.endswith("b"))
    assert b["verdict"] == "differs"
    overall = rows[-1]
    assert overall["verdict"] == "partly" and "a" in overall["reason"]
    assert "spread 2.500 %" in overall["bracket_or_error"]


def test_sweep_from_dict_scenes_and_grid():
    sw = scan_from_dict({"base": "one-point", "scenes": [{"name": "x", "vacancies": [[9, 8]]}, {}],
                          "grid": {"seed": [2, 3]}})
    assert [(p.scene.name, p.scene.vacancies, p.scene.seed) for p in sw.points] == [
        ("x", ((9, 8),), 2), ("x", ((9, 8),), 3), ("one-point", ((9, 9),), 2),
        ("one-point", ((9, 9),), 3)]


def test_two_scans_on_one_store_at_once(sweep, serial, tmp_path):
    """Two scans of the same grid into one store at the same time: both complete with the
    serial table, and every entry they leave reads back whole."""
    import threading
    tables = []
    threads = [threading.Thread(target=lambda: tables.append(run_scan(sweep, tmp_path)))
               for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(tables) == 2 and all(_physics(t) == _physics(serial[1]) for t in tables)
    assert not list((tmp_path / "scan" / "points").glob(".*.vacfrac-tmp-*"))
    assert run_scan(sweep, tmp_path).n_computed == 0


def test_report_scenes_on_the_cluster(client, tmp_path):
    """vacfrac report --scheduler: validation.paper.scenes.compute_scenes on the cluster's workers gives
    the analyses of the process pool's path, number for number."""
    from sim.scene import named_scene
    from validation.paper.scenes import compute_scenes
    scenes = {"a": named_scene("one-point", m=6, strain_step=0.005),
              "b": named_scene("one-point", m=6, strain_step=0.005)}       # one scene, two labels
    on_cluster, comp = compute_scenes(scenes, tmp_path / "c", client=client)
    local, _ = compute_scenes(scenes, tmp_path / "s", jobs=1)
    assert comp == {"a": True, "b": True}
    for k in ("eps_split", "eps_vanish"):
        assert getattr(on_cluster["a"], k) == getattr(local["a"], k) == getattr(on_cluster["b"], k)
    energies = [[(s["strain"], s["energy"], s["piston_force"]) for s in r.steps]
                for r in (on_cluster["a"], local["a"])]
    assert energies[0] == energies[1]


def test_interrupted_scan_reruns_without_recomputing(sweep, serial, tmp_path):
    """A scan stopped after its first point (here by an exception in the progress hook, as a
    kill would) keeps that point: the rerun computes the other three only."""
    class Stop(Exception):
        pass

    def stop_after_one(done, total, point):
        if point is not None:
            raise Stop
    with pytest.raises(Stop):
        run_scan(sweep, tmp_path, progress=stop_after_one)
    table = run_scan(sweep, tmp_path)
    assert (table.n_computed, table.n_reused) == (3, 1)
    assert _physics(table) == _physics(serial[1])


def test_point_rows_read_back_unchanged():
    """A row's entry -> PointResult.from_json -> entry is the identity, and every committed table
    (scans/results) reads back to the same record and CSV."""
    from pathlib import Path

    from validation.scans.table import PointResult
    from validation.analysis.records import EventValue
    row = PointResult(params={"m": 8, "seed": 1}, name="one-point", scene_key="k", code_version="v",
                      resolution=1e-4, eps_symmetry_break=None,
                      eps_split=EventValue(0.05, (0.0499, 0.0501)),
                      eps_vanish=EventValue(0.06, (0.0599, 0.0601)), wall_s=1.5)
    assert PointResult.from_json(row.to_json()).to_json() == row.to_json()
    assert row.to_json()["eps_split"] == {"value": 0.05, "bracket": [0.0499, 0.0501]}
    folder = REPO / "scans" / "results"
    for path in sorted(folder.glob("*.json")):
        record = json.loads(path.read_text())
        if "rows" not in record:
            continue
        table = ScanTable.from_json(record)
        assert table.to_json() == record
        assert table.to_csv() == path.with_suffix(".csv").read_text()


# -- issue 23: a table depends on its sweep alone ---------------------------------------------------
SCAN_A = 'name = "A"\nbase = {strain_step = 0.005}\nresolution = 1e-3\n[grid]\nm = [8]\nn = [7]\n'
SCAN_B = ('name = "B"\nbase = {m = 8, n = 7, strain_step = 0.005}\nresolution = 1e-3\n'
          '[grid]\nseed = [0, 1]\n[claim]\nclaim = "x"\nby = "seed"\n')
TABLE_FILES = ("B.csv", "B.json", "B-claims.csv", "B-claims.json")


def _scan_and_write(path, store):
    """Run the sweep at ``path`` on ``store`` as `vacfrac sweep` does (serially: the cluster's
    table is the serial one, test above) and return its written files' texts."""
    import re
    sw = load_scan(path)
    table = run_scan(sw, store)
    PointStore(store).write_table(table, scan_claims(table, **sw.claim), folder=store / "out")
    texts = {n: (store / "out" / n).read_text() for n in TABLE_FILES}
    # what may depend on the store's history: the measured wall times, and how many points this
    # run computed or reused (the CSV's wall_s column; the record's wall_s, n_computed, n_reused)
    rows = [line.split(",") for line in texts["B.csv"].splitlines()]
    k = rows[0].index("wall_s")
    texts["B.csv"] = "\n".join(",".join(r[:k] + r[k + 1:]) for r in rows)
    texts["B.json"] = re.sub(r'"(wall_s|n_computed|n_reused)": [0-9.e+-]+', r'"\1": _', texts["B.json"])
    return table, texts


def test_a_scans_table_does_not_depend_on_the_store(tmp_path):
    """Scan A (grid m = [8], n = [7]) then scan B (base m = 8, n = 7, grid seed = [0, 1], claim by
    seed) on one store: B's table and claims, CSV and JSON, are byte for byte those of B on a
    fresh store (before: B's first row kept A's params, and its claim read "None, seeds ['?']")."""
    (tmp_path / "A.toml").write_text(SCAN_A)
    (tmp_path / "B.toml").write_text(SCAN_B)
    run_scan(load_scan(tmp_path / "A.toml"), tmp_path / "shared")
    after_a, texts = _scan_and_write(tmp_path / "B.toml", tmp_path / "shared")
    fresh, fresh_texts = _scan_and_write(tmp_path / "B.toml", tmp_path / "fresh")
    assert (after_a.n_reused, fresh.n_reused) == (1, 0)       # A's point was there, and reused
    assert texts == fresh_texts
    assert [r.params for r in after_a.rows] == [{"seed": 0}, {"seed": 1}]
    assert "x: 0," in texts["B-claims.csv"] and "'?'" not in texts["B-claims.csv"]
    for entry in (tmp_path / "shared" / "scan" / "points").glob("*.json"):   # keyed by the scene
        assert '"params"' not in entry.read_text()


def test_points_of_one_scene_are_a_row_each_with_their_own_params(tmp_path):
    """m = [8, 8.0]: one scene, computed once, two rows, each with its own params (before: the
    first point's params on every row)."""
    sw = scan_from_dict({"base": {"strain_step": 0.005, "n": 7}, "resolution": 1e-3,
                          "grid": {"m": [8, 8.0]}})
    table = run_scan(sw, tmp_path)
    assert (table.n_computed, table.n_reused) == (1, 0)
    assert [r.params for r in table.rows] == [{"m": 8}, {"m": 8.0}]
    assert table.rows[0].physics() | {"params": None} == table.rows[1].physics() | {"params": None}
    lines = table.to_csv().splitlines()
    assert lines[0].startswith("name,m,scene_key,") and lines[1].startswith("custom,8,")
    assert lines[1].replace("custom,8,", "custom,8.0,", 1) == lines[2]


def test_cli_out_rewrites_its_own_table_only(sweep, serial, client, tmp_path, capsys):
    """--out: the same sweep again replaces its own table (`make sizes` into scans/results);
    another sweep of the same name is refused, files unchanged, unless --force."""
    store_s, _ = serial
    path, out = tmp_path / "grid.toml", tmp_path / "out"
    path.write_text(GRID)
    argv = ["sweep", str(path), "--scheduler", client.scheduler.address, "--store", str(store_s),
            "--out", str(out)]
    assert main(argv) == 0 and main(argv) == 0
    capsys.readouterr()
    first = (out / "grid.json").read_text()
    path.write_text(GRID.replace("seed = [0, 1]", "seed = [0]"))
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --out: ") and "grid.csv, grid.json" in err and "\n" not in err
    assert (out / "grid.json").read_text() == first
    assert main(argv + ["--force"]) == 0
    assert len(json.loads((out / "grid.json").read_text())["rows"]) == 2


def test_a_dask_worker_is_not_a_scheduler(client, tmp_path, capsys):
    worker = next(iter(client.scheduler_info()["workers"]))
    path = tmp_path / "grid.toml"
    path.write_text(GRID)
    assert main(["sweep", str(path), "--scheduler", worker, "--timeout", "2",
                 "--store", str(tmp_path / "store")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: --scheduler {worker}: answers as \"Worker\"") and "\n" not in err
