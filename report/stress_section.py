"""Report section 7, "Theory against simulation in the linear regime": Markdown and three figures
built from one :func:`validation.stress.stress_analysis` result (pure functions: no file I/O).

Stresses in the figures are divided by the measured far-field load P2 = -sigma_yy(far) of the
vacancy lattice (dimensionless), lengths are in R, strains in percent. Figures are built on
``matplotlib.figure.Figure`` (Agg) in the report's style context.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
import matplotlib.ticker  # noqa: E402

from .figures import styled  # noqa: E402

COMPONENTS = (("rr", r"\sigma_{rr}"), ("thth", r"\sigma_{\theta\theta}"), ("rth", r"\sigma_{r\theta}"))
SECTOR_COLOURS = {0.0: "#1f77b4", 45.0: "#2ca02c", 90.0: "#d62728"}
HOLE_STYLES = (("kirsch_fit", "fitted $a$", "-"), ("kirsch_a1", "$a = R$", "--"),
               ("kirsch_a2", "$a = 2R$", ":"))


def _f(x, digits=4) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"


def _pm(x, err, digits=3) -> str:
    if x is None:
        return "n/a"
    return f"{x:.{digits}f} ± {err:.{digits}f}"


def _pct(x, digits=2) -> str:
    return "n/a" if x is None else f"{100 * x:.{digits}f} %"


def _far_table(result) -> list[str]:
    p = result["params"]
    lines = ["| $\\varepsilon_y$ | $P$ ($E$) | $\\sigma_{xx}/\\sigma_{yy}$ perfect | vacancy | "
             "affine $1/(3(1-\\varepsilon)^2)$ | lattice $C_{xxyy}/C_{yyyy}$ | "
             "$-\\sigma_{yy}^\\mathrm{far}/P$ perfect | vacancy | box mean $\\sigma_{yy}/(-P)$ - 1 | "
             "lattice-area mean $/(-P)$ |", "|---|---|---|---|---|---|---|---|---|---|"]
    for row in result["far_field"]:
        fp, fv = row["perfect"], row["vacancy"]
        mp = row["mean_perfect"]
        lines.append(
            f"| {100 * row['strain']:.1f} % | {fp['P']:.3e} | {_pm(fp['ratio'], fp['ratio_err'], 4)} | "
            f"{_pm(fv['ratio'], fv['ratio_err'], 4)} | {row['affine_ratio']:.4f} | "
            f"{row['lattice_lateral_ratio']:.4f} | {fp['syy_over_P']:.4f} | {fv['syy_over_P']:.4f} | "
            f"{mp['syy_mean_voronoi'] / -mp['P'] - 1:.1e} | {mp['syy_mean_lattice'] / -mp['P']:.4f} |")
    lines += ["", f"Side-wall factor $m/(m-1)$ = {p['side_wall_factor']:.4f}."]
    return lines


def _contacts_table(result) -> list[str]:
    lines = ["| $\\varepsilon_y$ | lattice | $F_h/F_d$ | $k_h/k_d$ | share of $\\sigma_{xx}$ by horizontal contacts | "
             "$C_{xxxx}/C_{yyyy}$ | $C_{xxyy}/C_{yyyy}$ | $\\nu$ (isotropic projection) |",
             "|---|---|---|---|---|---|---|---|"]
    for row in result["far_field"]:
        lines.append(f"| {100 * row['strain']:.1f} % | affine (theory) | 0 | 0 | 0 | "
                     f"{row['affine_anisotropy']:.3f} | {row['lattice_lateral_ratio']:.4f} | "
                     f"{row['lattice_nu']:.4f} |")
        for lab, key in (("perfect, relaxed", "contacts_perfect"), ("vacancy, relaxed", "contacts_vacancy")):
            c = row.get(key)
            if c is None:
                continue
            lines.append(f"| | {lab} | {c['force_ratio_h']:.4f} | {c['stiffness_ratio_h']:.3f} | "
                         f"{_pct(c['xx_share_h'])} | {c['anisotropy']:.3f} | {c['lateral_ratio']:.4f} | "
                         f"{c['nu_iso']:.4f} |")
    return lines


def _ring_table(vac) -> list[str]:
    lines = ["| ring | $\\bar r$ ($R$) | rms, fitted $a$ | rms, $a = R$ | rms, $a = 2R$ | note |",
             "|---|---|---|---|---|---|"]
    for row in vac["ring_residuals"]:
        note = ", ".join(t for t, flag in (("core", row["core"]), ("wall rows", row["wall"])) if flag)
        lines.append(f"| {row['ring']} | {row['r_mean']:.2f} | {_pct(row['rms_fit_over_P2'], 1)} | "
                     f"{_pct(row['rms_a1_over_P2'], 1)} | {_pct(row['rms_a2_over_P2'], 1)} | {note} |")
    return lines


def _glide_lines(result) -> list[str]:
    vac = result["vacancy"]
    nu = result["params"]["nu_theory"]
    g = vac["glide"]
    if not g:
        return ["No dislocation with a non-zero Burgers vector was found at this strain."]
    lines = ["| core at ($R$) | $r$ from hole | angle of $b$ | $\\tau$ near core (disc "
             f"{result['params']['dislocation_disc']:g} $R$) | $\\tau$ far field | $\\tau$ Kirsch at core | "
             f"theory $\\sqrt{{3}}(1-\\nu)P/4$ (signed, $\\nu = {nu:.4g}$) |", "|---|---|---|---|---|---|---|"]
    for d in g:
        t = d["tau_theory"]
        lines.append(
            f"| ({d['position'][0]:.2f}, {d['position'][1]:.2f}) | {d['r_from_centre']:.2f} | "
            f"{d['angle_deg']:.1f}° | {d['tau_core'] / t:.3f} ± {d['tau_core_std'] / abs(t):.3f} | "
            f"{d['tau_far'] / t:.3f} | {_f(None if d['tau_kirsch'] is None else d['tau_kirsch'] / t, 3)} | "
            f"{t:.3e} (= 1) |")
    return ["Resolved shear $\\sigma_{x'y'}$ in the glide frame of each dislocation (rotation "
            "`theory.glide.rotate_stress` by the angle of $b$), in units of the theory's value:", ""] + lines


def _critical_lines(result) -> list[str]:
    c = result.get("critical")
    if not c:
        return ["The critical load was not evaluated here (pass an `analyse_scene` result as "
                "`critical=` to `stress_analysis`)."]
    lines = [f"Passing strain (theory, $h = b$, $\\nu = {result['params']['nu_theory']:.4g}$): "
             f"{_pct(c['passing_strain'])}. The passing load uses the incremental shear modulus "
             "$\\mu$ of the pre-compressed Hertz lattice at the event's strain "
             "(`theory.compressed_lattice.box_moduli`), $P_c = \\tau_P / (\\sqrt{3}(1-\\nu)/4)$; "
             "$P$ is the piston load on the branch before the event. That $\\mu$ is the isotropic "
             "projection of an anisotropic tangent (7.1), so $P_c$ is an estimate.", "",
             "| event | strain | strain / passing strain | $P$ ($E$) | $\\mu$ of the compressed lattice ($E$) | "
             "$\\tau_P$ ($E$) | passing load $P_c$ ($E$) | $P/P_c$ |", "|---|---|---|---|---|---|---|---|"]
    for key, lab in (("eps_split", "split"), ("eps_vanish", "vanish")):
        e = c.get(key)
        if not e:
            lines.append(f"| {lab} | not seen | | | | | | |")
            continue
        lines.append(f"| {lab} | {_pct(e['strain'])} | {e['strain_over_passing']:.3f} | {e['P']:.3e} | "
                     f"{e['mu_lattice']:.3e} | "
                     f"{e['tau_passing']:.3e} | {e['P_passing']:.3e} | {e['P_over_P_passing']:.3f} |")
    return lines


def _axis_deviation(vac, core) -> str:
    """Sentence: mean signed (simulation - Kirsch fitted) / P2 of sigma_rr per sector, over the
    bins outside the core that hold no wall row."""
    pr = vac["profiles"]
    parts = []
    for sector, where in ((90.0, "above and below the hole"), (45.0, "on the diagonals"),
                          (0.0, "beside it")):
        d = [(s[0] - k[0]) / vac["P2"] for s, k, sec, r, w in
             zip(pr["sim"], pr["kirsch_fit"], pr["sector_deg"], pr["r_mean"], pr["wall"])
             if sec == sector and r >= core and not w and k[0] is not None]
        if d:
            parts.append(f"{where} (sector {sector:g}°) $\\sigma_{{rr}}$ - Kirsch averages "
                         f"{100 * float(np.mean(d)):+.1f} % of $P_2$")
    return ("; ".join(parts) + " (positive: less compressive than Kirsch).") if parts else ""


def stress_markdown(result: dict) -> str:
    """The Markdown of report section 7 from a :func:`validation.stress.stress_analysis` result
    (numbers with their errors; the explanations quote the measured values)."""
    p = result["params"]
    vac = result["vacancy"]
    fit = vac["fit"]
    conc = vac["concentration"]
    far0 = result["far_field"]
    nu = p["nu_theory"]
    row_map = next((r for r in far0 if abs(r["strain"] - vac["strain"]) < 1e-12), far0[len(far0) // 2])
    cp = row_map.get("contacts_perfect") or {}
    cv = row_map.get("contacts_vacancy") or {}
    outside = [r for r in vac["ring_residuals"] if not r["core"] and not r["wall"]]
    walls = [r for r in vac["ring_residuals"] if r["wall"]]
    core = [r for r in vac["ring_residuals"] if r["core"]]
    incr = result.get("incremental_ratio") or []
    lines = [
        "## 7. Theory against simulation in the linear regime", "",
        f"Perfect and one-point-vacancy lattices, $m = {p['m']}$, $n = {p['n']}$ (Hertz, "
        f"$\\alpha = {p['alpha']:g}$), relaxed along the quasi-static protocol to the strains "
        f"{', '.join(_pct(e, 1) for e in p['strains'])}. Per-particle stress "
        "$\\sigma_i = \\mathrm{virial}_i / A_i$ (tension-positive, units of $E$). $A_i$ is the Voronoi "
        "area bounded by the walls (cells partition the box; used for the far fields, profiles, fit, "
        f"maps and glide stresses) or the lattice area $2\\sqrt{{3}}R^2 = {p['lattice_area']:.4f}\\,R^2$ "
        "(the stress in the material; given beside the Voronoi value for the mean stress and the "
        "concentration factor). A coarse-grained stress is "
        "$\\sum_i \\mathrm{virial}_i / \\sum_i A_i$ over a bin; the theory is averaged over the same "
        f"particles with the same weights. Far field: particles at least {p['wall_clearance']:g} $R$ "
        f"from every wall and, in the vacancy lattice, at least {p['far_radius']:g} $R$ from the hole; "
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
        f"{far0[0]['perfect']['syy_over_P']:.4f} (perfect), close to $m/(m-1)$ = "
        f"{p['side_wall_factor']:.4f}: the particles next to the side walls carry less vertical load "
        "(the end particles of the long rows have only two inclined contacts, those of the short rows a "
        "gap to the wall and a 1.5 times wider cell), so each row of $W = 2Rm$ carries its load $PW$ on "
        "$m - 1$ bulk-like particles. This is a finite-box effect of order $1/m$, not a failure of "
        "force balance. The Kirsch loads below are therefore the measured far field, "
        f"$P_1 = -\\sigma_{{xx}}^\\mathrm{{far}}$ = {vac['P1']:.4e}, $P_2 = -\\sigma_{{yy}}^\\mathrm{{far}}$ = "
        f"{vac['P2']:.4e} at {_pct(vac['strain'], 1)} (piston $P$ = {vac['P']:.4e}).",
        "",
        f"*Poisson ratio.* Theory (isotropic, $\\nu = {nu:.4g}$): $\\sigma_{{xx}}/\\sigma_{{yy}} = \\nu$. "
        "Under affine uniaxial strain only the inclined contacts load, each along $(1, \\sqrt{3}(1-\\varepsilon))$, "
        "so $\\sigma_{xx}/\\sigma_{yy} = 1/(3(1-\\varepsilon)^2) \\to 1/3$ exactly in the bulk. The relaxed "
        f"perfect lattice stays within {max(abs(r['perfect']['ratio'] - r['affine_ratio']) for r in far0):.1e} "
        "of that value: the inclined contacts push the particles sideways, the long rows (exactly "
        "wall to wall, horizontal contacts initially tangential) are squeezed and the horizontal "
        f"contacts start to carry load, but only {_pct(cp.get('xx_share_h'))} of $\\sigma_{{xx}}$ at "
        f"{_pct(row_map['strain'], 1)} (force ratio horizontal/inclined {_f(cp.get('force_ratio_h'), 3)}). "
        "The measured incremental ratio $d\\sigma_{xx}/d\\sigma_{yy}$ between strains is "
        + ", ".join(f"{r['perfect']:.4f} ({_pct(r['strain_lo'], 1)}-{_pct(r['strain_hi'], 1)})" for r in incr)
        + " for the perfect lattice, against the pre-compressed lattice theory's $C_{xxyy}/C_{yyyy}$ "
        "(" + ", ".join(f"{r['lattice_lateral_ratio']:.4f}" for r in far0) + " at the same strains). "
        "The vacancy lattice has a larger ratio, in its far field (table) and over the whole box "
        "(" + ", ".join(f"{r['vacancy']['box_ratio']:.4f}" for r in far0) + " as box means, against " + ", ".join(f"{r['perfect']['box_ratio']:.4f}" for r in far0)
        + " perfect), and the horizontal contacts of its far field carry "
        f"{_pct(cv.get('xx_share_h'))} of $\\sigma_{{xx}}$ (perfect: {_pct(cp.get('xx_share_h'))}). "
        "We read this as the hole widening horizontally under the vertical load (its side neighbours "
        f"sit at $r$ = {vac['concentration']['r_mean']:.3f} $R$, $2R$ before relaxation) against long "
        "rows that span the box without slack, so that the side walls take the widening up: a "
        "discrete, finite-box effect well above the continuum's $O(\\pi a^2/WH)$.",
        "",
        "*Anisotropy.* The isotropic continuum is not the right model of this packing in the linear "
        "regime: Hertz contacts at zero overlap have zero stiffness, so the incremental tangent of "
        "the box lattice is strongly anisotropic, $C_{xxxx}/C_{yyyy}$ = "
        f"{row_map['affine_anisotropy']:.3f} (affine theory, 1/9 for two bond families) and "
        f"{_f(cp.get('anisotropy'), 3)} / {_f(cv.get('anisotropy'), 3)} for the relaxed perfect / "
        "vacancy far field (isotropic: 1), although its isotropic projection gives "
        f"$\\nu \\approx$ {row_map['lattice_nu']:.4f}. Contact families:", "",
    ] + _contacts_table(result) + [
        "",
        f"### 7.2 The stress field around the vacancy (Kirsch), $\\varepsilon_y$ = {_pct(vac['strain'], 1)}", "",
        f"Rings {p['ring_width']:g} $R$ wide (one spacing) about the hole centre (the mean of the "
        f"first shell) times three sectors of the angle folded into [0°, 90°] by the box's mirrors "
        f"(edges {', '.join(f'{e:g}°' for e in p['sector_edges_deg'][1:-1])}; $\\sigma_{{r\\theta}}$ "
        "folded with sign(sin 2θ)). Hole radius fitted by least squares over the bins outside the "
        f"core ($\\bar r \\geq$ {p['core_radius']:g} $R$, two spacings) that hold no wall row: "
        f"**$a$ = {fit['a']:.3f} ± {fit['a_err']:.3f} $R$** (error from the scatter of the residuals, "
        f"which is systematic), rms residual {_pct(fit['rms_over_P2'], 1)} of $P_2$ over "
        f"{fit['n_res']} values. Residual (rms of simulation - Kirsch over the sectors and the three "
        "components of a ring, in % of $P_2$):", "",
    ] + _ring_table(vac) + [
        "",
        "*Where continuum theory fails.* "
        + (f"In the core (r < {p['core_radius']:g} $R$) the residual is "
           f"{', '.join(_pct(r['rms_fit_over_P2'], 1) for r in core)}: the hole is one missing disk, "
           "its neighbours are discrete particles and the Kirsch field varies by order one across one "
           "of them. " if core else "")
        + (f"Outside it the residual falls slowly, from {_pct(outside[0]['rms_fit_over_P2'], 1)} at "
           f"{outside[0]['r_mean']:.1f} $R$ to {_pct(outside[-1]['rms_fit_over_P2'], 1)} at "
           f"{outside[-1]['r_mean']:.1f} $R$, instead of vanishing like the $a^2/r^2$ terms: "
           f"{_axis_deviation(vac, p['core_radius'])} This long-range, direction-dependent disturbance belongs to the "
           "anisotropic contact network (7.1); the isotropic Kirsch solution cannot carry it. "
           if outside else "")
        + ("The rings with the wall rows (" + ", ".join(f"{r['r_mean']:.1f}" for r in walls) + " $R$) "
           f"deviate again ({', '.join(_pct(r['rms_fit_over_P2'], 1) for r in walls)}): the walls are "
           f"only ~{min(r['r_mean'] for r in walls) / 2:.0f} spacings from the hole, and their rows "
           "carry the wall contacts and the wall gaps." if walls else ""),
        "",
        "*Concentration factor* at $\\theta = 0, \\pi$ ($\\sigma_{\\theta\\theta}$ of the "
        f"{conc['n']} first-shell particles within 30° of the $x$ axis, at $\\bar r$ = "
        f"{conc['r_mean']:.3f} $R$, over $\\sigma_{{yy}}^\\mathrm{{far}}$):", "",
        "| measured (lattice area) | measured (Voronoi) | Kirsch at those particles, fitted $a$ | "
        "$a = R$ | $a = 2R$ | theory at the hole edge $3 - \\nu$ |", "|---|---|---|---|---|---|",
        f"| {_pm(conc['lattice'], conc['lattice_err'])} | {_pm(conc['voronoi'], conc['voronoi_err'])} | "
        f"{_f(conc['kirsch_fit'], 4)} | {_f(conc['kirsch_a1'], 4)} | {_f(conc['kirsch_a2'], 4)} | "
        f"{conc['theory']:.4f} |", "",
        "The factor $3 - \\nu$ belongs to the hole edge $r = a$, where no particle centre is: the first "
        "shell sits at $r \\approx 2R$, i.e. at $r/a \\approx$ "
        f"{conc['r_mean'] / fit['a']:.2f} for the fitted $a$, where Kirsch itself gives much less. "
        "The measured value is to be compared with Kirsch averaged over the same particles; the "
        "Voronoi value is lower still because the side neighbours' cells take in part of the empty "
        "site (a cell average over material and void).", "",
        "### 7.3 Resolved shear on the glide planes", "",
    ] + _glide_lines(result) + [
        "",
        "The far field rotated into the glide frame differs from the theory only by the far field's "
        "departures from $(-\\nu P, -P)$: $(\\sigma_{yy} - \\sigma_{xx})^\\mathrm{far} / (-(1 - \\nu) P)$ = "
        f"{(vac['far_field']['syy'] - vac['far_field']['sxx']) / (-(1 - nu) * vac['P']):.3f} "
        "(the factor $m/(m-1)$ and the lateral ratio of 7.1). "
        "At this strain the two dislocations are the bound pair at the hole "
        "(about one spacing from its centre): the disc around each core includes the hole and the "
        "other core, so the near-core stress measures the core, not the external stress the "
        "Peach-Koehler force needs.", "",
    ] + _critical_lines(result)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- figures

def _nan(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


@styled
def fig_stress_maps(result) -> Figure:
    """Per-particle sigma_rr, sigma_thth, sigma_rth (Voronoi areas) about the vacancy, simulation
    beside Kirsch with the fitted a (same colour scale per row), in units of P2; lengths in R."""
    vac = result["vacancy"]
    mp = vac["maps"]
    P2 = vac["P2"]
    x, y = _nan(mp["x"]), _nan(mp["y"])
    box = mp["box"]
    fig = Figure(figsize=(7.0, 8.6), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True, sharey=True)
    a = vac["fit"]["a"]
    for row, (key, tex) in enumerate(COMPONENTS):
        skey = {"rr": "srr", "thth": "stt", "rth": "srt"}[key]
        sim = _nan(mp[skey]) / P2
        kir = _nan(mp["kirsch_" + skey]) / P2
        both = np.concatenate([sim[np.isfinite(sim)], kir[np.isfinite(kir)]])
        lo, hi = np.percentile(both, [2, 98]) if both.size else (-1.0, 0.0)
        cmap = "RdBu_r" if key == "rth" else "viridis"
        if key == "rth":
            hi = max(abs(lo), abs(hi))
            lo = -hi
        for col, (vals, title) in enumerate(((sim, "simulation"), (kir, f"Kirsch, $a$ = {a:.2f} $R$"))):
            ax = axes[row, col]
            ok = np.isfinite(vals)
            sc = ax.scatter(x[ok], y[ok], c=vals[ok], s=16, marker="h", cmap=cmap, vmin=lo, vmax=hi,
                            linewidths=0)
            ax.scatter(x[~ok], y[~ok], s=16, marker="h", color="#bbbbbb", linewidths=0)
            ax.add_patch(Circle((0, 0), a, fill=False, ls="--", lw=0.8, color="k"))
            ax.plot([box[0], box[1], box[1], box[0], box[0]], [box[2], box[2], box[3], box[3], box[2]],
                    color="k", lw=1.0)
            ax.set_aspect("equal")
            ax.grid(False)
            ax.set_title(f"${tex}/P_2$, {title}")
            if row == 2:
                ax.set_xlabel("$x - x_c$ ($R$)")
            if col == 0:
                ax.set_ylabel("$y - y_c$ ($R$)")
        fig.colorbar(sc, ax=axes[row, :], shrink=0.9, label=f"${tex}/P_2$ (-)")
    fig.suptitle(f"Stresses around the vacancy at $\\varepsilon_y$ = {100 * mp['strain']:.1f} %, "
                 f"$P_2$ = {P2:.3e} $E$")
    return fig


@styled
def fig_ring_profiles(result) -> Figure:
    """Ring/sector profiles of sigma_rr, sigma_thth, sigma_rth (folded) against r: simulation
    (points, bars = spread) and Kirsch over the same bins for the fitted a, a = R, a = 2R (lines);
    last panel: rms residual per ring (percent of P2, log scale) against r, core and wall rings
    marked."""
    vac = result["vacancy"]
    pr = vac["profiles"]
    P2 = vac["P2"]
    r = _nan(pr["r_mean"])
    sectors = np.array(pr["sector_deg"], dtype=float)
    sim = np.array([_nan(v) for v in pr["sim"]]) / P2
    std = np.array([_nan(v) for v in pr["std"]]) / P2
    fig = Figure(figsize=(9.0, 6.6), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for c, (key, tex) in enumerate(COMPONENTS):
        ax = axes[c]
        for s, colour in SECTOR_COLOURS.items():
            sel = sectors == s
            if not sel.any():
                continue
            order = np.argsort(r[sel])
            rs = r[sel][order]
            ax.errorbar(rs, sim[sel][order, c], yerr=std[sel][order, c], fmt="o", ms=3.5, color=colour,
                        capsize=2, label=f"sim, sector {s:g}°")
            for hk, hlab, ls in HOLE_STYLES:
                kv = np.array([_nan(v) for v in pr[hk]])[sel][order, c] / P2
                ax.plot(rs, kv, ls=ls, color=colour, lw=1.0,
                        label=f"Kirsch, {hlab}" if s == 0.0 else None)
        ax.axvspan(0, result["params"]["core_radius"], color="#dddddd", alpha=0.5, lw=0)
        ax.set_xlabel("$r$ ($R$)")
        ax.set_ylabel(f"${tex}/P_2$ (-)" + (" (folded)" if key == "rth" else ""))
        ax.set_title(f"${tex}$")
    axes[0].legend(loc="best", ncol=1)
    ax = axes[3]
    rr = vac["ring_residuals"]
    rm = np.array([x["r_mean"] for x in rr])
    for hk, hlab, ls in (("fit", "fitted $a$", "-"), ("a1", "$a = R$", "--"), ("a2", "$a = 2R$", ":")):
        v = _nan([x[f"rms_{hk}_over_P2"] for x in rr]) * 100
        ax.plot(rm, v, ls=ls, marker="o", ms=3.5, color="k", label=f"Kirsch, {hlab}")
    for x in rr:
        if x["wall"]:
            ax.axvline(x["r_mean"], color="#9467bd", lw=0.8, alpha=0.6)
    ax.axvspan(0, result["params"]["core_radius"], color="#dddddd", alpha=0.5, lw=0)
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(matplotlib.ticker.FixedLocator([0.5, 1, 2, 5, 10, 20, 50]))
    ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("$r$ ($R$)")
    ax.set_ylabel("rms(simulation - Kirsch) / $P_2$ (%)")
    ax.set_title("residual per ring (grey: core; violet: wall rows)")
    ax.legend(loc="best")
    fig.suptitle(f"Ring profiles at $\\varepsilon_y$ = {100 * vac['strain']:.1f} %, "
                 f"fitted $a$ = {vac['fit']['a']:.2f} ± {vac['fit']['a_err']:.2f} $R$")
    return fig


@styled
def fig_far_field(result) -> Figure:
    """Left: far-field sigma_xx / sigma_yy against strain (perfect and vacancy lattices, bars =
    spread) with nu, the affine 1/(3 (1 - eps)^2) and the lattice theory's C_xxyy / C_yyyy.
    Middle: -sigma_yy(far) / P and the box mean against m / (m - 1) and 1. Right: the concentration
    factor, measured (two areas) and Kirsch over the same particles, against 3 - nu."""
    p = result["params"]
    far = result["far_field"]
    eps = np.array([r["strain"] for r in far]) * 100
    nu = p["nu_theory"]
    fig = Figure(figsize=(10.0, 3.5), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3, width_ratios=(1.2, 1.0, 1.0))
    dx = 0.015 * (eps.max() - eps.min() + 0.1)
    for (lat, colour, mk), off in zip((("perfect", "#1f77b4", "o"), ("vacancy", "#d62728", "s")), (-dx, dx)):
        ax1.errorbar(eps + off, [r[lat]["ratio"] for r in far], yerr=[r[lat]["ratio_err"] for r in far],
                     fmt=mk, color=colour, capsize=2, label=f"{lat} (far field)")
        ax1.plot(eps + off, [r[lat]["box_ratio"] for r in far], mk, mfc="none", color=colour,
                 label=f"{lat} (box mean)")
    ax1.axhline(nu, color="k", lw=1.0, label=f"$\\nu$ = {nu:.4g}")
    ax1.plot(eps, [r["affine_ratio"] for r in far], "k--", label="affine $1/(3(1-\\varepsilon)^2)$")
    ax1.plot(eps, [r["lattice_lateral_ratio"] for r in far], "k:", label="lattice $C_{xxyy}/C_{yyyy}$")
    ax1.set_xlabel("strain $\\varepsilon_y$ (%)")
    ax1.set_ylabel("$\\sigma_{xx}/\\sigma_{yy}$ (-)")
    ax1.set_title("lateral stress ratio against $\\nu$")
    ax1.legend(loc="best", fontsize=6.5)
    for (lat, colour, mk), off in zip((("perfect", "#1f77b4", "o"), ("vacancy", "#d62728", "s")), (-dx, dx)):
        ax2.errorbar(eps + off, [r[lat]["syy_over_P"] for r in far],
                     yerr=[r[lat]["syy_std"] / r[lat]["P"] for r in far], fmt=mk, color=colour,
                     capsize=2, label=f"{lat}, far field")
        ax2.plot(eps + off, [r[f"mean_{lat}"]["syy_mean_voronoi"] / -r[f"mean_{lat}"]["P"] for r in far], mk,
                 mfc="none", color=colour, label=f"{lat}, box mean (Voronoi)")
    ax2.axhline(p["side_wall_factor"], color="k", ls="--", lw=1.0, label="$m/(m-1)$")
    ax2.axhline(1.0, color="k", lw=1.0, label="$-\\sigma_{yy} = P$")
    ax2.set_xlabel("strain $\\varepsilon_y$ (%)")
    ax2.set_ylabel("$-\\sigma_{yy}/P$ (-)")
    ax2.set_title("vertical stress against the piston load")
    ax2.legend(loc="best", fontsize=6.5)
    conc = result["vacancy"]["concentration"]
    labels = ["sim\nlattice $A$", "sim\nVoronoi $A$", "Kirsch\nfitted $a$", "Kirsch\n$a = R$",
              "Kirsch\n$a = 2R$"]
    vals = [conc["lattice"], conc["voronoi"], conc["kirsch_fit"], conc["kirsch_a1"], conc["kirsch_a2"]]
    errs = [conc["lattice_err"], conc["voronoi_err"], 0.0, 0.0, 0.0]
    xs = np.arange(len(labels))
    ax3.bar(xs, _nan(vals), yerr=errs, capsize=3,
            color=["#d62728", "#ff9896", "#7f7f7f", "#aaaaaa", "#cccccc"])
    ax3.axhline(conc["theory"], color="k", ls="--", lw=1.0, label=f"$3 - \\nu$ = {conc['theory']:.3f} (hole edge)")
    ax3.set_xticks(xs, labels)
    ax3.set_xlabel("estimate (same first-shell particles)")
    ax3.set_ylabel("$\\sigma_{\\theta\\theta}(\\theta = 0, \\pi)/\\sigma_{yy}^{far}$ (-)")
    ax3.set_title(f"concentration factor, first shell ($r$ = {conc['r_mean']:.2f} $R$)")
    ax3.legend(loc="upper left", fontsize=6.5)
    return fig
