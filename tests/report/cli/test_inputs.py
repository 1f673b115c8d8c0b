"""Every bad input of the command line is refused before any work: exit code 2, one line on
stderr naming the flag, field or path and its valid range, never a traceback; a relaxation that
does not converge is one line saying what to change (exit code 1). Run in-process through
report.cli.main."""
import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from report.cli import main

TINY = 'm = 4\nn = 3\nstrain_step = 2e-3\nstrain_max = 4e-3\n'


class _Work(Exception):
    """Raised by the sweep and the analysis when a test expects no work to start."""


@pytest.fixture
def no_work(monkeypatch):
    import sim.protocol
    import validation.analysis.scene

    def boom(*a, **k):
        raise _Work
    monkeypatch.setattr(sim.protocol, "run", boom)
    monkeypatch.setattr(validation.analysis.scene, "analyse_scene", boom)


def _one_line(capsys, rc, code, words):
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == code, (rc, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def _file(tmp_path, what):
    """A scene path of each bad kind (or TOML text)."""
    p = tmp_path / "scene.toml"
    if what == "folder":
        p.mkdir()
    elif what == "binary":
        p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xd8\xff")
    elif what == "empty":
        p.write_bytes(b"")
    elif what != "missing":
        p.write_text(what)
    return str(p)


SCENE_FILES = [
    ("folder", ["is a folder"]),
    ("missing", ["does not exist"]),
    ("binary", ["not UTF-8 text, so not TOML"]),
    ("empty", ["is empty"]),
    ("m = [[[\n", ["not valid TOML"]),
    (TINY + "E = 1e308\n", ["E must be", "[1e-12, 1e+12]"]),
    (TINY + "alpha = 1e308\n", ["alpha must be", "(2, 8]"]),
    (TINY + "R = 1e-300\n", ["R must be", "[1e-06, 1e+06]"]),
    (TINY + "tol_abs = 1e300\n", ["tol_abs", "[1e-18, 1e-05]"]),
    (TINY + "tol_rel = 0.5\n", ["tol_rel", "[1e-12, 0.1]"]),
    (TINY + "fire_through = 0.5\n", ["fire_through", "[1e-18, 0.001]"]),
    (TINY + 'minimizer = "fire"\nfire_through = 1e-7\n', ["fire_through", "minimizer"]),
    ("m = 4\nn = 3\nstrain_step = 1e-300\n", ["strain_step", "pushes"]),
    (TINY + 'name = "../escaped"\n', ["name must be", "A-Z"]),
    (TINY + 'name = "a\\u0000b"\n', ["name must be"]),
    (TINY + 'observables = "p"\n', ["observables", "'p'"]),
    ('base = "one-point"\nm = 20000\nn = 19999\n', ["m, n", "sites"]),
    ('base = "one-point"\nm = 5000\nn = 4999\n', ["m, n", "estimated", "GB"]),
    ("bogus = 1\n", ["unknown scene key"]),
]


@pytest.mark.parametrize("command", ["run", "validate", "branches"])
@pytest.mark.parametrize("what, words", SCENE_FILES, ids=[w.strip().splitlines()[-1][:30] if w.strip() else w for w, _ in SCENE_FILES])
def test_bad_scene_file(no_work, capsys, tmp_path, command, what, words):
    path = _file(tmp_path, what)
    _one_line(capsys, main([command, path, "--quiet"] if command == "run" else [command, path]),
              2, words)


ARGS = [
    (["run", "--scene", "one-point", "--m", "1000000"], ["argument --m", "integer in [2, 10000]"]),
    (["run", "--scene", "one-point", "--m", "5000"], ["estimated", "GB", "valid: up to about"]),
    (["run", "--scene", "one-point", "--m", "abc"], ["argument --m", "integer in [2, "]),
    (["run", "--scene", "one-point", "--m", "1"], ["argument --m", "integer in [2, "]),
    (["run", "--scene", "one-point", "--seed", "-1"], ["argument --seed", "[0, "]),
    (["run", "--scene", "four-point"], ["argument --scene", "must be one of", "one-point"]),
    (["run"], ["give SCENE.toml or --scene NAME"]),
    (["run", "x.toml", "--scene", "one-point"], ["not both"]),
    (["run", "--scene", "one-point", "--bogus"], ["unrecognized arguments: --bogus"]),
    ([], ["vacfrac: error:", "required"]),
    (["validate", "--resolution", "inf"], ["argument --resolution", "[1e-09, 0.01]"]),
    (["validate", "--resolution", "1e300"], ["argument --resolution", "[1e-09, 0.01]"]),
    (["validate", "--resolution", "nan"], ["argument --resolution"]),
    (["validate", "--resolution", "-1"], ["argument --resolution"]),
    (["validate", "--resolution", "abc"], ["argument --resolution", "real number"]),
    (["validate", "--m", "0"], ["argument --m"]),
    (["theory", "--nu", "1.5"], ["argument --nu", "[-0.999999, 0.999999]"]),
    (["theory", "--nu", "inf"], ["argument --nu"]),
    (["theory", "--h-over-b", "0"], ["argument --h-over-b", "[1e-06, 1e+06]"]),
    (["bench", "sweep", "--m", "1"], ["argument --m", "[2, 10000]"]),
    (["bench", "sweep", "--repeat", "0"], ["argument --repeat", "[1, 100]"]),
    (["bench", "sweep", "--blas-threads", "0"], ["argument --blas-threads", "[1, "]),
    (["bench", "sweep", "--tol-abs", "1e300"], ["argument --tol-abs", "[1e-18, 1e-05]"]),
    (["bench", "accuracy", "--out", "/proc/vacfrac-test"], ["--out", "not writable"]),
    (["bench", "peers", "--out", "/proc/vacfrac-test"], ["--out", "not writable"]),
    (["bench", "slide", "--tau", "1"], ["argument --tau", "[1e-18, 0.001]"]),
    (["bench", "slide", "--tau", "nan"], ["argument --tau"]),
    (["bench", "slide", "--max-m", "3"], ["argument --max-m", "[20, 317]"]),
    # the ranges of issue 23 (each named, checked before work)
    (["branches", "--ds", "1e-300"], ["argument --ds", "[0.001, 0.004]"]),
    (["branches", "--ds", "10"], ["argument --ds", "[0.001, 0.004]"]),
    (["branches", "--ds", "1e308"], ["argument --ds", "[0.001, 0.004]"]),
    (["branches", "--ds", "nan"], ["argument --ds"]),
    (["branches", "--strain-max", "0.95"], ["argument --strain-max", "(0, 0.9)"]),
    (["branches", "--m", "2"], ["--m must be an integer in [3, 10000] for the one-point scene"]),
    (["run", "--scene", "two-vacancies", "--m", "8"], ["--m", "[9, 10000]", "two-vacancies"]),
    (["validate", "--scene", "three-point", "--m", "2"], ["--m", "[3, 10000]", "three-point"]),
    (["bench", "sweep", "--m", "2"], ["--m", "[3, 10000]", "one-point"]),
    (["bench", "fold", "--scene", "two-vacancies", "--m", "5"], ["--m", "[9, 10000]"]),
    (["bench", "peers", "--m", "2"], ["--m", "[3, 10000]"]),
    (["report", "--jobs", "0"], ["argument --jobs", "[1, "]),
    (["report", "--jobs", "100000"], ["argument --jobs", "[1, ", "twice this machine's CPUs"]),
    (["theory", "--nu", "0.9999999"], ["argument --nu", "[-0.999999, 0.999999]"]),
    (["theory", "--h-over-b", "1e-7"], ["argument --h-over-b", "[1e-06, 1e+06]"]),
    (["theory", "--moduli", "1e308,1e308,1,1"], ["--moduli", "nearly singular", "1e-06"]),
    (["theory", "--moduli", "1e12,1,0,1"], ["--moduli", "nearly singular", "1e-12 of its largest"]),
    (["theory", "--moduli", "1,1,0.999999999999,1"], ["--moduli", "nearly singular"]),
    (["theory", "--moduli", "1,1,1.5,1"], ["--moduli", "positive definite"]),
    (["theory", "--moduli", "3e300,3e300,1e300,1e300"], ["--moduli", "[1e-250, 1e+250]"]),
    (["theory", "--moduli", "5,1,1.5,1"], ["--moduli", "C_xxyy must be < C_yyyy"]),
    (["theory", "--moduli", ""], ["--moduli", "four numbers"]),
    (["bench", "peers", "--peers", ""], ["argument --peers", "lammps,jax-md"]),
    (["bench", "peers", "--peers", "lammps,gromacs"], ["argument --peers", "lammps,jax-md"]),
    (["bench", "peers", "--strain-max", "1e-4"], ["argument --strain-max", "[0.001, 0.9]"]),
    (["bench", "peers", "--repeat", "101"], ["argument --repeat", "[0, 100]"]),
    (["bench", "sweep", "--scene", ""], ["argument --scene", "must be one of"]),
    (["bench", "sweep", "--tol-rel", "0.5"], ["argument --tol-rel", "[1e-12, 0.1]"]),
    (["bench", "sweep", "--step-size", "2"], ["argument --step-size", "(0, 1]"]),
    (["bench", "sweep", "--max-iter", "0"], ["argument --max-iter", "[1, 1000000000]"]),
    (["bench", "scaling", "--big-max-iter", "0"], ["argument --big-max-iter"]),
    (["bench", "costs", "--max-m", "1000"], ["argument --max-m", "[20, 317]"]),
    (["validate", "--scene", ""], ["argument --scene", "must be one of"]),
]

#: every flag that takes a path or an address, with the command before it: "" is refused naming it
EMPTY = [
    (["run", "--scene", "one-point"], "--out"), (["report"], "--out"), (["report"], "--cache-dir"),
    (["report"], "--scheduler"), (["bench", "scaling"], "--cache-dir"),
] + [(["bench", b], "--out") for b in ("accuracy", "scaling", "peers", "sizes", "costs", "slide",
                                      "checkpoint", "all")]


@pytest.mark.parametrize("argv, flag", EMPTY, ids=[" ".join(a + [f]) for a, f in EMPTY])
@pytest.mark.parametrize("empty", ["", "  "])
def test_empty_path_or_address_is_refused_naming_the_flag(no_work, capsys, argv, flag, empty):
    _one_line(capsys, main(argv + [flag, empty]), 2, [f"argument {flag}", "must be a non-empty"])


@pytest.mark.parametrize("command", ["run", "validate", "branches"])
def test_an_empty_scene_file_name_is_refused(no_work, capsys, command):
    _one_line(capsys, main([command, ""]), 2, ["argument SCENE.toml", "non-empty path"])


@pytest.mark.parametrize("argv, words", ARGS, ids=[" ".join(a) for a, _ in ARGS])
def test_bad_arguments(no_work, capsys, argv, words):
    _one_line(capsys, main(argv), 2, words)


def test_a_toml_file_with_m_or_seed_flags_is_refused(no_work, capsys, tmp_path):
    path = _file(tmp_path, TINY)
    _one_line(capsys, main(["run", path, "--m", "8"]), 2, ["--m applies to a built-in --scene"])
    _one_line(capsys, main(["run", path, "--seed", "1"]), 2, ["--seed applies"])


@pytest.mark.parametrize("where, words", [
    ("file", ["is an existing file"]), ("under a file", ["is a file, not a folder"]),
    ("unwritable", ["not writable"]), ("foreign", ["not empty and holds no vacfrac run"])])
def test_bad_out_folder_refused_before_any_work(no_work, capsys, tmp_path, where, words):
    f = tmp_path / "f"
    f.write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "mine.txt").write_text("keep")
    out = {"file": f, "under a file": f / "sub" / "run", "unwritable": "/proc/vacfrac-test/run",
           "foreign": tmp_path / "foreign"}[where]
    before = sorted(p.name for p in tmp_path.rglob("*"))
    _one_line(capsys, main(["run", "--scene", "one-point", "--m", "4", "--out", str(out)]), 2, words)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_another_scenes_run_folder_is_refused_unless_forced(capsys, tmp_path):
    out = tmp_path / "run"
    scene = tmp_path / "s.toml"
    scene.write_text(TINY)
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    key = json.loads((out / "summary.json").read_text())["scene_key"]
    capsys.readouterr()
    other = tmp_path / "other.toml"
    other.write_text(TINY + "seed = 1\n")
    argv = ["run", str(other), "--out", str(out), "--quiet"]
    _one_line(capsys, main(argv), 2, ["holds the run of another scene", key, "--force"])
    assert json.loads((out / "summary.json").read_text())["scene_key"] == key  # untouched
    assert main(argv + ["--force"]) == 0
    assert json.loads((out / "summary.json").read_text())["scene_key"] != key


def test_a_tampered_checkpoint_is_refused_with_the_command_that_starts_afresh(capsys, tmp_path):
    out = tmp_path / "run"
    scene = tmp_path / "s.toml"
    scene.write_text(TINY)
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    ck = out / "checkpoint.journal"
    raw = bytearray(ck.read_bytes())
    raw[len(raw) // 3] ^= 0x10
    ck.write_bytes(bytes(raw))
    line = _one_line(capsys, main(["run", str(scene), "--out", str(out), "--quiet"]), 2,
                     ["cannot resume", "checkpoint.journal", "start afresh with: vacfrac run"])
    assert line.endswith("--force")
    assert main(["run", str(scene), "--out", str(out), "--quiet", "--force"]) == 0


def test_observables_as_one_string_runs(capsys, tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(TINY + 'observables = "positions"\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "r"), "--quiet", "--json"]) == 0
    summ = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summ["scene"]["observables"] == ["positions"]


@pytest.mark.parametrize("command", ["run", "validate"])
def test_a_convergence_error_is_one_line_saying_what_to_change(capsys, tmp_path, command):
    scene = tmp_path / "s.toml"
    scene.write_text(TINY + "tol_abs = 1e-18\nmax_iter = 1\n")
    argv = [command, str(scene)] + (["--out", str(tmp_path / "r"), "--quiet"] if command == "run" else [])
    _one_line(capsys, main(argv), 1, ["did not converge", "raise max_iter", "allow_unconverged"])


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(raw=st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_garbage_bytes_as_a_scene_file_never_give_a_traceback(no_work, capsys, tmp_path, raw):
    p = tmp_path / "garbage.toml"
    p.write_bytes(raw)
    capsys.readouterr()
    try:
        rc = main(["run", str(p), "--quiet", "--out", str(tmp_path / "r")])
    except _Work:  # the bytes were a valid scene: it would have run
        return
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err


@pytest.mark.parametrize("flag", ["--out", "--cache-dir"])
def test_report_refuses_an_unusable_folder_before_any_work(capsys, tmp_path, flag, monkeypatch):
    import report.build

    def boom(*a, **k):
        raise _Work
    monkeypatch.setattr(report.build, "build_report", boom)
    f = tmp_path / "f"
    f.write_text("x")
    _one_line(capsys, main(["report", "--quick", flag, str(f / "sub")]), 2,
              [flag, "is a file, not a folder"])
