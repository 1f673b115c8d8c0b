"""The records of the linear-regime stress analysis (validation.stress.linear_regime.stress_analysis): frozen,
read by attribute, written with ``to_json`` (the cache entry's JSON) and read back with
``from_json``.

Each record holds its numbers as the analysis stores them (floats, lists of floats with None where
a value does not exist), so ``to_json`` gives them back unchanged. Stresses in E, lengths in R,
strains as fractions; the field meanings are those of validation.stress.particles and
validation.stress.hole_fit, which compute them.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from .anisotropic import AnisotropicComparison, AnisotropicPassing


class _Plain:
    """A record of plain JSON values: one key per field, in field order."""

    def to_json(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_json(cls, d):
        return None if d is None else cls(**d)


@dataclass(frozen=True)
class FarField(_Plain):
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
class ContactFamilies(_Plain):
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
class MeanStress(_Plain):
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
class FarFieldRow:
    """One strain of the far-field table: both lattices' far fields, the affine ratio
    1/(3 (1 - eps)^2), the lattice theory's lateral ratio, nu and affine anisotropy, the contact
    families (None in a box too small for them) and the mean-stress checks."""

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

    def to_json(self) -> dict:
        j = lambda r: None if r is None else r.to_json()  # noqa: E731
        return dict(strain=self.strain, perfect=self.perfect.to_json(),
                    vacancy=self.vacancy.to_json(), affine_ratio=self.affine_ratio,
                    lattice_lateral_ratio=self.lattice_lateral_ratio, lattice_nu=self.lattice_nu,
                    affine_anisotropy=self.affine_anisotropy,
                    contacts_perfect=j(self.contacts_perfect),
                    contacts_vacancy=j(self.contacts_vacancy),
                    mean_perfect=self.mean_perfect.to_json(),
                    mean_vacancy=self.mean_vacancy.to_json())

    @classmethod
    def from_json(cls, d) -> FarFieldRow:
        return cls(d["strain"], FarField.from_json(d["perfect"]), FarField.from_json(d["vacancy"]),
                   d["affine_ratio"], d["lattice_lateral_ratio"], d["lattice_nu"],
                   d["affine_anisotropy"], ContactFamilies.from_json(d["contacts_perfect"]),
                   ContactFamilies.from_json(d["contacts_vacancy"]),
                   MeanStress.from_json(d["mean_perfect"]), MeanStress.from_json(d["mean_vacancy"]))


@dataclass(frozen=True)
class IncrementalRatio(_Plain):
    """d sigma_xx / d sigma_yy of the far fields between two consecutive strains."""

    strain_lo: float
    strain_hi: float
    perfect: float
    vacancy: float


@dataclass(frozen=True)
class StressParams(_Plain):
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
class RingProfiles(_Plain):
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
class HoleFit(_Plain):
    """The fitted hole radius (validation.stress.hole_fit.fit_hole_radius)."""

    a: float
    a_err: float
    rms: float
    rms_over_P2: float
    n_res: int
    at_bound: bool


@dataclass(frozen=True)
class RingResidual(_Plain):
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
class Concentration(_Plain):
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
class GlideStress(_Plain):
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
class StressMaps(_Plain):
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
class VacancyStress:
    """Around the vacancy at the map strain: its centre, the piston load P and the far loads P1, P2
    (compression-positive), the far field, the bin profiles, the hole fit, the ring residuals,
    the concentration factor, the glide stresses, the maps and the anisotropic comparison."""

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

    def to_json(self) -> dict:
        return dict(strain=self.strain, centre=self.centre, P=self.P, P1=self.P1, P2=self.P2,
                    far_field=self.far_field.to_json(), profiles=self.profiles.to_json(),
                    fit=self.fit.to_json(), ring_residuals=[r.to_json() for r in self.ring_residuals],
                    concentration=self.concentration.to_json(),
                    glide=[g.to_json() for g in self.glide], maps=self.maps.to_json(),
                    anisotropic=self.anisotropic.to_json())

    @classmethod
    def from_json(cls, d) -> VacancyStress:
        return cls(d["strain"], d["centre"], d["P"], d["P1"], d["P2"],
                   FarField.from_json(d["far_field"]), RingProfiles.from_json(d["profiles"]),
                   HoleFit.from_json(d["fit"]),
                   tuple(RingResidual.from_json(r) for r in d["ring_residuals"]),
                   Concentration.from_json(d["concentration"]),
                   tuple(GlideStress.from_json(g) for g in d["glide"]),
                   StressMaps.from_json(d["maps"]), AnisotropicComparison.from_json(d["anisotropic"]))


@dataclass(frozen=True)
class EventLoad(_Plain):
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
class CriticalLoad:
    """The theory's passing strain and the load at eps_split and eps_vanish (None when not seen)."""

    passing_strain: float
    eps_split: EventLoad | None
    eps_vanish: EventLoad | None

    def event(self, key: str) -> EventLoad | None:
        """The load at event ``key`` ("eps_split" or "eps_vanish")."""
        return getattr(self, key)

    def to_json(self) -> dict:
        j = lambda r: None if r is None else r.to_json()  # noqa: E731
        return dict(passing_strain=self.passing_strain, eps_split=j(self.eps_split),
                    eps_vanish=j(self.eps_vanish))

    @classmethod
    def from_json(cls, d):
        if d is None:
            return None
        return cls(d["passing_strain"], EventLoad.from_json(d["eps_split"]),
                   EventLoad.from_json(d["eps_vanish"]))


@dataclass(frozen=True)
class StressAnalysis:
    """The stress analysis: parameters, the far-field rows per strain, the incremental ratios,
    the field around the vacancy, the critical load (None without an analyse_scene result) and
    the anisotropic passing estimate (None when not asked for)."""

    params: StressParams
    far_field: tuple
    incremental_ratio: tuple
    vacancy: VacancyStress
    critical: CriticalLoad | None
    passing: AnisotropicPassing | None

    def to_json(self) -> dict:
        return dict(params=self.params.to_json(), far_field=[r.to_json() for r in self.far_field],
                    incremental_ratio=[r.to_json() for r in self.incremental_ratio],
                    vacancy=self.vacancy.to_json(),
                    critical=None if self.critical is None else self.critical.to_json(),
                    passing=None if self.passing is None else self.passing.to_json())

    @classmethod
    def from_json(cls, d) -> StressAnalysis:
        return cls(StressParams.from_json(d["params"]),
                   tuple(FarFieldRow.from_json(r) for r in d["far_field"]),
                   tuple(IncrementalRatio.from_json(r) for r in d["incremental_ratio"]),
                   VacancyStress.from_json(d["vacancy"]), CriticalLoad.from_json(d["critical"]),
                   None if d["passing"] is None else AnisotropicPassing.from_json(d["passing"]))
