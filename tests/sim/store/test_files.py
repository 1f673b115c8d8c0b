"""The suite's files: checksummed entries (JSON, never a pickle), journals of checksummed records,
one reader of whole files that takes only regular files within a cap, checkpoints that refuse to
resume from anything but this scene's, this code version's, untouched and sensible state, and run
folders that refuse another scene's run, a file, a path under a file and an unwritable place."""
import dataclasses
import json
import math
import os
import pickle
import shutil
import threading

import numpy as np
import pytest

from sim.store.entry import read_json_entry, write_json_entry
from sim.store.files import EntryError, FileRefused, read_regular
from sim.store.journal import encode_record, read_records
from sim.protocol import run
from sim.scene import Scene
from tests.sim.test_protocol import _interrupted_then_resumed  # run, interrupt after step k, resume
from sim.store.checkpoint import Checkpoint, CheckpointError, JOURNAL
from sim.store.outputs import write_outputs
from sim.store.run_folder import RunFolder, RunFolderError, safe_filename
from sim.store.step_records import journal_cap, record_cap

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


class _Boom:
    """Unpickling this creates a file: proof that something was unpickled."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def _journal(records):
    """The bytes of a journal of ``records`` ((meta, arrays) pairs), chained from the start."""
    out, prev = [], bytes(32)
    for meta, arrays in records:
        rec, prev = encode_record(prev, meta, arrays)
        out.append(rec)
    return b"".join(out)


def test_journal_records_keep_arrays_and_floats_exactly(tmp_path):
    arrays = {"pos_n2": np.random.default_rng(1).normal(size=(7, 2)),
              "i_p": np.arange(5, dtype=np.int64), "mask": np.array([True, False])}
    meta = {"x": 0.1 + 0.2, "nan": float("nan"), "big": 2 ** 62}
    raw = _journal([({"kind": "a"}, {}), (meta, arrays)])
    (head, rec), torn = read_records(raw, tmp_path / "j", 2 ** 20)
    assert torn is None and head.meta == {"kind": "a"} and not head.arrays and rec.end == len(raw)
    assert rec.meta["x"] == 0.1 + 0.2 and math.isnan(rec.meta["nan"]) and rec.meta["big"] == 2 ** 62
    for k, a in arrays.items():
        assert rec.arrays[k].dtype == a.dtype and rec.arrays[k].tobytes() == a.tobytes()
    with pytest.raises(ValueError, match="cannot be stored"):
        encode_record(bytes(32), {}, {"o": np.array([object()])})


def test_a_journal_cut_at_any_byte_keeps_every_whole_record(tmp_path):
    """A journal cut anywhere inside its last record (a write cut short by a kill) reads back as
    the records before it, the cut one reported as torn; cut inside an earlier record, everything
    from that record on is dropped the same way."""
    recs = [({"k": i}, {"a": np.full(3, float(i))}) for i in range(3)]
    raw = _journal(recs)
    ends = [r.end for r in read_records(raw, "j", 2 ** 20)[0]]
    for cut in range(len(raw)):
        got, torn = read_records(raw[:cut], "j", 2 ** 20)
        whole = sum(e <= cut for e in ends)
        assert [r.meta["k"] for r in got] == list(range(whole)), cut
        assert (torn is None) == (cut in [0] + ends), cut


def test_a_damaged_or_moved_record_is_refused(tmp_path):
    """One flipped bit in a record that is not the last, two records swapped, a record of another
    journal spliced in: the chained checksum refuses each."""
    recs = [({"k": i}, {"a": np.full(3, float(i))}) for i in range(3)]
    raw = _journal(recs)
    ends = [r.end for r in read_records(raw, "j", 2 ** 20)[0]]
    flipped = bytearray(raw)
    flipped[ends[0] + 60] ^= 0x01
    r0, r1, r2 = raw[:ends[0]], raw[ends[0]:ends[1]], raw[ends[1]:]
    other = _journal([({"k": 9}, {"a": np.zeros(3)})])
    for label, bad in {"flipped": bytes(flipped), "swapped": r0 + r2 + r1 + r1,
                       "spliced": r0 + other + r2}.items():
        with pytest.raises(EntryError, match="checksum") as exc:
            read_records(bad, "j", 2 ** 20)
        assert exc.value.kind == "checksum" and "\n" not in str(exc.value), label


def test_a_record_declaring_more_than_it_holds_is_refused_before_allocating(tmp_path):
    """A record whose listing claims an 8 TB array, or an object dtype, or whose header claims a
    body over the cap: refused from the header, nothing allocated, nothing unpickled."""
    import sim.store.journal as entry
    js = json.dumps({"arrays": [["a", "<f8", [10 ** 12]]]}).encode()
    body = entry._U32.pack(len(js)) + js + b"\0" * 64
    rec = entry._RECORD.pack(entry.JOURNAL_MAGIC, len(body), entry._chain(bytes(32), body)) + body
    with pytest.raises(EntryError, match="declares 8000000000000 bytes"):
        read_records(rec + rec, "j", 2 ** 20)
    js = json.dumps({"arrays": [["a", "|O", [1]]]}).encode()
    body = entry._U32.pack(len(js)) + js + pickle.dumps(object())
    rec = entry._RECORD.pack(entry.JOURNAL_MAGIC, len(body), entry._chain(bytes(32), body)) + body
    with pytest.raises(EntryError, match="numeric dtype"):
        read_records(rec + rec, "j", 2 ** 20)
    big = entry._RECORD.pack(entry.JOURNAL_MAGIC, 2 ** 40, bytes(32)) + b"x" * 100
    with pytest.raises(EntryError, match="over the cap"):
        read_records(big, "j", 2 ** 20)


# -- files that are not regular files --------------------------------------------------------------
def _specials(tmp_path):
    """label -> a path that is no regular file: a folder, a FIFO, a symlink to /dev/zero."""
    (tmp_path / "folder").mkdir()
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "zero").symlink_to("/dev/zero")
    return {"folder": (tmp_path / "folder", "a folder"), "fifo": (tmp_path / "fifo", "a FIFO"),
            "/dev/zero": (tmp_path / "zero", "a character device")}


def _within(seconds, fn, *args, **kwargs):
    """fn(*args, **kwargs) in a thread, which must return within ``seconds`` (a FIFO opened for reading
    would wait for a writer forever, /dev/zero read in full would fill the memory)."""
    box = {}

    def call():
        try:
            box["value"] = fn(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 -- handed to the test
            box["error"] = exc
    t = threading.Thread(target=call, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), f"{fn.__name__} did not return within {seconds} s"
    if "error" in box:
        raise box["error"]
    return box.get("value")


def test_read_regular_refuses_what_is_not_a_regular_file_within_its_cap(tmp_path):
    for label, (path, kind) in _specials(tmp_path).items():
        with pytest.raises(FileRefused) as exc:
            _within(10, read_regular, path, 2 ** 20, "scene file")
        assert exc.value.kind == "not regular" and f"is {kind}, not a regular file" in str(exc.value)
        assert str(path) in str(exc.value) and "\n" not in str(exc.value), label
    big = tmp_path / "big"
    big.write_bytes(b"x" * 3000)
    with pytest.raises(FileRefused, match=r"is 2.93 kB, over 1 kB, the cap for a scene file"):
        read_regular(big, 1024, "scene file")
    assert read_regular(big, 3000, "scene file") == b"x" * 3000
    assert read_regular(tmp_path / "missing", 10, missing_ok=True) is None
    with pytest.raises(FileRefused, match="does not exist") as exc:
        read_regular(tmp_path / "missing", 10, "checkpoint")
    assert exc.value.kind == "missing"
    (tmp_path / "link").symlink_to(big)  # a symlink to a regular file is read
    assert read_regular(tmp_path / "link", 3000) == b"x" * 3000


def test_every_reader_refuses_a_file_that_is_not_regular(tiny_run, tmp_path, monkeypatch, capsys):
    """A folder, a FIFO or a symlink to /dev/zero in the place of a checkpoint, a cache entry, the
    theory cache or a scene file: one line naming the path, at once; the cache entry and the
    theory cache are recomputed."""
    import theory.compiled as compiled
    from sim.store.entry import read_cache_entry
    from sim.scene_file import load_scene_toml
    s, _, _ = tiny_run
    specials = tmp_path / "specials"
    specials.mkdir()
    for label, (path, kind) in _specials(specials).items():
        folder = tmp_path / f"run-{label.replace('/', '')}"
        folder.mkdir()
        (folder / JOURNAL).symlink_to(path)
        ck = Checkpoint(folder, s, restart="vacfrac run --force")
        with pytest.raises(CheckpointError, match=f"is {kind}, not a regular file"):
            _within(10, ck.load)
        assert _within(10, read_cache_entry, path, key="k", version="v") is None
        assert f"{path}: is {kind}, not a regular file" in capsys.readouterr().err
        with pytest.raises(ValueError, match=f"scene file {path} is {kind}"):
            _within(10, load_scene_toml, path)
        text, why = _within(10, compiled._cached_text, path)
        assert text is None and why == f"is {kind}, not a regular file"


@pytest.fixture(scope="module")
def theory_source():
    """The compiled theory module's text, built with sympy (a few seconds)."""
    import theory.compiled as compiled
    return compiled.build_source()


@pytest.mark.parametrize("bad", ["a syntax error", "no functions", "a closed form not a string"])
def test_a_resealed_theory_cache_that_does_not_run_is_built_again(tmp_path, monkeypatch, capsys,
                                                                   theory_source, bad):
    """The theory cache's first line is the sha256 of the rest: an edit resealed with the right
    sha256 (a syntax error, a module without its functions, a closed form that is no string) is
    reported in one line on stderr and built again, never a traceback; the cache is rewritten
    with the module built fresh."""
    import theory.compiled as compiled
    path = tmp_path / "summary.py"
    monkeypatch.setattr(compiled, "cache_path", lambda: path)
    monkeypatch.setattr(compiled, "build_source", lambda: theory_source)
    text = {"a syntax error": "def uniform_stress(:\n",
            "no functions": "SHAPES = {}\nCLOSED_FORMS = {}\n",
            "a closed form not a string": theory_source.replace("CLOSED_FORMS = {",
                                                                "CLOSED_FORMS = {'x': 2, ")}[bad]
    path.write_text(compiled._seal(text))
    capsys.readouterr()
    ns = compiled._module()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "does not run" in err[0], err
    assert callable(ns["uniform_stress"]) and compiled._unseal(path.read_text()) == theory_source
    assert compiled._module() is not None and capsys.readouterr().err == ""  # the cache is used

# -- checkpoints -----------------------------------------------------------------------------------
def test_no_file_of_a_run_is_a_pickle(tiny_run):
    """Every file of the run folder: text, or the journal, whose records all hold numeric arrays
    (read without numpy's pickle path); no file starts with a pickle opcode."""
    _, state, folder = tiny_run
    names = sorted(p.name for p in folder.iterdir())
    assert names == [".vacfrac.lock", JOURNAL, "steps.csv", "summary.json", "trajectory.xyz"]
    for p in folder.iterdir():
        raw = p.read_bytes()
        assert not raw.startswith(b"\x80"), p  # pickle protocol 2+
        if p.name == JOURNAL:
            records, torn = read_records(raw, p, 2 ** 30)
            assert torn is None and len(records) == 1 + len(state.steps)
            assert all(a.dtype.kind in "biuf" for r in records for a in r.arrays.values())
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
            assert x is None or _bits(x) == _bits(y), (a.step, n)


def _bits(a):
    return None if a is None else (a.dtype.str, a.shape, a.tobytes())


def _same_state(a, b, wall=True):
    """Two sweep states equal bit for bit (the Step rows but for their wall time unless ``wall``)."""
    rows = (lambda st: st.steps) if wall else (lambda st: [dataclasses.replace(r, wall_s=0)
                                                           for r in st.steps])
    assert rows(a) == rows(b)
    assert (a.step, a.last_drop, a.finished, a.stop_reason) == (b.step, b.last_drop, b.finished,
                                                                b.stop_reason)
    assert _bits(a.pos_n2) == _bits(b.pos_n2) and _bits(a.mode_v) == _bits(b.mode_v)
    assert (a.chord_at is None) == (b.chord_at is None)
    if a.chord_at is not None:
        for x, y in zip(a.chord_at, b.chord_at):
            if isinstance(x, tuple) or isinstance(y, tuple):
                assert (x is None) == (y is None) and (x is None or all(
                    _bits(p) == _bits(q) for p, q in zip(x, y)))
            elif isinstance(x, np.ndarray):
                assert _bits(x) == _bits(y)
            else:
                assert x == y
    _same_frames(a.frames, b.frames)


def test_checkpoint_round_trip_is_exact(tiny_run):
    """Every Step row, every frame's positions, energies and virials, the positions, the chord
    operator's positions, height, pair lists and shift come back from the journal exactly."""
    s, state, folder = tiny_run
    assert all(f.pos_n2 is not None and f.e_n is not None and f.virial_n22 is not None
               for f in state.frames) and len(state.frames) == len(state.steps) == 4
    assert state.chord_at is not None
    _same_state(Checkpoint(folder, s).load(), state)


def _copy_run(tiny_run, tmp_path):
    s, _, folder = tiny_run
    (tmp_path / JOURNAL).write_bytes((folder / JOURNAL).read_bytes())
    return s, Checkpoint(tmp_path, s, restart="vacfrac run --force")


def _refused(ck, match):
    with pytest.raises(CheckpointError, match=match) as exc:
        ck.load()
    msg = str(exc.value)
    assert "\n" not in msg and msg.endswith("start afresh with: vacfrac run --force"), msg
    return msg


def test_tampered_checkpoint_is_refused(tiny_run, tmp_path):
    s, ck = _copy_run(tiny_run, tmp_path)
    raw = bytearray(ck.path.read_bytes())
    raw[len(raw) // 3] ^= 0x01  # one flipped bit in a record that is not the last
    ck.path.write_bytes(bytes(raw))
    _refused(ck, "checksum")


def test_a_checkpoint_cut_inside_its_first_step_is_refused(tiny_run, tmp_path):
    """The first save writes the head and the first step at once (atomically): a journal cut
    inside its first step is no journal a kill leaves, so it is refused, not resumed."""
    s, ck = _copy_run(tiny_run, tmp_path)
    ck.path.write_bytes(ck.path.read_bytes()[:300])
    _refused(ck, "no step recorded")


def test_a_journal_torn_in_its_last_record_resumes_from_the_record_before(tiny_run, tmp_path):
    """A save cut short anywhere in the record it appends (a kill at any byte of it): the journal
    loads as of the step before, says what it dropped, and the resumed sweep cuts the torn bytes
    off and ends with the state of the uninterrupted sweep, bit for bit (wall times aside)."""
    s, state, folder = tiny_run
    raw = (folder / JOURNAL).read_bytes()
    ends = [r.end for r in read_records(raw, "j", 2 ** 30)[0]]
    cuts = sorted(set(range(ends[-2], ends[-1], 61)) | {ends[-2] + 1, ends[-2] + 52, ends[-1] - 1})
    for cut in cuts:
        (tmp_path / JOURNAL).write_bytes(raw[:cut])
        ck = Checkpoint(tmp_path, s)
        back = ck.load()
        assert back.step == 3 and (ck.torn is None) == (cut == ends[-2]), cut
    resumed = run(s, checkpoint=ck)
    _same_state(resumed, state, wall=False)
    again = (tmp_path / JOURNAL).read_bytes()
    assert again[:ends[-2]] == raw[:ends[-2]] and read_records(again, "j", 2 ** 30)[1] is None
    _same_state(Checkpoint(tmp_path, s).load(), resumed)


def _reseal(tiny_run, tmp_path, change):
    """The tiny run's journal with ``change(records)`` applied to its (meta, arrays) records and
    every checksum recomputed (what someone who can write the file can do)."""
    s, _, folder = tiny_run
    records = [(r.meta, r.arrays) for r in read_records((folder / JOURNAL).read_bytes(), "j",
                                                          2 ** 30)[0]]
    change(records)
    (tmp_path / JOURNAL).write_bytes(_journal(records))
    return Checkpoint(tmp_path, s, restart="vacfrac run --force")


def test_shifted_positions_with_a_recomputed_checksum_are_refused(tiny_run, tmp_path):
    """Positions moved by 0.05 R and the journal resealed: the stored positions no longer have
    the recorded energy."""
    def move(records):
        records[-1][1]["state.pos_n2"] += 0.05
    _refused(_reseal(tiny_run, tmp_path, move), "energy")


def test_a_nan_energy_with_moved_positions_resealed_is_refused(tiny_run, tmp_path):
    """The last energy set to NaN (or infinity) and the positions moved, resealed: the energy of
    the stored positions is compared whatever the stored energy is, and a NaN is never equal."""
    for value in (float("nan"), float("inf")):
        def edit(records):
            records[-1][0]["row"]["energy"] = value
            records[-1][1]["state.pos_n2"] += 0.05
        msg = _refused(_reseal(tiny_run, tmp_path, edit), "energy")
        assert repr(value) in msg


def _set(path, value):
    """A change of records: ``path`` = (record index, "meta" or "arrays", key, ...)."""
    def change(records):
        i, part, *keys = path
        d = records[i][0 if part == "meta" else 1]
        for k in keys[:-1]:
            d = d[k]
        if value is _DROP:
            del d[keys[-1]]
        else:
            d[keys[-1]] = value(d[keys[-1]]) if callable(value) else value
    return change


_DROP = object()
WRONG = {
    "a step number as text": ((-1, "meta", "row", "step"), "4"),
    "an energy as a list": ((-1, "meta", "row", "energy"), [1.0]),
    "converged as text": ((2, "meta", "row", "converged"), "yes"),
    "a row without its strain": ((2, "meta", "row", "strain"), _DROP),
    "a head of another particle count": ((0, "meta", "n_particles"), "10"),
    "integer positions": ((-1, "arrays", "state.pos_n2"), lambda a: a.astype(np.int64)),
    "positions of 3 columns": ((-1, "arrays", "state.pos_n2"), lambda a: np.zeros((len(a), 3))),
    "a pair index beyond the particles": ((-1, "arrays", "chord.j_p"), lambda a: a + 10 ** 6),
    "pair indices as floats": ((-1, "arrays", "chord.i_p"), lambda a: a.astype(np.float64)),
    "a frame listing an unknown array": ((1, "meta", "frame"), ["pos_n2", "bogus"]),
    "a virial of the wrong shape": ((1, "arrays", "frame.virial_n22"), lambda a: a[:, 0]),
    "finished as text": ((-1, "meta", "state", "finished"), "no"),
    "a last drop after the last step": ((-1, "meta", "state", "last_drop"), 99),
    "a chord height as text": ((-1, "meta", "state", "chord", "H"), "33"),
    "an array that belongs to nothing": ((-1, "arrays", "extra"), np.zeros(3)),
    "a record of another kind": ((2, "meta", "kind"), "head"),
    "no state in the last record": ((-1, "meta", "state"), None),
}


@pytest.mark.parametrize("label", sorted(WRONG))
def test_members_of_the_wrong_type_or_shape_resealed_are_refused(tiny_run, tmp_path, label):
    """The checksum proves integrity, not sense: each member of a resealed journal with the right
    checksum and the wrong type or shape is refused in one line naming it, never a TypeError."""
    path, value = WRONG[label]
    msg = _refused(_reseal(tiny_run, tmp_path, _set(path, value)), "malformed|particles")
    assert "Error" not in msg.split("start afresh")[0], msg


def test_a_step_dropped_and_resealed_is_refused(tiny_run, tmp_path):
    _refused(_reseal(tiny_run, tmp_path, lambda records: records.pop(2)), "in the place of step 2")


def test_checkpoint_of_another_scene_or_code_version_is_refused(tiny_run, tmp_path):
    s, ck = _copy_run(tiny_run, tmp_path)
    other = Checkpoint(tmp_path, s.replace(seed=3), restart="vacfrac run --force")
    _refused(other, "written for key")
    ck.version = "0.0+000000000000"
    _refused(ck, "code version")


class _Snapshots:
    """A checkpoint that keeps the journal's bytes after every save."""

    def __init__(self, ck):
        self.ck, self.after = ck, []

    def load(self):
        return self.ck.load()

    def save(self, state):
        self.ck.save(state)
        self.after.append(self.ck.path.read_bytes())


def test_each_save_appends_its_step_and_nothing_else(tmp_path):
    """After the first save the journal only grows: each save leaves the bytes there untouched and
    adds one record, also across a resume."""
    s = Scene(**TINY)
    ck = _Snapshots(Checkpoint(tmp_path, s))
    with pytest.raises(KeyboardInterrupt):
        run(s, checkpoint=ck, progress=lambda st: (_ for _ in ()).throw(KeyboardInterrupt)
            if st.step == 2 else None)
    run(s, checkpoint=ck)
    assert len(ck.after) == 4
    for before, after in zip(ck.after, ck.after[1:]):
        assert after.startswith(before) and len(after) > len(before)
    counts = [len(read_records(a, "j", 2 ** 30)[0]) for a in ck.after]
    assert counts == [2, 3, 4, 5]  # the head and one record per step


def test_the_bytes_written_per_save_do_not_grow_with_the_steps(tmp_path):
    """Every byte a save hands to the kernel (/proc/self/io), at the first and at the last saves
    of a sweep of 40 and of one of 160 pushes: the same, whatever the step (a checkpoint that
    rewrote the sweep would write 40 and 160 times more at the last)."""
    from validation.bench.suite.checkpoint import TimedCheckpoint, bench_scene, written_bytes
    if written_bytes() is None:
        pytest.skip("no /proc/self/io here")
    per_save = {}
    for pushes in (40, 160):
        ck = TimedCheckpoint(Checkpoint(tmp_path / str(pushes), bench_scene(pushes)))
        run(bench_scene(pushes), checkpoint=ck)
        assert len(ck.nbytes) == pushes
        later = ck.nbytes[1:]  # the first save writes the head too, atomically
        per_save[pushes] = (np.median(later[:10]), np.median(later[-10:]))
    first = per_save[40][0]
    for pushes, (a, b) in per_save.items():
        assert 0.9 * first <= a <= 1.1 * first and 0.9 * first <= b <= 1.1 * first, per_save
    assert first < 4096


def test_superseded_states_are_compacted_and_a_resume_stays_bit_identical(tmp_path, monkeypatch):
    """With superseded states allowed no room (COMPACT_MIN_BYTES = 0) the journal is rewritten
    whenever they outgrow the history: it keeps one state, stays within twice the history, and a
    sweep cut after step 7 and resumed ends bit for bit like an uninterrupted one."""
    import sim.store.checkpoint as store
    monkeypatch.setattr(store, "COMPACT_MIN_BYTES", 0)
    s = Scene(**(TINY | dict(strain_step=1e-3, observables=("eigenvalues",))))  # no frames
    fresh = run(s)
    resumed = _interrupted_then_resumed(tmp_path, s, 7)
    _same_state(resumed, fresh, wall=False)
    records = read_records((tmp_path / JOURNAL).read_bytes(), "j", 2 ** 30)[0]
    with_state = [r.meta["state"] is not None for r in records[1:]]
    assert with_state[-1] and sum(with_state) < len(with_state) / 2, with_state
    ck = Checkpoint(tmp_path, s)
    _same_state(ck.load(), resumed)
    assert ck._superseded <= ck._history


def test_a_cache_checkpoint_restarts_instead(tiny_run, tmp_path):
    s, _ = _copy_run(tiny_run, tmp_path)
    ck = Checkpoint(tmp_path, s, stale="restart")
    ck.version = "other"
    assert ck.load() is None and "code version" in ck.discarded


@pytest.mark.parametrize("legacy", ["checkpoint.pkl", "checkpoint.npz"])
def test_a_checkpoint_of_an_older_version_is_never_read(tmp_path, legacy):
    marker = tmp_path / "pwned"
    (tmp_path / legacy).write_bytes(pickle.dumps(_Boom(marker)))
    ck = Checkpoint(tmp_path, Scene(**TINY), restart="vacfrac run --force")
    _refused(ck, f"{legacy} is a checkpoint of an older version")
    assert not marker.exists()


def test_the_caps_are_stated_and_scale_with_the_scene():
    s = Scene(**TINY)
    assert record_cap(s.n_particles) == 2 ** 20 + 8192 * s.n_particles
    big = s.replace(strain_step=s.strain_step / 10)
    assert journal_cap(big) > journal_cap(s) > 2 * record_cap(s.n_particles)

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
        assert not (copy / JOURNAL).exists() and not (copy / "summary.json").exists()
    with RunFolder(folder, s) as rf:  # the same scene: resumed
        assert rf.checkpoint().load().finished


@pytest.mark.parametrize("temp", [f".{JOURNAL}.vacfrac-tmp-4242-ab_cd12x",
                                  ".checkpoint.npz.x7k2_q9a.tmp"])  # an older version's name
def test_a_folder_holding_only_the_temp_file_of_a_cut_write_starts_afresh(tmp_path, temp):
    """A run killed in its first checkpoint write leaves only the temporary file of that write
    (this version's name, or the one an older version gave it, beside that version's frames
    folder): the folder is no foreign one, the run starts afresh and what the cut write left is
    removed; anything else there is still foreign."""
    s = Scene(**TINY)
    (tmp_path / temp).write_bytes(b"VFJ1 half a record")
    if temp.endswith(".tmp"):  # an older version wrote the first frame before its checkpoint
        (tmp_path / "frames").mkdir()
        (tmp_path / "frames" / "000001.npz").write_bytes(b"PK")
    with RunFolder(tmp_path, s) as rf:
        assert rf.checkpoint().load() is None
        assert sorted(p.name for p in tmp_path.iterdir()) == [".vacfrac.lock"]
    (tmp_path / temp).write_bytes(b"")
    (tmp_path / ".notes.tmp").write_text("mine")
    with pytest.raises(RunFolderError, match=r"not empty and holds no vacfrac run \(1 entries\)"):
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
    from validation.analysis.scene import analyse_scene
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
    from validation.analysis.scene import analyse_one, failure_path as _failure_path
    from validation.failure import ok
    scene = named_scene("one-point", **CACHE_SCENE)
    fail = _failure_path(tmp_path, scene)
    fail.write_text('{"error": "ValueError: made up"}')
    res, computed = analyse_one(scene, tmp_path, False)
    assert computed and ok(res) and not fail.exists()
    assert "recomputing" in capsys.readouterr().err


def test_the_analysis_record_round_trips_through_its_json(cache_entry):
    """SceneAnalysis.to_json is the cache entry's data; from_json of it gives the same JSON back,
    and so does a failure record (AnalysisError)."""
    from validation.analysis.records import SceneAnalysis
    from validation.failure import AnalysisError
    res, _, path = cache_entry
    d = res.to_json()
    assert read_json_entry(path) == d
    assert SceneAnalysis.from_json(d).to_json() == d
    assert SceneAnalysis.from_json(json.loads(json.dumps(d))).to_json() == d
    err = AnalysisError("ValueError: x", {"name": "one-point"}, "k")
    assert AnalysisError.from_json(err.to_json()) == err
    assert AnalysisError.from_json({"error": "x"}).to_json() == {"error": "x"}


def test_a_cache_entry_that_is_a_folder_is_reported_once_and_recomputed(cache_entry, tmp_path,
                                                                          capsys):
    """A folder where the cache entry should be: one line naming the entry (no temporary file),
    the analysis computed, the folder left alone."""
    res, _, path = cache_entry
    cache = tmp_path / "c"
    (cache / path.name).mkdir(parents=True)
    capsys.readouterr()
    again, ran = _analyse(cache)
    err = capsys.readouterr().err.strip().splitlines()
    assert ran > 0 and again.eps_split == res.eps_split
    assert len(err) == 1 and str(cache / path.name) in err[0] and "is a folder" in err[0], err
    assert "vacfrac-tmp" not in err[0] and (cache / path.name).is_dir()
    assert sorted(p.name for p in cache.iterdir()) == [path.name]


@pytest.mark.parametrize("field, value", [("eps_split", "0.0689"), ("resolution", "fine"),
                                          ("story", [1, 2]), ("steps", None)])
def test_a_cache_entry_resealed_with_a_member_of_the_wrong_type_is_recomputed(
        cache_entry, tmp_path, capsys, field, value):
    """The checksum proves integrity, not sense: an entry resealed with the right checksum and a
    member of the wrong type is reported in one line and recomputed, never a traceback."""
    from sim.version import code_version
    res, _, path = cache_entry
    cache = tmp_path / "c"
    cache.mkdir()
    entry = json.loads(path.read_text())
    data = dict(entry["data"], **{field: value})
    write_json_entry(cache / path.name, data, key=entry["key"], version=code_version())
    capsys.readouterr()
    again, ran = _analyse(cache)
    err = capsys.readouterr().err.strip().splitlines()
    assert ran > 0 and again.eps_split == res.eps_split
    assert len(err) == 1 and "recomputing" in err[0] and "not what this cache holds" in err[0], err


def test_a_cache_entry_that_cannot_be_written_is_reported_naming_it(tmp_path, capsys):
    """Writing a cache entry where a folder is (with nothing read before: a forced recompute):
    one line naming the entry, never its temporary file, and the caller goes on uncached."""
    from sim.store.entry import write_cache_entry
    (tmp_path / "e.json").mkdir()
    assert write_cache_entry(tmp_path / "e.json", {"x": 1}, key="k", version="v") is False
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cache entry {tmp_path / 'e.json'} not written" in err[0], err
    assert "vacfrac-tmp" not in err[0] and sorted(p.name for p in tmp_path.iterdir()) == ["e.json"]
    assert write_cache_entry(tmp_path / "f.json", {"x": 1}, key="k", version="v") is True
    assert read_json_entry(tmp_path / "f.json", key="k", version="v") == {"x": 1}
