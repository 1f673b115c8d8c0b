"""Report section 7.4 and 7.5: the anisotropic hole (Lekhnitskii, with the packing's tangent
stiffnesses beside Kirsch) and the passing strain of the anisotropic solid, as Markdown lines
from one :func:`validation.stress.linear_regime.stress_analysis` result (pure functions)."""
from __future__ import annotations

from ..format import _f, _pct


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
             "(`theory.lattice.anisotropic`; the field depends on the material through the roots "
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
             "`theory.lattice.anisotropic_glide`) in place of $\\mu/(1-\\nu)$, and the box's resolved shear "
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
             "and passes at the largest lobe ahead, `theory.lattice.anisotropic_glide.passing_stress`), shown "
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
