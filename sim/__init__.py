"""vacfrac.sim: the jitted Hertzian relaxer.

Conventions (written once, here, and used by every module of ``sim``):

Units
    Particle radius ``R`` (default 1), Young's modulus ``E`` (default 1). Lengths are in units of
    R, energies in E R^2 (2D: energy per unit thickness times R), forces in E R, stresses in E.

Array names carry their shape as a suffix
    ``pos_n2``   particle centres, shape (N, 2), columns (x, y)
    ``f_n2``     total force on each particle, (N, 2)
    ``e_n``      per-particle energy, (N,) (a pair's energy split half and half; a wall's to its particle)
    ``virial_n22`` per-particle virial, (N, 2, 2), tension-positive: stress times area (see forcefield)
    ``i_p, j_p`` the two particle indices of each listed pair, (P,), with i < j
    ``site_n2``  lattice address (row k, index j) of each particle, (N, 2) int
    Degrees of freedom are ordered (x0, y0, x1, y1, ...): the Hessian is (2N, 2N).

Geometry (the paper's box; sites: sim.lattice.SITE_CONVENTION)
    Walls at x = 0, x = W = 2 R m, y = 0 (floor) and y = H (the piston). Row k sits at
    y_k = R + k sqrt(3) R; a long row holds m particles at x = R + 2 R j, a short one m - 1 at
    x = 2 R + 2 R j. H0 = 2 R + (n - 1) sqrt(3) R, the stress-free height.
    Strain eps_y = (H0 - H) / H0, positive in compression.

Stress sign: tension-positive throughout; a compressed packing has negative stresses.
"""

import os as _os

from .version import source_hash as _source_hash


def _numba_cache_dir() -> None:
    """Key numba's on-disk cache by the code version: numba's ``cache=True`` does not notice when a
    jitted callee in another file changes, so a cache shared across versions could run old code.
    Set before numba is first imported (an explicit NUMBA_CACHE_DIR wins)."""
    if "NUMBA_CACHE_DIR" in _os.environ:
        return
    base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    _os.environ["NUMBA_CACHE_DIR"] = _os.path.join(base, "vacfrac", "numba", _source_hash(("sim",)))


_numba_cache_dir()


import importlib as _importlib

#: the public names of the package and the module each comes from (imported on first use, so
#: that importing the package loads no heavy dependency; PEP 562)
_WHERE = {
    "Scene": ".scene",
    "named_scene": ".scene",
    "load_scene_toml": ".scene_file",
    "scene_from_dict": ".scene_file",
    "run": ".protocol",
    "SweepState": ".sweep_state",
    "StepDrop": ".evaluation",
    "energy_drops": ".evaluation",
    "evaluate": ".evaluation",
    "particle_fields": ".evaluation",
    "Law": ".contact",
    "lattice_positions": ".lattice",
    "centre_site": ".lattice",
    "site_position": ".lattice",
    "sites_summary": ".lattice",
    "is_mirror_symmetric": ".lattice",
    "SITE_CONVENTION": ".lattice",
    "write_outputs": ".store.outputs",
}
__all__ = sorted(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(_importlib.import_module(_WHERE[name], __name__), name)
