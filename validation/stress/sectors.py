"""The Kirsch and anisotropic-hole comparison by sectors centred on the lattice's directions.

validation.stress.particles bins the stresses about the vacancy in three sectors of the folded
angle (edges 22.5 and 67.5 deg, centred on 0, 45 and 90 deg). The relaxed packing's tangent has
characteristics near +-60 deg (section 7 of the report: the X of force chains), and a 45-degree
sector straddles them. Here the same rings (one spacing wide) are cut into sectors centred on
0, 30, 60 and 90 deg (edges 15, 45, 75 deg): the 60-degree sector holds the glide lines and the
inclined bonds, the 30-degree one the directions between them. For Kirsch and for the
anisotropic hole with the vacancy far-field tangent, each with its own fitted radius (fitted on
these bins, like validation.stress.linear_regime does on its own), per sector: the mean signed residual
(simulation - theory) / P2 of sigma_rr, sigma_thth and the folded sigma_rtheta and their rms,
over the bins outside the core (r >= 4 R) that hold no wall row; the 45-degree sectors beside it
for comparison. Stresses tension-positive, in units of the far-field load P2.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.contact import Law
from sim.scene import named_scene
from sim.version import code_version

from ..record import Record, write_json
from .anisotropic import anisotropic_field, measured_tangents, symmetric_stiffness
from .hole_fit import fit_hole_radius, hole_profiles, kirsch_field
from .particles import (CORE_RADIUS, FAR_RADIUS, MIN_BIN, RING_WIDTH, WALL_CLEARANCE,
                              _components, far_field, polar_frame, to_polar, voronoi_areas)
from .linear_regime import relaxed_states, vacancy_centre

#: sector edges (deg, folded angle) centred on 0, 30, 60, 90 deg and on 0, 45, 90 deg
EDGES_30 = (0.0, 15.0, 45.0, 75.0, 90.0)
EDGES_45 = (0.0, 22.5, 67.5, 90.0)
COMPONENTS = ("rr", "thth", "rth")


def sector_index(theta_n, edges) -> np.ndarray:
    """Sector index (N,) of the angle folded into [0, 90] deg by the box's mirrors."""
    fold = np.degrees(np.arctan2(np.abs(np.sin(theta_n)), np.abs(np.cos(theta_n))))
    return np.clip(np.searchsorted(edges, fold, side="right") - 1, 0, len(edges) - 2)


def sector_bins(pos_n2, virial_n22, area_n, centre_2, W, H, edges) -> dict:
    """Ring x sector bins about ``centre_2`` as validation.stress.particles.ring_profiles makes them,
    with the sector ``edges`` given (arrays ring, sector, r_mean, n, sim (B, 3), wall, members)."""
    r, th = polar_frame(pos_n2, centre_2)
    r_max = min(centre_2[0], W - centre_2[0], centre_2[1], H - centre_2[1])
    wall_dist = np.minimum.reduce([pos_n2[:, 0], W - pos_n2[:, 0], pos_n2[:, 1], H - pos_n2[:, 1]])
    comp = _components(to_polar(virial_n22, th), th)
    ring = np.floor((r + 0.5 * RING_WIDTH) / RING_WIDTH).astype(int)
    sector = sector_index(th, edges)
    out = dict(ring=[], sector=[], r_mean=[], n=[], sim=[], wall=[], members=[])
    for k in range(1, int((r_max + 0.5 * RING_WIDTH) / RING_WIDTH) + 1):
        for s in range(len(edges) - 1):
            idx = np.flatnonzero((ring == k) & (sector == s))
            if len(idx) < MIN_BIN:
                continue
            a = area_n[idx]
            out["ring"].append(k)
            out["sector"].append(s)
            out["r_mean"].append(float((r[idx] * a).sum() / a.sum()))
            out["n"].append(len(idx))
            out["sim"].append(comp[idx].sum(axis=0) / a.sum())
            out["wall"].append(bool(wall_dist[idx].min() < 0.5 * WALL_CLEARANCE))
            out["members"].append(idx)
    for key in ("ring", "sector", "n"):
        out[key] = np.array(out[key], dtype=int)
    out["r_mean"] = np.array(out["r_mean"], float)
    out["sim"] = np.array(out["sim"], float).reshape(-1, 3)
    out["wall"] = np.array(out["wall"], bool)
    return out


def sector_deviations(bins, prof, P2, n_sectors) -> dict:
    """Per sector and component the mean signed and the rms (sim - theory) / P2 over the bins with
    r_mean >= CORE_RADIUS and no wall row: {"mean": [[rr, thth, rth] per sector], "rms": ...,
    "n_bins": [...]} (None where a sector has no bin or the theory is NaN there)."""
    use = (bins["r_mean"] >= CORE_RADIUS) & ~bins["wall"]
    mean, rms, nb = [], [], []
    for s in range(n_sectors):
        m = use & (bins["sector"] == s)
        d = (bins["sim"][m] - prof[m]) / P2
        ok = m.any() and np.all(np.isfinite(d))
        mean.append([float(v) for v in d.mean(axis=0)] if ok else None)
        rms.append([float(v) for v in np.sqrt((d ** 2).mean(axis=0))] if ok else None)
        nb.append(int(m.sum()))
    return dict(mean=mean, rms=rms, n_bins=nb)


@dataclass(frozen=True)
class SectorComparison(Record):
    """One theory on one set of sectors: the sector centres (deg), the fitted hole radius (R), the
    long-range rms / P2 and the per-sector deviations (:func:`sector_deviations`)."""

    TUPLES = ("centres",)

    theory: str
    centres: tuple
    a: float
    long_range_rms: float
    deviations: dict


def sector_comparison(m=20, n=19, strain=0.005, far_radius=FAR_RADIUS) -> tuple:
    """:class:`SectorComparison` for Kirsch and the anisotropic hole (vacancy far-field tangent,
    symmetric part) on the 30-degree-centred and the 45-degree sectors (module docstring), at the
    strain of report section 7.2."""
    vac = named_scene("one-point", m=m, n=n)
    perfect = named_scene("perfect", m=m, n=n)
    (sv,), (sp,) = relaxed_states(vac, [strain]), relaxed_states(perfect, [strain])
    pos, vir, H = sv["pos_n2"], sv["virial_n22"], sv["H"]
    centre = vacancy_centre(vac, pos, H)
    area = voronoi_areas(pos, vac.W, H)
    ff = far_field(sv, vac.W, centre, far_radius)
    P1, P2 = -ff["sxx"], -ff["syy"]
    law = Law.from_scene(vac)
    tan = next(t for t in measured_tangents({"perfect": sp, "vacancy": sv}, law, vac.W, centre,
                                            far_radius) if t.source == "vacancy")
    theories = (("Kirsch", kirsch_field(P1, P2)),
                ("anisotropic hole, vacancy tangent", anisotropic_field(P1, P2,
                                                                        symmetric_stiffness(tan.C)[0])))
    out = []
    for edges in (EDGES_30, EDGES_45):
        bins = sector_bins(pos, vir, area, centre, vac.W, H, edges)
        centres = tuple(0.5 * (a + b) if 0 < a and b < 90 else (0.0 if a == 0 else 90.0)
                        for a, b in zip(edges[:-1], edges[1:]))
        for label, fn in theories:
            fit = fit_hole_radius(bins, pos, area, centre, P1, P2, polar_fn=fn)
            prof = hole_profiles(bins, pos, area, centre, fit["a"], fn)
            use = (bins["r_mean"] >= CORE_RADIUS) & ~bins["wall"]
            d = (bins["sim"][use] - prof[use]) / P2
            out.append(SectorComparison(label, centres, float(fit["a"]),
                                        float(np.sqrt(np.mean(d ** 2))),
                                        sector_deviations(bins, prof, P2, len(edges) - 1)))
    return tuple(out)


RESULT_FILE = "sector-residuals.json"


@dataclass(frozen=True)
class SectorResiduals(Record):
    """``sector-residuals.json``: the comparisons with the code version."""

    NESTED = {"comparisons": ("tuple", SectorComparison)}

    code_version: str
    comparisons: tuple


def write_sector_residuals(folder) -> tuple:
    """``folder/sector-residuals.json`` (m = 20, n = 19, eps = 0.5 %)."""
    out = sector_comparison()
    write_json(Path(folder) / RESULT_FILE, SectorResiduals(code_version(), out))
    return out
