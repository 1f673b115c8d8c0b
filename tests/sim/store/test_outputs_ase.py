"""trajectory.xyz read back by ASE: every per-particle array survives with its values.

ASE reserves ``energy`` (the frame's total) and ``stress`` (the cell's): per-particle columns under
those names are lost or reshaped, so the file uses ``energies`` (ASE's per-atom name) and
``particle_stress`` (a name neither ASE nor OVITO reserves).
"""
import math

import numpy as np
import pytest

ase_io = pytest.importorskip("ase.io")

from sim.contact import Law  # noqa: E402
from sim.evaluation import evaluate  # noqa: E402
from sim.neighbours import cell_list_pairs  # noqa: E402
from sim.protocol import run  # noqa: E402
from sim.scene import named_scene  # noqa: E402
from sim.store.outputs import write_outputs  # noqa: E402


def test_ase_reads_every_per_particle_array(tmp_path):
    s = named_scene("one-point", m=6, n=5, strain_max=0.02, strain_step=0.01,
                    observables=("positions", "energy_per_particle", "virial"))
    st = run(s)
    write_outputs(tmp_path, s, st)
    frames = ase_io.read(tmp_path / "trajectory.xyz", index=":")
    recorded = [f for f in st.frames if f.pos_n2 is not None]
    assert len(frames) == len(recorded) > 1
    law = Law.from_scene(s)
    for atoms, fr in zip(frames, recorded):
        H = s.height(fr.step * s.strain_step)
        i_p, j_p = cell_list_pairs(fr.pos_n2, s.W, H, 2 * s.R + s.skin_length)
        ev = evaluate(fr.pos_n2, i_p, j_p, s.W, H, *law.args(), per_particle=True, virial=True)
        assert len(atoms) == len(fr.pos_n2)
        np.testing.assert_allclose(atoms.positions[:, :2], fr.pos_n2, rtol=0, atol=1e-11)
        e_n = atoms.get_potential_energies()
        assert e_n.shape == (len(atoms),)
        np.testing.assert_allclose(e_n, ev.e_n, rtol=1e-9, atol=1e-300)
        # the per-particle energies add up to the frame's total, which ASE keeps as the energy
        assert math.isclose(atoms.get_potential_energy(), ev.energy, rel_tol=1e-12)
        sig = atoms.arrays["particle_stress"]
        assert sig.shape == (len(atoms), 3)
        ref = np.asarray(ev.virial_n22) / (2.0 * math.sqrt(3.0) * s.R ** 2)
        np.testing.assert_allclose(sig, np.stack([ref[:, 0, 0], ref[:, 1, 1], ref[:, 0, 1]], 1),
                                   rtol=1e-9, atol=1e-300)
        assert atoms.info["step"] == fr.step
