"""The outputs of a run: ``steps.csv``, the extended-XYZ ``trajectory.xyz`` (ASE, OVITO) and
``summary.json`` (written last: it lists the sha256 of the other two). Every file is written
atomically, so an interrupted run leaves either the old or the new file, never half of one.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import platform
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..evaluation import energy_drops, particle_fields
from ..lattice import sites_summary
from ..sweep_state import STEP_FIELDS, SweepState
from ..version import code_version
from .files import atomic_write_text, json_safe


def steps_table(state: SweepState) -> list[dict]:
    return [json_safe(asdict(s)) for s in state.steps]


def summary(scene, state: SweepState) -> dict:
    """The run's summary (what summary.json holds, without the files' checksums): the scene and
    its key (``Scene.key()`` of the scene as given, the key ``vacfrac validate`` prints as
    ``scene_key`` too), its ``sites`` (lattice.sites_summary: the centre site and the vacancies
    with their positions), the ``energy_drops`` of the recorded steps (strain before and after,
    drop), the stop reason and every step."""
    strain = [s.strain for s in state.steps]
    energy = [s.energy for s in state.steps]
    return {
        "scene": scene.to_dict(),
        "scene_key": scene.key(),
        "sites": sites_summary(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long),
        "energy_drops": [d._asdict() for d in energy_drops(strain, energy)],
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


#: the per-particle columns of trajectory.xyz, as its Properties line declares them
XYZ_PROPERTIES = ("type:S:1:Z:I:1:pos:R:3:id:I:1:Radius:R:1:energies:R:1:local_energy:R:1:"
                  "Stress:R:6")


def xyz_frames(scene, state: SweepState) -> str:
    """Extended XYZ (ASE/OVITO) of the recorded frames, or of the final state if none.

    Per particle (the names are those OVITO's XYZ reader maps to its standard properties, compared
    lower-cased, and that ASE's reader keeps as per-atom arrays):

    - ``type`` "disk" (OVITO: Particle Type) and ``Z`` 0 (ASE's dummy element X: ASE needs an
      element, and a disk is none);
    - ``pos`` (x, y, 0) in units of R;
    - ``id``: the particle's row in ``pos_n2`` (0-based; OVITO: Particle Identifier);
    - ``Radius`` R (OVITO draws the disks at their size, not at its default 0.5);
    - ``energies`` and ``local_energy``: the per-particle energy e_n (E R^(alpha + 1/2)), the first
      for ASE (``atoms.get_potential_energies()``), the second for OVITO (Potential Energy);
    - ``Stress``: the per-particle stress, the virial divided by the area per particle of the
      stress-free lattice, 2 sqrt(3) R^2, tension positive, as OVITO's Stress Tensor (XX, YY, ZZ,
      XY, XZ, YZ; ZZ = XZ = YZ = 0 in 2D); ASE keeps it as ``atoms.arrays["Stress"]`` (N, 6)
      (ASE's own ``stress`` is the cell's and would swallow a per-atom column of that name).

    The comment line holds the cell (``Lattice``: W, H), ``step``, ``strain`` and the frame's total
    ``energy`` (ASE: ``atoms.get_potential_energy()``).
    """
    frames = [f for f in state.frames if f.pos_n2 is not None] or []
    out = io.StringIO()
    cell_area = 2.0 * math.sqrt(3.0) * scene.R ** 2
    todo = [(f.step, f.pos_n2) for f in frames] or [(state.step, state.pos_n2)]
    by_step = {s.step: s for s in state.steps}
    for step, pos in todo:
        H = scene.height(step * scene.strain_step)
        ev = particle_fields(scene, pos, H)
        strain = by_step[step].strain if step in by_step else 0.0
        out.write(f"{len(pos)}\n")
        out.write(f'Lattice="{scene.W:.12g} 0 0 0 {H:.12g} 0 0 0 1" Properties={XYZ_PROPERTIES} '
                  f'step={step} strain={strain:.10g} energy={ev.energy:.15g} pbc="F F F"\n')
        sig = np.asarray(ev.virial_n22) / cell_area
        for a in range(len(pos)):
            e = f"{ev.e_n[a]:.10e}"
            out.write(f"disk 0 {pos[a, 0]:.12f} {pos[a, 1]:.12f} 0.0 {a} {scene.R:.12g} {e} {e} "
                      f"{sig[a, 0, 0]:.10e} {sig[a, 1, 1]:.10e} 0 {sig[a, 0, 1]:.10e} 0 0\n")
    return out.getvalue()


def write_outputs(folder, scene, state: SweepState, extra: dict | None = None) -> dict:
    """Write steps.csv, trajectory.xyz and then summary.json into ``folder``; summary.json lists
    the sha256 of the other two (``files``), so a reader can tell a complete, consistent set of
    outputs from a mixed or damaged one; ``extra``: more keys for it (the command line's reading
    of the events). Returns the summary."""
    folder = Path(folder)
    texts = {"steps.csv": steps_csv(state), "trajectory.xyz": xyz_frames(scene, state)}
    for name, text in texts.items():
        atomic_write_text(folder / name, text)
    summ = summary(scene, state) | dict(extra or {})
    summ["files"] = {n: {"sha256": hashlib.sha256(t.encode()).hexdigest()} for n, t in texts.items()}
    atomic_write_text(folder / "summary.json", json.dumps(json_safe(summ), indent=1, sort_keys=True,
                                                         allow_nan=False))
    return summ
