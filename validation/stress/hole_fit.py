"""A hole field against the simulated stresses around the vacancy: the theory evaluated at the
particles (NaN inside the hole), averaged over the ring x sector bins of
:mod:`validation.stress.particles` with the simulation's weights, the least-squares hole radius,
the residual per ring, and the concentration factor at the first shell. A theory enters as
``polar_fn(r, theta, a)`` -> polar stress tensors (..., 2, 2) outside a hole of radius a (Kirsch:
:func:`kirsch_field`; the anisotropic hole: ``validation.stress.anisotropic``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from theory.isotropic.kirsch import kirsch_polar

from .particles import (CONCENTRATION_HALF_ANGLE_DEG, CORE_RADIUS, FIRST_SHELL_RADIUS, LATTICE_AREA,
                              field_profiles, polar_frame, to_polar)


@dataclass(frozen=True, eq=False)
class BinnedHole:
    """The vacancy's hole as the comparisons see it, the values that travel together: the ring x
    sector ``bins`` (:func:`validation.stress.particles.ring_profiles`), the positions ``pos``
    (N, 2, R), virials ``virial`` (N, 2, 2) and Voronoi areas ``area`` (N,) of the particles, the
    hole's ``centre`` (2,), and the far loads ``P1``, ``P2`` (> 0 compress, E / R)."""

    bins: dict
    pos: np.ndarray
    virial: np.ndarray
    area: np.ndarray
    centre: np.ndarray
    P1: float
    P2: float


def hole_field_n22(polar_fn, r_n, theta_n, a):
    """A hole field's polar tensors (N, 2, 2) at the particles, NaN for r < a (inside the hole);
    ``polar_fn(r, theta, a)`` evaluates the theory outside it."""
    out = np.full((len(r_n), 2, 2), np.nan)
    ok = r_n >= a
    if ok.any():
        out[ok] = polar_fn(r_n[ok], theta_n[ok], a)
    return out


def kirsch_field(P1, P2):
    """polar_fn(r, theta, a) of the Kirsch field under the loads P1, P2 (``theory.isotropic.kirsch``)."""
    return lambda r, t, a: kirsch_polar(r, t, a, P1, P2)


def _kirsch_n22(r_n, theta_n, a, P1, P2):
    return hole_field_n22(kirsch_field(P1, P2), r_n, theta_n, a)


def hole_profiles(bins, pos_n2, area_n, centre_2, a, polar_fn) -> np.ndarray:
    """A hole field (``polar_fn``, radius a) averaged like the simulation over each bin (B, 3); a
    row is NaN when a particle of the bin lies inside the hole (r < a)."""
    r, th = polar_frame(pos_n2, centre_2)
    return field_profiles(bins, hole_field_n22(polar_fn, r, th, a), th, area_n)


def kirsch_profiles(bins, pos_n2, area_n, centre_2, a, P1, P2) -> np.ndarray:
    """The Kirsch field averaged like the simulation over each bin of ``bins`` (B, 3)."""
    return hole_profiles(bins, pos_n2, area_n, centre_2, a, kirsch_field(P1, P2))


def fit_hole_radius(bins, pos_n2, area_n, centre_2, P1, P2, r_min=CORE_RADIUS, polar_fn=None) -> dict:
    """Least-squares hole radius a: minimizes the sum over the bins with r_mean >= r_min that hold
    no wall row of the squared (simulation - theory(a)) over the three polar components, loads
    P1, P2 fixed; the theory is Kirsch unless ``polar_fn`` (r, theta, a) gives another hole field
    under the same loads. Returns a, a_err (sqrt(s^2 / J^T J), s^2 = RSS / (n_res - 1): the scatter
    of the residuals, which here is systematic, not noise), rms residual (and over P2), n_res."""
    polar_fn = polar_fn or kirsch_field(P1, P2)
    use = (bins["r_mean"] >= r_min) & ~bins["wall"]
    if use.sum() < 2:
        raise ValueError("r_min leaves fewer than two bins for the hole-radius fit")
    sub = {"members": [m for m, u in zip(bins["members"], use) if u]}
    target = bins["sim"][use].ravel()
    r_all, _ = polar_frame(pos_n2, centre_2)
    a_max = 0.999 * min(float(r_all[idx].min()) for idx in sub["members"])

    scale = abs(P2) if P2 != 0 else 1.0

    def resid(p):  # in units of P2, so the solver's tolerances are relative ones
        return (hole_profiles(sub, pos_n2, area_n, centre_2, p[0], polar_fn).ravel() - target) / scale

    fit = least_squares(resid, x0=[0.5 * a_max], bounds=([1e-3], [a_max]), x_scale=[1.0],
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    res = fit.fun
    dof = max(len(res) - 1, 1)
    jtj = float(fit.jac[:, 0] @ fit.jac[:, 0])
    s2 = float(res @ res) / dof
    return dict(a=float(fit.x[0]), a_err=float(math.sqrt(s2 / jtj)) if jtj > 0 else math.inf,
                rms=float(math.sqrt(np.mean(res**2)) * scale), rms_over_P2=float(math.sqrt(np.mean(res**2))),
                n_res=int(len(res)), at_bound=bool(fit.active_mask[0] != 0))


def concentration_sector(pos_n2, centre_2) -> np.ndarray:
    """Mask (N,) of the first-shell particles within CONCENTRATION_HALF_ANGLE_DEG of theta = 0, pi."""
    r, th = polar_frame(pos_n2, centre_2)
    half = math.radians(CONCENTRATION_HALF_ANGLE_DEG)
    return (r < FIRST_SHELL_RADIUS) & (np.abs(np.sin(th)) < math.sin(half))


def theory_concentration(pos_n2, area_n, centre_2, polar_fn, a, syy_far):
    """A hole field's sigma_thth over the concentration sector's particles (area-weighted, the
    simulation's weights) over ``syy_far``; None when a particle lies inside the hole."""
    sel = concentration_sector(pos_n2, centre_2)
    r, th = polar_frame(pos_n2[sel], centre_2)
    k = hole_field_n22(polar_fn, r, th, a)[:, 1, 1]
    w = area_n[sel]
    return None if np.any(np.isnan(k)) else float((k * w).sum() / w.sum() / syy_far)


def concentration_factor(pos_n2, virial_n22, area_n, centre_2, syy_far, syy_far_std,
                         kirsch_a=()) -> dict:
    """sigma_thth of the first shell in the sectors |theta| < 30 deg about 0 and pi, over the far
    sigma_yy (Kirsch: 3 - nu at the hole edge). Voronoi (sum virial / sum area) and lattice-area
    values, errors from the spreads (the sector particles' and the far field's std) propagated;
    ``kirsch_a``: (a, P1, P2) tuples for which the Kirsch value over the same particles is given
    (None when a particle is inside the hole)."""
    sel = concentration_sector(pos_n2, centre_2)
    if sel.sum() == 0:
        raise ValueError("no first-shell particle in the concentration sector")
    r, th = polar_frame(pos_n2, centre_2)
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
    kir = [theory_concentration(pos_n2, area_n, centre_2, kirsch_field(P1, P2), aa, -P2)
           for (aa, P1, P2) in kirsch_a]
    return dict(voronoi=cf_v, voronoi_err=err_v, lattice=cf_l, lattice_err=err_l,
                n=int(sel.sum()), r_mean=float(r[sel].mean()), kirsch=kir)


def ring_residuals(bins, theory_b3, P2) -> list[dict]:
    """Per ring of ``bins``: ring, r_mean (mean over its bins), core (r_mean < CORE_RADIUS), wall (a
    bin holds a wall row), rms of simulation - theory over its sectors and three components (bins
    where the theory is NaN left out; None if none is left) and rms / P2."""
    out = []
    for k in np.unique(bins["ring"]):
        sel = np.flatnonzero(bins["ring"] == k)
        r_mean = float(bins["r_mean"][sel].mean())
        d = bins["sim"][sel] - theory_b3[sel]
        d = d[np.isfinite(d)]
        rms = float(math.sqrt(np.mean(d**2))) if d.size else None
        out.append(dict(ring=int(k), r_mean=r_mean, core=bool(r_mean < CORE_RADIUS),
                        wall=bool(bins["wall"][sel].any()), rms=rms,
                        rms_over_P2=rms / P2 if rms is not None else None))
    return out


def long_range_rms(bins, theory_b3, P2) -> float | None:
    """rms (simulation - theory) / P2 over the bins outside the core that hold no wall row (the
    bins of the hole-radius fit); None when the theory is NaN there."""
    use = (bins["r_mean"] >= CORE_RADIUS) & ~bins["wall"]
    d = (bins["sim"][use] - theory_b3[use]) / P2
    return None if not np.all(np.isfinite(d)) else float(math.sqrt(np.mean(d**2)))
