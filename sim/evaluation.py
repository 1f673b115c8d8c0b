"""The force field's validated entry from Python (:func:`evaluate`, :func:`hessian_csr`; the
definitions of every output are :mod:`sim.forcefield`'s) and the observables of a scene's state
built on it: its energy (:func:`state_energy`) and its per-particle fields (:func:`particle_fields`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse

from .contact import Law, check_law
from .forcefield import (accumulate, csr_from_triplets, energy_forces, hessian_capacity,
                         hessian_triplets)
from .neighbours import cell_list_pairs


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Result of :func:`evaluate` (definitions in the module docstring); arrays are read-only.

    energy: float (E R^2); f_n2: (N, 2) (E R); piston_force: float (E R, >= 0);
    e_n: (N,) or None; virial_n22: (N, 2, 2) (E R^2) or None; hessian: (2N, 2N) CSR or None.
    """

    energy: float
    f_n2: np.ndarray
    piston_force: float
    e_n: np.ndarray | None = None
    virial_n22: np.ndarray | None = None
    hessian: scipy.sparse.csr_matrix | None = None


def _prepare(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw):
    """Validate and convert the common inputs (Python level)."""
    pos = np.ascontiguousarray(pos_n2, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"pos_n2 must have shape (N, 2), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("pos_n2 must be finite (no NaN or inf)")
    i_arr = np.ascontiguousarray(i_p, dtype=np.int64).reshape(-1)
    j_arr = np.ascontiguousarray(j_p, dtype=np.int64).reshape(-1)
    if i_arr.shape != j_arr.shape:
        raise ValueError(f"i_p and j_p must have the same length, got {i_arr.size} and {j_arr.size}")
    if i_arr.size and not (np.all(i_arr >= 0) and np.all(i_arr < j_arr) and np.all(j_arr < len(pos))):
        raise ValueError(f"pairs must satisfy 0 <= i_p < j_p < N = {len(pos)}")
    W, H, R, alpha, c_pp, c_pw = (float(v) for v in (W, H, R, alpha, c_pp, c_pw))
    if not (math.isfinite(W) and W > 0.0):
        raise ValueError(f"W must be finite and > 0, got {W!r}")
    if not (math.isfinite(H) and H > 0.0):
        raise ValueError(f"H must be finite and > 0, got {H!r}")
    check_law(R, alpha, c_pp, c_pw)
    return pos, i_arr, j_arr, W, H, R, alpha, c_pp, c_pw


def _csr(rows, cols, vals, n):
    indptr, indices, data = csr_from_triplets(rows, cols, vals, 2 * n)
    return scipy.sparse.csr_matrix((data, indices, indptr), shape=(2 * n, 2 * n))


def evaluate(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, *, per_particle=False, virial=False,
             hessian=False) -> Evaluation:
    """Energy, forces and piston force, and on request e_n, virial_n22 and the sparse Hessian.

    Inputs as :func:`sim.forcefield.accumulate` (validated here; ValueError names the bad parameter). One call to
    :func:`sim.forcefield.accumulate` computes everything requested. The Hessian is a symmetric
    ``scipy.sparse.csr_matrix`` of shape (2N, 2N), dof order (x0, y0, x1, y1, ...).

    >>> import numpy as np
    >>> from sim.contact import contact_prefactors
    >>> c_pp, c_pw = contact_prefactors()
    >>> pos = np.array([[1.0, 1.0], [2.5, 1.0]])     # overlap 1/2, both on the floor at h = R
    >>> ev = evaluate(pos, [0], [1], 10.0, 10.0, 1.0, 2.5, c_pp, c_pw, per_particle=True)
    >>> bool(np.isclose(ev.energy, c_pp * 0.5 ** 2.5)), bool(np.isclose(ev.e_n.sum(), ev.energy))
    (True, True)
    >>> bool(ev.f_n2[0, 0] < 0.0 < ev.f_n2[1, 0]), ev.piston_force
    (True, 0.0)
    """
    pos, i_arr, j_arr, W, H, R, alpha, c_pp, c_pw = _prepare(pos_n2, i_p, j_p, W, H, R, alpha,
                                                             c_pp, c_pw)
    n = len(pos)
    f_n2 = np.empty((n, 2))
    e_n = np.empty(n if per_particle else 0)
    virial_n22 = np.empty((n if virial else 0, 2, 2))
    cap = hessian_capacity(n, len(i_arr)) if hessian else 0
    hr = np.empty(cap, dtype=np.int64)
    hc = np.empty(cap, dtype=np.int64)
    hv = np.empty(cap, dtype=np.float64)
    energy, piston, k = accumulate(pos, i_arr, j_arr, W, H, R, alpha, c_pp, c_pw,
                                   bool(per_particle), bool(virial), bool(hessian),
                                   f_n2, e_n, virial_n22, hr, hc, hv)
    for arr in (f_n2, e_n, virial_n22):
        arr.flags.writeable = False
    return Evaluation(
        energy=float(energy),
        f_n2=f_n2,
        piston_force=float(piston),
        e_n=e_n if per_particle else None,
        virial_n22=virial_n22 if virial else None,
        hessian=_csr(hr[:k], hc[:k], hv[:k], n) if hessian else None,
    )


def hessian_csr(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw) -> scipy.sparse.csr_matrix:
    """The Hessian d^2 U / dq dq (2N, 2N), symmetric CSR, duplicates summed (validated inputs)."""
    pos, i_arr, j_arr, W, H, R, alpha, c_pp, c_pw = _prepare(pos_n2, i_p, j_p, W, H, R, alpha,
                                                             c_pp, c_pw)
    rows, cols, vals = hessian_triplets(pos, i_arr, j_arr, W, H, R, alpha, c_pp, c_pw)
    return _csr(rows, cols, vals, len(pos))


def state_energy(scene, pos_n2, H) -> float:
    """U of the state ``pos_n2`` (N, 2) of ``scene`` in the box of height ``H`` (a fresh pair list
    with the scene's skin), in units of E R^(alpha + 1/2)."""
    i_p, j_p = cell_list_pairs(pos_n2, scene.W, H, 2 * scene.R + scene.skin_length)
    return energy_forces(pos_n2, i_p, j_p, scene.W, H, *Law.from_scene(scene).args(),
                         np.empty_like(pos_n2))


def particle_fields(scene, pos_n2, H) -> Evaluation:
    """The :class:`Evaluation` of a state of ``scene`` with the per-particle energies and virials
    (a fresh pair list with the scene's skin)."""
    i_p, j_p = cell_list_pairs(pos_n2, scene.W, H, 2 * scene.R + scene.skin_length)
    return evaluate(pos_n2, i_p, j_p, scene.W, H, *Law.from_scene(scene).args(), per_particle=True,
                    virial=True)


class StepDrop(NamedTuple):
    """The energy falling between two consecutive recorded steps: the strains before and after
    (fractions) and the drop U_before - U_after > 0 (E R^(alpha + 1/2); E R^2 at R = 1)."""

    strain_before: float
    strain_after: float
    drop: float


def energy_drops(strains, energies) -> list[StepDrop]:
    """Where the energy falls between consecutive recorded steps while the piston goes down, which
    only happens at a rearrangement (a reconstruction of the vacancy, its vanishing): a
    :class:`StepDrop` for each such pair of steps, in order of strain.

    >>> energy_drops([0.01, 0.02, 0.03], [1.0, 2.0, 1.5])
    [StepDrop(strain_before=0.02, strain_after=0.03, drop=0.5)]
    """
    return [StepDrop(float(s0), float(s1), float(e0 - e1))
            for s0, s1, e0, e1 in zip(strains, strains[1:], energies, energies[1:]) if e1 < e0]
