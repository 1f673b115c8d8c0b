"""The suite's files: checksummed entries (JSON and .npz, never a pickle), checkpoints that refuse
to resume from anything but this scene's, this code version's, untouched state, and run folders
that refuse another scene's run, a file, a path under a file and an unwritable place."""
import dataclasses
import io
import json
import pickle
import shutil
import zipfile

import numpy as np
import pytest

from sim.entry import (EntryError, read_json_entry, read_npz_entry, write_json_entry,
                       write_npz_entry)
from sim.protocol import run
from sim.scene import Scene
from tests.test_protocol import _interrupted_then_resumed  # run, interrupt after step k, resume
from sim.store import (CHECKPOINT, FRAMES, Checkpoint, CheckpointError, RunFolder, RunFolderError,
                       decode_frame, decode_state, encode_frame, encode_state, safe_filename,
                       write_outputs)

TINY = dict(m=5, n=4, vacancies=((1, 1),), strain_step=5e-3, strain_max=0.02,
            observables=("positions", "energy_per_particle", "virial"))


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A run folder of a 4-step sweep: checkpoint and outputs written as `vacfrac run` does."""
    folder = tmp_path_factory.mktemp("run")
    s = Scene(**TINY)
    with RunFolder(folder, s) as rf:
        state = run(s, checkpoint=rf.checkpoint())
        write_outputs(folder, s, state)
    return s, state, folder


# -- entries ---------------------------------------------------------------------------------------
def test_json_entry_round_trip_and_every_kind_of_damage(tmp_path):
    p = tmp_path / "e.json"
    data = {"eps_split": 0.0637, "steps": [1, 2, 3], "name": "one-point", "none": None}
    write_json_entry(p, data, key="k1", version="v1")
    assert read_json_entry(p, key="k1", version="v1") == data
    assert read_json_entry(tmp_path / "missing.json", key="k1") is None
    text = p.read_text()
    cases = {
        "edited": (text.replace("0.0637", "0.0689"), "checksum"),
        "truncated": (text[: len(text) // 2], "unreadable"),
        "empty": ("", "unreadable"),
        "garbage": ("\x89PNG\x00\xff", "unreadable"),
        "not an entry": (json.dumps({"eps_split": 0.0689}), "unreadable"),
        "a list": ("[1, 2]", "unreadable"),
    }
    for label, (bad, kind) in cases.items():
        q = tmp_path / f"{label}.json"
        q.write_bytes(bad.encode("utf-8", "surrogateescape"))
        with pytest.raises(EntryError) as exc:
            read_json_entry(q, key="k1", version="v1")
        assert exc.value.kind == kind, label
        assert "\n" not in str(exc.value) and str(q) in str(exc.value)
    with pytest.raises(EntryError, match="key") as exc:
        read_json_entry(p, key="k2", version="v1")
    assert exc.value.kind == "key"
    with pytest.raises(EntryError, match="code version") as exc:
        read_json_entry(p, key="k1", version="v2")
    assert exc.value.kind == "version"
    q = tmp_path / "bytes.json"
    q.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(EntryError, match="not valid JSON"):
        read_json_entry(q)


def test_npz_entry_keeps_arrays_and_floats_exactly(tmp_path):
    p = tmp_path / "e.npz"
    arrays = {"pos_n2": np.random.default_rng(1).normal(size=(7, 2)),
              "i_p": np.arange(5, dtype=np.int32), "mask": np.array([True, False])}
    data = {"x": 0.1 + 0.2, "nan": float("nan"), "big": 2 ** 62}
    write_npz_entry(p, data, arrays, key="k", version="v")
    got, arr = read_npz_entry(p, key="k", version="v")
    assert got["x"] == 0.1 + 0.2 and np.isnan(got["nan"]) and got["big"] == 2 ** 62
    for k, a in arrays.items():
        assert arr[k].dtype == a.dtype and np.array_equal(arr[k], a)
    raw = p.read_bytes()
    for label, bad in {"truncated": raw[: len(raw) // 2], "empty": b"", "garbage": b"PK\x03\x04junk"}.items():
        q = tmp_path / f"{label}.npz"
        q.write_bytes(bad)
        with pytest.raises(EntryError) as exc:
            read_npz_entry(q)
        assert exc.value.kind == "unreadable", label


def _rewrite_npz(src, dst, change):
    """Copy an .npz with one member's array changed (the header, and so its checksum, kept)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            name = info.filename[:-4]
            a = np.load(io.BytesIO(zin.read(info)), allow_pickle=False)
            a = change(name, a)
            buf = io.BytesIO()
            np.save(buf, a, allow_pickle=True)
            zout.writestr(info.filename, buf.getvalue())


class _Boom:
    """Unpickling this creates a file: proof that something was unpickled."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def test_a_crafted_npz_executes_nothing(tmp_path):
    """An object member carrying a pickle that would create a file: refused, nothing runs."""
    marker = tmp_path / "pwned"
    p = tmp_path / "e.npz"
    write_npz_entry(p, {}, {"pos_n2": np.zeros((2, 2))}, key="k", version="v")
    evil = np.empty(1, dtype=object)
    evil[0] = _Boom(marker)
    q = tmp_path / "evil.npz"
    _rewrite_npz(p, q, lambda name, a: evil if name == "pos_n2" else a)
    with pytest.raises(EntryError, match="unreadable|readable"):
        read_npz_entry(q)
    assert not marker.exists()


def test_a_declared_size_beyond_the_file_is_refused_before_allocating(tmp_path):
    """A member whose .npy header claims 8 TB: refused from its header, nothing allocated."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                               "shape": (10 ** 12,)})
    q = tmp_path / "big.npz"
    with zipfile.ZipFile(q, "w") as zf:
        zf.writestr("a.npy", buf.getvalue() + b"\0" * 64)
    with pytest.raises(EntryError, match="readable"):
        read_npz_entry(q)


def test_an_edited_array_breaks_the_checksum(tmp_path):
    p = tmp_path / "e.npz"
    write_npz_entry(p, {"n": 1}, {"pos_n2": np.ones((3, 2))}, key="k", version="v")
    q = tmp_path / "edited.npz"
    _rewrite_npz(p, q, lambda name, a: a + 0.05 if name == "pos_n2" else a)
    with pytest.raises(EntryError) as exc:
        read_npz_entry(q, key="k", version="v")
    assert exc.value.kind == "checksum"


# -- checkpoints -----------------------------------------------------------------------------------
def test_no_file_of_a_run_is_a_pickle(tiny_run):
    """Every file of the run folder: text, or an .npz whose members are all numeric .npy arrays
    loadable with allow_pickle=False; no file starts with a pickle opcode."""
    _, state, folder = tiny_run
    names = sorted(p.name for p in folder.iterdir())
    assert {CHECKPOINT, FRAMES, "summary.json", "steps.csv", "trajectory.xyz"} <= set(names)
    assert len(list((folder / FRAMES).iterdir())) == len(state.frames) == 4
    for p in folder.rglob("*"):
        if p.is_dir():
            continue
        raw = p.read_bytes()
        assert not raw.startswith(b"\x80"), p  # pickle protocol 2+
        if p.suffix == ".npz":
            with zipfile.ZipFile(p) as zf:
                for info in zf.infolist():
                    a = np.load(io.BytesIO(zf.read(info)), allow_pickle=False)
                    assert a.dtype.kind in "biuf", (p, info.filename)
        else:
            raw.decode("utf-8")
    summ = json.loads((folder / "summary.json").read_text())
    assert set(summ["files"]) == {"steps.csv", "trajectory.xyz"}


def _same_frames(fa, fb):
    """Frames equal exactly: the same steps, the same arrays present, every array bit for bit."""
    assert [f.step for f in fa] == [f.step for f in fb]
    for a, b in zip(fa, fb):
        for n in ("pos_n2", "e_n", "virial_n22"):
            x, y = getattr(a, n), getattr(b, n)
            assert (x is None) == (y is None), (a.step, n)
            assert x is None or (x.dtype == y.dtype and x.shape == y.shape
                                 and x.tobytes() == y.tobytes()), (a.step, n)


def test_checkpoint_round_trip_is_exact(tiny_run):
    """Positions, per-particle energies and virials of every frame and every Step row come back
    from the checkpoint (main entry plus one entry per frame) exactly."""
    s, state, folder = tiny_run
    assert all(f.pos_n2 is not None and f.e_n is not None and f.virial_n22 is not None
               for f in state.frames) and len(state.frames) == len(state.steps) == 4
    back = Checkpoint(folder, s).load()
    d1, a1 = encode_state(state)
    d2, a2 = encode_state(back)
    assert json.dumps(d1, sort_keys=True) == json.dumps(d2, sort_keys=True)
    assert a1.keys() == a2.keys() and all(np.array_equal(a1[k], a2[k]) for k in a1)
    assert back.steps == state.steps
    _same_frames(back.frames, state.frames)
    again = decode_state(d1, a1, [decode_frame(*encode_frame(f)) for f in state.frames])
    assert again.steps == state.steps and again.pos_n2.tobytes() == state.pos_n2.tobytes()
    _same_frames(again.frames, state.frames)


def _copy_run(tiny_run, tmp_path):
    s, _, folder = tiny_run
    (tmp_path / CHECKPOINT).write_bytes((folder / CHECKPOINT).read_bytes())
    shutil.copytree(folder / FRAMES, tmp_path / FRAMES)
    return s, Checkpoint(tmp_path, s, restart="vacfrac run --force")


def _refused(ck, match):
    with pytest.raises(CheckpointError, match=match) as exc:
        ck.load()
    msg = str(exc.value)
    assert "\n" not in msg and msg.endswith("start afresh with: vacfrac run --force"), msg


def test_tampered_checkpoint_is_refused(tiny_run, tmp_path):
    s, ck = _copy_run(tiny_run, tmp_path)
    raw = bytearray(ck.path.read_bytes())
    raw[len(raw) // 3] ^= 0x01  # one flipped bit inside the arrays
    ck.path.write_bytes(bytes(raw))
    _refused(ck, "sha256|readable")


def test_truncated_checkpoint_is_refused(tiny_run, tmp_path):
    s, ck = _copy_run(tiny_run, tmp_path)
    ck.path.write_bytes(ck.path.read_bytes()[:200])
    _refused(ck, "truncated")


def test_shifted_positions_with_a_recomputed_checksum_are_refused(tiny_run, tmp_path):
    """Positions moved by 0.05 R and the entry rewritten with a valid checksum: the stored
    positions no longer have the recorded energy."""
    s, state, _ = tiny_run
    state.pos_n2 = state.pos_n2 + 0.05
    ck = Checkpoint(tmp_path, s, restart="vacfrac run --force")
    try:
        ck.save(state)
    finally:
        state.pos_n2 = state.pos_n2 - 0.05
    _refused(ck, "energy")


def test_cut_steps_with_a_recomputed_checksum_are_refused(tiny_run, tmp_path):
    s, state, _ = tiny_run
    cut = dataclasses.replace(state, steps=state.steps[:-1])
    ck = Checkpoint(tmp_path, s, restart="vacfrac run --force")
    ck.save(cut)
    _refused(ck, "recorded steps")


def test_checkpoint_of_another_scene_or_code_version_is_refused(tiny_run, tmp_path):
    s, ck = _copy_run(tiny_run, tmp_path)
    other = Checkpoint(tmp_path, s.replace(seed=3), restart="vacfrac run --force")
    _refused(other, "written for key")
    ck.version = "0.0+000000000000"
    _refused(ck, "code version")


def test_each_frame_file_is_written_once(tmp_path, monkeypatch):
    """Every save writes the checkpoint; a frame's entry is written by the save of its step only
    (a sweep of n steps: n checkpoint writes, one write per frame), also across a resume."""
    import sim.store as store
    writes = []
    real = store.write_npz_entry
    monkeypatch.setattr(store, "write_npz_entry", lambda path, *a, **k: (writes.append(path),
                                                                         real(path, *a, **k))[1])
    s = Scene(**TINY)
    ck = Checkpoint(tmp_path, s)
    state = _interrupted_then_resumed(tmp_path, s, 2)
    frames = [ck.frame_path(f.step) for f in state.frames]
    assert len(frames) == len(state.steps) == 4
    assert sorted(writes) == sorted(frames + [ck.path] * 4)  # steps 1-2, then 3-4 after the resume
    assert writes[:2] == [frames[0], ck.path]  # the frame before the checkpoint that pins it
    assert sorted((tmp_path / FRAMES).iterdir()) == frames


def _swap(a, b):
    ra, rb = a.read_bytes(), b.read_bytes()
    a.write_bytes(rb)
    b.write_bytes(ra)


@pytest.mark.parametrize("damage, match", [
    ("flipped byte", "sha256|readable"), ("missing", "missing"), ("swapped", "sha256 differs"),
    ("another frame's copy", "sha256 differs"), ("truncated", "truncated")])
def test_a_damaged_frame_file_is_refused(tiny_run, tmp_path, damage, match):
    """Each frame is pinned by the checkpoint's own checksum: a frame file with one flipped byte,
    missing, exchanged with another step's, replaced by a copy of another step's, or cut short,
    is refused in one line with the restart hint, and a cache's checkpoint is set aside."""
    s, ck = _copy_run(tiny_run, tmp_path)
    f2, f3 = ck.frame_path(2), ck.frame_path(3)
    if damage == "flipped byte":
        raw = bytearray(f2.read_bytes())
        raw[len(raw) // 2] ^= 0x01
        f2.write_bytes(bytes(raw))
    elif damage == "missing":
        f2.unlink()
    elif damage == "swapped":
        _swap(f2, f3)
    elif damage == "another frame's copy":
        f2.write_bytes(f3.read_bytes())
    else:
        f2.write_bytes(f2.read_bytes()[:300])
    _refused(ck, match)
    cache = Checkpoint(tmp_path, s, stale="restart")
    assert cache.load() is None and str(f2) in cache.discarded


def test_a_resume_with_frames_is_bit_identical(tiny_run, tmp_path):
    """A sweep cut after step 2 and resumed, with a stale frame file of step 3 there (as an
    interrupted save leaves one: the frame written, the checkpoint not): the resumed sweep
    overwrites it and ends with the steps and every frame array of an uninterrupted sweep, bit
    for bit."""
    s, state, folder = tiny_run
    ck = Checkpoint(tmp_path, s)
    ck.frame_path(3).parent.mkdir()
    ck.frame_path(3).write_bytes((folder / FRAMES / ck.frame_path(2).name).read_bytes())
    resumed = _interrupted_then_resumed(tmp_path, s, 2)
    assert resumed.steps[-1].step == 4 and resumed.finished
    fresh = run(s)
    for got in (resumed, Checkpoint(tmp_path, s).load()):
        assert [dataclasses.replace(r, wall_s=0) for r in got.steps] == \
            [dataclasses.replace(r, wall_s=0) for r in fresh.steps]
        assert got.pos_n2.tobytes() == fresh.pos_n2.tobytes()
        _same_frames(got.frames, fresh.frames)


def test_a_cache_checkpoint_restarts_instead(tiny_run, tmp_path):
    s, _ = _copy_run(tiny_run, tmp_path)
    ck = Checkpoint(tmp_path, s, stale="restart")
    ck.version = "other"
    assert ck.load() is None and "code version" in ck.discarded


def test_a_legacy_pickle_checkpoint_is_never_read(tmp_path):
    marker = tmp_path / "pwned"
    (tmp_path / "checkpoint.pkl").write_bytes(pickle.dumps(_Boom(marker)))
    ck = Checkpoint(tmp_path, Scene(**TINY), restart="vacfrac run --force")
    _refused(ck, "pickle")
    assert not marker.exists()


# -- run folders -----------------------------------------------------------------------------------
def test_a_folder_holding_another_scenes_run_is_refused_unless_forced(tiny_run, tmp_path):
    s, _, folder = tiny_run
    other = s.replace(seed=5)
    with pytest.raises(RunFolderError, match="another scene .*--force"):
        with RunFolder(folder, other):
            pass
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    with RunFolder(copy, other, force=True):
        assert not (copy / CHECKPOINT).exists() and not (copy / "summary.json").exists()
        assert not (copy / FRAMES).exists()
    with RunFolder(folder, s) as rf:  # the same scene: resumed
        assert rf.checkpoint().load().finished


def test_a_folder_holding_only_frames_is_a_run_cut_before_its_first_checkpoint(tiny_run, tmp_path):
    """The first save writes the step's frame, then the checkpoint: a folder holding only frames
    starts afresh (the frames are overwritten step by step); anything else there is foreign."""
    s, _, folder = tiny_run
    shutil.copytree(folder / FRAMES, tmp_path / FRAMES)
    with RunFolder(tmp_path, s) as rf:
        assert rf.checkpoint().load() is None
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(RunFolderError, match="not empty"):
        with RunFolder(tmp_path, s):
            pass


def test_out_folder_refusals(tmp_path):
    s = Scene(**TINY)
    f = tmp_path / "a-file"
    f.write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    cases = [(f, "is an existing file"), (f / "sub", "is a file, not a folder"),
             (tmp_path / "foreign", "not empty and holds no vacfrac run"),
             ("/proc/vacfrac-test-out", "not writable"), (str(tmp_path) + "/a\x00b", "NUL")]
    for path, match in cases:
        with pytest.raises(RunFolderError, match=match):
            with RunFolder(path, s):
                pass
    assert (tmp_path / "foreign" / "notes.txt").read_text() == "mine"


def test_a_folder_in_use_is_refused(tmp_path):
    s = Scene(**TINY)
    with RunFolder(tmp_path / "r", s):
        with pytest.raises(RunFolderError, match="in use"):
            with RunFolder(tmp_path / "r", s.replace(seed=2)):
                pass
    with RunFolder(tmp_path / "r", s):  # released
        pass


@pytest.mark.parametrize("name, safe", [("../escaped", "_escaped"), ("a\x00b", "a_b"),
                                        ("..", "scene"), ("one-point", "one-point"),
                                        ("x" * 100, "x" * 64)])
def test_safe_filename(name, safe):
    assert safe_filename(name) == safe


# -- the result cache ------------------------------------------------------------------------------
CACHE_SCENE = dict(m=5, strain_step=1e-2, strain_max=0.05, stop="strain_max")


def _analyse(cache, capsys=None):
    """(result, steps run) of validation's analysis of a tiny scene cached in ``cache``."""
    from sim.scene import named_scene
    from validation.analysis import analyse_scene
    ran = []
    res = analyse_scene(named_scene("one-point", **CACHE_SCENE), cache_dir=cache,
                        progress=lambda st: ran.append(st.step))
    return res, len(ran)


@pytest.fixture(scope="module")
def cache_entry(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    res, ran = _analyse(cache)
    (path,) = cache.iterdir()
    return res, ran, path


def test_cache_entries_are_checksummed_json_not_pickles(cache_entry, tmp_path):
    res, ran, path = cache_entry
    assert ran > 0
    raw = path.read_bytes()
    assert not raw.startswith(b"\x80")
    entry = json.loads(raw)
    assert entry["format"] == "vacfrac-entry-1" and len(entry["sha256"]) == 64
    assert entry["data"]["scene_key"] == res.scene_key
    assert entry["data"] == res.to_json()  # the entry is the record's JSON
    cache = tmp_path / "c"
    cache.mkdir()
    (cache / path.name).write_bytes(raw)
    again, ran = _analyse(cache)
    assert ran == 0 and again.to_json() == json.loads(json.dumps(res.to_json()))


@pytest.mark.parametrize("damage", ["edited", "truncated", "empty", "garbage", "plain json"])
def test_a_damaged_cache_entry_is_reported_and_recomputed(cache_entry, tmp_path, capsys, damage):
    """The issue's edit (eps_split set to 0.0689) and the other ways an entry breaks: one line on
    standard error, the analysis runs again, the damaged value is never returned."""
    res, _, path = cache_entry
    text = path.read_text()
    bad = {"edited": text.replace('"eps_split":null', '"eps_split":{"value":0.0689,"bracket":[0.068,0.069]}'),
           "truncated": text[: len(text) // 2], "empty": "", "garbage": "\x00\xff\xfe garbage",
           "plain json": json.dumps({"eps_split": {"value": 0.0689}})}[damage]
    assert bad != text
    cache = tmp_path / "c"
    cache.mkdir()
    (cache / path.name).write_bytes(bad.encode("utf-8", "surrogateescape"))
    capsys.readouterr()
    again, ran = _analyse(cache)
    err = capsys.readouterr().err.strip().splitlines()
    assert ran > 0 and again.eps_split == res.eps_split
    assert len(err) == 1 and "recomputing" in err[0] and path.name in err[0], err
    assert read_json_entry(cache / path.name)["eps_split"] == res.to_json()["eps_split"]  # rewritten


def test_a_damaged_failure_record_is_recomputed(tmp_path, capsys):
    """The report's record of a failed scene is a checksummed entry too: garbage there is
    reported and the scene analysed again, not shown as its error."""
    from sim.scene import named_scene
    from validation.plan import _failure_path, analyse_one
    from validation.scene_analysis import ok
    scene = named_scene("one-point", **CACHE_SCENE)
    fail = _failure_path(tmp_path, scene)
    fail.write_text('{"error": "ValueError: made up"}')
    res, computed = analyse_one(scene, tmp_path, False)
    assert computed and ok(res) and not fail.exists()
    assert "recomputing" in capsys.readouterr().err


def test_the_analysis_record_round_trips_through_its_json(cache_entry):
    """SceneAnalysis.to_json is the cache entry's data; from_json of it gives the same JSON back,
    and so does a failure record (AnalysisError)."""
    from validation.scene_analysis import AnalysisError, SceneAnalysis
    res, _, path = cache_entry
    d = res.to_json()
    assert read_json_entry(path) == d
    assert SceneAnalysis.from_json(d).to_json() == d
    assert SceneAnalysis.from_json(json.loads(json.dumps(d))).to_json() == d
    err = AnalysisError("ValueError: x", {"name": "one-point"}, "k")
    assert AnalysisError.from_json(err.to_json()) == err
    assert AnalysisError.from_json({"error": "x"}).to_json() == {"error": "x"}
