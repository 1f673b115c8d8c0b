"""Files of a run: the checkpoint, summary.json, steps.csv and the extended-XYZ trajectory.

The only file I/O of ``sim``. Every write is atomic (a temporary file in the same folder, then
``os.replace``), so an interrupted run leaves either the old or the new file, never half of one.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import pickle
import platform
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .protocol import STEP_FIELDS, SweepState
from .version import code_version

CHECKPOINT = "checkpoint.pkl"


def atomic_write_bytes(path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


class Checkpoint:
    """Saves the complete sweep state after every step in ``folder/checkpoint.pkl``; ``load``
    returns it only if it was written for the same scene key and code version."""

    def __init__(self, folder, scene):
        self.path = Path(folder) / CHECKPOINT
        self.tag = (scene.key(), code_version())

    def load(self) -> SweepState | None:
        if not self.path.exists():
            return None
        with open(self.path, "rb") as fh:
            tag, state = pickle.load(fh)
        return state if tag == self.tag else None

    def save(self, state: SweepState) -> None:
        atomic_write_bytes(self.path, pickle.dumps((self.tag, state), protocol=5))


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
    """The run's summary (what summary.json holds)."""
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


def write_steps_csv(path, state: SweepState) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(STEP_FIELDS), lineterminator="\n")
    w.writeheader()
    for row in steps_table(state):
        w.writerow({k: ("" if row[k] is None else row[k]) for k in STEP_FIELDS})
    atomic_write_text(path, buf.getvalue())


def xyz_frames(scene, state: SweepState) -> str:
    """Extended XYZ (ASE/OVITO) of the recorded frames, or of the final state if none.

    Per particle: species X, pos (x, y, 0), energy (e_n) and stress (xx, yy, xy: the virial
    divided by the area per particle of the stress-free lattice, 2 sqrt(3) R^2) where recorded.
    """
    from .forcefield import evaluate
    from .minimize import Law
    from .neighbours import cell_list_pairs
    law = Law.from_scene(scene)
    frames = [f for f in state.frames if f.pos_n2 is not None] or []
    out = io.StringIO()
    cell_area = 2.0 * math.sqrt(3.0) * scene.R ** 2
    todo = [(f.step, f.pos_n2) for f in frames] or [(state.step, state.pos_n2)]
    by_step = {s.step: s for s in state.steps}
    for step, pos in todo:
        H = scene.height(step * scene.strain_step)
        i_p, j_p = cell_list_pairs(pos, scene.W, H, 2 * scene.R + scene.skin)
        ev = evaluate(pos, i_p, j_p, scene.W, H, *law.args(), per_particle=True, virial=True)
        strain = by_step[step].strain if step in by_step else 0.0
        out.write(f"{len(pos)}\n")
        out.write(f'Lattice="{scene.W:.12g} 0 0 0 {H:.12g} 0 0 0 1" '
                  f'Properties=species:S:1:pos:R:3:energy:R:1:stress:R:3 '
                  f'step={step} strain={strain:.10g} energy={ev.energy:.15g} pbc="F F F"\n')
        sig = np.asarray(ev.virial_n22) / cell_area
        for a in range(len(pos)):
            out.write(f"X {pos[a, 0]:.12f} {pos[a, 1]:.12f} 0.0 {ev.e_n[a]:.10e} "
                      f"{sig[a, 0, 0]:.10e} {sig[a, 1, 1]:.10e} {sig[a, 0, 1]:.10e}\n")
    return out.getvalue()


def write_outputs(folder, scene, state: SweepState) -> dict:
    """Write summary.json, steps.csv and trajectory.xyz into ``folder``; returns the summary."""
    folder = Path(folder)
    summ = summary(scene, state)
    atomic_write_text(folder / "summary.json", json.dumps(summ, indent=1, sort_keys=True))
    write_steps_csv(folder / "steps.csv", state)
    atomic_write_text(folder / "trajectory.xyz", xyz_frames(scene, state))
    return summ
