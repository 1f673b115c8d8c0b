"""Simulated stresses in the linear regime against the continuum theory (paper, Sec. "Stress
analysis of vacancy structure": the uniform solution, the Kirsch field of the hole, the resolved
shear on the glide planes), built on the per-particle stresses and bins of
:mod:`validation.stress.particles`; the anisotropic solid's comparison is
:mod:`validation.stress.anisotropic`.

Used where: far fields, ring/sector profiles, the Kirsch fit, the maps and the near-core glide
stresses use Voronoi areas; the concentration factor and the far-field ratio are given with both
areas (lattice and Voronoi).

The analysis returns a :class:`validation.stress.records.StressAnalysis` of plain floats and
lists (JSON-friendly, None where a value does not exist, e.g. the Kirsch field inside the fitted
hole).
"""
from __future__ import annotations

import math

import numpy as np

from sim.contact import Law
from sim.evaluation import evaluate
from sim.lattice import centre_site, lattice_positions, site_position
from sim.neighbours import cell_list_pairs
from sim.protocol import run
from sim.scene import named_scene
from theory.lattice.compressed_lattice import box_lattice_state, box_moduli
from theory.lattice.anisotropic_glide import box_glide_frame, hole_resolved_shear
from theory.dislocation.glide import rotate_stress
from theory.lattice.lattice_moduli import lattice_tangent
from theory.dislocation.passing import passing_strain, passing_stress_over_mu, resolved_shear_over_P
from theory.isotropic.uniform import uniform_stress

from .anisotropic import (AnisotropicPassing, anisotropic_comparison, anisotropic_passing, measured_tangents,
                                 symmetric_stiffness)
from ..analysis.defects import find_defects
from .hole_fit import (BinnedHole, concentration_factor, fit_hole_radius, hole_field_n22, kirsch_field, kirsch_profiles,
                       ring_residuals)
from .particles import (CORE_RADIUS, DISLOCATION_DISC, FAR_RADIUS, FIRST_SHELL_RADIUS, LATTICE_AREA,
                              RING_WIDTH, SECTOR_EDGES_DEG, SECTOR_NAMES_DEG, WALL_CLEARANCE, bin_stress,
                              contact_families, far_field, mean_stress_check, particle_stress, polar_frame,
                              ring_profiles, to_polar, voronoi_areas)
from .particles import json_floats as _lst
from .records import (Concentration, ContactFamilies, CriticalLoad, EventLoad, FarField, FarFieldRow,
                             GlideStress, HoleFit, IncrementalRatio, MeanStress, RingProfiles, RingResidual,
                             StressAnalysis, StressMaps, StressParams, VacancyStress)

#: Strains of the sweep along which the passing estimate takes the packing's own tangent.
#: Finer near the events (split at ~6.4 %); above the split the vacancy lattice's far field is
#: that of the split state.
PASSING_STRAINS = (0.01, 0.02, 0.03, 0.04, 0.05, 0.055, 0.06, 0.065, 0.07, 0.08)

STRAIN_STEP = 1e-3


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


# ---------------------------------------------------------------- glide planes

def glide_stresses(scene, hole: BinnedHole, H, P, sigma_far_22, nu, a, anisotropic=None) -> tuple:
    """For each dislocation (5-7 pair with b != 0, ``find_defects(mapping="bond")``: the open
    hole's pairs read b = 0 with the lattice mapping): the coarse-grained stress of the particles
    within DISLOCATION_DISC of the core rotated into its glide frame (phi = angle of b), the
    measured far field and the Kirsch field at the core (radius ``a``, the ``hole``'s centre and
    loads: a :class:`validation.stress.hole_fit.BinnedHole`) rotated the same way, and the theory's signed sigma_x'y' of the uniform box stress at that
    phi (magnitude sqrt(3)(1 - nu) P / 4; paper, the equation for sigma_x'y'). tau_core_std is
    the spread of the particles' sigma_x'y' in the disc. With ``anisotropic`` = (C_33, a) also the
    anisotropic hole field at the core (tau_anisotropic, same loads) and the anisotropic box's
    uniform sigma_x'y' (tau_theory_anisotropic, sigma_xx / sigma_yy = C12 / C22; None without).
    Stresses in E, positions in R; one :class:`GlideStress` per dislocation."""
    pos_n2, virial_n22, area_n = hole.pos, hole.virial, hole.area
    centre, P1, P2 = hole.centre, hole.P1, hole.P2
    d = find_defects(pos_n2, scene.W, H, scene.R, mapping="bond")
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
        kp = hole_field_n22(kirsch_field(P1, P2), rk, tk, a)[0]
        # polar -> Cartesian is the rotation by -theta; then into the glide frame
        g_k = None if np.isnan(kp).any() else float(
            rotate_stress(rotate_stress(kp, -tk[0]), phi)[0, 1])
        g_a = g_ab = None
        if anisotropic is not None:
            C_33, a_an = anisotropic
            if rk[0] >= a_an:
                g_a = float(hole_resolved_shear(*(dis.position_2 - centre), a_an, [[-P1, 0.0], [0.0, -P2]],
                                                C_33, phi))
            g_ab = float(box_glide_frame(C_33, phi)[0, 1] * P)
        out.append(GlideStress(position=[float(v) for v in dis.position_2], angle_deg=math.degrees(phi),
                               r_from_centre=float(rk[0]), n=n,
                               tau_core=float(g_core[0, 1]), tau_core_std=spread,
                               sigma_core_glide=g_core.tolist(), tau_far=float(g_far[0, 1]),
                               tau_kirsch=g_k, tau_theory=float(g_th[0, 1]), tau_anisotropic=g_a,
                               tau_theory_anisotropic=g_ab,
                               tau_theory_abs=float(resolved_shear_over_P(nu) * P)))
    return tuple(out)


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


def critical_load(critical, scene, nu, c_pp) -> CriticalLoad:
    """The load at eps_split and eps_vanish of an ``analyse_scene`` result (:func:`load_before`)
    against the passing estimate P_c = tau_P / (|tau| / P) = mu / (2 sqrt(3) pi (1 - nu)^2) (h = b)
    with tau_P = mu b / (8 pi (1 - nu) h) and |tau| / P = sqrt(3)(1 - nu)/4 (``theory.dislocation.passing``),
    mu the incremental shear modulus of the pre-compressed Hertz lattice at that strain
    (``theory.lattice.compressed_lattice.box_moduli``, in units of c per R, times the pair prefactor
    ``c_pp``); and the strains against the passing strain. Stresses in E."""
    e_pass = float(passing_strain(nu))
    out = {}
    for key in ("eps_split", "eps_vanish"):
        ev = getattr(critical, key)
        if not ev:
            out[key] = None
            continue
        eps = float(ev.value)
        P = load_before(critical.steps, float(ev.bracket[0]), eps, scene.W)
        mu = c_pp * float(box_moduli(eps, scene.alpha)["mu"])
        tau_p = float(passing_stress_over_mu(nu)) * mu
        P_c = tau_p / float(resolved_shear_over_P(nu))
        out[key] = EventLoad(strain=eps, P=P, tau=float(resolved_shear_over_P(nu)) * P, mu_lattice=mu,
                             tau_passing=tau_p, P_passing=P_c, P_over_P_passing=P / P_c,
                             strain_over_passing=eps / e_pass)
    return CriticalLoad(e_pass, out["eps_split"], out["eps_vanish"])


# ---------------------------------------------------------------- the analysis

def stress_analysis(m=20, n=19, strains=(0.002, 0.005, 0.01), *, nu_theory=1.0 / 3.0,
                    map_strain=0.005, far_radius=FAR_RADIUS, critical=None, passing=True) -> StressAnalysis:
    """Simulated stresses of the perfect and the one-point-vacancy lattice (m x n, the paper's
    Hertz law) at small strains against the theory (paper, Sec. "Stress analysis of vacancy
    structure"). A :class:`StressAnalysis` (floats, lists, None; ``to_json`` the cache's JSON).

    Fields: ``params``; ``far_field``: per strain, the perfect and the vacancy lattice
    (:func:`far_field`), the affine ratio 1/(3 (1 - eps)^2), the lattice theory
    (``box_moduli``: lateral_ratio, nu) and the mean-stress checks (:func:`mean_stress_check`);
    ``incremental_ratio``: d sigma_xx / d sigma_yy between consecutive strains (far fields);
    ``vacancy`` at ``map_strain`` (a multiple of 1e-3 among or besides ``strains``): centre, loads
    P1 = -sigma_xx_far, P2 = -sigma_yy_far (vacancy lattice), the ring/sector ``profiles`` with
    the Kirsch values for the fitted a, a = R and a = 2R, the fit, per-ring residuals, the
    ``concentration`` factor, the ``glide`` stresses at the dislocations and the ``maps``
    (per-particle positions relative to the centre, Cartesian and polar stresses, Kirsch at the
    fitted a), the ``anisotropic`` comparison (``validation.stress.anisotropic.AnisotropicComparison``
    as JSON: Kirsch and the anisotropic hole with the affine, perfect and vacancy far-field
    tangents); ``critical`` when an ``analyse_scene`` result is passed (:func:`critical_load`);
    ``passing`` (with ``passing=True``): :func:`anisotropic_passing_strain`.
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

    far = _far_field_rows(strains, perfect, vac, st_p, st_v, law, far_radius)
    incr = _incremental_ratios(far)
    vacancy = _vacancy_stress(vac, st_v[float(map_strain)], st_p[float(map_strain)], law,
                              map_strain, nu_theory, far_radius)
    return StressAnalysis(
        params=StressParams(m=int(m), n=int(n), strains=list(strains), nu_theory=float(nu_theory),
                            alpha=float(vac.alpha), ring_width=RING_WIDTH, sector_edges_deg=list(SECTOR_EDGES_DEG),
                            core_radius=CORE_RADIUS, far_radius=float(far_radius), wall_clearance=WALL_CLEARANCE,
                            dislocation_disc=DISLOCATION_DISC, lattice_area=LATTICE_AREA,
                            W=float(W), H0=float(vac.H0), n_particles_perfect=perfect.n_particles,
                            n_particles_vacancy=vac.n_particles, side_wall_factor=m / (m - 1.0)),
        far_field=tuple(far), incremental_ratio=tuple(incr), vacancy=vacancy,
        critical=critical_load(critical, vac, nu_theory, law.c_pp) if critical else None,
        passing=anisotropic_passing_strain(m, n, far_radius=far_radius) if passing else None)


def _far_field_rows(strains, perfect, vac, st_p, st_v, law, far_radius) -> list:
    """One :class:`FarFieldRow` per strain: the far fields of the perfect lattice ``perfect`` and
    the vacancy lattice ``vac`` from their relaxed states ``st_p``, ``st_v`` ({strain: state}),
    the affine and lattice theory's ratios, the contact families and the mean-stress checks."""
    W = perfect.W
    far = []
    for e in strains:
        sv = st_v[e]
        c = vacancy_centre(vac, sv["pos_n2"], sv["H"])
        bm = box_moduli(e, perfect.alpha)
        C_aff = lattice_tangent(*box_lattice_state(e, perfect.alpha))
        far.append(FarFieldRow(
            strain=e, perfect=FarField(**far_field(st_p[e], W)),
            vacancy=FarField(**far_field(sv, W, c, far_radius)),
            affine_ratio=1.0 / (3.0 * (1.0 - e) ** 2),
            lattice_lateral_ratio=float(bm["lateral_ratio"]), lattice_nu=float(bm["nu"]),
            affine_anisotropy=float(C_aff[0, 0, 0, 0] / C_aff[1, 1, 1, 1]),
            contacts_perfect=ContactFamilies.from_json(contact_families(st_p[e], W, law)),
            contacts_vacancy=ContactFamilies.from_json(contact_families(sv, W, law, c, far_radius)),
            mean_perfect=MeanStress(**mean_stress_check(st_p[e], W)),
            mean_vacancy=MeanStress(**mean_stress_check(sv, W))))
    return far


def _incremental_ratios(far) -> list:
    """d sigma_xx / d sigma_yy of the far fields between consecutive strains of ``far``."""
    incr = []
    for f0, f1 in zip(far[:-1], far[1:]):
        ratio = {}
        for lat in ("perfect", "vacancy"):
            d_xx = getattr(f1, lat).sxx - getattr(f0, lat).sxx
            d_yy = getattr(f1, lat).syy - getattr(f0, lat).syy
            ratio[lat] = d_xx / d_yy
        incr.append(IncrementalRatio(f0.strain, f1.strain, ratio["perfect"], ratio["vacancy"]))
    return incr


def _vacancy_stress(vac, sv, st_perfect, law, map_strain, nu_theory, far_radius) -> VacancyStress:
    """The stress around the vacancy of ``vac`` in its relaxed state ``sv`` at ``map_strain``
    (``st_perfect``: the perfect lattice's state there, for its tangent): the far-field loads, the
    ring profiles and Kirsch fit, the residuals, the concentration factor, the maps, the
    anisotropic comparison and the glide stresses."""
    W = vac.W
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
    for r_fit, r_a1, r_a2 in zip(*(ring_residuals(bins, kv, P2) for kv in (k_fit, k_a1, k_a2))):
        row = {k: r_fit[k] for k in ("ring", "r_mean", "core", "wall")}
        for key, rr in (("fit", r_fit), ("a1", r_a1), ("a2", r_a2)):
            row[f"rms_{key}"], row[f"rms_{key}_over_P2"] = rr["rms"], rr["rms_over_P2"]
        ring_res.append(RingResidual(**row))
    conc = concentration_factor(pos, vir, area, centre, ff["syy"], ff["syy_std"],
                                kirsch_a=((a_fit, P1, P2), (1.0, P1, P2), (2.0, P1, P2)))
    conc.update(theory=3.0 - nu_theory, kirsch_fit=conc["kirsch"][0], kirsch_a1=conc["kirsch"][1],
                kirsch_a2=conc["kirsch"][2])
    del conc["kirsch"]
    P = sv["piston_force"] / W
    sigma_far = np.array([[ff["sxx"], ff["sxy"]], [ff["sxy"], ff["syy"]]])
    r, th = polar_frame(pos, centre)
    sig = particle_stress(vir, area)
    pol = to_polar(sig, th)
    kir = hole_field_n22(kirsch_field(P1, P2), r, th, a_fit)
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
    tangents = measured_tangents({"perfect": st_perfect, "vacancy": sv}, law, W, centre, far_radius)
    hole = BinnedHole(bins, pos, vir, area, centre, P1, P2)
    aniso = anisotropic_comparison(hole, tangents, conc, kirsch_field(P1, P2))
    pref = next((t for t in aniso.theories if t.label == aniso.preferred), None)
    an_args = None if pref is None or pref.reason is not None else (
        symmetric_stiffness(next(t for t in tangents if t.source == "vacancy").C)[0], pref.a)
    glide = glide_stresses(vac, hole, H, P, sigma_far, nu_theory, a_fit, an_args)
    return VacancyStress(strain=float(map_strain), centre=_lst(centre), P=float(P), P1=P1, P2=P2,
                         far_field=FarField(**ff), profiles=RingProfiles(**profiles), fit=HoleFit(**fit),
                         ring_residuals=tuple(ring_res), concentration=Concentration(**conc), glide=glide,
                         maps=StressMaps(**maps), anisotropic=aniso)


def anisotropic_passing_strain(m=20, n=19, strains=PASSING_STRAINS, h_over_b=1.0,
                               far_radius=FAR_RADIUS) -> AnisotropicPassing:
    """The passing strain of the vacancy's dislocation pair with the packing's own tangent
    (``validation.stress.anisotropic.anisotropic_passing``): the perfect and the one-point-vacancy
    lattices (m x n) relaxed along the quasi-static protocol to ``strains`` (multiples of 1e-3),
    their far-field tangents and the affine one at each strain, and the self-consistent
    eps = e_P(C(eps)) per tangent. For the claims table: ``.value("vacancy")`` (energy factor,
    vacancy far-field tangent), ``.paper`` = sqrt(3)/(8 pi)."""
    perfect = named_scene("perfect", m=m, n=n)
    vac = named_scene("one-point", m=m, n=n)
    law = Law.from_scene(vac)
    st_p = {s["strain"]: s for s in relaxed_states(perfect, strains)}
    by_strain = {}
    for sv in relaxed_states(vac, strains):
        centre = vacancy_centre(vac, sv["pos_n2"], sv["H"])
        by_strain[sv["strain"]] = measured_tangents({"perfect": st_p[sv["strain"]], "vacancy": sv}, law,
                                                    vac.W, centre, far_radius)
    return anisotropic_passing(by_strain, m, n, h_over_b)
