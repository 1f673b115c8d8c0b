"""The solid this packing is, against its particle stresses: Lekhnitskii's anisotropic hole
(``theory.lattice.anisotropic``) with the packing's own tangent beside the isotropic Kirsch field, and the
anisotropic passing estimate (``theory.lattice.anisotropic_glide``) with the tangent measured along the
quasi-static sweep.

Tangents. The incremental Cauchy-stress tangent C_ijkl of the prestressed lattice
(``theory.lattice.lattice_moduli.lattice_tangent``) from three bond states: ``affine`` (the box lattice
mapped affinely, ``theory.lattice.compressed_lattice.box_lattice_state``), ``perfect`` (the mean contact
forces and stiffnesses of the relaxed perfect lattice's far field) and ``vacancy`` (those of the
vacancy lattice's far field), :func:`validation.stress.particles.contact_families`. A prestressed
tangent has neither minor nor major symmetry; elasticity needs a symmetric stiffness, taken as
(:data:`CHOICES`)

* ``symmetric``: the fully symmetrized part (mean over ij <-> ji, kl <-> lk and ij <-> kl);
* ``lateral``: C12 = C_xxyy, the response sigma_xx to e_yy that sets the box's lateral ratio;
* ``transposed``: C12 = C_yyxx;

with C11 = C_xxxx, C22 = C_yyyy and C66 the symmetric-strain shear modulus in all three. The
lattice is orthotropic in x, y; the shear couplings C16, C26 of a measured tangent (mean bond
vectors, ~1e-5 of C22) are dropped and their size recorded.

Records are frozen dataclasses with ``to_json``; stresses in E, lengths in R.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from theory.lattice.anisotropic import characteristic_roots, concentration_factor, hole_stress_polar
from theory.lattice.stiffness import tensor_to_voigt
from theory.lattice.anisotropic_glide import energy_factor, passing_strain_exact
from theory.lattice.compressed_lattice import box_lattice_state
from theory.lattice.lattice_moduli import lattice_tangent, tangent_asymmetry

from ..record import Record
from .hole_fit import (BinnedHole, fit_hole_radius, hole_field_n22, hole_profiles, long_range_rms, ring_residuals,
                       theory_concentration)
from .particles import SECTOR_NAMES_DEG, contact_families, polar_frame
from .particles import json_floats as _floats

CHOICES = ("symmetric", "lateral", "transposed")
SOURCES = ("affine", "perfect", "vacancy")


def symmetric_stiffness(C_2222, choice: str = "symmetric") -> tuple[np.ndarray, float]:
    """(Voigt stiffness (3, 3), dropped shear coupling max(|C16|, |C26|) / C22) of a tangent
    C_ijkl (2, 2, 2, 2) by ``choice`` (module); orthotropic by construction."""
    C = np.asarray(C_2222, dtype=float)
    if choice not in CHOICES:
        raise ValueError(f"choice must be one of {CHOICES}, got {choice!r}")
    V = tensor_to_voigt(C)
    dropped = float(max(abs(V[0, 2]), abs(V[1, 2])) / V[1, 1])
    V[0, 2] = V[2, 0] = V[1, 2] = V[2, 1] = 0.0
    if choice == "lateral":
        V[0, 1] = V[1, 0] = C[0, 0, 1, 1]
    elif choice == "transposed":
        V[0, 1] = V[1, 0] = C[1, 1, 0, 0]
    return V, dropped


@dataclass(frozen=True)
class Tangent(Record):
    """One tangent: where it comes from, at which strain, its entries (C_ijkl, units c_pp / R) and
    its symmetry defects (``theory.lattice.lattice_moduli.tangent_asymmetry``)."""

    TUPLES = ("C_2222",)
    DERIVED = ("anisotropy",)
    source: str
    strain: float
    C_2222: tuple
    minor_asymmetry: float
    major_asymmetry: float

    @classmethod
    def of(cls, source, strain, C_2222):
        C = np.asarray(C_2222, dtype=float)
        minor, major = tangent_asymmetry(C)
        return cls(source, float(strain), tuple(map(tuple, C.reshape(4, 4).tolist())), float(minor), float(major))

    @property
    def C(self) -> np.ndarray:
        return np.array(self.C_2222).reshape(2, 2, 2, 2)

    @property
    def anisotropy(self) -> float:
        return float(self.C[0, 0, 0, 0] / self.C[1, 1, 1, 1])


@dataclass(frozen=True)
class HoleTheory(Record):
    """One hole theory against the simulation at the map strain: ``label``; the tangent and the
    symmetric choice (None for Kirsch); moduli (C11, C22, C12, C66) / C22 and the characteristic
    roots (mu_1, mu_2 as re, im pairs) when the stiffness is positive definite, else ``reason``;
    the fitted hole radius a (a_err, fit rms / P2); the per-ring rms / P2 (None in a ring the hole
    covers); the long-range rms / P2 (the fit's bins: outside the core, no wall row); the mean
    signed (simulation - theory) / P2 of sigma_rr and sigma_thth per sector (0, 45, 90 deg) over
    those bins; the concentration factor at the hole edge (theta = 0, the measured far load) and
    over the first-shell particles; the bin profiles (B, 3)."""

    TUPLES = ("moduli", "roots", "ring_rms_over_P2", "sector_rr_dev_over_P2", "sector_tt_dev_over_P2",
              "profiles")
    label: str
    source: str | None
    choice: str | None
    moduli: tuple | None
    roots: tuple | None
    reason: str | None
    a: float | None = None
    a_err: float | None = None
    fit_rms_over_P2: float | None = None
    ring_rms_over_P2: tuple = ()
    long_range_rms_over_P2: float | None = None
    sector_rr_dev_over_P2: tuple = ()
    sector_tt_dev_over_P2: tuple = ()
    concentration_edge: float | None = None
    concentration_first_shell: float | None = None
    dropped_shear_coupling: float | None = None
    profiles: tuple = ()


@dataclass(frozen=True)
class AnisotropicComparison(Record):
    """Kirsch and the anisotropic hole against the simulation around the vacancy: the map strain,
    the measured far loads P1, P2 (compression-positive), the rings (number, mean r, core, wall),
    the measured first-shell concentration factor (lattice and Voronoi areas), the tangents and
    the theories (``theories[0]`` is Kirsch), the label of the preferred anisotropic theory
    (vacancy far-field tangent, symmetric part) and its polar field at every particle
    (``preferred_map``: srr, stt, srt; None inside the hole)."""

    TUPLES = ("rings", "ring_r_mean", "ring_core", "ring_wall")
    NESTED = {"tangents": ("tuple", Tangent), "theories": ("tuple", HoleTheory)}
    strain: float
    P1: float
    P2: float
    rings: tuple
    ring_r_mean: tuple
    ring_core: tuple
    ring_wall: tuple
    measured_concentration_lattice: float
    measured_concentration_voronoi: float
    tangents: tuple
    theories: tuple
    preferred: str
    preferred_map: dict

    def theory(self, label: str) -> HoleTheory:
        return next(t for t in self.theories if t.label == label)


def anisotropic_field(P1, P2, C_33):
    """polar_fn(r, theta, a) of the anisotropic hole under sigma_far = diag(-P1, -P2)."""
    far = [[-P1, 0.0], [0.0, -P2]]
    return lambda r, t, a: hole_stress_polar(r, t, a, far, C_33)


def measured_tangents(states: dict, law, W, centre_2, far_radius) -> tuple:
    """(affine, perfect, vacancy) :class:`Tangent` at one strain; ``states``: {'perfect': state,
    'vacancy': state} (``validation.stress.linear_regime.relaxed_states``), ``centre_2`` the vacancy's centre."""
    e = states["vacancy"]["strain"]
    out = [Tangent.of("affine", e, lattice_tangent(*box_lattice_state(e, law.alpha)))]
    for source, centre in (("perfect", None), ("vacancy", centre_2)):
        fam = contact_families(states[source], W, law, centre, far_radius)
        if fam is not None:
            out.append(Tangent.of(source, e, fam["tangent"]))
    return tuple(out)


def _sector_devs(bins, prof, P2, column):
    use = (bins["r_mean"] >= 4.0) & ~bins["wall"]
    out = []
    for s in range(len(SECTOR_NAMES_DEG)):
        m = use & (bins["sector"] == s)
        d = (bins["sim"][m, column] - prof[m, column]) / P2
        out.append(float(np.mean(d)) if m.any() and np.all(np.isfinite(d)) else None)
    return tuple(out)


def _theory(label, source, choice, polar_fn, hole: BinnedHole, **extra) -> HoleTheory:
    bins, pos, area, centre, P1, P2 = hole.bins, hole.pos, hole.area, hole.centre, hole.P1, hole.P2
    fit = fit_hole_radius(bins, pos, area, centre, P1, P2, polar_fn=polar_fn)
    prof = hole_profiles(bins, pos, area, centre, fit["a"], polar_fn)
    rings = ring_residuals(bins, prof, P2)
    edge = float(polar_fn(np.array([fit["a"]]), np.array([0.0]), fit["a"])[0, 1, 1] / -P2)
    return HoleTheory(label=label, source=source, choice=choice, reason=None, a=fit["a"], a_err=fit["a_err"],
                      fit_rms_over_P2=fit["rms_over_P2"],
                      ring_rms_over_P2=tuple(r["rms_over_P2"] for r in rings),
                      long_range_rms_over_P2=long_range_rms(bins, prof, P2),
                      sector_rr_dev_over_P2=_sector_devs(bins, prof, P2, 0),
                      sector_tt_dev_over_P2=_sector_devs(bins, prof, P2, 1),
                      concentration_edge=edge,
                      concentration_first_shell=theory_concentration(pos, area, centre, polar_fn, fit["a"], -P2),
                      profiles=tuple(tuple(_floats(row)) for row in prof), **extra)


def anisotropic_comparison(hole: BinnedHole, tangents, concentration: dict,
                           kirsch_fn) -> AnisotropicComparison:
    """Kirsch (``kirsch_fn`` = polar_fn of the Kirsch field) and the anisotropic hole for every
    tangent and symmetric choice against the ring x sector bins of the vacancy lattice's
    :class:`validation.stress.hole_fit.BinnedHole` (far loads P1, P2 > 0 compress;
    ``concentration``: the measured first-shell factor of
    ``validation.stress.hole_fit.concentration_factor``). A tangent whose symmetric stiffness is
    not positive definite gets a theory with its ``reason`` and no field."""
    bins, pos_n2, centre_2, P1, P2 = hole.bins, hole.pos, hole.centre, hole.P1, hole.P2
    theories = [_theory("Kirsch", None, None, kirsch_fn, hole, moduli=None, roots=None)]
    for tan in tangents:
        for choice in CHOICES:
            V, dropped = symmetric_stiffness(tan.C, choice)
            label = f"anisotropic, {tan.source}, {choice}"
            moduli = tuple(float(v) for v in (V[0, 0], V[1, 1], V[0, 1], V[2, 2]) / V[1, 1])
            try:
                mu1, mu2 = characteristic_roots(V)
            except ValueError:
                det = V[0, 0] * V[1, 1] - V[0, 1] ** 2
                theories.append(HoleTheory(label, tan.source, choice, moduli, None,
                                           f"not positive definite: C11 C22 - C12^2 = {det / V[1, 1] ** 2:+.3g} C22^2",
                                           dropped_shear_coupling=dropped))
                continue
            theories.append(_theory(label, tan.source, choice, anisotropic_field(P1, P2, V), hole,
                                    moduli=moduli,
                                    roots=(mu1.real, mu1.imag, mu2.real, mu2.imag),
                                    dropped_shear_coupling=dropped))
    preferred = "anisotropic, vacancy, symmetric"
    pref = next((t for t in theories if t.label == preferred and t.reason is None), None)
    preferred_map = {}
    if pref is not None:
        V, _ = symmetric_stiffness(next(t for t in tangents if t.source == "vacancy").C)
        r, th = polar_frame(pos_n2, centre_2)
        f = hole_field_n22(anisotropic_field(P1, P2, V), r, th, pref.a)
        preferred_map = dict(srr=_floats(f[:, 0, 0]), stt=_floats(f[:, 1, 1]), srt=_floats(f[:, 0, 1]), a=pref.a)
    rings = np.unique(bins["ring"])
    r_mean = [float(bins["r_mean"][bins["ring"] == k].mean()) for k in rings]
    return AnisotropicComparison(
        strain=float(tangents[0].strain), P1=float(P1), P2=float(P2), rings=tuple(int(k) for k in rings),
        ring_r_mean=tuple(r_mean), ring_core=tuple(bool(r < 4.0) for r in r_mean),
        ring_wall=tuple(bool(bins["wall"][bins["ring"] == k].any()) for k in rings),
        measured_concentration_lattice=float(concentration["lattice"]),
        measured_concentration_voronoi=float(concentration["voronoi"]),
        tangents=tuple(tangents), theories=tuple(theories), preferred=preferred, preferred_map=preferred_map)


# ---------------------------------------------------------------- passing

@dataclass(frozen=True)
class PassingPoint(Record):
    """The passing estimate with one tangent: its source and strain, moduli (C11, C22, C12, C66) / C22
    (symmetric part), the energy factor of b at 60 deg over C22, the passing strain by the energy
    factor, by the exact field along the vacancy pair's path and by its largest lobe
    (``theory.lattice.anisotropic_glide.passing_stress``; None when not positive definite)."""

    TUPLES = ("moduli",)
    source: str
    strain: float
    anisotropy: float
    moduli: tuple
    positive_definite: bool
    energy_factor_over_C22: float | None
    strain_estimate: float | None
    strain_pair: float | None
    strain_largest: float | None
    concentration_factor_box: float | None


@dataclass(frozen=True)
class AnisotropicPassing(Record):
    """The passing strain of the vacancy's dislocation pair with the packing's own tangent along the
    sweep (h = b): the points (every source at every strain), the self-consistent strains
    eps = e_P(C(eps)) per source and estimate (linear interpolation of e_P(eps) - eps between the
    sweep's strains; None without a crossing), the paper's sqrt(3)/(8 pi) and the isotropic 2D
    value 1/(3 sqrt(3) pi) (energy factor mu (1 + nu), nu = 1/3)."""

    NESTED = {"points": ("tuple", PassingPoint)}
    m: int
    n: int
    h_over_b: float
    points: tuple
    self_consistent: dict
    paper: float
    isotropic_2d: float

    def value(self, source: str = "vacancy", estimate: str = "estimate") -> float | None:
        return self.self_consistent.get(source, {}).get(estimate)


def passing_point(tan: Tangent, h_over_b: float = 1.0) -> PassingPoint:
    """The passing estimate with the symmetric part of one tangent."""
    V, _ = symmetric_stiffness(tan.C)
    moduli = tuple(float(v) for v in (V[0, 0], V[1, 1], V[0, 1], V[2, 2]) / V[1, 1])
    try:
        ex = passing_strain_exact(V, math.pi / 3, h_over_b)
    except ValueError:
        return PassingPoint(tan.source, tan.strain, tan.anisotropy, moduli, False, None, None, None, None, None)
    rho = V[0, 1] / V[1, 1]
    return PassingPoint(tan.source, tan.strain, tan.anisotropy, moduli, True,
                        energy_factor(V, math.pi / 3) / V[1, 1], ex["strain_estimate"], ex["strain_pair"],
                        ex["strain_largest"], concentration_factor(V, [[-rho, 0.0], [0.0, -1.0]]))


def _crossing(strains, values):
    """First eps with values(eps) = eps by linear interpolation (None if none)."""
    pts = [(e, v) for e, v in zip(strains, values) if v is not None]
    for (e0, v0), (e1, v1) in zip(pts[:-1], pts[1:]):
        g0, g1 = v0 - e0, v1 - e1
        if g0 == 0:
            return float(e0)
        if g0 * g1 < 0:
            return float(e0 + (e1 - e0) * g0 / (g0 - g1))
    return None


def anisotropic_passing(tangents_by_strain: dict, m: int, n: int, h_over_b: float = 1.0) -> AnisotropicPassing:
    """:class:`AnisotropicPassing` from {strain: (Tangent, ...)} (``measured_tangents`` along a sweep)."""
    strains = sorted(tangents_by_strain)
    points = [passing_point(t, h_over_b) for e in strains for t in tangents_by_strain[e]]
    sc = {}
    for source in SOURCES:
        sc[source] = {}
        for key in ("estimate", "pair", "largest"):
            vals = [next((getattr(p, f"strain_{key}") for p in points if p.source == source and p.strain == e), None)
                    for e in strains]
            sc[source][key] = _crossing(strains, vals)
    return AnisotropicPassing(int(m), int(n), float(h_over_b), tuple(points), sc,
                              math.sqrt(3) / (8 * math.pi), 1 / (3 * math.sqrt(3) * math.pi))
