"""The checkpoint of a sweep: a journal (``checkpoint.journal``, :class:`Checkpoint`) of a head
record (the scene key, the code version, the particle count), then one record per step, appended
when the step is done (:mod:`sim.store.step_records`), so a save costs the step's data, not the
whole sweep's. Each record carries the sha256 of itself chained over the records before it: a
record cut short by a kill is dropped on resume and everything before it kept; a record edited,
moved or damaged anywhere else is refused. No pickle.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..evaluation import state_energy
from ..sweep_state import SweepState
from ..version import code_version
from .files import EntryError, FileRefused, atomic_write_bytes, read_regular, write_at
from .journal import encode_record, read_records
from .step_records import (COMPACT_MIN_BYTES, _expect, _Malformed, decode_step, encode_step,
                           journal_cap, record_cap)


JOURNAL = "checkpoint.journal"
JOURNAL_FORMAT = "vacfrac-checkpoint-2"
#: files of older versions' checkpoints, never read (a pickle; an .npz with its frames folder)
LEGACY_CHECKPOINTS = ("checkpoint.pkl", "checkpoint.npz")
FRAMES = "frames"
#: the longest time between two fsyncs of the journal: a killed process loses nothing of what it
#: wrote (the kernel has it); a machine that loses power loses at most the pushes of the last
#: SYNC_INTERVAL_S seconds, which the resumed run recomputes (an fsync costs ~3 ms here, ten
#: pushes at m = 4)
SYNC_INTERVAL_S = 1.0


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed from; one line, ending with how to start afresh."""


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
        e = state_energy(scene, state.pos_n2, scene.height(state.step * scene.strain_step))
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
