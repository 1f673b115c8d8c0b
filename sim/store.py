"""Files of a run: the checkpoint, summary.json, steps.csv and the extended-XYZ trajectory, and
the run folder that holds them.

The only file I/O of ``sim`` (with :mod:`sim.entry`, the checksummed entries and atomic writes
used here and by the result caches). Every write is atomic, so an interrupted run leaves either
the old or the new file, never half of one. The checkpoint is an .npz entry (never a pickle) with
the scene key, the code version and a sha256 of its content, all verified on resume; each
recorded frame is an entry of its own under ``frames/``, written once and pinned by the
checkpoint through its sha256.
"""
from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import json
import math
import platform
import re
import shutil
import tempfile
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from .entry import (EntryError, atomic_write_bytes, atomic_write_text, entry_key,  # noqa: F401
                    read_json_entry, read_npz_entry, read_npz_entry_sha256, write_json_entry,
                    write_npz_entry)
from .protocol import STEP_FIELDS, Frame, Step, SweepState
from .version import code_version

CHECKPOINT = "checkpoint.npz"
FRAMES = "frames"  # the folder of the checkpoint's frames, one entry per recorded step
LEGACY_CHECKPOINT = "checkpoint.pkl"  # older versions pickled; never read
OUTPUTS = ("steps.csv", "trajectory.xyz", "summary.json")  # summary.json last: it lists the others
LOCK = ".vacfrac.lock"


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


def encode_step(s: Step) -> bytes:
    """One Step row as a JSON object, every number exactly (floats by repr, NaN included)."""
    return json.dumps({k: _plain(getattr(s, k)) for k in STEP_NAMES}, sort_keys=True,
                      separators=(",", ":")).encode()


def encode_frame(frame: Frame):
    """``(data, arrays)`` of one Frame: its step and which arrays it has, the arrays as they are."""
    have = [n for n in FRAME_ARRAYS if getattr(frame, n) is not None]
    return {"step": int(frame.step), "has": have}, {n: getattr(frame, n) for n in have}


def decode_frame(data, arrays) -> Frame:
    """The inverse of :func:`encode_frame` (KeyError/TypeError/ValueError on a malformed one)."""
    return Frame(int(data["step"]), **{n: arrays[n] for n in data["has"]})


def encode_state(state: SweepState, rows=None, frames=None):
    """``(data, arrays)`` of a sweep state without the frames' arrays (each frame is an entry of its
    own, :func:`encode_frame`; ``data["frames"]`` lists them): every number exactly, arrays as they
    are, the Step rows a JSON list held as bytes (``steps_json``: joined from rows encoded once, not
    re-serialized by every save). ``rows`` (:func:`encode_step` of each step) and ``frames`` (the
    listing) may be given already encoded."""
    arrays = {"pos_n2": state.pos_n2}
    if state.mode_v is not None:
        arrays["mode_v"] = state.mode_v
    chord = None
    if state.chord_at is not None:
        pos, H, i_p, j_p, shift, pattern_pairs = state.chord_at
        arrays.update(chord_pos_n2=pos, chord_i_p=i_p, chord_j_p=j_p)
        if pattern_pairs is not None:
            arrays.update(chord_pattern_i_p=pattern_pairs[0], chord_pattern_j_p=pattern_pairs[1])
        chord = {"H": float(H), "shift": float(shift)}
    if frames is None:
        frames = [encode_frame(f)[0] for f in state.frames]
    if rows is None:
        rows = [encode_step(s) for s in state.steps]
    arrays["steps_json"] = np.frombuffer(b"[" + b",".join(rows) + b"]", dtype=np.uint8)
    data = {"step": int(state.step), "last_drop": _plain(state.last_drop),
            "finished": bool(state.finished), "stop_reason": state.stop_reason, "chord": chord,
            "frames": frames}
    return data, arrays


def decode_state(data, arrays, frames) -> SweepState:
    """The inverse of :func:`encode_state`, ``frames`` the decoded Frames that ``data["frames"]``
    lists (KeyError/TypeError/ValueError on a malformed one)."""
    rows = json.loads(arrays["steps_json"].tobytes().decode("utf-8"))
    steps = [Step(**{k: d[k] for k in STEP_NAMES}) for d in rows]
    if [int(fd["step"]) for fd in data["frames"]] != [f.step for f in frames]:
        raise ValueError("the frames are not those the state lists")
    chord = data["chord"]
    pattern_pairs = None  # a checkpoint of a banded-path sweep (or of an older version) has none
    if "chord_pattern_i_p" in arrays:
        pattern_pairs = (arrays["chord_pattern_i_p"], arrays["chord_pattern_j_p"])
    chord_at = None if chord is None else (arrays["chord_pos_n2"], chord["H"], arrays["chord_i_p"],
                                           arrays["chord_j_p"], chord["shift"], pattern_pairs)
    return SweepState(step=int(data["step"]), pos_n2=arrays["pos_n2"], steps=steps,
                      frames=list(frames), mode_v=arrays.get("mode_v"), last_drop=data["last_drop"],
                      chord_at=chord_at, finished=bool(data["finished"]),
                      stop_reason=str(data["stop_reason"]))


def _extend(memo: list, items: list, encode) -> list:
    """``memo`` (pairs (item, its code)) brought up to ``items``, encoding only the new ones: a
    sweep only appends frozen records, so when the item the memo ends with is still at its place
    the memo is a prefix of ``items``; otherwise (not an extension) every item is taken again, the
    codes of items the memo holds (the very same objects) reused."""
    n = len(memo)
    keep = {}
    if len(items) < n or (n and items[n - 1] is not memo[-1][0]):
        keep = {id(it): code for it, code in memo}  # the memo holds them: the ids are theirs
        memo = []
    for it in items[len(memo):]:
        memo.append((it, keep[id(it)] if id(it) in keep else encode(it)))
    return memo


def check_state(scene, state: SweepState) -> str | None:
    """Why ``state`` cannot be a state of ``scene``'s sweep, or None: every step recorded once and
    in order at its strain, the positions finite and of the scene's particle count, and the last
    step's energy that of the stored positions (catches positions or steps edited together with
    the checksum)."""
    n = scene.n_particles
    if state.pos_n2.shape != (n, 2) or not np.all(np.isfinite(state.pos_n2)):
        return f"positions of shape {state.pos_n2.shape}, the scene has {n} particles"
    if [s.step for s in state.steps] != list(range(1, state.step + 1)):
        return f"step {state.step} but {len(state.steps)} recorded steps"
    for s in state.steps:
        if s.strain != s.step * scene.strain_step:
            return f"step {s.step} at strain {s.strain!r}, not {s.step} x {scene.strain_step!r}"
    if state.steps:
        from .forcefield import energy_forces
        from .contact import Law
        from .neighbours import cell_list_pairs
        H = scene.height(state.step * scene.strain_step)
        i_p, j_p = cell_list_pairs(state.pos_n2, scene.W, H, 2 * scene.R + scene.skin_length)
        e = energy_forces(state.pos_n2, i_p, j_p, scene.W, H, *Law.from_scene(scene).args(),
                          np.empty_like(state.pos_n2))
        last = state.steps[-1].energy  # a non-finite one (allow_unconverged) cannot be compared
        if math.isfinite(last) and not abs(e - last) <= 1e-9 * abs(last):
            return f"the stored positions have energy {e!r}, step {state.step} recorded {last!r}"
    return None


class Checkpoint:
    """Saves the complete sweep state after every step in ``folder/checkpoint.npz`` (a checksummed
    entry for the scene key and code version), each recorded Frame once, when it first appears, as
    an entry of its own in ``folder/frames/<step>.npz`` that the checkpoint pins by its sha256, so
    a save costs the new step's data, not the whole sweep's. ``load`` returns the state, or None
    when there is none; a checkpoint or frame that is missing, unreadable, edited, of another scene
    or of another code version raises :class:`CheckpointError` ending with ``restart`` (how to start
    afresh), or with ``stale="restart"`` (a cache) is set aside (``discarded`` says why) and the
    sweep starts over. A frame file of a step beyond the checkpoint (an interrupted save) is
    overwritten when the sweep gets there again."""

    def __init__(self, folder, scene, *, restart=None, stale="refuse"):
        if stale not in ("refuse", "restart"):
            raise ValueError(f"stale must be 'refuse' or 'restart', got {stale!r}")
        self.folder = Path(folder)
        self.path = self.folder / CHECKPOINT
        self.scene = scene
        self.key, self.version = scene.key(), code_version()
        self.restart = restart or f"delete {self.path}"
        self.stale = stale
        self.discarded = None
        self._rows, self._frames = [], []  # (Step, its row), (Frame, its listing) saved so far

    def frame_path(self, step: int) -> Path:
        return self.folder / FRAMES / f"{int(step):06d}.npz"

    def _refuse(self, reason):
        if self.stale == "restart":
            self.discarded = reason
            return None
        raise CheckpointError(f"cannot resume: {reason}; start afresh with: {self.restart}")

    def _load_frame(self, fd):
        """The Frame that listing ``fd`` of the checkpoint pins, or the reason it cannot be had."""
        path = self.frame_path(fd["step"])
        try:
            got = read_npz_entry_sha256(path, key=self.key, version=self.version)
        except EntryError as exc:
            return str(exc)
        if got is None:
            return f"{path}: the frame of step {fd['step']} is missing"
        data, arrays, sha = got
        if sha != fd["sha256"] or data != {"step": fd["step"], "has": fd["has"]}:
            return f"{path}: not the frame of step {fd['step']} the checkpoint lists (sha256 differs)"
        return decode_frame(data, arrays)

    def load(self) -> SweepState | None:
        self._rows, self._frames = [], []
        try:
            got = read_npz_entry(self.path, key=self.key, version=self.version)
        except EntryError as exc:
            return self._refuse(str(exc))
        if got is None:
            legacy = self.folder / LEGACY_CHECKPOINT
            if legacy.exists() and self.stale == "refuse":
                return self._refuse(f"{legacy} is a pickle from an older version, never read")
            return None
        data, arrays = got
        try:
            frames = [self._load_frame(fd) for fd in data["frames"]]
            why = next((f for f in frames if isinstance(f, str)), None)
            state = None if why else decode_state(data, arrays, frames)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            return self._refuse(f"{self.path}: malformed sweep state ({type(exc).__name__})")
        if why:
            return self._refuse(why)
        why = check_state(self.scene, state)
        if why:
            return self._refuse(f"{self.path}: {why}")
        self._rows = [(s, encode_step(s)) for s in state.steps]
        self._frames = list(zip(state.frames, data["frames"]))
        return state

    def _write_frame(self, frame: Frame) -> dict:
        data, arrays = encode_frame(frame)
        sha = write_npz_entry(self.frame_path(frame.step), data, arrays, key=self.key,
                              version=self.version)
        return dict(data, sha256=sha)

    def save(self, state: SweepState) -> None:
        self._rows = _extend(self._rows, state.steps, encode_step)
        self._frames = _extend(self._frames, state.frames, self._write_frame)  # before the listing
        data, arrays = encode_state(state, [r for _, r in self._rows], [f for _, f in self._frames])
        write_npz_entry(self.path, data, arrays, key=self.key, version=self.version)


# -- the run folder --------------------------------------------------------------------------------
class RunFolderError(ValueError):
    """An output folder that cannot take this run (one line)."""


def _folder_key(folder: Path):
    """The scene key of the run stored in ``folder`` (from its checkpoint, else its summary.json),
    "unreadable" when run files are there but neither says, or None when there are no run files."""
    if not any((folder / n).exists() for n in (CHECKPOINT, LEGACY_CHECKPOINT) + OUTPUTS):
        return None
    key = entry_key(folder / CHECKPOINT)
    if key is None:
        try:
            key = json.loads((folder / "summary.json").read_text())["scene_key"]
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
        with tempfile.TemporaryFile(dir=probe, prefix=".vacfrac-probe-"):
            pass
    except OSError as exc:
        raise RunFolderError(f"output folder {folder}: {probe} is not writable "
                             f"({exc.strerror or exc})") from None


class RunFolder:
    """The output folder of one scene's run, held (an exclusive lock) while the run writes there.

    Entering it refuses (RunFolderError, before any work) a folder that is a file, lies under a
    file, is not writable, is in use by another run, holds another scene's run or files that are
    not a run; with ``force`` the old run's files are removed instead (the run starts afresh) and
    foreign files are left alone. A folder holding this scene's run is resumed from its checkpoint.
    """

    def __init__(self, folder, scene, *, force=False, restart=None):
        self.folder, self.scene, self.force, self.restart = Path(folder), scene, force, restart
        self._fh = None

    def __enter__(self) -> "RunFolder":
        check_out_folder(self.folder)
        if self.folder.is_dir():  # refuse before writing anything there (checked again, locked)
            self._claim(dry=True)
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
        try:
            self._claim()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _claim(self, dry=False):
        key = _folder_key(self.folder)
        hint = "give another output folder or add --force to replace it"
        if key is None:
            foreign = [p.name for p in self.folder.iterdir()  # frames: of a first save cut short
                       if p.name != LOCK and not (p.name == FRAMES and p.is_dir())]
            if foreign and not self.force:
                raise RunFolderError(f"output folder {self.folder} is not empty and holds no vacfrac "
                                     f"run ({len(foreign)} entries); {hint}")
            return
        if self.force and not dry:
            for n in (CHECKPOINT, LEGACY_CHECKPOINT) + OUTPUTS:
                (self.folder / n).unlink(missing_ok=True)
            frames = self.folder / FRAMES
            if frames.is_dir() and not frames.is_symlink():
                shutil.rmtree(frames)
        elif key != self.scene.key() and not self.force:
            what = "an unreadable run" if key == "unreadable" else f"the run of another scene (key {key})"
            raise RunFolderError(f"output folder {self.folder} holds {what}; {hint}")

    def checkpoint(self) -> Checkpoint:
        return Checkpoint(self.folder, self.scene, restart=self.restart)

    def __exit__(self, *exc):
        if self._fh is not None:
            fcntl.flock(self._fh, fcntl.LOCK_UN)
            self._fh.close()
            self._fh = None
        return False


# -- outputs ---------------------------------------------------------------------------------------
def json_safe(obj):
    """``obj`` made JSON-ready, recursively: numpy scalars to Python numbers, non-finite floats
    (JSON has no NaN or inf) to None, tuples to lists."""
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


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
    atomic_write_text(folder / "summary.json", json.dumps(summ, indent=1, sort_keys=True))
    return summ
