"""The peers' side of ``vacfrac bench peers``: the suite's scene run by LAMMPS and by JAX-MD.

This file runs in the interpreter that has the peers installed (``make peers`` makes
``.venv-peers``; ``pip install -e '.[peers]'`` into the suite's own venv works too), started by
:mod:`validation.bench.peers.benchmark` as

    python -m validation.bench.peers.worker REQUEST.json RESULT.json
    python -m validation.bench.peers.worker --probe     # {peer: why it cannot run, or null}

It and its modules import only numpy and the standard library at the top (so the tests can use
the law functions without any peer) and never ``sim``: the request carries everything, the start
coordinates (the suite's jittered lattice, bit for bit), the law's prefactors, the box and the
list of piston heights. A peer that cannot be imported gives ``{"status": "missing"}`` with the
install hint, never an exception.

The scene, in the peers' terms (units R = E = 1; ``../shared/SCENE.md``)

    pair   V_pp(r) = c_pp (2R - r)^alpha          r < 2R
    wall   V_pw(h) = c_pw (R - h)^alpha           h < R, h the distance to the wall
    walls  x = 0, x = W, y = 0 and the piston y = H

One push: y -> y H_new / H_old for every particle (the same float operation as
``sim.protocol.advance``), the piston to H_new, relax to max_i |f_i| <= ftol.

LAMMPS runs in :mod:`validation.bench.peers.run_lammps`, JAX-MD in :mod:`validation.bench.peers.run_jax`,
both with the law and tables of :mod:`validation.bench.peers.law`.
"""
from __future__ import annotations

import json
import platform
import sys

import numpy as np

from . import run_jax as peer_jax, run_lammps as peer_lammps

PEERS = ("lammps", "jax-md")
INSTALL_HINT = {"lammps": peer_lammps.INSTALL, "jax-md": peer_jax.INSTALL}
RUNNERS = {"lammps": peer_lammps.run_lammps, "jax-md": peer_jax.run_jax}
PROBES = {"lammps": peer_lammps.missing, "jax-md": peer_jax.missing}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--probe"]:
        print(json.dumps({peer: probe() for peer, probe in PROBES.items()}))
        return 0
    if len(argv) != 2:
        print("usage: python -m validation.bench.peers.worker REQUEST.json RESULT.json",
              file=sys.stderr)
        return 2
    with open(argv[0]) as fh:
        req = json.load(fh)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    peer = req["peer"]
    if peer not in RUNNERS:
        res = dict(status="error", error=f"unknown peer {peer!r}; known: {list(RUNNERS)}")
    else:
        res = RUNNERS[peer](req, progress)
    res["python"] = dict(executable=sys.executable, version=platform.python_version(),
                         numpy=np.__version__)
    with open(argv[1], "w") as fh:
        json.dump(res, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
