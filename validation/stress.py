"""Simulated stresses in the linear regime against the continuum theory (paper, Sec. "Stress
analysis of vacancy structure": the uniform solution, the Kirsch field of the hole, the resolved
shear on the glide planes).

Per-particle stress. sigma_i = virial_i / A_i (tension-positive, units of E), with virial_i the
per-particle virial of :mod:`sim.forcefield` (pairs split half and half, wall contacts to their
particle) and one of two areas:

* the Voronoi area bounded by the walls (:func:`voronoi_areas`): the cells partition the box
  exactly, so sum_i sigma_i A_i / (W H) is the mean stress of the box, and the cells next to the
  vacancy absorb the empty site (a cell average over material and void, the continuum meaning);
* the lattice area 2 sqrt(3) R^2 (:data:`LATTICE_AREA`): the stress in the material itself, used
  beside the Voronoi value where the difference matters (wall rows, the first shell of the hole).

Used where: far fields, ring/sector profiles, the Kirsch fit, the maps and the near-core glide
stresses use Voronoi areas; the concentration factor and the far-field ratio are given with both.

Coarse graining. A bin (a set of particles) has the stress sum_i virial_i / sum_i A_i, i.e. the
area-weighted mean of sigma_i; the theory is averaged over the same particles with the same
weights (the Kirsch field evaluated at every particle centre), so simulation and theory are
compared bin by bin. Polar components at particle i use its own angle theta_i about the vacancy
centre (``theory.glide.rotate_stress`` with phi = theta_i). Bins are rings of width
:data:`RING_WIDTH` (one lattice spacing) times three sectors of the angle folded into
[0, 90 deg] by the mirrors x -> -x, y -> -y of the box (edges 22.5 and 67.5 deg, so no lattice
direction of the first shells sits on an edge); sigma_rtheta changes sign under either mirror
and is folded with sign(sin 2 theta), the same for the Kirsch values.

Every function returns plain floats and lists where it builds the result dict (JSON-friendly,
None where a value does not exist, e.g. the Kirsch field inside the fitted hole).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import Voronoi

from sim.forcefield import evaluate
from sim.lattice import centre_site, lattice_positions, site_position
from sim.contact import Law
from sim.neighbours import cell_list_pairs
from sim.protocol import run
from sim.scene import named_scene
from theory.compressed_lattice import box_lattice_state, box_moduli, hertz_force, hertz_stiffness
from theory.lattice_moduli import isotropic_moduli, lattice_tangent
from theory.glide import rotate_stress
from theory.kirsch import kirsch_polar
from theory.passing import passing_strain, passing_stress_over_mu, resolved_shear_over_P
from theory.uniform import uniform_stress

from .defects import find_defects

#: Area per particle of the triangular lattice of spacing 2R: 2 sqrt(3) R^2 (R = 1).
LATTICE_AREA = 2.0 * math.sqrt(3.0)
#: Ring width of the profiles, units of R: one lattice spacing (2R); ring k covers
#: [2k - 1, 2k + 1) R, centred on the k-th shell distance 2k R.
RING_WIDTH = 2.0
#: Sector edges (deg) of the folded angle; the sectors are named by their centres.
SECTOR_EDGES_DEG = (0.0, 22.5, 67.5, 90.0)
SECTOR_NAMES_DEG = (0.0, 45.0, 90.0)
#: The core where continuum theory is not expected to hold: r < 2 spacings (4 R). Rings whose
#: particle-mean radius is below it are left out of the hole-radius fit.
CORE_RADIUS = 4.0
#: Far field of the vacancy lattice: particles at r >= FAR_RADIUS (4 spacings: the Kirsch
#: perturbation ~ a^2 / r^2 is below 1/16 there for a <= 2R) and, for both lattices, at least
#: WALL_CLEARANCE (2 spacings) from every wall (the wall rows carry the wall contacts).
FAR_RADIUS = 8.0
WALL_CLEARANCE = 4.0
#: First shell of the vacancy: the six particles within 3R of its centre (they sit at ~2R).
FIRST_SHELL_RADIUS = 3.0
#: The concentration-factor sector: |theta| < 30 deg about theta = 0 or pi (the two side neighbours).
CONCENTRATION_HALF_ANGLE_DEG = 30.0
#: Bins with fewer particles than this are not reported (never single particles).
MIN_BIN = 3
#: A far field needs at least this many particles.
MIN_FAR = 12
#: Radius (R) of the disc of particles whose coarse-grained stress is taken "at" a dislocation core.
DISLOCATION_DISC = 4.0
#: Strains must be multiples of the protocol's step (to 1e-9) to be recorded by the sweep.
STRAIN_STEP = 1e-3


# ---------------------------------------------------------------- per-particle stress

def _check_box(pos_n2, W, H) -> np.ndarray:
    pos = np.asarray(pos_n2, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2 or len(pos) < 1:
        raise ValueError(f"pos_n2 must have shape (N, 2) with N >= 1, got {pos.shape}")
    for name, v in (("W", W), ("H", H)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite length > 0, got {v!r}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("pos_n2 must be finite")
    if np.any(pos <= 0) or np.any(pos[:, 0] >= W) or np.any(pos[:, 1] >= H):
        raise ValueError(f"pos_n2: every centre must lie strictly inside the box (0, W={W}) x (0, H={H})")
    return pos


def voronoi_areas(pos_n2, W, H) -> np.ndarray:
    """Voronoi cell areas (N,) of the centres inside the box [0, W] x [0, H], bounded by the walls.

    Mirror trick: the points are reflected across the four walls; the bisector between a point
    and its own image is the wall, so every original cell is closed, lies inside the box, and the
    cells partition it (sum = W H to round-off). Centres must lie strictly inside the box.
    Units: R^2.

    >>> import numpy as np
    >>> a = voronoi_areas(np.array([[1.0, 1.0], [3.0, 1.0]]), 4.0, 2.0)
    >>> a.tolist()
    [4.0, 4.0]
    """
    pos = _check_box(pos_n2, W, H)
    n = len(pos)
    x, y = pos[:, 0], pos[:, 1]
    images = [pos, np.column_stack([-x, y]), np.column_stack([2 * W - x, y]),
              np.column_stack([x, -y]), np.column_stack([x, 2 * H - y])]
    vor = Voronoi(np.concatenate(images))
    area = np.empty(n)
    for i in range(n):
        region = vor.regions[vor.point_region[i]]
        if -1 in region or len(region) < 3:
            raise ValueError(f"pos_n2: the Voronoi cell of particle {i} is not closed")
        v = vor.vertices[region]
        ang = np.arctan2(v[:, 1] - y[i], v[:, 0] - x[i])
        v = v[np.argsort(ang)]
        area[i] = 0.5 * abs(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(v[:, 1], np.roll(v[:, 0], -1)))
    return area


def particle_stress(virial_n22, area_n) -> np.ndarray:
    """sigma_i = virial_i / A_i, (N, 2, 2), tension-positive (E when virial is in E R^2, A in R^2).

    ``area_n``: (N,) areas > 0 or one scalar (e.g. LATTICE_AREA).
    """
    v = np.asarray(virial_n22, dtype=np.float64)
    if v.ndim != 3 or v.shape[1:] != (2, 2):
        raise ValueError(f"virial_n22 must have shape (N, 2, 2), got {v.shape}")
    a = np.broadcast_to(np.asarray(area_n, dtype=np.float64), (len(v),))
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError("area_n must be finite and > 0")
    return v / a[:, None, None]


def polar_frame(pos_n2, centre_2):
    """Polar coordinates about ``centre_2``: (r_n (N,) in R, theta_n (N,) in (-pi, pi])."""
    d = np.asarray(pos_n2, dtype=np.float64) - np.asarray(centre_2, dtype=np.float64)
    return np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0])


def to_polar(tensor_n22, theta_n) -> np.ndarray:
    """Tensors (N, 2, 2) in the polar basis at each theta_i: [[rr, r theta], [theta r, theta theta]]
    (the frame rotated by theta_i, ``theory.glide.rotate_stress``)."""
    return rotate_stress(tensor_n22, theta_n)


def folded_sector(theta_n) -> np.ndarray:
    """Sector index (N,) in {0, 1, 2} of the angle folded into [0, 90 deg] (SECTOR_EDGES_DEG)."""
    fold = np.degrees(np.arctan2(np.abs(np.sin(theta_n)), np.abs(np.cos(theta_n))))
    return np.clip(np.searchsorted(SECTOR_EDGES_DEG, fold, side="right") - 1, 0, len(SECTOR_NAMES_DEG) - 1)


def _fold_sign(theta_n):
    """sign(sin 2 theta) (+1 on the axes): folds sigma_rtheta with the two mirrors."""
    s = np.sign(np.sin(2.0 * theta_n))
    return np.where(s == 0, 1.0, s)


def _components(polar_n22, theta_n):
    """(rr, thth, folded r theta) columns (N, 3) of polar tensors."""
    return np.column_stack([polar_n22[:, 0, 0], polar_n22[:, 1, 1],
                            _fold_sign(theta_n) * polar_n22[:, 0, 1]])


def bin_stress(virial_n22, area_n, mask) -> tuple[np.ndarray, np.ndarray, int]:
    """Coarse-grained stress of the particles in ``mask``: (sum virial / sum area (2, 2),
    std of the per-particle sigma_i = virial_i / A_i over the bin (2, 2), count)."""
    mask = np.asarray(mask, dtype=bool)
    v = np.asarray(virial_n22)[mask]
    a = np.asarray(area_n)[mask]
    if len(v) == 0:
        raise ValueError("mask selects no particle")
    sig = v / a[:, None, None]
    return v.sum(axis=0) / a.sum(), sig.std(axis=0), int(mask.sum())


# ---------------------------------------------------------------- states

def relaxed_states(scene, strains) -> list[dict]:
    """Relaxed states of ``scene`` at the given strains along the quasi-static protocol
    (:func:`sim.protocol.run` with steps of STRAIN_STEP up to max(strains), recording positions
    and virials). Each: strain, H, pos_n2 (N, 2), virial_n22 (N, 2, 2), piston_force, fmax."""
    strains = [float(e) for e in strains]
    k_of = []
    for e in strains:
        k = int(round(e / STRAIN_STEP))
        if not (0 < e < 0.5 and abs(k * STRAIN_STEP - e) < 1e-9):
            raise ValueError(f"strains must be positive multiples of {STRAIN_STEP} below 0.5, got {e!r}")
        k_of.append(k)
    sc = scene.replace(strain_step=STRAIN_STEP, strain_max=max(k_of) * STRAIN_STEP, stop="strain_max",
                       observables=("positions", "virial"))
    state = run(sc)
    steps = {s.step: s for s in state.steps}
    frames = {f.step: f for f in state.frames}
    out = []
    for e, k in zip(strains, k_of):
        s, f = steps[k], frames[k]
        out.append(dict(strain=e, H=s.H, pos_n2=f.pos_n2, virial_n22=f.virial_n22,
                        piston_force=s.piston_force, fmax=s.fmax))
    return out


def affine_state(scene, strain) -> dict:
    """The perfect (or vacancy) lattice of ``scene`` mapped affinely y -> y (1 - strain), not
    relaxed, with its virials (same keys as :func:`relaxed_states`; fmax of the affine state)."""
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    H = scene.height(strain)
    pos[:, 1] *= H / scene.H0
    law = Law.from_scene(scene)
    i_p, j_p = cell_list_pairs(pos, scene.W, H, 2 * scene.R + scene.skin)
    ev = evaluate(pos, i_p, j_p, scene.W, H, *law.args(), virial=True)
    return dict(strain=float(strain), H=H, pos_n2=pos, virial_n22=np.array(ev.virial_n22),
                piston_force=ev.piston_force, fmax=float(np.max(np.hypot(*ev.f_n2.T))))


def _far_mask(pos_n2, W, H, centre_2=None, far_radius=FAR_RADIUS):
    """Particles >= WALL_CLEARANCE from every wall and, with a centre, >= far_radius from it."""
    x, y = pos_n2[:, 0], pos_n2[:, 1]
    mask = (np.minimum(x, W - x) >= WALL_CLEARANCE) & (np.minimum(y, H - y) >= WALL_CLEARANCE)
    if centre_2 is not None:
        mask &= np.hypot(*(pos_n2 - centre_2).T) >= far_radius
    if mask.sum() < MIN_FAR:
        raise ValueError(f"far_radius: only {int(mask.sum())} far-field particles (need {MIN_FAR}); "
                         f"use a larger box or a smaller far_radius (got {far_radius})")
    return mask


def vacancy_centre(scene, pos_n2, H) -> np.ndarray:
    """Centre (2,) of the hole: the mean of the first-shell particles (within FIRST_SHELL_RADIUS of
    the centre site mapped affinely to the height H). Units of R."""
    k, j = centre_site(scene.m, scene.n, scene.first_row_long, scene.R)
    x0, y0 = site_position(k, j, scene.m, scene.R, scene.first_row_long)
    site = np.array([x0, y0 * H / scene.H0])
    near = np.hypot(*(pos_n2 - site).T) < FIRST_SHELL_RADIUS
    if near.sum() < 3:
        raise ValueError("no first shell found around the centre site")
    return pos_n2[near].mean(axis=0)


# ---------------------------------------------------------------- far field

def far_field(state: dict, W, centre_2=None, far_radius=FAR_RADIUS) -> dict:
    """Far-field stress of one state: particles >= WALL_CLEARANCE from the walls and, if a vacancy
    ``centre_2`` is given, >= ``far_radius`` (R) from it (Voronoi areas); at least MIN_FAR of
    them, else ValueError. Returns floats: sxx, syy, sxy
    (sum virial / sum area), their spreads sxx_std, syy_std, sxy_std (std over the particles),
    ratio = sxx / syy with ratio_err (the spreads propagated; the ratio is the same with the
    lattice area), syy_lattice (mean virial_yy / LATTICE_AREA), n; the box means box_sxx, box_syy,
    box_ratio (all particles: sum virial / (W H)); P = piston_force / W and syy_over_P = -syy / P."""
    pos, vir, H = state["pos_n2"], state["virial_n22"], state["H"]
    area = voronoi_areas(pos, W, H)
    mask = _far_mask(pos, W, H, centre_2, far_radius)
    s, sd, n = bin_stress(vir, area, mask)
    ratio = s[0, 0] / s[1, 1]
    err = abs(ratio) * math.hypot(sd[0, 0] / s[0, 0], sd[1, 1] / s[1, 1])
    total = vir.sum(axis=0) / (W * H)
    P = float(state["piston_force"] / W)
    return dict(sxx=float(s[0, 0]), syy=float(s[1, 1]), sxy=float(s[0, 1]),
                sxx_std=float(sd[0, 0]), syy_std=float(sd[1, 1]), sxy_std=float(sd[0, 1]),
                ratio=float(ratio), ratio_err=float(err),
                syy_lattice=float(vir[mask, 1, 1].mean() / LATTICE_AREA), n=n,
                box_sxx=float(total[0, 0]), box_syy=float(total[1, 1]),
                box_ratio=float(total[0, 0] / total[1, 1]), P=P, syy_over_P=float(-s[1, 1] / P))


def contact_families(state: dict, W, law: Law, centre_2=None, far_radius=FAR_RADIUS) -> dict | None:
    """The three contact families of the far-field particles (both ends in the far-field set of
    :func:`far_field`): horizontal (bond angle within 30 deg of 0), +60 and +120 deg. Per family
    the mean Hertz force and stiffness over its neighbour pairs (r < 2.1 R; pairs out of contact
    count 0; ``theory.compressed_lattice.hertz_force`` / ``hertz_stiffness`` with c = c_pp), the
    share of the pair virial_xx carried by the horizontal contacts, and the incremental tangent of
    that bond state (``theory.lattice_moduli.lattice_tangent`` with the mean bond vectors):
    anisotropy C_xxxx / C_yyyy (1 for an isotropic solid), lateral ratio C_xxyy / C_yyyy and the
    isotropic projection's nu. None when a family has no pair in the far field (small boxes)."""
    pos, H = state["pos_n2"], state["H"]
    mask = _far_mask(pos, W, H, centre_2, far_radius)
    i_p, j_p = cell_list_pairs(pos, W, H, 2.1 * law.R)
    keep = mask[i_p] & mask[j_p]
    d = pos[j_p[keep]] - pos[i_p[keep]]
    d = np.where(((d[:, 1] < 0) | ((d[:, 1] == 0) & (d[:, 0] < 0)))[:, None], -d, d)  # upper half
    r = np.hypot(d[:, 0], d[:, 1])
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))          # in [0, 180)
    fam = np.where((ang < 30) | (ang >= 150), 0, np.where(ang < 90, 1, 2))
    overlap = np.clip(2.0 * law.R - r, 0.0, None)
    F = hertz_force(overlap, law.c_pp, law.alpha)
    K = hertz_stiffness(overlap, law.c_pp, law.alpha)
    d = np.where(((fam == 0) & (d[:, 0] < 0))[:, None], -d, d)  # horizontal bonds along +x
    if any(not np.any(fam == q) for q in range(3)):
        return None
    f3 = np.array([F[fam == q].mean() for q in range(3)])
    k3 = np.array([K[fam == q].mean() for q in range(3)])
    e1 = d[fam == 0].mean(axis=0)
    e2 = d[fam == 1].mean(axis=0)
    C = lattice_tangent(e1, e2, f3, k3)
    wxx = F * d[:, 0] ** 2 / np.where(r > 0, r, 1.0)
    return dict(force=f3.tolist(), stiffness=k3.tolist(),
                force_ratio_h=float(f3[0] / f3[1:].mean()), stiffness_ratio_h=float(k3[0] / k3[1:].mean()),
                xx_share_h=float(wxx[fam == 0].sum() / wxx.sum()),
                anisotropy=float(C[0, 0, 0, 0] / C[1, 1, 1, 1]),
                lateral_ratio=float(C[0, 0, 1, 1] / C[1, 1, 1, 1]),
                nu_iso=float(isotropic_moduli(C)[2]), n_pairs=int(keep.sum()))


def mean_stress_check(state: dict, W) -> dict:
    """The box mean of sigma_yy against the piston pressure: Voronoi (sum sigma_i A_i / sum A_i =
    sum virial / (W H)) and lattice-area (mean of virial_yy / LATTICE_AREA) means, -P, the area
    sum against W H, and the equilibrium bound N fmax / W on |mean sigma_yy + P| (the virial
    theorem: sum virial_yy = -H F_piston - sum y_i f_iy, |y_i| < H)."""
    pos, vir, H = state["pos_n2"], state["virial_n22"], state["H"]
    area = voronoi_areas(pos, W, H)
    sig = particle_stress(vir, area)
    mean_v = float((sig[:, 1, 1] * area).sum() / area.sum())
    mean_l = float(particle_stress(vir, LATTICE_AREA)[:, 1, 1].mean())
    P = float(state["piston_force"] / W)
    return dict(strain=state["strain"], P=P, syy_mean_voronoi=mean_v, syy_mean_lattice=mean_l,
                rel_err_voronoi=abs(mean_v + P) / P, rel_err_lattice=abs(mean_l + P) / P,
                area_sum=float(area.sum()), box_area=float(W * H),
                bound=float(len(pos) * state["fmax"] / W))


# ---------------------------------------------------------------- around the vacancy

def _kirsch_n22(r_n, theta_n, a, P1, P2):
    """Kirsch polar tensors (N, 2, 2) at the particles, NaN for r < a (inside the hole)."""
    out = np.full((len(r_n), 2, 2), np.nan)
    ok = r_n >= a
    if ok.any():
        out[ok] = kirsch_polar(r_n[ok], theta_n[ok], a, P1, P2)
    return out


def ring_profiles(pos_n2, virial_n22, area_n, centre_2, W, H) -> dict:
    """Ring x sector bins (see module docstring) of the polar stresses about ``centre_2``.

    Returns arrays: ring (B,), sector (B,), r_mean (B,) (area-weighted particle radius), n (B,),
    sim (B, 3) = (rr, thth, folded r theta) = sum virial / sum area, std (B, 3) of the
    per-particle values, wall (B,) bool: the bin holds a particle within WALL_CLEARANCE / 2 (one
    spacing) of a wall, i.e. a wall row; and the per-bin particle index lists ``members``. Bins
    with fewer than MIN_BIN particles are dropped. Rings run out to the nearest wall.
    """
    r, th = polar_frame(pos_n2, centre_2)
    r_max = min(centre_2[0], W - centre_2[0], centre_2[1], H - centre_2[1])
    wall_dist = np.minimum.reduce([pos_n2[:, 0], W - pos_n2[:, 0], pos_n2[:, 1], H - pos_n2[:, 1]])
    comp_v = _components(to_polar(virial_n22, th), th)
    ring = np.floor((r + 0.5 * RING_WIDTH) / RING_WIDTH).astype(int)
    sector = folded_sector(th)
    out = dict(ring=[], sector=[], r_mean=[], n=[], sim=[], std=[], wall=[], members=[])
    for k in range(1, int((r_max + 0.5 * RING_WIDTH) / RING_WIDTH) + 1):
        for s in range(len(SECTOR_NAMES_DEG)):
            idx = np.flatnonzero((ring == k) & (sector == s))
            if len(idx) < MIN_BIN:
                continue
            a = area_n[idx]
            out["ring"].append(k)
            out["sector"].append(s)
            out["r_mean"].append(float((r[idx] * a).sum() / a.sum()))
            out["n"].append(len(idx))
            out["sim"].append(comp_v[idx].sum(axis=0) / a.sum())
            out["std"].append((comp_v[idx] / a[:, None]).std(axis=0))
            out["wall"].append(bool(wall_dist[idx].min() < 0.5 * WALL_CLEARANCE))
            out["members"].append(idx)
    out["wall"] = np.array(out["wall"], dtype=bool)
    for key in ("ring", "sector", "n"):
        out[key] = np.array(out[key], dtype=int)
    for key in ("r_mean", "sim", "std"):
        out[key] = np.array(out[key], dtype=float)
    return out


def kirsch_profiles(bins, pos_n2, area_n, centre_2, a, P1, P2) -> np.ndarray:
    """The Kirsch field averaged like the simulation over each bin of ``bins`` (B, 3); a row is
    NaN when a particle of the bin lies inside the hole (r < a)."""
    r, th = polar_frame(pos_n2, centre_2)
    comp = _components(_kirsch_n22(r, th, a, P1, P2), th)
    out = np.empty((len(bins["members"]), 3))
    for b, idx in enumerate(bins["members"]):
        w = area_n[idx]
        out[b] = (comp[idx] * w[:, None]).sum(axis=0) / w.sum()
    return out


def fit_hole_radius(bins, pos_n2, area_n, centre_2, P1, P2, r_min=CORE_RADIUS) -> dict:
    """Least-squares hole radius a: minimizes the sum over the bins with r_mean >= r_min that hold
    no wall row of the squared (simulation - Kirsch(a)) over the three polar components, loads
    P1, P2 fixed. Returns a, a_err (sqrt(s^2 / J^T J), s^2 = RSS / (n_res - 1): the scatter of the
    residuals, which here is systematic, not noise), rms residual (and over P2), n_res."""
    use = (bins["r_mean"] >= r_min) & ~bins["wall"]
    if use.sum() < 2:
        raise ValueError("r_min leaves fewer than two bins for the hole-radius fit")
    sub = {"members": [m for m, u in zip(bins["members"], use) if u]}
    target = bins["sim"][use].ravel()
    r_all, _ = polar_frame(pos_n2, centre_2)
    a_max = 0.999 * min(float(r_all[idx].min()) for idx in sub["members"])

    scale = abs(P2) if P2 != 0 else 1.0

    def resid(p):  # in units of P2, so the solver's tolerances are relative ones
        return (kirsch_profiles(sub, pos_n2, area_n, centre_2, p[0], P1, P2).ravel() - target) / scale

    fit = least_squares(resid, x0=[0.5 * a_max], bounds=([1e-3], [a_max]), x_scale=[1.0],
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    res = fit.fun
    dof = max(len(res) - 1, 1)
    jtj = float(fit.jac[:, 0] @ fit.jac[:, 0])
    s2 = float(res @ res) / dof
    return dict(a=float(fit.x[0]), a_err=float(math.sqrt(s2 / jtj)) if jtj > 0 else math.inf,
                rms=float(math.sqrt(np.mean(res**2)) * scale), rms_over_P2=float(math.sqrt(np.mean(res**2))),
                n_res=int(len(res)), at_bound=bool(fit.active_mask[0] != 0))


def concentration_factor(pos_n2, virial_n22, area_n, centre_2, syy_far, syy_far_std,
                         kirsch_a=()) -> dict:
    """sigma_thth of the first shell in the sectors |theta| < 30 deg about 0 and pi, over the far
    sigma_yy (Kirsch: 3 - nu at the hole edge). Voronoi (sum virial / sum area) and lattice-area
    values, errors from the spreads (the sector particles' and the far field's std) propagated;
    ``kirsch_a``: (a, P1, P2) tuples for which the Kirsch value over the same particles is given
    (None when a particle is inside the hole)."""
    r, th = polar_frame(pos_n2, centre_2)
    half = math.radians(CONCENTRATION_HALF_ANGLE_DEG)
    sel = (r < FIRST_SHELL_RADIUS) & (np.abs(np.sin(th)) < math.sin(half))
    if sel.sum() == 0:
        raise ValueError("no first-shell particle in the concentration sector")
    tt = to_polar(virial_n22[sel], th[sel])[:, 1, 1]
    a = area_n[sel]
    s_v = tt.sum() / a.sum()
    s_l = tt.mean() / LATTICE_AREA
    sd_v = (tt / a).std()
    sd_l = (tt / LATTICE_AREA).std()

    def ratio(s, sd):
        cf = s / syy_far
        return float(cf), float(abs(cf) * math.hypot(sd / s, syy_far_std / syy_far))
    cf_v, err_v = ratio(s_v, sd_v)
    cf_l, err_l = ratio(s_l, sd_l)
    kir = []
    for (aa, P1, P2) in kirsch_a:
        k = _kirsch_n22(r[sel], th[sel], aa, P1, P2)[:, 1, 1]
        kir.append(None if np.any(np.isnan(k)) else float((k * a).sum() / a.sum() / -P2))
    return dict(voronoi=cf_v, voronoi_err=err_v, lattice=cf_l, lattice_err=err_l,
                n=int(sel.sum()), r_mean=float(r[sel].mean()), kirsch=kir)


# ---------------------------------------------------------------- glide planes

def glide_stresses(scene, pos_n2, virial_n22, area_n, H, P, sigma_far_22, nu, kirsch_args) -> list:
    """For each dislocation (5-7 pair with b != 0, ``find_defects(mapping="bond")``: the open
    hole's pairs read b = 0 with the lattice mapping): the coarse-grained stress of the particles
    within DISLOCATION_DISC of the core rotated into its glide frame (phi = angle of b), the
    measured far field and the Kirsch field at the core (``kirsch_args`` = (centre, a, P1, P2))
    rotated the same way, and the theory's signed sigma_x'y' of the uniform box stress at that
    phi (magnitude sqrt(3)(1 - nu) P / 4; paper, the equation for sigma_x'y'). tau_core_std is
    the spread of the particles' sigma_x'y' in the disc. Stresses in E, positions in R."""
    d = find_defects(pos_n2, scene.W, H, scene.R, mapping="bond")
    centre, a, P1, P2 = kirsch_args
    out = []
    for dis in d.dislocations:
        if dis.b_magnitude <= 0:
            continue
        phi = dis.angle
        near = np.hypot(*(pos_n2 - dis.position_2).T) < DISLOCATION_DISC
        s, _, n = bin_stress(virial_n22, area_n, near)
        g_core = rotate_stress(s, phi)
        spread = float(rotate_stress(particle_stress(virial_n22[near], area_n[near]), phi)[:, 0, 1].std())
        g_far = rotate_stress(sigma_far_22, phi)
        g_th = rotate_stress(uniform_stress(P, nu), phi)
        rk, tk = polar_frame(dis.position_2[None, :], centre)
        kp = _kirsch_n22(rk, tk, a, P1, P2)[0]
        # polar -> Cartesian is the rotation by -theta; then into the glide frame
        g_k = None if np.isnan(kp).any() else float(
            rotate_stress(rotate_stress(kp, -tk[0]), phi)[0, 1])
        out.append(dict(position=[float(v) for v in dis.position_2], angle_deg=math.degrees(phi),
                        r_from_centre=float(rk[0]), n=n,
                        tau_core=float(g_core[0, 1]), tau_core_std=spread,
                        sigma_core_glide=g_core.tolist(), tau_far=float(g_far[0, 1]),
                        tau_kirsch=g_k, tau_theory=float(g_th[0, 1]),
                        tau_theory_abs=float(resolved_shear_over_P(nu) * P)))
    return out


def load_before(steps, eps_lo, eps, W) -> float:
    """P = piston_force / W at strain ``eps`` on the branch before an event bracketed from below by
    ``eps_lo``: linear through the last two recorded steps with strain <= eps_lo (extrapolated;
    interpolating across the event would mix in the load after a drop). ``steps``: rows with
    "strain" and "piston_force"."""
    pts = sorted((float(r["strain"]), float(r["piston_force"])) for r in steps
                 if r.get("piston_force") is not None and float(r["strain"]) <= eps_lo + 1e-12)
    if len(pts) < 2:
        raise ValueError("steps: need two recorded steps before the event to read its load")
    (e0, f0), (e1, f1) = pts[-2], pts[-1]
    return (f1 + (f1 - f0) / (e1 - e0) * (eps - e1)) / W


def critical_load(critical: dict, scene, nu, c_pp) -> dict:
    """The load at eps_split and eps_vanish of an ``analyse_scene`` result (:func:`load_before`)
    against the passing estimate P_c = tau_P / (|tau| / P) = mu / (2 sqrt(3) pi (1 - nu)^2) (h = b)
    with tau_P = mu b / (8 pi (1 - nu) h) and |tau| / P = sqrt(3)(1 - nu)/4 (``theory.passing``),
    mu the incremental shear modulus of the pre-compressed Hertz lattice at that strain
    (``theory.compressed_lattice.box_moduli``, in units of c per R, times the pair prefactor
    ``c_pp``); and the strains against the passing strain. Stresses in E."""
    out = dict(passing_strain=float(passing_strain(nu)))
    for key in ("eps_split", "eps_vanish"):
        ev = critical.get(key)
        if not ev:
            out[key] = None
            continue
        eps = float(ev["value"])
        P = load_before(critical["steps"], float(ev["bracket"][0]), eps, scene.W)
        mu = c_pp * float(box_moduli(eps, scene.alpha)["mu"])
        tau_p = float(passing_stress_over_mu(nu)) * mu
        P_c = tau_p / float(resolved_shear_over_P(nu))
        out[key] = dict(strain=eps, P=P, tau=float(resolved_shear_over_P(nu)) * P, mu_lattice=mu,
                        tau_passing=tau_p, P_passing=P_c, P_over_P_passing=P / P_c,
                        strain_over_passing=eps / out["passing_strain"])
    return out


# ---------------------------------------------------------------- the analysis

def _lst(a):
    """Array -> (nested) list of floats with NaN as None (JSON has no NaN)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        v = float(arr)
        return v if math.isfinite(v) else None
    return [_lst(row) for row in arr]


def stress_analysis(m=20, n=19, strains=(0.002, 0.005, 0.01), *, nu_theory=1.0 / 3.0,
                    map_strain=0.005, far_radius=FAR_RADIUS, critical=None) -> dict:
    """Simulated stresses of the perfect and the one-point-vacancy lattice (m x n, the paper's
    Hertz law) at small strains against the theory (paper, Sec. "Stress analysis of vacancy
    structure"). JSON-friendly dict (floats, lists, None).

    Keys: ``params``; ``far_field``: per strain, the perfect and the vacancy lattice
    (:func:`far_field`), the affine ratio 1/(3 (1 - eps)^2), the lattice theory
    (``box_moduli``: lateral_ratio, nu) and the mean-stress checks (:func:`mean_stress_check`);
    ``incremental_ratio``: d sigma_xx / d sigma_yy between consecutive strains (far fields);
    ``vacancy`` at ``map_strain`` (a multiple of 1e-3 among or besides ``strains``): centre, loads
    P1 = -sigma_xx_far, P2 = -sigma_yy_far (vacancy lattice), the ring/sector ``profiles`` with
    the Kirsch values for the fitted a, a = R and a = 2R, the fit, per-ring residuals, the
    ``concentration`` factor, the ``glide`` stresses at the dislocations and the ``maps``
    (per-particle positions relative to the centre, Cartesian and polar stresses, Kirsch at the
    fitted a); ``critical`` when an ``analyse_scene`` result is passed (:func:`critical_load`).
    nu_theory in (-1, 1) is the Poisson ratio of the theory curves; ``far_radius`` (R) the
    distance from the vacancy beyond which its lattice counts as far field (smaller boxes than the
    paper's need less than the default 8 R).
    """
    if not -1.0 < float(nu_theory) < 1.0:
        raise ValueError(f"nu_theory must lie in (-1, 1), got {nu_theory!r}")
    strains = tuple(sorted(float(e) for e in strains))
    if len(strains) < 1:
        raise ValueError("strains must hold at least one strain")
    all_strains = tuple(sorted(set(strains) | {float(map_strain)}))
    perfect = named_scene("perfect", m=m, n=n)
    vac = named_scene("one-point", m=m, n=n)
    W = perfect.W
    st_p = {s["strain"]: s for s in relaxed_states(perfect, all_strains)}
    st_v = {s["strain"]: s for s in relaxed_states(vac, all_strains)}
    law = Law.from_scene(vac)

    far = []
    for e in strains:
        sv = st_v[e]
        c = vacancy_centre(vac, sv["pos_n2"], sv["H"])
        bm = box_moduli(e, perfect.alpha)
        C_aff = lattice_tangent(*box_lattice_state(e, perfect.alpha))
        far.append(dict(strain=e, perfect=far_field(st_p[e], W), vacancy=far_field(sv, W, c, far_radius),
                        affine_ratio=1.0 / (3.0 * (1.0 - e) ** 2),
                        lattice_lateral_ratio=float(bm["lateral_ratio"]), lattice_nu=float(bm["nu"]),
                        affine_anisotropy=float(C_aff[0, 0, 0, 0] / C_aff[1, 1, 1, 1]),
                        contacts_perfect=contact_families(st_p[e], W, law),
                        contacts_vacancy=contact_families(sv, W, law, c, far_radius),
                        mean_perfect=mean_stress_check(st_p[e], W),
                        mean_vacancy=mean_stress_check(sv, W)))
    incr = []
    for f0, f1 in zip(far[:-1], far[1:]):
        row = dict(strain_lo=f0["strain"], strain_hi=f1["strain"])
        for lat in ("perfect", "vacancy"):
            d_xx = f1[lat]["sxx"] - f0[lat]["sxx"]
            d_yy = f1[lat]["syy"] - f0[lat]["syy"]
            row[lat] = d_xx / d_yy
        incr.append(row)

    # -- around the vacancy at the map strain
    sv = st_v[float(map_strain)]
    pos, vir, H = sv["pos_n2"], sv["virial_n22"], sv["H"]
    centre = vacancy_centre(vac, pos, H)
    area = voronoi_areas(pos, W, H)
    ff = far_field(sv, W, centre, far_radius)
    P1, P2 = -ff["sxx"], -ff["syy"]
    bins = ring_profiles(pos, vir, area, centre, W, H)
    fit = fit_hole_radius(bins, pos, area, centre, P1, P2)
    a_fit = fit["a"]
    k_fit = kirsch_profiles(bins, pos, area, centre, a_fit, P1, P2)
    k_a1 = kirsch_profiles(bins, pos, area, centre, 1.0 * vac.R, P1, P2)
    k_a2 = kirsch_profiles(bins, pos, area, centre, 2.0 * vac.R, P1, P2)
    ring_res = []
    for k in np.unique(bins["ring"]):
        sel = np.flatnonzero(bins["ring"] == k)
        row = dict(ring=int(k), r_mean=float(bins["r_mean"][sel].mean()),
                   core=bool(bins["r_mean"][sel].mean() < CORE_RADIUS), wall=bool(bins["wall"][sel].any()))
        for key, kv in (("fit", k_fit), ("a1", k_a1), ("a2", k_a2)):
            d = bins["sim"][sel] - kv[sel]
            d = d[np.isfinite(d)]
            rms = float(math.sqrt(np.mean(d**2))) if d.size else None
            row[f"rms_{key}"] = rms
            row[f"rms_{key}_over_P2"] = rms / P2 if rms is not None else None
        ring_res.append(row)
    conc = concentration_factor(pos, vir, area, centre, ff["syy"], ff["syy_std"],
                                kirsch_a=((a_fit, P1, P2), (1.0, P1, P2), (2.0, P1, P2)))
    conc.update(theory=3.0 - nu_theory, kirsch_fit=conc["kirsch"][0], kirsch_a1=conc["kirsch"][1],
                kirsch_a2=conc["kirsch"][2])
    del conc["kirsch"]
    P = sv["piston_force"] / W
    sigma_far = np.array([[ff["sxx"], ff["sxy"]], [ff["sxy"], ff["syy"]]])
    glide = glide_stresses(vac, pos, vir, area, H, P, sigma_far, nu_theory, (centre, a_fit, P1, P2))

    r, th = polar_frame(pos, centre)
    sig = particle_stress(vir, area)
    pol = to_polar(sig, th)
    kir = _kirsch_n22(r, th, a_fit, P1, P2)
    maps = dict(strain=float(map_strain), x=_lst(pos[:, 0] - centre[0]), y=_lst(pos[:, 1] - centre[1]),
                sxx=_lst(sig[:, 0, 0]), syy=_lst(sig[:, 1, 1]), sxy=_lst(sig[:, 0, 1]),
                srr=_lst(pol[:, 0, 0]), stt=_lst(pol[:, 1, 1]), srt=_lst(pol[:, 0, 1]),
                kirsch_srr=_lst(kir[:, 0, 0]), kirsch_stt=_lst(kir[:, 1, 1]),
                kirsch_srt=_lst(kir[:, 0, 1]), box=[float(-centre[0]), float(W - centre[0]),
                                                    float(-centre[1]), float(H - centre[1])])
    profiles = dict(ring=bins["ring"].tolist(), sector_deg=[SECTOR_NAMES_DEG[s] for s in bins["sector"]],
                    r_mean=_lst(bins["r_mean"]), n=bins["n"].tolist(), wall=bins["wall"].tolist(),
                    sim=_lst(bins["sim"]), std=_lst(bins["std"]), kirsch_fit=_lst(k_fit),
                    kirsch_a1=_lst(k_a1), kirsch_a2=_lst(k_a2), components=["rr", "thth", "rth_folded"])
    vacancy = dict(strain=float(map_strain), centre=_lst(centre), P=float(P), P1=P1, P2=P2,
                   far_field=ff, profiles=profiles, fit=fit,
                   ring_residuals=ring_res, concentration=conc, glide=glide, maps=maps)
    result = dict(
        params=dict(m=int(m), n=int(n), strains=list(strains), nu_theory=float(nu_theory),
                    alpha=float(vac.alpha), ring_width=RING_WIDTH, sector_edges_deg=list(SECTOR_EDGES_DEG),
                    core_radius=CORE_RADIUS, far_radius=float(far_radius), wall_clearance=WALL_CLEARANCE,
                    dislocation_disc=DISLOCATION_DISC, lattice_area=LATTICE_AREA,
                    W=float(W), H0=float(vac.H0), n_particles_perfect=perfect.n_particles,
                    n_particles_vacancy=vac.n_particles, side_wall_factor=m / (m - 1.0)),
        far_field=far, incremental_ratio=incr, vacancy=vacancy,
        critical=critical_load(critical, vac, nu_theory, law.c_pp) if critical else None)
    return result
