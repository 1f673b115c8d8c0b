"""The peers' side of ``vacfrac bench peers``: the suite's scene run by LAMMPS and by JAX-MD.

This file runs in the interpreter that has the peers installed (``make peers`` makes
``.venv-peers``; ``pip install -e '.[peers]'`` into the suite's own venv works too), started by
:mod:`validation.peers` as

    python peer_worker.py REQUEST.json RESULT.json

It imports only numpy and the standard library at the top (so the tests can use its law
functions without any peer) and never imports ``sim``: the request carries everything, the start
coordinates (the suite's jittered lattice, bit for bit), the law's prefactors, the box and the
list of piston heights. A peer that cannot be imported gives ``{"status": "missing"}`` with the
install hint, never an exception.

The scene, in the peers' terms (units R = E = 1; ``../shared/SCENE.md``)

    pair   V_pp(r) = c_pp (2R - r)^alpha          r < 2R
    wall   V_pw(h) = c_pw (R - h)^alpha           h < R, h the distance to the wall
    walls  x = 0, x = W, y = 0 and the piston y = H

One push: y -> y H_new / H_old for every particle (the same float operation as
``sim.protocol.advance``), the piston to H_new, relax to max_i |f_i| <= ftol.

LAMMPS: ``pair_style table spline N`` (the table in RSQ spacing from rlo to 2R, values of
:func:`pair_energy` / :func:`pair_force` at the nodes, exact end slopes via FPRIME) or
``pair_style lepton`` (the formula, no table), walls by ``fix wall/table spline`` (or
``fix wall/lepton``) with ``fix_modify energy yes``, the piston a ``yhi`` wall at ``v_H``,
``fix enforce2d``, ``min_modify norm max`` (max per-atom force, the suite's criterion),
``minimize 0.0 ftol maxiter maxeval``. JAX-MD: ``energy.soft_sphere_pair`` with sigma = 2R,
epsilon = alpha c_pp (2R)^alpha (its law is epsilon/alpha (1 - r/sigma)^alpha, so this is V_pp)
plus :func:`walls_energy`, ``minimize.fire_descent`` run in a jitted ``lax.while_loop`` until
max_i |f_i| <= ftol or a step cap.
"""
from __future__ import annotations

import json
import os
import platform
import re
import statistics
import sys
import tempfile
import time

import numpy as np

PEERS = ("lammps", "jax-md")
INSTALL_HINT = {
    "lammps": "make peers   (or: pip install -e '.[peers]'; LAMMPS's wheel needs mpich's "
              "libmpi.so.12, which the peers' worker loads from <venv>/lib)",
    "jax-md": "make peers   (or: pip install -e '.[peers]')",
}


# -- the law, in plain numpy (xp = numpy or jax.numpy) -------------------------------------------
def pair_energy(r, c_pp, R, alpha, xp=np):
    """V_pp(r) = c_pp (2R - r)^alpha for r < 2R, else 0 (elementwise)."""
    d = xp.maximum(2.0 * R - r, 0.0)
    return c_pp * d ** alpha


def pair_force(r, c_pp, R, alpha, xp=np):
    """-dV_pp/dr = alpha c_pp (2R - r)^(alpha - 1) for r < 2R, else 0 (repulsive, >= 0)."""
    d = xp.maximum(2.0 * R - r, 0.0)
    return alpha * c_pp * d ** (alpha - 1.0)


def pair_force_slope(r, c_pp, R, alpha):
    """d/dr of :func:`pair_force`: -alpha (alpha - 1) c_pp (2R - r)^(alpha - 2)."""
    d = max(2.0 * R - r, 0.0)
    return -alpha * (alpha - 1.0) * c_pp * d ** (alpha - 2.0)


def wall_energy(h, c_pw, R, alpha, xp=np):
    """V_pw(h) = c_pw (R - h)^alpha for h < R, else 0 (elementwise)."""
    d = xp.maximum(R - h, 0.0)
    return c_pw * d ** alpha


def wall_force(h, c_pw, R, alpha, xp=np):
    """-dV_pw/dh = alpha c_pw (R - h)^(alpha - 1) for h < R, else 0."""
    d = xp.maximum(R - h, 0.0)
    return alpha * c_pw * d ** (alpha - 1.0)


def wall_force_slope(h, c_pw, R, alpha):
    d = max(R - h, 0.0)
    return -alpha * (alpha - 1.0) * c_pw * d ** (alpha - 2.0)


def walls_energy(pos_n2, W, H, c_pw, R, alpha, xp=np):
    """Energy of all particles with the four walls x = 0, x = W, y = 0, y = H (the piston)."""
    x = pos_n2[:, 0]
    y = pos_n2[:, 1]
    return (xp.sum(wall_energy(x, c_pw, R, alpha, xp)) + xp.sum(wall_energy(W - x, c_pw, R, alpha, xp))
            + xp.sum(wall_energy(y, c_pw, R, alpha, xp)) + xp.sum(wall_energy(H - y, c_pw, R, alpha, xp)))


def soft_sphere_params(c_pp, R, alpha):
    """(sigma, epsilon) of JAX-MD's soft sphere epsilon/alpha (1 - r/sigma)^alpha equal to V_pp:
    sigma = 2R, epsilon = alpha c_pp (2R)^alpha."""
    sigma = 2.0 * R
    return sigma, alpha * c_pp * sigma ** alpha


def soft_sphere(dr, sigma, epsilon, alpha, xp=np):
    """JAX-MD's ``energy.soft_sphere`` law (jax_md 0.2.29 source): epsilon/alpha (1 - dr/sigma)^alpha
    for dr < sigma, else 0; here for numpy to test the mapping (a slow test compares it with
    JAX-MD's own function)."""
    u = dr / sigma
    return xp.where(u < 1.0, epsilon / alpha * xp.maximum(1.0 - u, 0.0) ** alpha, 0.0)


def all_pairs(n):
    """Index arrays (i, j), i < j, of every pair of n particles."""
    i, j = np.triu_indices(n, k=1)
    return i, j


def total_energy(pos_n2, W, H, c_pp, c_pw, R, alpha, pair="table"):
    """Total energy in numpy over all pairs: the pair term from the function that fills the
    LAMMPS table (``pair="table"``: :func:`pair_energy`) or from JAX-MD's law with
    :func:`soft_sphere_params` (``pair="soft_sphere"``), plus :func:`walls_energy`."""
    pos = np.asarray(pos_n2, dtype=np.float64)
    i, j = all_pairs(len(pos))
    r = np.hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
    if pair == "table":
        e_pp = np.sum(pair_energy(r, c_pp, R, alpha))
    elif pair == "soft_sphere":
        sigma, eps = soft_sphere_params(c_pp, R, alpha)
        e_pp = np.sum(soft_sphere(r, sigma, eps, alpha))
    else:
        raise ValueError(f"pair must be 'table' or 'soft_sphere', got {pair!r}")
    return float(e_pp + walls_energy(pos, W, H, c_pw, R, alpha))


# -- LAMMPS tables -------------------------------------------------------------------------------
def pair_table_nodes(n, rlo, R):
    """The r of the n nodes LAMMPS computes for ``N n RSQ rlo 2R``: sqrt(rlo^2 + (rhi^2 - rlo^2) i/(n-1))
    (pair_table.cpp, read_table), so the file's values sit exactly on them."""
    rhi = 2.0 * R
    i = np.arange(n, dtype=np.float64)
    return np.sqrt(rlo * rlo + (rhi * rhi - rlo * rlo) * i / (n - 1))


def pair_table_text(n, rlo, c_pp, R, alpha, keyword="HERTZ") -> str:
    """A ``pair_style table`` file: n rows r, V_pp(r), -V_pp'(r) at :func:`pair_table_nodes`,
    RSQ spacing from rlo to 2R, exact end slopes of the force (FPRIME)."""
    r = pair_table_nodes(n, rlo, R)
    e = pair_energy(r, c_pp, R, alpha)
    f = pair_force(r, c_pp, R, alpha)
    head = (f"# V_pp = c_pp (2R - r)^alpha, c_pp = {c_pp:.17g}, R = {R:.17g}, alpha = {alpha:.17g}\n"
            f"{keyword}\nN {n} RSQ {rlo:.17g} {2.0 * R:.17g} FPRIME "
            f"{pair_force_slope(rlo, c_pp, R, alpha):.17g} {pair_force_slope(2.0 * R, c_pp, R, alpha):.17g}\n\n")
    return head + _table_rows(r, e, f)


def _table_rows(x, e, f) -> str:
    """The numbered rows ``k x V -V'`` of a LAMMPS table file, full double precision."""
    return "".join(f"{k + 1} {x[k]:.17g} {e[k]:.17g} {f[k]:.17g}\n" for k in range(len(x)))


def wall_table_nodes(n, hlo, R):
    """The n nodes of a ``fix wall/table`` file from hlo to R, lo + i (hi - lo)/(n - 1): the same
    expression LAMMPS uses for its internal table (fix_wall_table.cpp, compute_table)."""
    delta = (R - hlo) / (n - 1)
    return hlo + np.arange(n, dtype=np.float64) * delta


def wall_table_text(n, hlo, c_pw, R, alpha, keyword="HERTZW") -> str:
    """A ``fix wall/table`` file: n rows h, V_pw(h), -V_pw'(h) from hlo to R (exact end slopes)."""
    h = wall_table_nodes(n, hlo, R)
    e = wall_energy(h, c_pw, R, alpha)
    f = wall_force(h, c_pw, R, alpha)
    head = (f"# V_pw = c_pw (R - h)^alpha, c_pw = {c_pw:.17g}, R = {R:.17g}, alpha = {alpha:.17g}\n"
            f"{keyword}\nN {n} FP {wall_force_slope(hlo, c_pw, R, alpha):.17g} "
            f"{wall_force_slope(R, c_pw, R, alpha):.17g}\n\n")
    return head + _table_rows(h, e, f)


# -- helpers ---------------------------------------------------------------------------------------
def _fmax(f_n2):
    f = np.asarray(f_n2)
    return float(np.max(np.hypot(f[:, 0], f[:, 1]))) if len(f) else 0.0


def _summary(walls):
    return dict(wall_s_median=float(statistics.median(walls)), wall_s_min=float(min(walls)),
                wall_s_all=[float(w) for w in walls], repeats=len(walls))


def _preload_mpi():
    """Load mpich's libmpi.so.12 from this interpreter's prefix (the LAMMPS wheel links it and
    does not find it otherwise, unless LD_LIBRARY_PATH names <venv>/lib)."""
    import ctypes
    for d in (os.path.join(sys.prefix, "lib"), os.path.join(sys.prefix, "lib64")):
        p = os.path.join(d, "libmpi.so.12")
        if os.path.exists(p):
            try:
                ctypes.CDLL(p, mode=ctypes.RTLD_GLOBAL)
                return p
            except OSError:
                pass
    return None


# -- LAMMPS --------------------------------------------------------------------------------------
class LammpsScene:
    """One LAMMPS instance holding the scene; ``push(k)`` does push k and its minimization."""

    def __init__(self, req, min_style, pair_style, workdir, log_path=None):
        import lammps
        sc = req["scene"]
        st = req["settings"]["lammps"]
        self.req = req
        self.heights = sc["heights"]
        self.ftol = float(req["settings"]["ftol"])
        self.maxiter = int(st["maxiter"])
        self.maxeval = int(st["maxeval"])
        args = ["-screen", "none", "-nocite", "-log", log_path or "none"]
        self.lmp = lammps.lammps(cmdargs=args)
        L = self.lmp
        R, alpha, c_pp, c_pw, W, H0 = (float(sc[k]) for k in ("R", "alpha", "c_pp", "c_pw", "W", "H0"))
        pos = np.asarray(req["pos0"], dtype=np.float64)
        n = len(pos)
        L.commands_string(f"""
units lj
dimension 2
boundary f f p
atom_style atomic
atom_modify map array sort 0 0.0
region box block {-R:.17g} {W + R:.17g} {-R:.17g} {H0 + R:.17g} -0.5 0.5
create_box 1 box
mass 1 1.0
""")
        x = np.zeros((n, 3))
        x[:, :2] = pos
        L.create_atoms(n, list(range(1, n + 1)), [1] * n, x.reshape(-1).tolist())
        if pair_style == "table":
            L.commands_string(f"pair_style table spline {int(st['pair_table_n'])}\n"
                              f"pair_coeff 1 1 {st['pair_table_file']} HERTZ {2.0 * R:.17g}")
            wall = (f"wall/table spline {int(st['wall_table_n'])}", f"{st['wall_table_file']} HERTZW {R:.17g}")
        elif pair_style == "lepton":
            L.commands_string(f"pair_style lepton {2.0 * R:.17g}\n"
                              f"pair_coeff 1 1 \"{c_pp:.17g}*({2.0 * R:.17g}-r)^{alpha:.17g}\"")
            wall = ("wall/lepton", f"\"{c_pw:.17g}*({R:.17g}-r)^{alpha:.17g}\" {R:.17g}")
        else:
            raise ValueError(f"pair_style must be table or lepton, got {pair_style!r}")
        L.commands_string(f"""
neighbor {float(st['skin']):.17g} bin
neigh_modify delay 0 every 1 check yes
variable H internal {float(self.heights[0]):.17g}
fix walls all {wall[0]} xlo 0.0 {wall[1]} xhi {W:.17g} {wall[1]} ylo 0.0 {wall[1]} yhi v_H {wall[1]}
fix_modify walls energy yes
fix twod all enforce2d
thermo_style custom step pe fmax fnorm
thermo_modify norm no
thermo 0
min_style {min_style}
min_modify norm max
timestep {float(st['timestep']):.17g}
""")
        ids = np.asarray(L.numpy.extract_atom("id")[:n])
        if not (np.array_equal(ids, np.arange(1, n + 1)) and np.array_equal(self._x()[:, :2], pos)):
            raise RuntimeError("LAMMPS did not store the start coordinates bit for bit")

    def _x(self):
        return self.lmp.numpy.extract_atom("x")[: self.lmp.get_natoms()]

    def state(self):
        """(energy, forces (N, 2), positions (N, 2)) of the current configuration, in atom-id order."""
        ids = np.asarray(self.lmp.numpy.extract_atom("id")[: self.lmp.get_natoms()])
        order = np.argsort(ids)
        x = np.array(self._x()[order, :2])
        f = np.array(self.lmp.numpy.extract_atom("f")[: self.lmp.get_natoms()][order, :2])
        return float(self.lmp.get_thermo("pe")), f, x

    def evaluate(self, pos_n2, H):
        """Energy and forces at given positions and piston height (``run 0``)."""
        x = self._x()
        x[:, 0] = pos_n2[:, 0]
        x[:, 1] = pos_n2[:, 1]
        self.lmp.set_internal_variable("H", float(H))
        self.lmp.command("run 0 post no")
        e, f, _ = self.state()
        return e, f

    def push(self, k):
        """Push k: scale every y by H_k / H_(k-1), move the piston to H_k, minimize."""
        x = self._x()
        x[:, 1] *= self.heights[k] / self.heights[k - 1]
        self.lmp.set_internal_variable("H", float(self.heights[k]))
        self.lmp.command(f"minimize 0.0 {self.ftol:.17g} {self.maxiter} {self.maxeval}")

    def close(self):
        self.lmp.close()


_STATS = re.compile(r"Iterations, force evaluations\s*=\s*(\d+)\s+(\d+)")
_CRIT = re.compile(r"Stopping criterion\s*=\s*(.+)")


def _parse_min_log(path):
    text = open(path).read()
    its = [(int(a), int(b)) for a, b in _STATS.findall(text)]
    crit = [c.strip() for c in _CRIT.findall(text)]
    return its, crit


def lammps_version():
    import lammps
    L = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        v = L.version()
        pk = list(L.installed_packages)
    finally:
        L.close()
    from importlib.metadata import version
    return dict(lammps_version=int(v), python_package=version("lammps"), packages_used=[
        p for p in ("EXTRA-FIX", "LEPTON") if p in pk], has_lepton="LEPTON" in pk)


def lammps_tables(req, workdir):
    """Write the pair and wall tables; returns their settings (file names, N, ranges)."""
    sc = req["scene"]
    st = req["settings"]["lammps"]
    R, alpha, c_pp, c_pw = (float(sc[k]) for k in ("R", "alpha", "c_pp", "c_pw"))
    pf = os.path.join(workdir, "hertz_pair.table")
    wf = os.path.join(workdir, "hertz_wall.table")
    with open(pf, "w") as fh:
        fh.write(pair_table_text(int(st["pair_table_n"]), float(st["pair_rlo"]), c_pp, R, alpha))
    with open(wf, "w") as fh:
        fh.write(wall_table_text(int(st["wall_table_n"]), float(st["wall_hlo"]), c_pw, R, alpha))
    st["pair_table_file"] = pf
    st["wall_table_file"] = wf
    return pf, wf


def lammps_table_scan(req, workdir, n_scan=200001):
    """Error of the tabulated pair law against :func:`pair_energy`/:func:`pair_force`, from
    LAMMPS's own ``pair_write`` at n_scan distances in [rlo, 2R] (max absolute errors, and the
    max relative energy error where the overlap is above 1e-3 R)."""
    import lammps
    sc = req["scene"]
    st = req["settings"]["lammps"]
    R, alpha, c_pp = (float(sc[k]) for k in ("R", "alpha", "c_pp"))
    out = os.path.join(workdir, "pair_write.txt")
    L = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        L.commands_string(f"""
units lj
dimension 2
boundary f f p
atom_style atomic
region box block -1 1 -1 1 -0.5 0.5
create_box 1 box
mass 1 1.0
pair_style table spline {int(st['pair_table_n'])}
pair_coeff 1 1 {st['pair_table_file']} HERTZ {2.0 * R:.17g}
pair_write 1 1 {n_scan} r {float(st['pair_rlo']):.17g} {2.0 * R * (1 - 1e-12):.17g} {out} HERTZ_SCAN
""")
    finally:
        L.close()
    d = _read_pair_write(out)
    os.remove(out)
    r, e, f = d[:, 0], d[:, 1], d[:, 2]
    e_ex = pair_energy(r, c_pp, R, alpha)
    f_ex = pair_force(r, c_pp, R, alpha)
    big = (2.0 * R - r) > 1e-3 * R
    return dict(pair_n_scan=int(n_scan), r_range=[float(r[0]), float(r[-1])],
                pair_energy_abs_error_max=float(np.max(np.abs(e - e_ex))),
                pair_energy_rel_error_max_overlap_above_1e_3=float(np.max(np.abs(e - e_ex)[big] / e_ex[big])),
                pair_force_abs_error_max=float(np.max(np.abs(f - f_ex))),
                pair_note="pair_write prints 15 significant digits, so relative errors below "
                          "~1e-15 are not resolved")


def lammps_wall_scan(req, workdir, n_scan=2001):
    """Error of the tabulated wall law against :func:`wall_energy`/:func:`wall_force`: n_scan
    atoms at distances h in [hlo, R) from a floor ``fix wall/table`` (2.5 R apart in x, no pair
    force), one ``run 0``; the max absolute force error per atom and the error of the summed
    energy."""
    import lammps
    sc = req["scene"]
    st = req["settings"]["lammps"]
    R, alpha, c_pw = (float(sc[k]) for k in ("R", "alpha", "c_pw"))
    h = np.linspace(float(st["wall_hlo"]), R, n_scan, endpoint=False)
    x = np.zeros((n_scan, 3))
    x[:, 0] = 2.5 * R * np.arange(n_scan)
    x[:, 1] = h
    L = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        L.commands_string(f"""
units lj
dimension 2
boundary f f p
atom_style atomic
atom_modify map array sort 0 0.0
region box block -1 {x[-1, 0] + 1:.17g} -1 {2 * R:.17g} -0.5 0.5
create_box 1 box
mass 1 1.0
""")
        L.create_atoms(n_scan, list(range(1, n_scan + 1)), [1] * n_scan, x.reshape(-1).tolist())
        L.commands_string(f"""
pair_style zero {2.0 * R:.17g}
pair_coeff * *
fix w all wall/table spline {int(st['wall_table_n'])} ylo 0.0 {st['wall_table_file']} HERTZW {R:.17g}
fix_modify w energy yes
thermo_style custom step pe
thermo_modify norm no
run 0 post no
""")
        fy = np.array(L.numpy.extract_atom("f")[:n_scan, 1])
        e = float(L.get_thermo("pe"))
    finally:
        L.close()
    f_ex = wall_force(h, c_pw, R, alpha)
    e_ex = float(np.sum(wall_energy(h, c_pw, R, alpha)))
    return dict(wall_n_scan=int(n_scan), h_range=[float(h[0]), float(h[-1])],
                wall_force_abs_error_max=float(np.max(np.abs(fy - f_ex))),
                wall_energy_sum_rel_error=float(abs(e - e_ex) / e_ex))


def _read_pair_write(path):
    rows = []
    with open(path) as fh:
        for line in fh:
            p = line.split()
            if len(p) == 4 and p[0].isdigit():
                rows.append((float(p[1]), float(p[2]), float(p[3])))
    return np.array(rows)


def run_lammps(req, progress):
    try:
        _preload_mpi()
        import lammps  # noqa: F401
        info = lammps_version()
    except Exception as exc:  # ImportError, OSError (libmpi), ...
        return dict(status="missing", error=f"{type(exc).__name__}: {exc}", install=INSTALL_HINT["lammps"])
    st = req["settings"]["lammps"]
    n_push = len(req["scene"]["heights"]) - 1
    repeat = int(req["settings"]["repeat"])
    out = dict(status="ok", version=info, runs=[])
    with tempfile.TemporaryDirectory(prefix="vacfrac-lammps-") as wd:
        lammps_tables(req, wd)
        out["table_scan"] = lammps_table_scan(req, wd) | lammps_wall_scan(req, wd)
        progress(f"lammps: pair table N={st['pair_table_n']}: scan {out['table_scan']}")
        # the tabulation (and lepton) error on the suite's own states
        checks = req.get("check_states") or []
        for pair_style in st["pair_styles"]:
            if checks:
                ls = LammpsScene(req, "fire", pair_style, wd)
                try:
                    ev = [ls.evaluate(np.asarray(c["pos"]), c["H"]) for c in checks]
                finally:
                    ls.close()
                out.setdefault("check_states", {})[pair_style] = [
                    dict(step=c["step"], energy=e, f_n2=f.tolist()) for c, (e, f) in zip(checks, ev)]
            for min_style in st["min_styles"]:
                label = f"lammps {pair_style} {min_style}"
                try:
                    out["runs"].append(_lammps_run(req, wd, pair_style, min_style, label, n_push,
                                                   repeat, progress))
                except Exception as exc:  # a LAMMPS error: say so, go on with the next run
                    out["runs"].append(dict(peer="lammps", label=label, pair_style=pair_style,
                                            min_style=min_style, status="error",
                                            error=f"{type(exc).__name__}: {exc}"))
                    progress(f"{label}: error {exc}")
    return out


def _lammps_run(req, wd, pair_style, min_style, label, n_push, repeat, progress):
    """One LAMMPS sweep setting: an untimed, logged warm-up sweep, then ``repeat`` timed ones."""
    st = req["settings"]["lammps"]
    # untimed warm-up sweep, logged: force evaluations, stop reasons, states
    log = os.path.join(wd, f"warm-{pair_style}-{min_style}.log")
    ls = LammpsScene(req, min_style, pair_style, wd, log_path=log)
    steps = []
    try:
        t0 = time.perf_counter()
        for k in range(1, n_push + 1):
            ls.push(k)
            e, f, x = ls.state()
            steps.append(dict(step=k, energy=e, fmax=_fmax(f), pos=x.tolist()))
        warm_s = time.perf_counter() - t0
    finally:
        ls.close()
    its, crit = _parse_min_log(log)
    if len(its) != n_push:
        raise RuntimeError(f"{label}: parsed {len(its)} minimization stats, expected {n_push}")
    for s, (it, ne), c in zip(steps, its, crit):
        s.update(n_iter=it, n_force_evals=ne, reason=c,
                 converged=bool(s["fmax"] <= req["settings"]["ftol"]))
    # timed sweeps: fresh instance each, no log, only the push loop timed
    walls = []
    identical = True
    for r in range(repeat):
        ls = LammpsScene(req, min_style, pair_style, wd)
        try:
            es = []
            t0 = time.perf_counter()
            for k in range(1, n_push + 1):
                ls.push(k)
                es.append(ls.lmp.get_thermo("pe"))
            walls.append(time.perf_counter() - t0)
        finally:
            ls.close()
        identical &= es == [s["energy"] for s in steps]
        progress(f"{label}: run {r + 1}/{repeat} {walls[-1]:.3f} s")
    settings = dict(pair_style=pair_style, min_style=min_style,
                    minimize=f"minimize 0.0 {req['settings']['ftol']:g} {st['maxiter']} {st['maxeval']}",
                    min_modify="norm max", timestep=st["timestep"], skin=st["skin"])
    if pair_style == "table":
        settings.update(pair=f"pair_style table spline {st['pair_table_n']} (RSQ spacing, "
                             f"r from {st['pair_rlo']} to 2R, FPRIME)",
                        wall=f"fix wall/table spline {st['wall_table_n']} (h from "
                             f"{st['wall_hlo']} to R, FP)")
    else:
        settings.update(pair="pair_style lepton 2R: c_pp*(2R-r)^alpha",
                        wall="fix wall/lepton: c_pw*(R-r)^alpha")
    res = dict(
        peer="lammps", label=label, pair_style=pair_style, min_style=min_style,
        status="ok", settings=settings, warm_up_s=float(warm_s),
        bit_identical_repeats=bool(identical),
        force_evaluations=int(sum(s["n_force_evals"] for s in steps)),
        iterations=int(sum(s["n_iter"] for s in steps)),
        stop_reasons=sorted({s["reason"] for s in steps}), steps=steps, **_summary(walls))
    progress(f"{label}: median {res['wall_s_median']:.3f} s, "
             f"{res['force_evaluations']} force evaluations")
    return res


# -- JAX-MD --------------------------------------------------------------------------------------
def jax_versions():
    from importlib.metadata import version
    import jax
    return dict(jax=jax.__version__, jaxlib=version("jaxlib"), jax_md=version("jax-md"),
                backend=jax.default_backend(), x64=bool(jax.config.jax_enable_x64))


def make_jax_relaxer(req, dt_start, dt_max, pairs="neighbor_list"):
    """The scene in JAX-MD, jitted. Returns ``(energy(pos, H, nbrs), relax, allocate)``:
    ``relax(pos0, nbrs, H) -> (pos, nbrs, n_steps, fmax, energy)`` runs ``minimize.fire_descent``
    inside ``lax.while_loop`` until max_i |f_i| <= ftol, max_steps, or a neighbor-list overflow
    (then the caller reallocates with ``allocate(pos)`` and relaxes again from the same start).
    ``pairs``: "neighbor_list" (``energy.soft_sphere_neighbor_list``, OrderedSparse, skin
    ``dr_threshold`` = the suite's skin, rebuilt by ``nbrs.update`` every step as JAX-MD does) or
    "dense" (``energy.soft_sphere_pair``, all N^2 pairs; ``nbrs`` is then None)."""
    import jax
    import jax.numpy as jnp
    from jax_md import energy, minimize, partition, space
    sc = req["scene"]
    R, alpha, c_pp, c_pw, W, H0 = (float(sc[k]) for k in ("R", "alpha", "c_pp", "c_pw", "W", "H0"))
    ftol = float(req["settings"]["ftol"])
    max_steps = int(req["settings"]["jax"]["max_steps"])
    skin = float(req["settings"]["jax"]["skin"])
    js_nl = req["settings"]["jax"]["neighbor_list"]
    sigma, eps = soft_sphere_params(c_pp, R, alpha)
    f64 = jnp.float64
    # float64 arrays: jax_md's maybe_downcast turns Python floats into float32
    law = dict(sigma=jnp.array(sigma, f64), epsilon=jnp.array(eps, f64), alpha=jnp.array(alpha, f64))
    disp, shift = space.free()
    if pairs == "neighbor_list":
        # free space; the cell list needs a box holding every particle: a square of side
        # max(W, H0) + 2R (a Python float, hashable pytree metadata, see below)
        box = float(max(W, H0) + 2.0 * R)
        _, pair_nl = energy.soft_sphere_neighbor_list(
            disp, box, dr_threshold=skin, format=partition.OrderedSparse, **law)
        # the list itself from partition.neighbor_list with Python-float cutoffs: the one
        # soft_sphere_neighbor_list builds carries its cutoff as a jax array in the pytree
        # metadata, which jax 0.10 cannot compare when a second relaxer is traced
        neighbor_fn = partition.neighbor_list(disp, box, float(sigma), skin,
                                              format=partition.OrderedSparse,
                                              disable_cell_list=bool(js_nl["disable_cell_list"]),
                                              capacity_multiplier=float(js_nl["capacity_multiplier"]))

        def total(pos, H, nbrs):
            return pair_nl(pos, nbrs) + walls_energy(pos, W, H, c_pw, R, alpha, xp=jnp)

        def allocate(pos, extra_capacity=0):
            return neighbor_fn.allocate(jnp.asarray(pos), extra_capacity=int(extra_capacity))
    elif pairs == "dense":
        pair = energy.soft_sphere_pair(disp, **law)

        def total(pos, H, nbrs):
            return pair(pos) + walls_energy(pos, W, H, c_pw, R, alpha, xp=jnp)

        def allocate(pos, extra_capacity=0):
            return None
    else:
        raise ValueError(f"pairs must be neighbor_list or dense, got {pairs!r}")

    def fmax(F):
        return jnp.max(jnp.sqrt(jnp.sum(F * F, axis=1)))

    def overflow(nb):
        return jnp.array(False) if nb is None else nb.did_buffer_overflow != 0

    @jax.jit
    def relax(pos0, nbrs, H):
        e_fn = lambda pos, neighbor=None: total(pos, H, neighbor)  # noqa: E731
        init, apply = minimize.fire_descent(e_fn, shift, dt_start=dt_start, dt_max=dt_max)
        if nbrs is not None:
            nbrs = nbrs.update(pos0)
        state = init(pos0, neighbor=nbrs)

        def cond(c):
            s, nb, i = c
            return (fmax(s.force) > ftol) & (i < max_steps) & ~overflow(nb)

        def body(c):
            s, nb, i = c
            s = apply(s, neighbor=nb)
            if nb is not None:
                nb = nb.update(s.position)
            return s, nb, i + 1

        state, nbrs, n = jax.lax.while_loop(cond, body, (state, nbrs, 0))
        return state.position, nbrs, n, fmax(state.force), e_fn(state.position, nbrs)

    return jax.jit(total), relax, allocate


def run_jax(req, progress):
    try:
        import jax
        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp
        import jax_md  # noqa: F401
        info = jax_versions()
    except Exception as exc:
        return dict(status="missing", error=f"{type(exc).__name__}: {exc}", install=INSTALL_HINT["jax-md"])
    sc = req["scene"]
    heights = [float(h) for h in sc["heights"]]
    n_push = len(heights) - 1
    repeat = int(req["settings"]["repeat"])
    ftol = float(req["settings"]["ftol"])
    js = req["settings"]["jax"]
    out = dict(status="ok", version=info, runs=[])
    pos0 = np.asarray(req["pos0"], dtype=np.float64)

    def one(variant):
        dt_start, dt_max = float(variant["dt_start"]), float(variant["dt_max"])
        pairs = variant.get("pairs", "neighbor_list")
        t0 = time.perf_counter()
        total, relax, allocate = make_jax_relaxer(req, dt_start, dt_max, pairs)
        jax.block_until_ready(relax(jnp.asarray(pos0), allocate(pos0), heights[1]))
        compile_s = time.perf_counter() - t0
        if req.get("check_states"):
            grad = jax.jit(jax.grad(total))
            out.setdefault("check_states", {})[f"soft_sphere {pairs}"] = [
                dict(step=c["step"], energy=float(total(jnp.asarray(c["pos"]), c["H"], allocate(c["pos"]))),
                     f_n2=(-np.asarray(grad(jnp.asarray(c["pos"]), c["H"], allocate(c["pos"])))).tolist())
                for c in req["check_states"]]

        def sweep(record):
            pos = pos0.copy()
            nbrs = allocate(pos)
            steps = []
            reallocs = 0
            for k in range(1, n_push + 1):
                pos[:, 1] *= heights[k] / heights[k - 1]
                for attempt in range(1, 11):
                    p, nb, n, fm, e = relax(jnp.asarray(pos), nbrs, heights[k])
                    if nb is None or not bool(nb.did_buffer_overflow):
                        break
                    # overflow: a list with 10 % more room per attempt, the same start again
                    nbrs = allocate(pos, extra_capacity=0.1 * attempt * nb.idx.shape[-1])
                    reallocs += 1
                else:
                    raise RuntimeError(f"step {k}: the neighbor list overflowed 10 times")
                nbrs = nb
                pos = np.array(p)  # blocks until ready
                finite = bool(np.isfinite(float(e)) and np.all(np.isfinite(pos)))
                if record:
                    fm = float(fm)
                    steps.append(dict(step=k, energy=float(e), fmax=fm, n_iter=int(n),
                                      n_force_evals=int(n) + 1, converged=bool(fm <= ftol),
                                      reason=("fmax <= ftol" if fm <= ftol else
                                              "max_steps" if finite else "non_finite"),
                                      pos=pos.tolist()))
                else:
                    steps.append(float(e))
                if not finite:  # diverged: the rest of the sweep would be NaN
                    break
            return steps, reallocs

        label = f"jax-md {pairs} dt_start={dt_start:.4g} dt_max={dt_max:.4g}"
        t0 = time.perf_counter()
        steps, reallocs = sweep(True)
        warm_s = time.perf_counter() - t0
        walls = []
        identical = True
        for r in range(int(variant.get("repeat", repeat))):
            t0 = time.perf_counter()
            es, _ = sweep(False)
            walls.append(time.perf_counter() - t0)
            identical &= es == [s["energy"] for s in steps]
            progress(f"{label}: run {r + 1} {walls[-1]:.3f} s")
        pair_desc = ("energy.soft_sphere_neighbor_list (OrderedSparse, dr_threshold "
                     f"{js['skin']:g}, updated every step)" if pairs == "neighbor_list"
                     else "energy.soft_sphere_pair (all pairs)")
        res = dict(
            peer="jax-md", label=label, status="ok", min_style="fire_descent", pairs=pairs,
            settings=dict(pair=f"{pair_desc}, space.free(), sigma = 2R, epsilon = alpha c_pp (2R)^alpha, "
                               "alpha, float64",
                          wall="custom jitted sum of c_pw max(R - h, 0)^alpha over the four walls",
                          minimizer=f"minimize.fire_descent(dt_start={dt_start:.6g}, dt_max={dt_max:.6g}, "
                                    "other parameters JAX-MD defaults) in a jitted lax.while_loop until "
                                    f"max_i |f_i| <= {ftol:g} or {js['max_steps']} steps",
                          note=variant.get("note", "")),
            compile_s=float(compile_s), warm_up_s=float(warm_s), bit_identical_repeats=bool(identical),
            neighbor_reallocations=int(reallocs),
            force_evaluations=int(sum(s["n_force_evals"] for s in steps)),
            iterations=int(sum(s["n_iter"] for s in steps)),
            stop_reasons=sorted({s["reason"] for s in steps}), steps=steps, **_summary(walls))
        progress(f"{label}: median {res['wall_s_median']:.3f} s, "
                 f"{res['force_evaluations']} force evaluations")
        return res

    for variant in js["variants"]:
        try:
            out["runs"].append(one(variant))
        except Exception as exc:
            label = f"jax-md {variant.get('pairs', 'neighbor_list')} dt_start={variant['dt_start']:.4g}"
            out["runs"].append(dict(peer="jax-md", label=label, min_style="fire_descent",
                                    status="error", error=f"{type(exc).__name__}: {exc}"))
            progress(f"{label}: error {exc}")
    return out


RUNNERS = {"lammps": run_lammps, "jax-md": run_jax}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python peer_worker.py REQUEST.json RESULT.json", file=sys.stderr)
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
