"""Report section 7, "Theory against simulation in the linear regime": the Markdown built from one
:func:`validation.stress.linear_regime.stress_analysis` result (pure functions: no file I/O), Kirsch and the
anisotropic hole beside the particle stresses; the figures are :mod:`report.figures.stress`
(imported here, where the report finds a section's ``fig_*`` functions).
"""
from __future__ import annotations

import numpy as np

from ..format import _attr, _f, _pct, _pm
from .anisotropic import _anisotropic_lines, _passing_lines

# the figures of the section, found by report.build as this module's fig_* functions
from ..figures.stress import (fig_anisotropic_passing, fig_far_field, fig_ring_profiles,  # noqa: F401
                             fig_stress_maps)


def _far_table(result) -> list[str]:
    p = result.params
    lines = ["| $\\varepsilon_y$ | $P$ ($E$) | $\\sigma_{xx}/\\sigma_{yy}$ perfect | vacancy | "
             "affine $1/(3(1-\\varepsilon)^2)$ | lattice $C_{xxyy}/C_{yyyy}$ | "
             "$-\\sigma_{yy}^\\mathrm{far}/P$ perfect | vacancy | box mean $\\sigma_{yy}/(-P)$ - 1 | "
             "lattice-area mean $/(-P)$ |", "|---|---|---|---|---|---|---|---|---|---|"]
    for row in result.far_field:
        fp, fv = row.perfect, row.vacancy
        mp = row.mean_perfect
        lines.append(
            f"| {100 * row.strain:.1f} % | {fp.P:.3e} | {_pm(fp.ratio, fp.ratio_err, 4)} | "
            f"{_pm(fv.ratio, fv.ratio_err, 4)} | {row.affine_ratio:.4f} | "
            f"{row.lattice_lateral_ratio:.4f} | {fp.syy_over_P:.4f} | {fv.syy_over_P:.4f} | "
            f"{mp.syy_mean_voronoi / -mp.P - 1:.1e} | {mp.syy_mean_lattice / -mp.P:.4f} |")
    lines += ["", f"Side-wall factor $m/(m-1)$ = {p.side_wall_factor:.4f}."]
    return lines


def _contacts_table(result) -> list[str]:
    lines = ["| $\\varepsilon_y$ | lattice | $F_h/F_d$ | $k_h/k_d$ | share of $\\sigma_{xx}$ by horizontal contacts | "
             "$C_{xxxx}/C_{yyyy}$ | $C_{xxyy}/C_{yyyy}$ | $\\nu$ (isotropic projection) |",
             "|---|---|---|---|---|---|---|---|"]
    for row in result.far_field:
        lines.append(f"| {100 * row.strain:.1f} % | affine (theory) | 0 | 0 | 0 | "
                     f"{row.affine_anisotropy:.3f} | {row.lattice_lateral_ratio:.4f} | "
                     f"{row.lattice_nu:.4f} |")
        for lab, key in (("perfect, relaxed", "contacts_perfect"), ("vacancy, relaxed", "contacts_vacancy")):
            c = getattr(row, key)
            if c is None:
                continue
            lines.append(f"| | {lab} | {c.force_ratio_h:.4f} | {c.stiffness_ratio_h:.3f} | "
                         f"{_pct(c.xx_share_h)} | {c.anisotropy:.3f} | {c.lateral_ratio:.4f} | "
                         f"{c.nu_iso:.4f} |")
    return lines


def _ring_table(vac) -> list[str]:
    lines = ["| ring | $\\bar r$ ($R$) | rms, fitted $a$ | rms, $a = R$ | rms, $a = 2R$ | note |",
             "|---|---|---|---|---|---|"]
    for row in vac.ring_residuals:
        note = ", ".join(t for t, flag in (("core", row.core), ("wall rows", row.wall)) if flag)
        lines.append(f"| {row.ring} | {row.r_mean:.2f} | {_pct(row.rms_fit_over_P2, 1)} | "
                     f"{_pct(row.rms_a1_over_P2, 1)} | {_pct(row.rms_a2_over_P2, 1)} | {note} |")
    return lines


def _glide_lines(result) -> list[str]:
    vac = result.vacancy
    nu = result.params.nu_theory
    g = vac.glide
    if not g:
        return ["No dislocation with a non-zero Burgers vector was found at this strain."]
    lines = ["| core at ($R$) | $r$ from hole | angle of $b$ | $\\tau$ near core (disc "
             f"{result.params.dislocation_disc:g} $R$) | $\\tau$ far field | $\\tau$ Kirsch at core | "
             "$\\tau$ anisotropic hole at core | anisotropic box $\\tau$ | "
             f"theory $\\sqrt{{3}}(1-\\nu)P/4$ (signed, $\\nu = {nu:.4g}$) |", "|---|---|---|---|---|---|---|---|---|"]
    for d in g:
        t = d.tau_theory
        rel = [_f(None if v is None else v / t, 3)
               for v in (d.tau_kirsch, d.tau_anisotropic, d.tau_theory_anisotropic)]
        lines.append(
            f"| ({d.position[0]:.2f}, {d.position[1]:.2f}) | {d.r_from_centre:.2f} | "
            f"{d.angle_deg:.1f}° | {d.tau_core / t:.3f} ± {d.tau_core_std / abs(t):.3f} | "
            f"{d.tau_far / t:.3f} | {rel[0]} | {rel[1]} | {rel[2]} | {t:.3e} (= 1) |")
    return ["Resolved shear $\\sigma_{x'y'}$ in the glide frame of each dislocation (rotation "
            "`theory.dislocation.glide.rotate_stress` by the angle of $b$), in units of the theory's value:", ""] + lines


def _critical_lines(result) -> list[str]:
    c = result.critical
    if not c:
        return ["The critical load was not evaluated here (pass an `analyse_scene` result as "
                "`critical=` to `stress_analysis`)."]
    lines = [f"Passing strain (theory, $h = b$, $\\nu = {result.params.nu_theory:.4g}$): "
             f"{_pct(c.passing_strain)}. The passing load uses the incremental shear modulus "
             "$\\mu$ of the pre-compressed Hertz lattice at the event's strain "
             "(`theory.lattice.compressed_lattice.box_moduli`), $P_c = \\tau_P / (\\sqrt{3}(1-\\nu)/4)$; "
             "$P$ is the piston load on the branch before the event. That $\\mu$ is the isotropic "
             "projection of an anisotropic tangent (7.1), so $P_c$ is an estimate.", "",
             "| event | strain | strain / passing strain | $P$ ($E$) | $\\mu$ of the compressed lattice ($E$) | "
             "$\\tau_P$ ($E$) | passing load $P_c$ ($E$) | $P/P_c$ |", "|---|---|---|---|---|---|---|---|"]
    for key, lab in (("eps_split", "split"), ("eps_vanish", "vanish")):
        e = c.event(key)
        if not e:
            lines.append(f"| {lab} | not seen | | | | | | |")
            continue
        lines.append(f"| {lab} | {_pct(e.strain)} | {e.strain_over_passing:.3f} | {e.P:.3e} | "
                     f"{e.mu_lattice:.3e} | "
                     f"{e.tau_passing:.3e} | {e.P_passing:.3e} | {e.P_over_P_passing:.3f} |")
    return lines


def _axis_deviation(vac, core) -> str:
    """Sentence: mean signed (simulation - Kirsch fitted) / P2 of sigma_rr per sector, over the
    bins outside the core that hold no wall row."""
    pr = vac.profiles
    parts = []
    for sector, where in ((90.0, "above and below the hole"), (45.0, "on the diagonals"),
                          (0.0, "beside it")):
        d = [(s[0] - k[0]) / vac.P2 for s, k, sec, r, w in
             zip(pr.sim, pr.kirsch_fit, pr.sector_deg, pr.r_mean, pr.wall)
             if sec == sector and r >= core and not w and k[0] is not None]
        if d:
            parts.append(f"{where} (sector {sector:g}°) $\\sigma_{{rr}}$ - Kirsch averages "
                         f"{100 * float(np.mean(d)):+.1f} % of $P_2$")
    return ("; ".join(parts) + " (positive: less compressive than Kirsch).") if parts else ""


def stress_markdown(result: dict) -> str:
    """The Markdown of report section 7 from a :func:`validation.stress.linear_regime.stress_analysis` result
    (numbers with their errors; the explanations quote the measured values)."""
    lines = (_intro_lines(result) + _far_field_lines(result) + [""] + _hole_lines(result)
             + _glide_section_lines(result) + _critical_lines(result) + [""]
             + _anisotropic_lines(result) + [""] + _passing_lines(result))
    return "\n".join(lines) + "\n"


def _intro_lines(result) -> list[str]:
    """The scenes, the per-particle stress and the far field's particles."""
    p = result.params
    return [
        "## 7. Theory against simulation in the linear regime", "",
        f"Perfect and one-point-vacancy lattices, $m = {p.m}$, $n = {p.n}$ (Hertz, "
        f"$\\alpha = {p.alpha:g}$), relaxed along the quasi-static protocol to the strains "
        f"{', '.join(_pct(e, 1) for e in p.strains)}. Per-particle stress "
        "$\\sigma_i = \\mathrm{virial}_i / A_i$ (tension-positive, units of $E$). $A_i$ is the Voronoi "
        "area bounded by the walls (cells partition the box; used for the far fields, profiles, fit, "
        f"maps and glide stresses) or the lattice area $2\\sqrt{{3}}R^2 = {p.lattice_area:.4f}\\,R^2$ "
        "(the stress in the material; given beside the Voronoi value for the mean stress and the "
        "concentration factor). A coarse-grained stress is "
        "$\\sum_i \\mathrm{virial}_i / \\sum_i A_i$ over a bin; the theory is averaged over the same "
        f"particles with the same weights. Far field: particles at least {p.wall_clearance:g} $R$ "
        f"from every wall and, in the vacancy lattice, at least {p.far_radius:g} $R$ from the hole; "
        "error bars are the spread (std) over those particles.", "",
        "### 7.1 Far field, Poisson ratio and the piston load", "",
    ]


def _far_field_lines(result) -> list[str]:
    """7.1: the far-field table, the mean stress, the side-wall factor, the Poisson ratio, the
    anisotropy and the contact families."""
    p = result.params
    vac = result.vacancy
    far0 = result.far_field
    nu = p.nu_theory
    row_map = next((r for r in far0 if abs(r.strain - vac.strain) < 1e-12), far0[len(far0) // 2])
    cp, cv = row_map.contacts_perfect, row_map.contacts_vacancy
    incr = result.incremental_ratio
    return _far_table(result) + [
        "",
        "*Mean stress.* The Voronoi-weighted box mean of $\\sigma_{yy}$ equals $-P = -F_\\mathrm{piston}/W$ "
        "to the equilibrium tolerance (the virial theorem; the Voronoi areas sum to $WH$), in both "
        "lattices. With the lattice area the mean is a few per cent larger in magnitude, because "
        "$N \\cdot 2\\sqrt{3}R^2 < WH$ (the wall gaps).",
        "",
        f"*Far field against $-P$.* In the middle of the box $-\\sigma_{{yy}}/P$ = "
        f"{far0[0].perfect.syy_over_P:.4f} (perfect), close to $m/(m-1)$ = "
        f"{p.side_wall_factor:.4f}: the particles next to the side walls carry less vertical load "
        "(the end particles of the long rows have only two inclined contacts, those of the short rows a "
        "gap to the wall and a 1.5 times wider cell), so each row of $W = 2Rm$ carries its load $PW$ on "
        "$m - 1$ bulk-like particles. This is a finite-box effect of order $1/m$, not a failure of "
        "force balance. The Kirsch loads below are therefore the measured far field, "
        f"$P_1 = -\\sigma_{{xx}}^\\mathrm{{far}}$ = {vac.P1:.4e}, $P_2 = -\\sigma_{{yy}}^\\mathrm{{far}}$ = "
        f"{vac.P2:.4e} at {_pct(vac.strain, 1)} (piston $P$ = {vac.P:.4e}).",
        "",
        f"*Poisson ratio.* Theory (isotropic, $\\nu = {nu:.4g}$): $\\sigma_{{xx}}/\\sigma_{{yy}} = \\nu$. "
        "Under affine uniaxial strain only the inclined contacts load, each along $(1, \\sqrt{3}(1-\\varepsilon))$, "
        "so $\\sigma_{xx}/\\sigma_{yy} = 1/(3(1-\\varepsilon)^2) \\to 1/3$ exactly in the bulk. The relaxed "
        f"perfect lattice stays within {max(abs(r.perfect.ratio - r.affine_ratio) for r in far0):.1e} "
        "of that value: the inclined contacts push the particles sideways, the long rows (exactly "
        "wall to wall, horizontal contacts initially tangential) are squeezed and the horizontal "
        f"contacts start to carry load, but only {_pct(_attr(cp, 'xx_share_h'))} of $\\sigma_{{xx}}$ at "
        f"{_pct(row_map.strain, 1)} (force ratio horizontal/inclined {_f(_attr(cp, 'force_ratio_h'), 3)}). "
        "The measured incremental ratio $d\\sigma_{xx}/d\\sigma_{yy}$ between strains is "
        + ", ".join(f"{r.perfect:.4f} ({_pct(r.strain_lo, 1)}-{_pct(r.strain_hi, 1)})" for r in incr)
        + " for the perfect lattice, against the pre-compressed lattice theory's $C_{xxyy}/C_{yyyy}$ "
        "(" + ", ".join(f"{r.lattice_lateral_ratio:.4f}" for r in far0) + " at the same strains). "
        "The vacancy lattice has a larger ratio, in its far field (table) and over the whole box "
        "(" + ", ".join(f"{r.vacancy.box_ratio:.4f}" for r in far0) + " as box means, against " + ", ".join(f"{r.perfect.box_ratio:.4f}" for r in far0)
        + " perfect), and the horizontal contacts of its far field carry "
        f"{_pct(_attr(cv, 'xx_share_h'))} of $\\sigma_{{xx}}$ (perfect: {_pct(_attr(cp, 'xx_share_h'))}). "
        "We read this as the hole widening horizontally under the vertical load (its side neighbours "
        f"sit at $r$ = {vac.concentration.r_mean:.3f} $R$, $2R$ before relaxation) against long "
        "rows that span the box without slack, so that the side walls take the widening up: a "
        "discrete, finite-box effect well above the continuum's $O(\\pi a^2/WH)$.",
        "",
        "*Anisotropy.* The isotropic continuum is not the right model of this packing in the linear "
        "regime: Hertz contacts at zero overlap have zero stiffness, so the incremental tangent of "
        "the box lattice is strongly anisotropic, $C_{xxxx}/C_{yyyy}$ = "
        f"{row_map.affine_anisotropy:.3f} (affine theory, 1/9 for two bond families) and "
        f"{_f(_attr(cp, 'anisotropy'), 3)} / {_f(_attr(cv, 'anisotropy'), 3)} for the relaxed perfect / "
        "vacancy far field (isotropic: 1), although its isotropic projection gives "
        f"$\\nu \\approx$ {row_map.lattice_nu:.4f}. Contact families:", "",
    ] + _contacts_table(result)


def _hole_lines(result) -> list[str]:
    """7.2: the Kirsch fit around the vacancy, where it fails, and the concentration factor."""
    p = result.params
    vac = result.vacancy
    fit = vac.fit
    conc = vac.concentration
    outside = [r for r in vac.ring_residuals if not r.core and not r.wall]
    walls = [r for r in vac.ring_residuals if r.wall]
    core = [r for r in vac.ring_residuals if r.core]
    return [
        f"### 7.2 The stress field around the vacancy (Kirsch), $\\varepsilon_y$ = {_pct(vac.strain, 1)}", "",
        f"Rings {p.ring_width:g} $R$ wide (one spacing) about the hole centre (the mean of the "
        f"first shell) times three sectors of the angle folded into [0°, 90°] by the box's mirrors "
        f"(edges {', '.join(f'{e:g}°' for e in p.sector_edges_deg[1:-1])}; $\\sigma_{{r\\theta}}$ "
        "folded with sign(sin 2θ)). Hole radius fitted by least squares over the bins outside the "
        f"core ($\\bar r \\geq$ {p.core_radius:g} $R$, two spacings) that hold no wall row: "
        f"**$a$ = {fit.a:.3f} ± {fit.a_err:.3f} $R$** (error from the scatter of the residuals, "
        f"which is systematic), rms residual {_pct(fit.rms_over_P2, 1)} of $P_2$ over "
        f"{fit.n_res} values. Residual (rms of simulation - Kirsch over the sectors and the three "
        "components of a ring, in % of $P_2$):", "",
    ] + _ring_table(vac) + [
        "",
        "*Where continuum theory fails.* "
        + (f"In the core (r < {p.core_radius:g} $R$) the residual is "
           f"{', '.join(_pct(r.rms_fit_over_P2, 1) for r in core)}: the hole is one missing disk, "
           "its neighbours are discrete particles and the Kirsch field varies by order one across one "
           "of them. " if core else "")
        + (f"Outside it the residual falls slowly, from {_pct(outside[0].rms_fit_over_P2, 1)} at "
           f"{outside[0].r_mean:.1f} $R$ to {_pct(outside[-1].rms_fit_over_P2, 1)} at "
           f"{outside[-1].r_mean:.1f} $R$, instead of vanishing like the $a^2/r^2$ terms: "
           f"{_axis_deviation(vac, p.core_radius)} Whether this long-range, direction-dependent "
           "disturbance belongs to the anisotropic contact network (7.1) is tested in 7.4 with the "
           "anisotropic hole. "
           if outside else "")
        + ("The rings with the wall rows (" + ", ".join(f"{r.r_mean:.1f}" for r in walls) + " $R$) "
           f"deviate again ({', '.join(_pct(r.rms_fit_over_P2, 1) for r in walls)}): the walls are "
           f"only ~{min(r.r_mean for r in walls) / 2:.0f} spacings from the hole, and their rows "
           "carry the wall contacts and the wall gaps." if walls else ""),
        "",
        "*Concentration factor* at $\\theta = 0, \\pi$ ($\\sigma_{\\theta\\theta}$ of the "
        f"{conc.n} first-shell particles within 30° of the $x$ axis, at $\\bar r$ = "
        f"{conc.r_mean:.3f} $R$, over $\\sigma_{{yy}}^\\mathrm{{far}}$):", "",
        "| measured (lattice area) | measured (Voronoi) | Kirsch at those particles, fitted $a$ | "
        "$a = R$ | $a = 2R$ | theory at the hole edge $3 - \\nu$ |", "|---|---|---|---|---|---|",
        f"| {_pm(conc.lattice, conc.lattice_err)} | {_pm(conc.voronoi, conc.voronoi_err)} | "
        f"{_f(conc.kirsch_fit, 4)} | {_f(conc.kirsch_a1, 4)} | {_f(conc.kirsch_a2, 4)} | "
        f"{conc.theory:.4f} |", "",
        "The factor $3 - \\nu$ belongs to the hole edge $r = a$, where no particle centre is: the first "
        "shell sits at $r \\approx 2R$, i.e. at $r/a \\approx$ "
        f"{conc.r_mean / fit.a:.2f} for the fitted $a$, where Kirsch itself gives much less. "
        "The measured value is to be compared with Kirsch averaged over the same particles; the "
        "Voronoi value is lower still because the side neighbours' cells take in part of the empty "
        "site (a cell average over material and void).", "",
    ]


def _glide_section_lines(result) -> list[str]:
    """7.3: the resolved shear on the glide planes and why the near-core stress is not the
    Peach-Koehler force's."""
    vac = result.vacancy
    nu = result.params.nu_theory
    return ["### 7.3 Resolved shear on the glide planes", ""] + _glide_lines(result) + [
        "",
        "The far field rotated into the glide frame differs from the theory only by the far field's "
        "departures from $(-\\nu P, -P)$: $(\\sigma_{yy} - \\sigma_{xx})^\\mathrm{far} / (-(1 - \\nu) P)$ = "
        f"{(vac.far_field.syy - vac.far_field.sxx) / (-(1 - nu) * vac.P):.3f} "
        "(the factor $m/(m-1)$ and the lateral ratio of 7.1). "
        "At this strain the two dislocations are the bound pair at the hole "
        "(about one spacing from its centre): the disc around each core includes the hole and the "
        "other core, so the near-core stress measures the core, not the external stress the "
        "Peach-Koehler force needs.", "",
    ]
