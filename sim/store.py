"""Files of a run: the checkpoint, summary.json, steps.csv and the extended-XYZ trajectory, and
the run folder that holds them.

The only file I/O of ``sim`` (with :mod:`sim.entry`: atomic writes, journals of checksummed
records, the reader of whole files and the result caches' entries). Every output is written
atomically, so an interrupted run leaves either the old or the new file, never half of one.

The checkpoint is a journal (``checkpoint.journal``, :class:`Checkpoint`): a head record (the
scene key, the code version, the particle count), then one record per step, appended when the
step is done: its Step row, its Frame (when the scene records one) and the state a sweep resumes
from (positions, the last minimum's lowest mode and the chord operator's positions and pair
lists), so a save costs the step's data, not the whole sweep's. Each record carries the sha256 of
itself chained over the records before it: a record cut short by a kill is dropped on resume and
everything before it kept; a record edited, moved or damaged anywhere else is refused. No pickle.
"""
from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import json
import math
import os
import platform
import re
import shutil
import tempfile
import time
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from .entry import (TEMP_MARK, EntryError, FileRefused, atomic_write_bytes,  # noqa: F401
                    atomic_write_text, check_types, encode_record, is_temp_file, json_safe,
                    read_json_entry, read_records, read_regular, remove_temp_files, write_at,
                    write_json_entry)
from .protocol import STEP_FIELDS, Frame, Step, SweepState
from .version import code_version

JOURNAL = "checkpoint.journal"
JOURNAL_FORMAT = "vacfrac-checkpoint-2"
#: files of older versions' checkpoints, never read (a pickle; an .npz with its frames folder)
LEGACY_CHECKPOINTS = ("checkpoint.pkl", "checkpoint.npz")
FRAMES = "frames"
OUTPUTS = ("steps.csv", "trajectory.xyz", "summary.json")  # summary.json last: it lists the others
LOCK = ".vacfrac.lock"
#: the longest time between two fsyncs of the journal: a killed process loses nothing of what it
#: wrote (the kernel has it); a machine that loses power loses at most the pushes of the last
#: SYNC_INTERVAL_S seconds, which the resumed run recomputes (an fsync costs ~3 ms here, ten
#: pushes at m = 4)
SYNC_INTERVAL_S = 1.0
#: the journal is rewritten without the superseded states once these outgrow both this and the
#: history (the rows and frames): its size stays within twice what the sweep recorded
COMPACT_MIN_BYTES = 64 * 2 ** 20
#: size caps, checked before anything is read: a record holds at most RECORD_BASE_BYTES plus
#: RECORD_BYTES_PER_PARTICLE x N (a frame: 56 N, a state: 48 N + 32 bytes per listed pair), the
#: history at most HISTORY_BASE_BYTES + HISTORY_BYTES_PER_PARTICLE x N per step
RECORD_BASE_BYTES = 2 ** 20
RECORD_BYTES_PER_PARTICLE = 8 * 2 ** 10
HISTORY_BASE_BYTES = 16 * 2 ** 10
HISTORY_BYTES_PER_PARTICLE = 64
#: the cap of a summary.json read for the scene key of a folder's run
SUMMARY_MAX_BYTES = 2 ** 30


def safe_filename(name: str, fallback: str = "scene") -> str:
    """``name`` as one safe path component: characters other than letters, digits and ``._+-``
    become ``_``, leading dots are dropped (no hidden files, no ``..``), at most 64 characters."""
    s = re.sub(r"[^A-Za-z0-9._+-]", "_", str(name)).lstrip(".")[:64]
    return s or fallback


# -- the checkpoint ------------------------------------------------------------------------------
class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed from; one line, ending with how to start afresh."""


def _plain(v):
    """numpy scalars as Python numbers (floats kept exactly, NaN included)."""
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


FRAME_ARRAYS = ("pos_n2", "e_n", "virial_n22")
STEP_NAMES = tuple(f.name for f in fields(Step))
_FLOAT64 = "<f8"
_INDEX_DTYPES = ("<i8", "<i4")


def record_cap(n_particles: int) -> int:
    """The largest record a journal of a scene of ``n_particles`` may hold (bytes)."""
    return RECORD_BASE_BYTES + RECORD_BYTES_PER_PARTICLE * int(n_particles)


def journal_cap(scene) -> int:
    """The largest journal of ``scene``: the history of every push it may make, as much again of
    superseded states (or COMPACT_MIN_BYTES) and two records (bytes)."""
    pushes = math.ceil(scene.strain_max / scene.strain_step) + 1
    history = pushes * (HISTORY_BASE_BYTES + HISTORY_BYTES_PER_PARTICLE * scene.n_particles)
    return 2 * history + COMPACT_MIN_BYTES + 2 * record_cap(scene.n_particles)


def _same_array(a, b) -> bool:
    return a is b or (a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes())


def encode_step(s: Step, frame: Frame | None, state: SweepState | None):
    """``(meta, arrays)`` of the journal record of step ``s``: its row (every number exactly, NaN
    included), its ``frame`` (or None) and, when given, the ``state`` to resume from after it. The
    chord operator's positions and pattern are not stored again when they are the state's
    positions and the chord's pair list (what they are, bit for bit, in a verified sweep)."""
    arrays = {}
    have = None
    if frame is not None:
        have = [n for n in FRAME_ARRAYS if getattr(frame, n) is not None]
        arrays.update({f"frame.{n}": getattr(frame, n) for n in have})
    meta = {"kind": "step", "row": {k: _plain(getattr(s, k)) for k in STEP_NAMES},
            "frame": have, "state": None}
    if state is not None:
        arrays["state.pos_n2"] = state.pos_n2
        if state.mode_v is not None:
            arrays["state.mode_v"] = state.mode_v
        chord = None
        if state.chord_at is not None:
            pos, H, i_p, j_p, shift, pattern = state.chord_at
            chord = {"H": float(H), "shift": float(shift), "pos": "own", "pattern": None}
            if _same_array(pos, state.pos_n2):
                chord["pos"] = "state"
            else:
                arrays["chord.pos_n2"] = pos
            arrays.update({"chord.i_p": i_p, "chord.j_p": j_p})
            if pattern is not None:
                if _same_array(pattern[0], i_p) and _same_array(pattern[1], j_p):
                    chord["pattern"] = "pairs"
                else:
                    chord["pattern"] = "own"
                    arrays.update({"chord.pattern_i_p": pattern[0], "chord.pattern_j_p": pattern[1]})
        meta["state"] = {"step": int(state.step), "last_drop": _plain(state.last_drop),
                         "finished": bool(state.finished), "stop_reason": state.stop_reason,
                         "chord": chord}
    return meta, arrays


class _Malformed(ValueError):
    """A record whose content, checksum-verified, is not what a checkpoint of this scene holds."""


def _expect(ok, what):
    if not ok:
        raise _Malformed(what)


def _keys(d, names, what):
    _expect(isinstance(d, dict) and set(d) == set(names),
            f"{what} is not an object of {', '.join(sorted(names))}")


def _array(arrays, name, shape, dtypes=(_FLOAT64,), finite=False):
    a = arrays.get(name)
    _expect(a is not None, f"array {name} is missing")
    _expect(a.dtype.str in dtypes and a.shape == shape,
            f"array {name} is {a.dtype.str} of shape {a.shape}, not {'/'.join(dtypes)} of "
            f"shape {shape}")
    _expect(not finite or bool(np.all(np.isfinite(a))), f"array {name} is not finite")
    return a


def _pairs(arrays, prefix, n):
    i_p, j_p = arrays.get(f"{prefix}i_p"), arrays.get(f"{prefix}j_p")
    _expect(i_p is not None and j_p is not None, f"arrays {prefix}i_p/j_p are missing")
    for a, name in ((i_p, "i_p"), (j_p, "j_p")):
        _expect(a.dtype.str in _INDEX_DTYPES and a.ndim == 1 and a.shape == i_p.shape,
                f"array {prefix}{name} is {a.dtype.str} of shape {a.shape}, not one integer "
                f"index per pair")
    _expect(not i_p.size or bool(np.all((0 <= i_p) & (i_p < j_p) & (j_p < n))),
            f"pairs {prefix}i_p/j_p are not particle indices 0 <= i < j < {n}")
    return i_p, j_p


def decode_step(meta, arrays, n, last: bool):
    """``(Step, Frame or None, state part or None)`` of a step record's verified content, every
    member type- and shape-checked against a scene of ``n`` particles (the state only of the
    ``last`` record: the others are superseded); _Malformed naming the member otherwise."""
    _keys(meta, ("kind", "row", "frame", "state"), "the record")
    _expect(meta["kind"] == "step", f"a record of kind {meta['kind']!r}, not a step")
    row = meta["row"]
    _keys(row, STEP_NAMES, "the step row")
    try:
        step = Step(**row)
        check_types(step)
    except TypeError as exc:
        raise _Malformed(f"the step row: {exc}") from None
    have = meta["frame"]
    expected = set()
    frame = None
    if have is not None:
        _expect(isinstance(have, list) and have == [f for f in FRAME_ARRAYS if f in have],
                f"the frame lists {have!r}, not names of {FRAME_ARRAYS}")
        shapes = {"pos_n2": (n, 2), "e_n": (n,), "virial_n22": (n, 2, 2)}
        frame = Frame(step.step, **{f: _array(arrays, f"frame.{f}", shapes[f]) for f in have})
        expected |= {f"frame.{f}" for f in have}
    state = meta["state"]
    if state is not None and last:
        _keys(state, ("step", "last_drop", "finished", "stop_reason", "chord"), "the state")
        _expect(state["step"] == step.step and type(state["step"]) is int,
                f"the state of step {state['step']!r} in the record of step {step.step}")
        ld = state["last_drop"]
        _expect(ld is None or (type(ld) is int and 1 <= ld <= step.step),
                f"last_drop {ld!r} is not None or a step 1..{step.step}")
        _expect(type(state["finished"]) is bool and type(state["stop_reason"]) is str,
                "finished is not true/false or stop_reason not a string")
        pos = _array(arrays, "state.pos_n2", (n, 2), finite=True)
        expected.add("state.pos_n2")
        mode_v = None
        if "state.mode_v" in arrays:
            mode_v = _array(arrays, "state.mode_v", (2 * n,))
            expected.add("state.mode_v")
        chord, chord_at = state["chord"], None
        if chord is not None:
            _keys(chord, ("H", "shift", "pos", "pattern"), "the chord")
            _expect(type(chord["H"]) is float and math.isfinite(chord["H"]) and chord["H"] > 0
                    and type(chord["shift"]) is float and math.isfinite(chord["shift"]),
                    f"the chord's H {chord['H']!r} or shift {chord['shift']!r} is not a finite float")
            _expect(chord["pos"] in ("state", "own") and chord["pattern"] in (None, "pairs", "own"),
                    f"the chord's pos {chord['pos']!r} or pattern {chord['pattern']!r} is unknown")
            cpos = pos
            if chord["pos"] == "own":
                cpos = _array(arrays, "chord.pos_n2", (n, 2), finite=True)
                expected.add("chord.pos_n2")
            i_p, j_p = _pairs(arrays, "chord.", n)
            expected |= {"chord.i_p", "chord.j_p"}
            pattern = None
            if chord["pattern"] == "pairs":
                pattern = (i_p, j_p)
            elif chord["pattern"] == "own":
                pattern = _pairs(arrays, "chord.pattern_", n)
                expected |= {"chord.pattern_i_p", "chord.pattern_j_p"}
            chord_at = (cpos, chord["H"], i_p, j_p, chord["shift"], pattern)
        state = dict(pos_n2=pos, mode_v=mode_v, last_drop=ld, chord_at=chord_at,
                     finished=state["finished"], stop_reason=state["stop_reason"])
    elif state is not None:
        _expect(isinstance(state, dict), "the state is not an object")
        expected |= {k for k in arrays if k.startswith(("state.", "chord."))}
        state = None
    _expect(set(arrays) == expected, f"arrays {sorted(set(arrays) ^ expected)} do not belong "
                                     f"to the record")
    return step, frame, state


def check_state(scene, state: SweepState) -> str | None:
    """Why ``state`` cannot be a state of ``scene``'s sweep, or None: every step recorded once and
    in order at its strain and height, the positions finite and of the scene's particle count, and
    the stored positions with the energy the last step recorded, whatever that is (a NaN or an
    infinity recorded is refused too: finite positions have a finite energy). Catches positions or
    steps edited together with the checksum."""
    n = scene.n_particles
    if state.pos_n2.shape != (n, 2):
        return f"positions of shape {state.pos_n2.shape}, the scene has {n} particles"
    if not np.all(np.isfinite(state.pos_n2)):
        return "positions that are not finite"
    if [s.step for s in state.steps] != list(range(1, state.step + 1)):
        return f"step {state.step} but {len(state.steps)} recorded steps"
    for s in state.steps:
        if s.strain != s.step * scene.strain_step:
            return f"step {s.step} at strain {s.strain!r}, not {s.step} x {scene.strain_step!r}"
        if s.H != scene.height(s.strain):
            return f"step {s.step} at height {s.H!r}, not H0 (1 - {s.strain!r})"
    if state.steps:
        from .forcefield import energy_forces
        from .contact import Law
        from .neighbours import cell_list_pairs
        H = scene.height(state.step * scene.strain_step)
        i_p, j_p = cell_list_pairs(state.pos_n2, scene.W, H, 2 * scene.R + scene.skin_length)
        e = energy_forces(state.pos_n2, i_p, j_p, scene.W, H, *Law.from_scene(scene).args(),
                          np.empty_like(state.pos_n2))
        last = state.steps[-1].energy
        if not (math.isfinite(last) and abs(e - last) <= 1e-9 * abs(last)):
            return f"the stored positions have energy {e!r}, step {state.step} recorded {last!r}"
    return None


class Checkpoint:
    """The checkpoint of one sweep: ``folder/checkpoint.journal`` (see the module docstring) for
    the scene's key and the code version. ``save(state)`` after every step appends the records of
    the steps that are new (one, in a sweep) and is what a step costs, not the whole sweep: the
    journal is written whole only by the first save, by a save of a state that does not extend the
    saved one, and when superseded states outgrow the history (COMPACT_MIN_BYTES); those writes
    are atomic. Appends are fsync-ed at most SYNC_INTERVAL_S apart, and at the sweep's end.

    ``load`` returns the state, or None when there is none; a journal whose last record was cut
    short (a kill during a save) resumes from the record before (``torn`` says what was dropped;
    the next save cuts it off). A journal that is not a regular file, is over its cap
    (:func:`journal_cap`), is edited, damaged, of another scene or code version, or holds members
    of the wrong type or shape or a state the scene cannot have (:func:`check_state`) raises
    :class:`CheckpointError` ending with ``restart`` (how to start afresh), or with
    ``stale="restart"`` (a cache) is set aside (``discarded`` says why) and the sweep starts over."""

    def __init__(self, folder, scene, *, restart=None, stale="refuse"):
        if stale not in ("refuse", "restart"):
            raise ValueError(f"stale must be 'refuse' or 'restart', got {stale!r}")
        self.folder = Path(folder)
        self.path = self.folder / JOURNAL
        self.scene = scene
        self.key, self.version = scene.key(), code_version()
        self.restart = restart or f"delete {self.path}"
        self.stale = stale
        self.discarded = self.torn = None
        self._forget()

    def _forget(self):
        """No journal of this checkpoint's on disk yet: the next save writes it whole."""
        self._n_steps, self._last, self._n_frames = 0, None, 0  # steps saved, the last, frames
        self._end, self._digest = 0, None  # where the journal's last record ends; its digest
        self._history = self._superseded = self._state_bytes = 0  # bytes in the journal
        self._synced = time.monotonic()

    def _refuse(self, reason):
        self._forget()
        if self.stale == "restart":
            self.discarded = reason
            return None
        raise CheckpointError(f"cannot resume: {reason}; start afresh with: {self.restart}")

    def head(self) -> dict:
        return {"kind": "head", "format": JOURNAL_FORMAT, "key": self.key,
                "code_version": self.version, "n_particles": self.scene.n_particles}

    def load(self) -> SweepState | None:
        self._forget()
        self.discarded = self.torn = None
        try:
            raw = read_regular(self.path, journal_cap(self.scene), "checkpoint", missing_ok=True)
        except FileRefused as exc:
            return self._refuse(str(exc))
        if raw is None:
            legacy = [self.folder / n for n in LEGACY_CHECKPOINTS if (self.folder / n).exists()]
            if legacy and self.stale == "refuse":
                return self._refuse(f"{legacy[0]} is a checkpoint of an older version of vacfrac "
                                    f"(never read: a pickle or an .npz this version does not resume)")
            return None
        n = self.scene.n_particles
        try:
            records, torn = read_records(raw, self.path, record_cap(n))
            state = self._decode(records)
        except EntryError as exc:
            return self._refuse(str(exc))
        except _Malformed as exc:
            return self._refuse(f"{self.path}: malformed checkpoint: {exc}")
        why = check_state(self.scene, state)
        if why:
            return self._refuse(f"{self.path}: {why}")
        self.torn = torn
        self._saved(state)
        self._end, self._digest = records[-1].end, records[-1].digest
        return state

    def _saved(self, state) -> None:
        self._n_steps, self._last, self._n_frames = len(state.steps), state.steps[-1], len(state.frames)

    def _decode(self, records) -> SweepState:
        if not records:
            raise _Malformed("no head record")
        head = records[0].meta
        want = self.head()
        if not (isinstance(head, dict) and head.get("kind") == "head"
                and head.get("format") == JOURNAL_FORMAT and set(head) == set(want)):
            raise EntryError(self.path, "unreadable", f"not a {JOURNAL_FORMAT} journal")
        if head["key"] != self.key:
            raise EntryError(self.path, "key", f"written for key {head['key']}, not {self.key}")
        if head["code_version"] != self.version:
            raise EntryError(self.path, "version", f"written by code version "
                                                   f"{head['code_version']}, this is {self.version}")
        n = self.scene.n_particles
        if head["n_particles"] != n or records[0].arrays:
            raise _Malformed(f"a head of {head['n_particles']!r} particles, the scene has {n}")
        if len(records) < 2:
            raise _Malformed("no step recorded")
        steps, frames, last = [], [], None
        self._history = records[0].end
        for i, rec in enumerate(records[1:], 1):
            try:
                step, frame, part = decode_step(rec.meta, rec.arrays, n, i == len(records) - 1)
                _expect(step.step == i, f"the step {step.step!r} in the place of step {i}")
            except _Malformed as exc:
                raise _Malformed(f"record {i}: {exc}") from None
            steps.append(step)
            if frame is not None:
                frames.append(frame)
            size = rec.end - records[i - 1].end
            state_bytes = sum(a.nbytes for k, a in rec.arrays.items() if not k.startswith("frame."))
            self._history += size - state_bytes
            self._superseded += self._state_bytes
            self._state_bytes, last = state_bytes, part
        if last is None:
            raise _Malformed(f"record {len(records) - 1}: the last record holds no state")
        return SweepState(step=steps[-1].step, steps=steps, frames=frames, **last)

    def _extends(self, state) -> bool:
        """Whether ``state`` continues what the journal holds: the saved steps are its first ones
        (a sweep only appends frozen records: its last saved step at its place says so), its
        frames after the saved ones are of new steps, and there is a new step."""
        n = self._n_steps
        if not self._end or len(state.steps) <= n or len(state.frames) < self._n_frames:
            return False
        if not (state.steps[n - 1] is self._last or state.steps[n - 1] == self._last):
            return False
        return all(f.step > n for f in state.frames[self._n_frames:])

    @staticmethod
    def _records(state, first: int, first_frame: int, prev: bytes):
        """The records of ``state.steps[first:]`` (their frames among ``state.frames[first_frame:]``,
        the state in the last), chained after ``prev``: (bytes, digest, bytes of history, bytes of
        the state)."""
        frames = {f.step: f for f in state.frames[first_frame:]}
        out, history, state_bytes = [], 0, 0
        todo = state.steps[first:]
        for k, s in enumerate(todo):
            last = k == len(todo) - 1
            meta, arrays = encode_step(s, frames.get(s.step), state if last else None)
            rec, prev = encode_record(prev, meta, arrays)
            out.append(rec)
            if last:
                state_bytes = sum(np.asarray(a).nbytes for name, a in arrays.items()
                                  if not name.startswith("frame."))
            history += len(rec) - state_bytes
        return b"".join(out), prev, history, state_bytes

    def save(self, state: SweepState) -> None:
        if not state.steps:
            raise ValueError("a checkpoint saves a sweep after its first step")
        now = time.monotonic()
        if not self._extends(state) or self._superseded + self._state_bytes > max(
                COMPACT_MIN_BYTES, self._history):
            head, prev = encode_record(bytes(32), self.head(), {})
            data, digest, history, state_bytes = self._records(state, 0, 0, prev)
            atomic_write_bytes(self.path, head + data)
            self._end, self._history, self._superseded = len(head) + len(data), len(head) + history, 0
            self._synced = now
        else:
            data, digest, history, state_bytes = self._records(state, self._n_steps, self._n_frames,
                                                               self._digest)
            sync = state.finished or now - self._synced >= SYNC_INTERVAL_S
            write_at(self.path, data, self._end, sync=sync)
            if sync:
                self._synced = now
            self._end += len(data)
            self._history += history
            self._superseded += self._state_bytes
        self._digest, self._state_bytes = digest, state_bytes
        self._saved(state)


# -- the run folder --------------------------------------------------------------------------------
class RunFolderError(ValueError):
    """An output folder that cannot take this run (one line)."""


RUN_FILES = (JOURNAL,) + LEGACY_CHECKPOINTS + OUTPUTS
#: the temporary files of older versions' writes of a run file (``.NAME.<8 random>.tmp``)
_LEGACY_TEMP = re.compile(r"\.(checkpoint\.npz|steps\.csv|trajectory\.xyz|summary\.json)"
                          r"\.[a-z0-9_]{8}\.tmp")


def _own_temp(name: str) -> bool:
    """A temporary file of a write of the suite's cut short (this version's or an older one's)."""
    return is_temp_file(name) or bool(_LEGACY_TEMP.fullmatch(name))


def journal_key(path) -> str | None:
    """The scene key of the journal at ``path`` (its checksum-verified head, any code version), or
    None when there is no readable journal there."""
    try:
        raw = read_regular(path, 2 ** 62, "checkpoint", missing_ok=True, limit=2 ** 16)
        records, _ = read_records(raw or b"", path, 2 ** 16, max_records=1)
    except (FileRefused, EntryError):
        return None
    head = records[0].meta if records else None
    if isinstance(head, dict) and head.get("format") == JOURNAL_FORMAT and isinstance(
            head.get("key"), str):
        return head["key"]
    return None


def _folder_key(folder: Path):
    """The scene key of the run stored in ``folder`` (from its checkpoint, else its summary.json),
    "unreadable" when run files are there but neither says, or None when there are no run files."""
    if not any((folder / n).exists() or (folder / n).is_symlink() for n in RUN_FILES):
        return None
    key = journal_key(folder / JOURNAL)
    if key is None:
        try:
            raw = read_regular(folder / "summary.json", SUMMARY_MAX_BYTES, "run summary")
            key = json.loads(raw)["scene_key"]
        except Exception:  # missing, unreadable, not JSON, not a summary: nothing to trust
            key = None
    return key if isinstance(key, str) else "unreadable"


def check_out_folder(folder) -> None:
    """Refuse an output folder that is a file, lies under a file or cannot be created or written
    (RunFolderError), before any work."""
    folder = Path(folder)
    if "\x00" in str(folder):
        raise RunFolderError(f"output folder {str(folder)!r}: a path cannot hold a NUL byte")
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"output folder {folder} is an existing file; give a folder")
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise RunFolderError(f"output folder {folder}: {probe} is a file, not a folder")
    try:  # a real write, not os.access: that says yes to root on a read-only mount
        with tempfile.TemporaryFile(dir=probe, prefix=f".probe{TEMP_MARK}{os.getpid()}-"):
            pass
    except OSError as exc:
        raise RunFolderError(f"output folder {folder}: {probe} is not writable "
                             f"({exc.strerror or exc})") from None


class FolderLock:
    """The exclusive lock of an output folder (``LOCK`` in it, the folder made if need be), held
    while one vacfrac command writes there: a run (:class:`RunFolder`) or a scan's table (``vacfrac
    sweep --out``). Entering it refuses (RunFolderError) a folder another command holds."""

    def __init__(self, folder):
        self.folder, self._fh = Path(folder), None

    def __enter__(self) -> "FolderLock":
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._fh = open(self.folder / LOCK, "a")
        except OSError as exc:
            raise RunFolderError(f"output folder {self.folder}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(self._fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._fh.close()
            raise RunFolderError(f"output folder {self.folder} is in use by another vacfrac run") from None
        return self

    def __exit__(self, *exc):
        if self._fh is not None:
            fcntl.flock(self._fh, fcntl.LOCK_UN)
            self._fh.close()
            self._fh = None
        return False


class RunFolder:
    """The output folder of one scene's run, held (an exclusive lock) while the run writes there.

    Entering it refuses (RunFolderError, before any work) a folder that is a file, lies under a
    file, is not writable, is in use by another run, holds another scene's run or files that are
    not a run; with ``force`` the old run's files are removed instead (the run starts afresh) and
    foreign files are left alone. A folder holding this scene's run is resumed from its checkpoint.
    """

    def __init__(self, folder, scene, *, force=False, restart=None):
        self.folder, self.scene, self.force, self.restart = Path(folder), scene, force, restart
        self._lock = None

    def __enter__(self) -> "RunFolder":
        check_out_folder(self.folder)
        if self.folder.is_dir():  # refuse before writing anything there (checked again, locked)
            self._claim(dry=True)
        self._lock = FolderLock(self.folder).__enter__()
        try:
            self._claim()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _claim(self, dry=False):
        """Refuse a folder this run cannot take (see the class); when ``dry`` is False (the lock
        is held: no other vacfrac run writes here) remove the suite's temporary files left by a
        write cut short, and with ``force`` the old run's files."""
        if not dry:
            remove_temp_files(self.folder, _own_temp)
        key = _folder_key(self.folder)
        hint = "give another output folder or add --force to replace it"
        frames = self.folder / FRAMES  # an older version's frames: its first save cut short
        old_frames = frames.is_dir() and not frames.is_symlink()
        if key is None:
            foreign = [p.name for p in self.folder.iterdir()
                       if p.name != LOCK and not _own_temp(p.name) and not (
                           p.name == FRAMES and old_frames)]
            if foreign and not self.force:
                raise RunFolderError(f"output folder {self.folder} is not empty and holds no vacfrac "
                                     f"run ({len(foreign)} entries); {hint}")
            if old_frames and not dry:
                shutil.rmtree(frames)
            return
        if self.force and not dry:
            for n in RUN_FILES:
                (self.folder / n).unlink(missing_ok=True)
            if old_frames:
                shutil.rmtree(frames)
        elif key != self.scene.key() and not self.force:
            what = ("an unreadable run (or one of an older version)" if key == "unreadable"
                    else f"the run of another scene (key {key})")
            raise RunFolderError(f"output folder {self.folder} holds {what}; {hint}")

    def checkpoint(self) -> Checkpoint:
        return Checkpoint(self.folder, self.scene, restart=self.restart)

    def __exit__(self, *exc):
        if self._lock is not None:
            self._lock.__exit__()
            self._lock = None
        return False


# -- outputs ---------------------------------------------------------------------------------------
def steps_table(state: SweepState) -> list[dict]:
    return [json_safe(asdict(s)) for s in state.steps]


def summary(scene, state: SweepState) -> dict:
    """The run's summary (what summary.json holds, without the files' checksums)."""
    return {
        "scene": scene.to_dict(),
        "scene_key": scene.key(),
        "code_version": code_version(),
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "processor": platform.machine()},
        "finished": state.finished,
        "stop_reason": state.stop_reason,
        "n_steps": len(state.steps),
        "wall_s_total": float(sum(s.wall_s for s in state.steps)),
        "steps": steps_table(state),
    }


def steps_csv(state: SweepState) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(STEP_FIELDS), lineterminator="\n")
    w.writeheader()
    for row in steps_table(state):
        w.writerow({k: ("" if row[k] is None else row[k]) for k in STEP_FIELDS})
    return buf.getvalue()


def write_steps_csv(path, state: SweepState) -> None:
    atomic_write_text(path, steps_csv(state))


def xyz_frames(scene, state: SweepState) -> str:
    """Extended XYZ (ASE/OVITO) of the recorded frames, or of the final state if none.

    Per particle: species X, pos (x, y, 0), ``energies`` (e_n: ASE's per-atom name, so
    ``atoms.get_potential_energies()`` returns it) and ``particle_stress`` (xx, yy, xy: the virial
    divided by the area per particle of the stress-free lattice, 2 sqrt(3) R^2; a name neither ASE
    nor OVITO reserves, so both keep it as a per-atom (N, 3) array). The frame's total energy is the
    ``energy`` key of the comment line. ASE reserves ``energy`` and ``stress`` for the frame's total
    and the cell's stress: per-particle columns under those names would be lost or reshaped.
    """
    from .forcefield import evaluate
    from .contact import Law
    from .neighbours import cell_list_pairs
    law = Law.from_scene(scene)
    frames = [f for f in state.frames if f.pos_n2 is not None] or []
    out = io.StringIO()
    cell_area = 2.0 * math.sqrt(3.0) * scene.R ** 2
    todo = [(f.step, f.pos_n2) for f in frames] or [(state.step, state.pos_n2)]
    by_step = {s.step: s for s in state.steps}
    for step, pos in todo:
        H = scene.height(step * scene.strain_step)
        i_p, j_p = cell_list_pairs(pos, scene.W, H, 2 * scene.R + scene.skin_length)
        ev = evaluate(pos, i_p, j_p, scene.W, H, *law.args(), per_particle=True, virial=True)
        strain = by_step[step].strain if step in by_step else 0.0
        out.write(f"{len(pos)}\n")
        out.write(f'Lattice="{scene.W:.12g} 0 0 0 {H:.12g} 0 0 0 1" '
                  f'Properties=species:S:1:pos:R:3:energies:R:1:particle_stress:R:3 '
                  f'step={step} strain={strain:.10g} energy={ev.energy:.15g} pbc="F F F"\n')
        sig = np.asarray(ev.virial_n22) / cell_area
        for a in range(len(pos)):
            out.write(f"X {pos[a, 0]:.12f} {pos[a, 1]:.12f} 0.0 {ev.e_n[a]:.10e} "
                      f"{sig[a, 0, 0]:.10e} {sig[a, 1, 1]:.10e} {sig[a, 0, 1]:.10e}\n")
    return out.getvalue()


def write_outputs(folder, scene, state: SweepState) -> dict:
    """Write steps.csv, trajectory.xyz and then summary.json into ``folder``; summary.json lists
    the sha256 of the other two (``files``), so a reader can tell a complete, consistent set of
    outputs from a mixed or damaged one. Returns the summary."""
    folder = Path(folder)
    texts = {"steps.csv": steps_csv(state), "trajectory.xyz": xyz_frames(scene, state)}
    for name, text in texts.items():
        atomic_write_text(folder / name, text)
    summ = summary(scene, state)
    summ["files"] = {n: {"sha256": hashlib.sha256(t.encode()).hexdigest()} for n, t in texts.items()}
    atomic_write_text(folder / "summary.json", json.dumps(json_safe(summ), indent=1, sort_keys=True,
                                                         allow_nan=False))
    return summ
