"""A sweep's step as a journal record and back: its Step row (every number exactly, NaN
included), its Frame (when the scene records one) and the state a sweep resumes from (positions,
the last minimum's lowest mode and the chord operator's positions and pair lists), with the size
caps of a record and of a journal, checked before anything is read.
"""
from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from ..sweep_state import Frame, Step, SweepState
from .entry import check_types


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
