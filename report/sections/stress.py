"""Report section 7, "Theory against simulation in the linear regime": the Markdown built from one
:func:`validation.stress.linear_regime.stress_analysis` result (pure functions: no file I/O), Kirsch and the
anisotropic hole beside the particle stresses; the figures are :mod:`report.figures.stress`
(imported here, where the report finds a section's ``fig_*`` functions).
"""
from __future__ import annotations

import math

import numpy as np

# the figures of the section, found by report.build as this module's fig_* functions
from ..figures.stress import (fig_anisotropic_passing, fig_far_field, fig_ring_profiles,  # noqa: F401
                             fig_stress_maps)


def _f(x, digits=4) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"


def _pm(x, err, digits=3) -> str:
    if x is None:
        return "n/a"
    return f"{x:.{digits}f} ± {err:.{digits}f}"


def _attr(record, name):
    """``record.name``, None when there is no record (e.g. no contact families in a small box)."""
    return None if record is None else getattr(record, name)


def _pct(x, digits=2) -> str:
    return "n/a" if x is None else f"{100 * x:.{digits}f} %"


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
            "`theory.glide.rotate_stress` by the angle of $b$), in units of the theory's value:", ""] + lines


def _critical_lines(result) -> list[str]:
    c = result.critical
    if not c:
        return ["The critical load was not evaluated here (pass an `analyse_scene` result as "
                "`critical=` to `stress_analysis`)."]
    lines = [f"Passing strain (theory, $h = b$, $\\nu = {result.params.nu_theory:.4g}$): "
             f"{_pct(c.passing_strain)}. The passing load uses the incremental shear modulus "
             "$\\mu$ of the pre-compressed Hertz lattice at the event's strain "
             "(`theory.compressed_lattice.box_moduli`), $P_c = \\tau_P / (\\sqrt{3}(1-\\nu)/4)$; "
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
    p = result.params
    vac = result.vacancy
    fit = vac.fit
    conc = vac.concentration
    far0 = result.far_field
    nu = p.nu_theory
    row_map = next((r for r in far0 if abs(r.strain - vac.strain) < 1e-12), far0[len(far0) // 2])
    cp, cv = row_map.contacts_perfect, row_map.contacts_vacancy
    outside = [r for r in vac.ring_residuals if not r.core and not r.wall]
    walls = [r for r in vac.ring_residuals if r.wall]
    core = [r for r in vac.ring_residuals if r.core]
    incr = result.incremental_ratio
    lines = [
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
    ] + _far_table(result) + [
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
    ] + _contacts_table(result) + [
        "",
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
        "### 7.3 Resolved shear on the glide planes", "",
    ] + _glide_lines(result) + [
        "",
        "The far field rotated into the glide frame differs from the theory only by the far field's "
        "departures from $(-\\nu P, -P)$: $(\\sigma_{yy} - \\sigma_{xx})^\\mathrm{far} / (-(1 - \\nu) P)$ = "
        f"{(vac.far_field.syy - vac.far_field.sxx) / (-(1 - nu) * vac.P):.3f} "
        "(the factor $m/(m-1)$ and the lateral ratio of 7.1). "
        "At this strain the two dislocations are the bound pair at the hole "
        "(about one spacing from its centre): the disc around each core includes the hole and the "
        "other core, so the near-core stress measures the core, not the external stress the "
        "Peach-Koehler force needs.", "",
    ] + _critical_lines(result) + [""] + _anisotropic_lines(result) + [""] + _passing_lines(result)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- the anisotropic solid

def _theory(a, label):
    return next((t for t in a.theories if t.label == label), None)


def _spread(a, source, key):
    """max - min of a theory quantity over the three symmetric choices of one tangent."""
    vals = [getattr(t, key) for t in a.theories if t.source == source and getattr(t, key) is not None]
    return max(vals) - min(vals) if len(vals) > 1 else None


def _anisotropic_lines(result) -> list[str]:
    """Section 7.4: Lekhnitskii's hole with the packing's tangents beside Kirsch, the residuals,
    the concentration factors, the choice of symmetric stiffness and the verdict."""
    a = result.vacancy.anisotropic
    if not a:
        return []
    kir = a.theories[0]
    lines = ["### 7.4 The solid this packing is: the anisotropic hole", "",
             "Lekhnitskii's traction-free hole in a rectilinearly anisotropic 2D solid "
             "(`theory.anisotropic`; the field depends on the material through the roots "
             "$\\mu_1, \\mu_2$ of its characteristic equation, $\\mu = i$ for isotropy) under the same "
             f"measured far load ($P_1$ = {a.P1:.4e}, $P_2$ = {a.P2:.4e}), averaged over the same "
             "bins and fitted in its hole radius like Kirsch, with three tangents of the box lattice "
             f"at {_pct(a.strain, 1)}: affine, and the mean contact state of the relaxed perfect lattice's "
             "and of the vacancy lattice's far field (7.1). The prestressed tangent has neither minor nor "
             "major symmetry; elasticity needs a symmetric stiffness, taken as its fully symmetrized part "
             "(main rows), or with $C_{12} = C_{xxyy}$ (the box's lateral response) or $C_{12} = C_{yyxx}$ "
             "(rows 'lateral', 'transposed').", "",
             "| tangent | $C_{xxxx}/C_{yyyy}$ | $C_{xxyy}$, $C_{yyxx}$ / $C_{yyyy}$ | $C_{xyxy}/C_{yyyy}$ | "
             "minor / major asymmetry | $\\mu_1$, $\\mu_2$ (symmetric part) |", "|---|---|---|---|---|---|"]
    for tan in a.tangents:
        C = tan.C_2222          # 4x4 rows xx, xy, yx, yy
        sym = _theory(a, f"anisotropic, {tan.source}, symmetric")
        roots = ("not positive definite" if sym is None or sym.roots is None else
                 f"{sym.roots[0]:+.3f}{sym.roots[1]:+.3f}i, {sym.roots[2]:+.3f}{sym.roots[3]:+.3f}i")
        lines.append(f"| {tan.source} | {tan.anisotropy:.3f} | {C[0][3] / C[3][3]:.4f}, {C[3][0] / C[3][3]:.4f} | "
                     f"{(C[1][1] + C[1][2]) / 2 / C[3][3]:.4f} | {tan.minor_asymmetry:.1e} / "
                     f"{tan.major_asymmetry:.1e} | {roots} |")
    lines += ["", "| theory | fitted $a$ ($R$) | long-range rms / $P_2$ | $\\sigma_{rr}$ - theory, sectors "
              "0° / 45° / 90° | $\\sigma_{\\theta\\theta}$ - theory, same | concentration at the hole edge | "
              "at the first shell |", "|---|---|---|---|---|---|---|"]
    for t in a.theories:
        if t.reason is not None:
            if t.choice == "symmetric":
                lines.append(f"| {t.label} | {t.reason} | | | | | |")
            continue
        devs = [" / ".join("n/a" if d is None else f"{100 * d:+.1f} %" for d in getattr(t, k))
                for k in ("sector_rr_dev_over_P2", "sector_tt_dev_over_P2")]
        lines.append(f"| {t.label} | {t.a:.3f} ± {t.a_err:.3f} | {_pct(t.long_range_rms_over_P2)} | "
                     f"{devs[0]} | {devs[1]} | {_f(t.concentration_edge, 4)} | "
                     f"{_f(t.concentration_first_shell, 4)} |")
    lines += ["", f"Measured at the first shell: {a.measured_concentration_lattice:.3f} (lattice area), "
              f"{a.measured_concentration_voronoi:.3f} (Voronoi). Residual per ring (rms over sectors and "
              "components, % of $P_2$):", "",
              "| ring | $\\bar r$ ($R$) | Kirsch | anisotropic, vacancy far field | anisotropic, perfect | note |",
              "|---|---|---|---|---|---|"]
    vac_t = _theory(a, "anisotropic, vacancy, symmetric")
    per_t = _theory(a, "anisotropic, perfect, symmetric")
    for i, ring in enumerate(a.rings):
        note = ", ".join(w for w, flag in (("core", a.ring_core[i]), ("wall rows", a.ring_wall[i])) if flag)
        cells = [_pct(t.ring_rms_over_P2[i], 1) if t and t.reason is None else "n/a"
                 for t in (kir, vac_t, per_t)]
        lines.append(f"| {ring} | {a.ring_r_mean[i]:.2f} | {' | '.join(cells)} | {note} |")
    wall_r = [r for r, w in zip(a.ring_r_mean, a.ring_wall) if w]
    walls = min(wall_r) / 2.0 if wall_r else float("nan")
    shell_r = result.vacancy.concentration.r_mean
    lines += ["", _choice_sentence(a), "", _verdict(a, kir, vac_t, per_t, shell_r, walls)]
    return lines


def _choice_sentence(a) -> str:
    parts = []
    for source in ("perfect", "vacancy"):
        d_rms = _spread(a, source, "long_range_rms_over_P2")
        d_edge = _spread(a, source, "concentration_edge")
        d_shell = _spread(a, source, "concentration_first_shell")
        if d_rms is not None:
            parts.append(f"{source}: long-range rms by {100 * d_rms:.2f} points of $P_2$, the edge "
                         f"concentration by {d_edge:.3f}, the first-shell one by {d_shell:.3f}")
    affine = [t for t in a.theories if t.source == "affine"]
    aff = (" The affine tangent is not positive definite under any of the three choices: with the "
           "horizontal contacts at zero overlap (zero Hertz stiffness) only two bond families carry "
           "stiffness, its bond part has the zero-energy strain $e_{xx} = -3 e_{yy}$, and the prestress "
           "tips it below zero; it has no hole solution." if affine and all(t.reason for t in affine) else "")
    return ("*Choice of the symmetric stiffness.* Across the three choices the numbers move little ("
            + "; ".join(parts) + ")." + aff)


def _verdict(a, kir, vac_t, per_t, shell_r, walls) -> str:
    """The verdict sentence from the numbers: how much of Kirsch's long-range residual the best
    anisotropic theory removes, the first-shell concentration, the 90-degree sector."""
    k_lr = kir.long_range_rms_over_P2
    rows = [(lab, t) for lab, t in (("vacancy far-field", vac_t), ("perfect-lattice", per_t))
            if t and t.reason is None]
    if not rows or k_lr is None:
        return "*Verdict.* No anisotropic tangent gave a hole solution here."
    best_lab, best = min(rows, key=lambda r: r[1].long_range_rms_over_P2)
    removed = 1 - best.long_range_rms_over_P2 / k_lr
    meas = a.measured_concentration_lattice
    how = (f"removes {100 * removed:.0f} % of it" if removed > 0 else
           f"removes none of it: the best anisotropic solution ({best_lab} tangent) leaves "
           f"{_pct(best.long_range_rms_over_P2)}, {100 * -removed:.0f} % more")
    conc = (f"At the first shell the anisotropic hole gives {best.concentration_first_shell:.3f} against "
            f"Kirsch's {kir.concentration_first_shell:.3f} and the measured {meas:.3f}: "
            + ("closer to the measurement." if abs(best.concentration_first_shell - meas)
               < abs(kir.concentration_first_shell - meas) else "further from the measurement.")
            + f" At the hole edge it gives {best.concentration_edge:.3f} against Kirsch's "
            f"{kir.concentration_edge:.3f}"
            + (": lower at the edge (the packing is soft along $x$) but larger at the first shell, so its "
               "field falls off more slowly." if best.concentration_edge < kir.concentration_edge
               and best.concentration_first_shell > kir.concentration_first_shell else "."))
    k90, b90 = kir.sector_rr_dev_over_P2[2], best.sector_rr_dev_over_P2[2]
    sectors = ("" if k90 is None or b90 is None else
               f" Above and below the hole (sector 90°) $\\sigma_{{rr}}$ - theory averages {100 * b90:+.1f} % of "
               f"$P_2$ for the anisotropic hole against {100 * k90:+.1f} % for Kirsch"
               + (": the soft-$x$ solid moves the field the wrong way there." if abs(b90) > abs(k90) else "."))
    return ("*Verdict.* Kirsch leaves a long-range residual of "
            f"{_pct(k_lr)} of $P_2$ (bins outside the core without wall rows); the linear anisotropic "
            f"solid with the packing's own tangent {how}. {conc}{sectors} "
            + ("So the residual is not the anisotropy of the linear continuum: what remains is what "
               "neither continuum has: the hole is one missing disk whose neighbours relax discretely "
               f"(7.1: the side neighbours move out to $r$ = {shell_r:.2f} $R$ and load the horizontal "
               "contacts), the contact state near the hole need not be the far field's whose tangent "
               f"the theory takes (not measured here), and the rigid walls are only ~{walls:.0f} spacings away."
               if removed <= 0 else "What remains is discreteness at the hole and the finite box."))


def _passing_lines(result) -> list[str]:
    """Section 7.5: the anisotropic passing estimate with the tangent along the sweep."""
    p = result.passing
    if not p:
        return []
    crit = result.critical
    meas = ", ".join(f"{lab} {_pct(crit.event(k).strain)}" for k, lab in (("eps_split", "split"),
                                                                           ("eps_vanish", "vanish"))
                     if crit is not None and crit.event(k))
    lines = ["### 7.5 The passing estimate with the packing's own tangent", "",
             "The passing stress of the pair, $\\tau_P = K b/(8\\pi h)$, with the energy factor $K(60°)$ of "
             "an edge dislocation in the anisotropic solid (Stroh; Hirth & Lothe's orthotropic closed form, "
             "`theory.anisotropic_glide`) in place of $\\mu/(1-\\nu)$, and the box's resolved shear "
             "$|\\tau| = \\frac{\\sqrt{3}}{4}(C_{yyyy} - C_{xxyy})|e_{yy}|$: "
             "$e_P = K (b/h) / (2\\sqrt{3}\\pi (C_{yyyy} - C_{xxyy}))$, $h = b$, with the symmetric part of "
             "the tangent measured along the sweep. For a 2D isotropic solid $K = 2\\mu(\\lambda+\\mu)/"
             "(\\lambda+2\\mu) = \\mu(1+\\nu)$ (2D $\\nu$), i.e. $\\mu/(1-\\nu')$ with the plane-strain "
             f"$\\nu' = \\nu/(1+\\nu)$: at $\\nu = 1/3$ the passing strain is {_pct(p.isotropic_2d)}; the "
             f"paper's {_pct(p.paper)} puts the 2D $\\nu$ into $\\mu/(1-\\nu)$ (9/8 of $K$). "
             "Off the symmetry planes the anisotropic field's lobes are unequal: the exact passing stress "
             "is the largest shear one dislocation exerts along its partner's path (for the vacancy the "
             "partner sits on the $-y'$ side in the glide frame of $+b$, 7.3, and the compression drives "
             "it to $+x'$; split at $s = 0$, the pair settles at the stable zero of the partner's field "
             "and passes at the largest lobe ahead, `theory.anisotropic_glide.passing_stress`), shown "
             "beside the largest lobe in any direction.", "",
             "| $\\varepsilon_y$ | $C_{xxxx}/C_{yyyy}$ perfect | vacancy | $e_P$ perfect | $e_P$ vacancy | "
             "exact: pair's path, largest lobe (vacancy) | concentration factor (box), vacancy |", "|---|---|---|---|---|---|---|"]
    strains = sorted({q.strain for q in p.points})
    for e in strains:
        q = {x.source: x for x in p.points if x.strain == e}
        per, vac = q.get("perfect"), q.get("vacancy")
        lines.append(f"| {_pct(e, 1)} | {_f(per and per.anisotropy, 3)} | {_f(vac and vac.anisotropy, 3)} | "
                     f"{_pct(per and per.strain_estimate)} | {_pct(vac and vac.strain_estimate)} | "
                     f"{_pct(vac and vac.strain_pair)}, {_pct(vac and vac.strain_largest)} | "
                     f"{_f(vac and vac.concentration_factor_box, 4)} |")
    lines += ["", "Self-consistent passing strain $\\varepsilon = e_P(C(\\varepsilon))$ (crossing of the "
              "columns with the strain, linear between the sweep's strains): "
              f"**{_pct(p.value('vacancy', 'estimate'))}** with the vacancy far-field tangent "
              f"(exact field along the pair's path: {_pct(p.value('vacancy', 'pair'))}; largest lobe "
              f"{_pct(p.value('vacancy', 'largest'))}), "
              f"{_pct(p.value('perfect', 'estimate'))} with the perfect lattice's "
              f"(exact: {_pct(p.value('perfect', 'pair'))}; largest lobe {_pct(p.value('perfect', 'largest'))}); "
              "the affine tangent has "
              "none (not positive definite). Against the paper's "
              f"{_pct(p.paper)}" + (f" and the measured {meas}" if meas else "") + ". The tangent's "
              "anisotropy changes with strain (the horizontal contacts load as the rows are squeezed), so "
              "only the self-consistent value is an estimate of the event"
              + (f"; above the split ({_pct(crit.eps_split.strain)}) the vacancy lattice's far field "
                 "is that of the split state." if crit is not None and crit.eps_split else ".")]
    return lines
