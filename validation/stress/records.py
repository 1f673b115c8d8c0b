"""The records of the linear-regime stress analysis (validation.stress.linear_regime.stress_analysis): frozen,
read by attribute, written with ``to_json`` (the cache entry's JSON) and read back with
``from_json`` (validation.record: lossless and key-checked).

Each record holds its numbers as the analysis stores them (floats, lists of floats with None where
a value does not exist), so ``to_json`` gives them back unchanged. Stresses in E, lengths in R,
strains as fractions; the field meanings are those of validation.stress.particles and
validation.stress.hole_fit, which compute them.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..record import Record
from .anisotropic import AnisotropicComparison, AnisotropicPassing


@dataclass(frozen=True)
class FarField(Record):
    """The far-field stress of one state (validation.stress.particles.far_field): mean stresses,
    their spreads, the ratio sxx / syy with its error, the lattice-area syy, the number of
    particles, the box means, the piston load P and -syy / P."""

    sxx: float
    syy: float
    sxy: float
    sxx_std: float
    syy_std: float
    sxy_std: float
    ratio: float
    ratio_err: float
    syy_lattice: float
    n: int
    box_sxx: float
    box_syy: float
    box_ratio: float
    P: float
    syy_over_P: float


@dataclass(frozen=True)
class ContactFamilies(Record):
    """The far field's three contact families (validation.stress.particles.contact_families)."""

    force: list
    stiffness: list
    force_ratio_h: float
    stiffness_ratio_h: float
    xx_share_h: float
    anisotropy: float
    lateral_ratio: float
    nu_iso: float
    n_pairs: int
    tangent: list


@dataclass(frozen=True)
class MeanStress(Record):
    """The box mean of sigma_yy against -P (validation.stress.particles.mean_stress_check)."""

    strain: float
    P: float
    syy_mean_voronoi: float
    syy_mean_lattice: float
    rel_err_voronoi: float
    rel_err_lattice: float
    area_sum: float
    box_area: float
    bound: float


@dataclass(frozen=True)
class FarFieldRow(Record):
    """One strain of the far-field table: both lattices' far fields, the affine ratio
    1/(3 (1 - eps)^2), the lattice theory's lateral ratio, nu and affine anisotropy, the contact
    families (None in a box too small for them) and the mean-stress checks."""

    NESTED = {"perfect": FarField, "vacancy": FarField, "contacts_perfect": ContactFamilies,
              "contacts_vacancy": ContactFamilies, "mean_perfect": MeanStress,
              "mean_vacancy": MeanStress}

    strain: float
    perfect: FarField
    vacancy: FarField
    affine_ratio: float
    lattice_lateral_ratio: float
    lattice_nu: float
    affine_anisotropy: float
    contacts_perfect: ContactFamilies | None
    contacts_vacancy: ContactFamilies | None
    mean_perfect: MeanStress
    mean_vacancy: MeanStress


@dataclass(frozen=True)
class IncrementalRatio(Record):
    """d sigma_xx / d sigma_yy of the far fields between two consecutive strains."""

    strain_lo: float
    strain_hi: float
    perfect: float
    vacancy: float


@dataclass(frozen=True)
class StressParams(Record):
    """The analysis's parameters: box, strains, the theory's nu, the binning and the areas."""

    m: int
    n: int
    strains: list
    nu_theory: float
    alpha: float
    ring_width: float
    sector_edges_deg: list
    core_radius: float
    far_radius: float
    wall_clearance: float
    dislocation_disc: float
    lattice_area: float
    W: float
    H0: float
    n_particles_perfect: int
    n_particles_vacancy: int
    side_wall_factor: float


@dataclass(frozen=True)
class RingProfiles(Record):
    """Per ring x sector bin: ring, folded sector (deg), mean r, particles, wall row held, the
    simulation's (rr, thth, rth folded) stresses and their spread, and Kirsch for the fitted a,
    a = R and a = 2R (None inside the hole)."""

    ring: list
    sector_deg: list
    r_mean: list
    n: list
    wall: list
    sim: list
    std: list
    kirsch_fit: list
    kirsch_a1: list
    kirsch_a2: list
    components: list


@dataclass(frozen=True)
class HoleFit(Record):
    """The fitted hole radius (validation.stress.hole_fit.fit_hole_radius)."""

    a: float
    a_err: float
    rms: float
    rms_over_P2: float
    n_res: int
    at_bound: bool


@dataclass(frozen=True)
class RingResidual(Record):
    """One ring's rms of simulation - Kirsch (fitted a, a = R, a = 2R), also over P2."""

    ring: int
    r_mean: float
    core: bool
    wall: bool
    rms_fit: float | None
    rms_fit_over_P2: float | None
    rms_a1: float | None
    rms_a1_over_P2: float | None
    rms_a2: float | None
    rms_a2_over_P2: float | None


@dataclass(frozen=True)
class Concentration(Record):
    """The first shell's concentration factor (validation.stress.hole_fit.concentration_factor), the
    theory's 3 - nu at the hole edge and Kirsch over the same particles (fitted a, R, 2R)."""

    voronoi: float
    voronoi_err: float
    lattice: float
    lattice_err: float
    n: int
    r_mean: float
    theory: float
    kirsch_fit: float | None
    kirsch_a1: float | None
    kirsch_a2: float | None


@dataclass(frozen=True)
class GlideStress(Record):
    """The resolved shear at one dislocation in its glide frame (validation.stress.linear_regime.glide_stresses)."""

    position: list
    angle_deg: float
    r_from_centre: float
    n: int
    tau_core: float
    tau_core_std: float
    sigma_core_glide: list
    tau_far: float
    tau_kirsch: float | None
    tau_theory: float
    tau_anisotropic: float | None
    tau_theory_anisotropic: float | None
    tau_theory_abs: float


@dataclass(frozen=True)
class StressMaps(Record):
    """Per particle at the map strain: position relative to the hole centre, Cartesian and polar
    stresses, Kirsch's polar field at the fitted a; the box relative to the centre."""

    strain: float
    x: list
    y: list
    sxx: list
    syy: list
    sxy: list
    srr: list
    stt: list
    srt: list
    kirsch_srr: list
    kirsch_stt: list
    kirsch_srt: list
    box: list


@dataclass(frozen=True)
class VacancyStress(Record):
    """Around the vacancy at the map strain: its centre, the piston load P and the far loads P1, P2
    (compression-positive), the far field, the bin profiles, the hole fit, the ring residuals,
    the concentration factor, the glide stresses, the maps and the anisotropic comparison."""

    NESTED = {"far_field": FarField, "profiles": RingProfiles, "fit": HoleFit,
              "ring_residuals": ("tuple", RingResidual), "concentration": Concentration,
              "glide": ("tuple", GlideStress), "maps": StressMaps,
              "anisotropic": AnisotropicComparison}

    strain: float
    centre: list
    P: float
    P1: float
    P2: float
    far_field: FarField
    profiles: RingProfiles
    fit: HoleFit
    ring_residuals: tuple
    concentration: Concentration
    glide: tuple
    maps: StressMaps
    anisotropic: AnisotropicComparison


@dataclass(frozen=True)
class EventLoad(Record):
    """The load at one bisected event against the passing estimate (validation.stress.linear_regime.critical_load)."""

    strain: float
    P: float
    tau: float
    mu_lattice: float
    tau_passing: float
    P_passing: float
    P_over_P_passing: float
    strain_over_passing: float


@dataclass(frozen=True)
class CriticalLoad(Record):
    """The theory's passing strain and the load at eps_split and eps_vanish (None when not seen)."""

    NESTED = {"eps_split": EventLoad, "eps_vanish": EventLoad}

    passing_strain: float
    eps_split: EventLoad | None
    eps_vanish: EventLoad | None

    def event(self, key: str) -> EventLoad | None:
        """The load at event ``key`` ("eps_split" or "eps_vanish")."""
        return getattr(self, key)


@dataclass(frozen=True)
class StressAnalysis(Record):
    """The stress analysis: parameters, the far-field rows per strain, the incremental ratios,
    the field around the vacancy, the critical load (None without an analyse_scene result) and
    the anisotropic passing estimate (None when not asked for)."""

    NESTED = {"params": StressParams, "far_field": ("tuple", FarFieldRow),
              "incremental_ratio": ("tuple", IncrementalRatio), "vacancy": VacancyStress,
              "critical": CriticalLoad, "passing": AnisotropicPassing}

    params: StressParams
    far_field: tuple
    incremental_ratio: tuple
    vacancy: VacancyStress
    critical: CriticalLoad | None
    passing: AnisotropicPassing | None
