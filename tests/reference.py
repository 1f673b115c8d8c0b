"""Shared test helpers: reference fields and configurations (append only)."""


# --- validation.analysis.defects / validation.analysis.order (tests/test_defects.py) ---
def edge_dislocation_displacement(xy_n2, b_2, nu=1.0 / 3.0):
    """Displacement (N, 2) of an isotropic-elasticity edge dislocation at the origin, Burgers
    vector ``b_2``, line direction +z (Hirth & Lothe, Theory of Dislocations, eq. 3-45, in the frame
    whose x' axis is along b):
    u_x' = b/(2 pi) [theta + x'y' / (2 (1 - nu) r^2)],
    u_y' = -b/(2 pi) [(1 - 2 nu)/(4 (1 - nu)) ln r^2 + (x'^2 - y'^2) / (4 (1 - nu) r^2)].
    The branch cut of theta is the slip plane behind the core (x' < 0); the extra half-plane is on
    the y' > 0 (compressed) side; the counter-clockwise loop integral of du is +b."""
    import math

    import numpy as np

    xy = np.asarray(xy_n2, dtype=np.float64)
    b = float(np.hypot(*b_2))
    c, s = b_2[0] / b, b_2[1] / b
    x = c * xy[:, 0] + s * xy[:, 1]
    y = -s * xy[:, 0] + c * xy[:, 1]
    r2 = x * x + y * y
    ux = b / (2 * math.pi) * (np.arctan2(y, x) + x * y / (2 * (1 - nu) * r2))
    uy = -b / (2 * math.pi) * ((1 - 2 * nu) / (4 * (1 - nu)) * np.log(r2)
                               + (x * x - y * y) / (4 * (1 - nu) * r2))
    return np.stack([c * ux - s * uy, s * ux + c * uy], axis=1)


def triangular_patch(radius, R=1.0):
    """Sites (N, 2) of the triangular lattice of spacing 2R with horizontal rows and a site at the
    origin, inside the disc |r| <= radius."""
    import math

    import numpy as np

    k = int(radius / (2 * R * 0.8)) + 2
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    p = np.stack([2 * R * (i + 0.5 * j), 2 * R * (math.sqrt(3) / 2) * j], -1).reshape(-1, 2)
    return p[np.hypot(p[:, 0], p[:, 1]) <= radius]


def square_patch(n_side, R=1.0):
    """Sites (n_side^2, 2) of a square lattice of spacing 2R, corner at the origin."""
    import numpy as np

    i, j = np.meshgrid(np.arange(n_side), np.arange(n_side), indexing="ij")
    return 2.0 * R * np.stack([i.ravel(), j.ravel()], axis=1).astype(np.float64)


def affine_lattice(m, n, eps=0.0, vacancies=(), first_row_long=True, R=1.0):
    """The m x n lattice (sim.lattice) affinely compressed y -> y H / H0 to the height
    H = H0 (1 - eps): returns ``(pos_n2, site_n2, W, H)``."""
    from sim.lattice import box_width, lattice_positions, stress_free_height

    pos, site = lattice_positions(m, n, vacancies=vacancies, R=R, first_row_long=first_row_long)
    H0 = stress_free_height(n, R)
    H = H0 * (1.0 - eps)
    pos[:, 1] *= H / H0
    return pos, site, box_width(m, R), H

def jittered_start(scene, strain, amplitude, seed):
    """The scene's lattice jittered by ``amplitude`` R (uniform per coordinate, numpy seed
    ``seed``), then affinely compressed to ``strain``: returns ``(pos_n2, H)``, unrelaxed."""
    import numpy as np
    from sim.lattice import lattice_positions

    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies)
    pos = pos + amplitude * np.random.default_rng(seed).uniform(-1, 1, pos.shape)
    H = scene.height(strain)
    pos[:, 1] *= H / scene.H0
    return pos, H


# --- force-field references (tests/test_forcefield.py; usable by any test) --------------------
def central_gradient(fun, q, h):
    """Central-difference gradient of the scalar fun at the flat vector q, step h: (len(q),)."""
    import numpy as np

    q = np.asarray(q, dtype=float)
    g = np.empty_like(q)
    for a in range(q.size):
        e = np.zeros_like(q)
        e[a] = h
        g[a] = (fun(q + e) - fun(q - e)) / (2.0 * h)
    return g


def central_jacobian(fun, q, h):
    """Central-difference Jacobian d fun_a / d q_b of the vector fun at q, step h: (len(f), len(q))."""
    import numpy as np

    q = np.asarray(q, dtype=float)
    cols = []
    for b in range(q.size):
        e = np.zeros_like(q)
        e[b] = h
        cols.append((np.asarray(fun(q + e)) - np.asarray(fun(q - e))) / (2.0 * h))
    return np.stack(cols, axis=1)


def reference_hertz(pos_n2, W, H, R, alpha, c_pp, c_pw):
    """Plain-numpy, all-pairs evaluation of the scene's Hertzian energy (SCENE.md), written
    independently of sim.contact / sim.forcefield.

    Returns a dict: energy, f_n2 (N, 2), e_n (N,), virial_22 (2, 2; sum over particles, same
    definition as sim.forcefield), and push = {'left', 'right', 'floor', 'piston'}: the magnitude
    of the normal force the particles exert on each wall (>= 0).
    """
    import numpy as np

    pos = np.asarray(pos_n2, dtype=float)
    n = len(pos)
    f = np.zeros((n, 2))
    e_n = np.zeros(n)
    vir = np.zeros((2, 2))
    energy = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            rij = pos[j] - pos[i]
            r = float(np.hypot(*rij))
            if r < 2.0 * R:
                d = 2.0 * R - r
                u = c_pp * d ** alpha
                energy += u
                e_n[i] += u / 2
                e_n[j] += u / 2
                fij = -(c_pp * alpha * d ** (alpha - 1.0)) * rij / r  # on i, away from j
                f[i] += fij
                f[j] -= fij
                vir += np.outer(rij, fij)
    push = {}
    # (name, coordinate, signed distance h, inward normal sign)
    walls = (("left", 0, pos[:, 0], 1.0), ("right", 0, W - pos[:, 0], -1.0),
             ("floor", 1, pos[:, 1], 1.0), ("piston", 1, H - pos[:, 1], -1.0))
    for name, c, h_n, s in walls:
        d_n = np.clip(R - h_n, 0.0, None)
        u_n = c_pw * d_n ** alpha
        mag_n = c_pw * alpha * d_n ** (alpha - 1.0)
        energy += u_n.sum()
        e_n += u_n
        f[:, c] += s * mag_n
        vir[c, c] += np.sum(-h_n * mag_n)  # r_iw = -s h, f_iw = s mag
        push[name] = float(mag_n.sum())
    return {"energy": energy, "f_n2": f, "e_n": e_n, "virial_22": vir, "push": push}


# --- theory (tests/test_theory_*.py) ------------------------------------------------------------
def sympy_eval(expr, values, digits=30):
    """Evaluate a sympy expression or Matrix at ``values`` ({symbol: float}) with ``digits``
    significant digits; returns a float or a float ndarray of the Matrix's shape. The floats are
    converted exactly (a double is a dyadic rational), so the result is the expression's value at
    exactly the numbers the numeric function received."""
    import numpy as np
    import sympy as sp

    subs = {s: sp.Float(float(v), digits) for s, v in values.items()}
    if isinstance(expr, sp.MatrixBase):
        return np.array([[float(sp.N(e.subs(subs), digits)) for e in row]
                         for row in expr.tolist()], dtype=float)
    return float(sp.N(sp.sympify(expr).subs(subs), digits))


def hertz_lattice_stress(e1_2, e2_2, H_22, alpha=2.5, c=1.0, d0=2.0):
    """Cauchy (virial) stress, tension-positive, of the triangular lattice with lattice vectors
    e1, e2 after the homogeneous deformation F = I + H, with the *nonlinear* Hertz pair force
    F(l) = c alpha (d0 - l)^(alpha - 1) for l < d0 (else 0) on the three bonds e1, e2, e2 - e1:
    sigma = -(1/A) sum_b F(l_b) rho_b rho_b^T / l_b, rho_b = F r_b, A = det[F e1, F e2].
    Written independently of theory.lattice.lattice_moduli (no linearization) for finite differences."""
    import numpy as np

    F = np.eye(2) + np.asarray(H_22, dtype=float)
    e1 = F @ np.asarray(e1_2, dtype=float)
    e2 = F @ np.asarray(e2_2, dtype=float)
    area = e1[0] * e2[1] - e1[1] * e2[0]
    sigma = np.zeros((2, 2))
    for rho in (e1, e2, e2 - e1):
        length = float(np.hypot(*rho))
        overlap = max(d0 - length, 0.0)
        sigma -= c * alpha * overlap ** (alpha - 1.0) * np.outer(rho, rho) / length
    return sigma / area


# --- synthetic analysis results (tests/test_branch_claims.py, tests/test_claims_seeds.py) ---
def bracketed(lo, hi):
    """A bisected event with bracket [lo, hi] and value its midpoint."""
    from validation.analysis.records import EventValue
    return EventValue(0.5 * (lo + hi), (lo, hi))


def synthetic_analysis(scene: dict, **fields):
    """A SceneAnalysis of ``scene`` (a scene dict, only the keys a test reads) with no steps, no
    events and no fits, except the ``fields`` given (``eps_split=bracketed(lo, hi)``, ...)."""
    from validation.analysis.records import SceneAnalysis
    base = dict(scene=scene, scene_key="synthetic", code_version="test", resolution=1e-4, steps=(),
                events={}, reconfigurations=None, eps_symmetry_break=None, eps_split=None,
                eps_vanish=None, eps_instability=None, energy_drop=None, energy_drops=(),
                rows_before=None, rows_after=None, fits=None, story={}, all_minima=True)
    return SceneAnalysis(**(base | fields))


# --- the committed benchmark files (tests/test_bench_records.py, tests/test_benchmarks.py) ---
def committed_bench(stem: str):
    """The record (validation.bench.records.read_bench) of ``report/out/bench/<stem>.json``."""
    import json

    from validation.bench.records import read_bench
    from report.paths import BENCH_DIR
    return read_bench(json.loads((BENCH_DIR / f"{stem}.json").read_text()))


def file_hashes(folder) -> dict:
    """{path relative to ``folder``: sha256} of every file under it (a build's output, compared
    with a rebuild's)."""
    import hashlib
    from pathlib import Path
    folder = Path(folder)
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}
