"""LAMMPS running the suite's scene, for :mod:`validation.bench.peers.worker` (in the peers'
interpreter; ``lammps`` is imported only when a run starts).

``pair_style table spline N`` (the table in RSQ spacing from rlo to 2R, values of
:func:`validation.bench.peers.law.pair_energy` / ``pair_force`` at the nodes, exact end slopes via
FPRIME) or ``pair_style lepton`` (the formula, no table), walls by ``fix wall/table spline`` (or
``fix wall/lepton``) with ``fix_modify energy yes``, the piston a ``yhi`` wall at ``v_H``,
``fix enforce2d``, ``min_modify norm max`` (max per-atom force, the suite's criterion),
``minimize 0.0 ftol maxiter maxeval``.
"""
from __future__ import annotations

import os
import re
import sys
import tempfile
import time

import numpy as np

from .law import (fmax, pair_energy, pair_force, pair_table_text, run_summary, wall_energy,
                       wall_force, wall_table_text)

#: how to install LAMMPS for the peers
INSTALL = ("make peers   (or: pip install -e '.[peers]'; LAMMPS's wheel needs mpich's "
           "libmpi.so.12, which the peers' worker loads from <venv>/lib)")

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

def _box_commands(xlo, xhi, ylo, yhi, atom_map=True) -> str:
    """The opening of every LAMMPS input here: 2D Lennard-Jones units, one atom type of mass 1 in
    a box [xlo, xhi] x [ylo, yhi] with fixed x, y boundaries (the walls are fixes); ``atom_map``
    keeps atoms unsorted and mapped by id, so positions come back in the order they went in."""
    return ("units lj\ndimension 2\nboundary f f p\natom_style atomic\n"
            + ("atom_modify map array sort 0 0.0\n" if atom_map else "")
            + f"region box block {xlo:.17g} {xhi:.17g} {ylo:.17g} {yhi:.17g} -0.5 0.5\n"
              "create_box 1 box\nmass 1 1.0\n")

class LammpsScene:
    """One LAMMPS instance holding the scene; ``push(k)`` does push k and its minimization."""

    def __init__(self, req, min_style, pair_style, workdir, log_path=None, timestep=None,
                 line=None):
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
        L.commands_string(_box_commands(-R, W + R, -R, H0 + R))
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
min_modify norm max{f" line {line}" if line else ""}
timestep {float(st['timestep'] if timestep is None else timestep):.17g}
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
        L.commands_string(_box_commands(-1.0, 1.0, -1.0, 1.0, atom_map=False) + f"""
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
        L.commands_string(_box_commands(-1.0, x[-1, 0] + 1, -1.0, 2 * R))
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


def missing() -> str | None:
    """Why LAMMPS cannot run in this interpreter (one line), or None when it can."""
    try:
        _preload_mpi()
        import lammps  # noqa: F401
        lammps_version()
    except Exception as exc:  # ImportError, OSError (libmpi), ...
        return f"{type(exc).__name__}: {exc}"
    return None


def run_lammps(req, progress):
    why = missing()
    if why is not None:
        return dict(status="missing", error=why, install=INSTALL)
    info = lammps_version()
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
            for setting in lammps_settings(st):
                min_style = setting["min_style"]
                label = f"lammps {pair_style} {setting_label(setting)}"
                try:
                    out["runs"].append(_lammps_run(req, wd, pair_style, setting, label, n_push,
                                                   repeat, progress))
                except Exception as exc:  # a LAMMPS error: say so, go on with the next run
                    out["runs"].append(dict(peer="lammps", label=label, pair_style=pair_style,
                                            min_style=min_style, status="error",
                                            error=f"{type(exc).__name__}: {exc}"))
                    progress(f"{label}: error {exc}")
    return out


def lammps_settings(st):
    """The minimizer settings a LAMMPS peer is run with: ``st["runs"]`` (dicts of min_style,
    timestep, line), else one per ``st["min_styles"]`` at ``st["timestep"]``."""
    if st.get("runs"):
        return [dict(min_style=r["min_style"], timestep=float(r.get("timestep", st["timestep"])),
                     line=r.get("line")) for r in st["runs"]]
    return [dict(min_style=m, timestep=float(st["timestep"]), line=None) for m in st["min_styles"]]


def setting_label(setting):
    """``fire dt=0.1``, ``cg line=forcezero``, ``cg`` (LAMMPS's default line search)."""
    if setting["min_style"] == "fire":
        return f"fire dt={setting['timestep']:g}"
    return setting["min_style"] + (f" line={setting['line']}" if setting.get("line") else "")


def _lammps_run(req, wd, pair_style, setting, label, n_push, repeat, progress):
    """One LAMMPS sweep setting: a logged warm-up sweep (its time ``warm_up_s``), then ``repeat``
    timed ones. A warm-up that passes the settings' ``budget_s`` stops at that push: the run is
    reported with the pushes done, ``over_budget`` and its warm-up time, no timed repeats."""
    st = req["settings"]["lammps"]
    min_style = setting["min_style"]
    kw = dict(timestep=setting["timestep"], line=setting.get("line"))
    budget = st.get("budget_s")
    # warm-up sweep, logged: force evaluations, stop reasons, states
    log = os.path.join(wd, f"warm-{pair_style}-{min_style}.log")
    ls = LammpsScene(req, min_style, pair_style, wd, log_path=log, **kw)
    steps = []
    warm_push = []
    over = False
    try:
        t0 = time.perf_counter()
        for k in range(1, n_push + 1):
            tk = time.perf_counter()
            ls.push(k)
            warm_push.append(time.perf_counter() - tk)
            e, f, x = ls.state()
            steps.append(dict(step=k, energy=e, fmax=fmax(f), pos=x.tolist()))
            if budget is not None and time.perf_counter() - t0 > budget and k < n_push:
                over = True
                progress(f"{label}: over the budget of {budget:g} s at push {k}/{n_push}")
                break
        warm_s = time.perf_counter() - t0
    finally:
        ls.close()
    its, crit = _parse_min_log(log)
    if len(its) != len(steps):
        raise RuntimeError(f"{label}: parsed {len(its)} minimization stats, expected {len(steps)}")
    for s, (it, ne), c in zip(steps, its, crit):
        s.update(n_iter=it, n_force_evals=ne, reason=c,
                 converged=bool(s["fmax"] <= req["settings"]["ftol"]))
    # timed sweeps: fresh instance each, no log, only the push loop timed
    walls = [warm_s] if over or repeat == 0 else []  # repeat 0: the logged sweep is the timing
    per_push = [warm_push] if walls else []
    identical = True
    for r in range(0 if over else repeat):
        ls = LammpsScene(req, min_style, pair_style, wd, **kw)
        try:
            es, pp = [], []
            t0 = time.perf_counter()
            for k in range(1, n_push + 1):
                tk = time.perf_counter()
                ls.push(k)
                pp.append(time.perf_counter() - tk)
                es.append(ls.lmp.get_thermo("pe"))
            walls.append(time.perf_counter() - t0)
            per_push.append(pp)
        finally:
            ls.close()
        identical &= es == [s["energy"] for s in steps]
        progress(f"{label}: run {r + 1}/{repeat} {walls[-1]:.3f} s")
    settings = dict(pair_style=pair_style, min_style=min_style,
                    minimize=f"minimize 0.0 {req['settings']['ftol']:g} {st['maxiter']} {st['maxeval']}",
                    min_modify="norm max" + (f" line {kw['line']}" if kw["line"] else ""),
                    timestep=kw["timestep"], skin=st["skin"])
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
        status="ok", settings=settings, warm_up_s=float(warm_s), timestep=kw["timestep"],
        line=kw["line"], over_budget=over, pushes_done=len(steps),
        bit_identical_repeats=bool(identical) and not over,
        **run_summary(steps, walls, per_push))
    progress(f"{label}: median {res['wall_s_median']:.3f} s, "
             f"{res['force_evaluations']} force evaluations")
    return res

