"""trajectory.xyz read back by ASE: every per-particle column, by name, shape and value.

The columns are named as OVITO's XYZ reader maps them (lower-cased: ``type`` -> Particle Type,
``id`` -> Particle Identifier, ``radius`` -> Radius, ``local_energy`` -> Potential Energy,
``stress`` -> Stress Tensor XX YY ZZ XY XZ YZ) and as ASE keeps them: ``energies`` is ASE's
per-atom energy; ``Stress`` (capitalised) stays a per-atom array in ASE, whose ``stress`` is the
cell's; ``Z`` 0 is ASE's dummy element X (ASE needs an element; a disk is none).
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
from sim.store.outputs import XYZ_PROPERTIES, write_outputs  # noqa: E402

#: every per-particle array ASE holds after reading the file (atoms.arrays), with its shape
#: per particle; ``energies`` goes to ASE's calculator (get_potential_energies)
ARRAYS = {"numbers": (), "positions": (3,), "type": (), "id": (), "Radius": (), "local_energy": (),
          "Stress": (6,)}


def _frames(tmp_path, R=1.0):
    s = named_scene("one-point", m=6, n=5, strain_max=0.02, strain_step=0.01, R=R,
                    observables=("positions", "energy_per_particle", "virial"))
    st = run(s)
    write_outputs(tmp_path, s, st)
    return s, st, ase_io.read(tmp_path / "trajectory.xyz", index=":")


def test_ase_reads_every_column_with_its_name_shape_and_value(tmp_path):
    """Each frame: the arrays ASE keeps are exactly ARRAYS with their shapes; positions, ids,
    radii (R = 2), the disk type, energies (both columns) and the stress tensor equal the state's,
    the per-particle energies add up to the frame's total energy."""
    s, st, frames = _frames(tmp_path, R=2.0)  # not OVITO's default radius 0.5, nor 1
    recorded = [f for f in st.frames if f.pos_n2 is not None]
    assert len(frames) == len(recorded) > 1
    assert "Properties=" + XYZ_PROPERTIES in (tmp_path / "trajectory.xyz").read_text().splitlines()[1]
    law = Law.from_scene(s)
    for atoms, fr in zip(frames, recorded):
        n = len(fr.pos_n2)
        assert len(atoms) == n
        assert {k: v.shape for k, v in atoms.arrays.items()} == {k: (n, *sh) for k, sh in ARRAYS.items()}
        assert set(atoms.calc.results) == {"energy", "energies"}
        H = s.height(fr.step * s.strain_step)
        i_p, j_p = cell_list_pairs(fr.pos_n2, s.W, H, 2 * s.R + s.skin_length)
        ev = evaluate(fr.pos_n2, i_p, j_p, s.W, H, *law.args(), per_particle=True, virial=True)
        np.testing.assert_allclose(atoms.positions[:, :2], fr.pos_n2, rtol=0, atol=1e-11)
        assert (atoms.positions[:, 2] == 0).all()
        assert atoms.get_chemical_symbols() == ["X"] * n
        assert list(atoms.arrays["type"]) == ["disk"] * n
        assert list(atoms.arrays["id"]) == list(range(n))
        assert (atoms.arrays["Radius"] == s.R).all()
        np.testing.assert_allclose(atoms.cell.lengths()[:2], [s.W, H], rtol=1e-11)
        e_n = atoms.get_potential_energies()
        np.testing.assert_allclose(e_n, ev.e_n, rtol=1e-9, atol=1e-300)
        np.testing.assert_array_equal(atoms.arrays["local_energy"], e_n)
        assert math.isclose(atoms.get_potential_energy(), ev.energy, rel_tol=1e-12)
        assert math.isclose(e_n.sum(), ev.energy, rel_tol=1e-9)
        ref = np.asarray(ev.virial_n22) / (2.0 * math.sqrt(3.0) * s.R ** 2)
        zero = np.zeros(n)
        want = np.stack([ref[:, 0, 0], ref[:, 1, 1], zero, ref[:, 0, 1], zero, zero], 1)
        np.testing.assert_allclose(atoms.arrays["Stress"], want, rtol=1e-9, atol=1e-300)
        assert atoms.info["step"] == fr.step
