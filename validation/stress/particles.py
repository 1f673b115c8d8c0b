"""Per-particle stresses of a relaxed packing and their coarse graining (paper, Sec. "Stress
analysis of vacancy structure"): Voronoi areas bounded by the walls, the far field, the contact
families and their tangent, the mean-stress check, and the ring x sector bins about a hole.

Per-particle stress. sigma_i = virial_i / A_i (tension-positive, units of E), with virial_i the
per-particle virial of :mod:`sim.forcefield` (pairs split half and half, wall contacts to their
particle) and one of two areas:

* the Voronoi area bounded by the walls (:func:`voronoi_areas`): the cells partition the box
  exactly, so sum_i sigma_i A_i / (W H) is the mean stress of the box, and the cells next to the
  vacancy absorb the empty site (a cell average over material and void, the continuum meaning);
* the lattice area 2 sqrt(3) R^2 (:data:`LATTICE_AREA`): the stress in the material itself, used
  beside the Voronoi value where the difference matters (wall rows, the first shell of the hole).

Coarse graining. A bin (a set of particles) has the stress sum_i virial_i / sum_i A_i, i.e. the
area-weighted mean of sigma_i; a theory is averaged over the same particles with the same
weights (:func:`field_profiles`), so simulation and theory are compared bin by bin. Polar
components at particle i use its own angle theta_i about the vacancy centre
(``theory.dislocation.glide.rotate_stress`` with phi = theta_i). Bins are rings of width :data:`RING_WIDTH`
(one lattice spacing) times three sectors of the angle folded into [0, 90 deg] by the mirrors
x -> -x, y -> -y of the box (edges 22.5 and 67.5 deg, so no lattice direction of the first shells
sits on an edge); sigma_rtheta changes sign under either mirror and is folded with
sign(sin 2 theta), the same for the theory values.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import Voronoi

from sim.contact import Law
from sim.neighbours import cell_list_pairs
from theory.lattice.compressed_lattice import hertz_force, hertz_stiffness
from theory.dislocation.glide import rotate_stress
from theory.lattice.lattice_moduli import isotropic_moduli, lattice_tangent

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
    (the frame rotated by theta_i, ``theory.dislocation.glide.rotate_stress``)."""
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
    count 0; ``theory.lattice.compressed_lattice.hertz_force`` / ``hertz_stiffness`` with c = c_pp), the
    share of the pair virial_xx carried by the horizontal contacts, and the incremental tangent of
    that bond state (``theory.lattice.lattice_moduli.lattice_tangent`` with the mean bond vectors):
    anisotropy C_xxxx / C_yyyy (1 for an isotropic solid), lateral ratio C_xxyy / C_yyyy and the
    isotropic projection's nu, and the tangent itself (``tangent``, C_ijkl as nested lists, units of
    c_pp / R). None when a family has no pair in the far field (small boxes)."""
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
                nu_iso=float(isotropic_moduli(C)[2]), n_pairs=int(keep.sum()), tangent=C.tolist())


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


# ---------------------------------------------------------------- bins about a hole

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



def field_profiles(bins, theory_n22, theta_n, area_n) -> np.ndarray:
    """A theory's polar tensors at the particles (N, 2, 2; NaN where it does not exist, e.g. inside
    the hole) averaged like the simulation over each bin of :func:`ring_profiles`: (B, 3) columns
    (rr, thth, folded r theta), area-weighted; a row is NaN when one of its particles is NaN."""
    comp = _components(theory_n22, theta_n)
    out = np.empty((len(bins["members"]), 3))
    for b, idx in enumerate(bins["members"]):
        w = area_n[idx]
        out[b] = (comp[idx] * w[:, None]).sum(axis=0) / w.sum()
    return out


def json_floats(a):
    """Array -> (nested) list of floats with NaN as None (JSON has no NaN)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        v = float(arr)
        return v if math.isfinite(v) else None
    return [json_floats(row) for row in arr]
