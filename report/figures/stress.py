"""Report section 7's figures, built from one :func:`validation.stress.linear_regime.stress_analysis` result
(pure functions: no file I/O): the stress maps, the ring profiles, the far field and concentration
factor, the anisotropic passing estimate; simulation beside Kirsch and the anisotropic hole.

Stresses are divided by the measured far-field load P2 = -sigma_yy(far) of the vacancy lattice
(dimensionless), lengths are in R, strains in percent. Figures are built on
``matplotlib.figure.Figure`` (Agg) in the report's style context.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
import matplotlib.ticker  # noqa: E402

from .paper import styled  # noqa: E402

COMPONENTS = (("rr", r"\sigma_{rr}"), ("thth", r"\sigma_{\theta\theta}"), ("rth", r"\sigma_{r\theta}"))
SECTOR_COLOURS = {0.0: "#1f77b4", 45.0: "#2ca02c", 90.0: "#d62728"}
#: the anisotropic theories drawn beside Kirsch (label in the result, legend text, line style)
ANISO_STYLES = (("anisotropic, vacancy, symmetric", "anisotropic, vacancy far-field $C$", "-."),
                ("anisotropic, perfect, symmetric", "anisotropic, perfect-lattice $C$", ":"))


# ---------------------------------------------------------------- figures

def _nan(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def _aniso(vac, label):
    """The anisotropic theory ``label`` of the result's comparison (a dict), or None."""
    a = vac.anisotropic
    return None if a is None else next((t for t in a.theories if t.label == label and t.reason is None),
                                       None)


@styled
def fig_stress_maps(result) -> Figure:
    """Per-particle sigma_rr, sigma_thth, sigma_rth (Voronoi areas) about the vacancy: simulation
    beside Kirsch with its fitted a and the anisotropic hole (vacancy far-field tangent) with its
    fitted a (same colour scale per row), in units of P2; lengths in R."""
    vac = result.vacancy
    mp = vac.maps
    P2 = vac.P2
    x, y = _nan(mp.x), _nan(mp.y)
    box = mp.box
    amap = (None if vac.anisotropic is None else vac.anisotropic.preferred_map) or {}
    ncol = 3 if amap else 2
    fig = Figure(figsize=(3.4 * ncol + 0.6, 8.6), layout="constrained")
    axes = fig.subplots(3, ncol, sharex=True, sharey=True)
    a = vac.fit.a
    for row, (key, tex) in enumerate(COMPONENTS):
        skey = {"rr": "srr", "thth": "stt", "rth": "srt"}[key]
        panels = [(_nan(getattr(mp, skey)) / P2, "simulation", None),
                  (_nan(getattr(mp, "kirsch_" + skey)) / P2, f"Kirsch, $a$ = {a:.2f} $R$", a)]
        if amap:
            panels.append((_nan(amap[skey]) / P2, f"anisotropic, $a$ = {amap['a']:.2f} $R$", amap["a"]))
        both = np.concatenate([v[np.isfinite(v)] for v, _, _ in panels])
        lo, hi = np.percentile(both, [2, 98]) if both.size else (-1.0, 0.0)
        cmap = "RdBu_r" if key == "rth" else "viridis"
        if key == "rth":
            hi = max(abs(lo), abs(hi))
            lo = -hi
        for col, (vals, title, radius) in enumerate(panels):
            ax = axes[row, col]
            ok = np.isfinite(vals)
            sc = ax.scatter(x[ok], y[ok], c=vals[ok], s=16, marker="h", cmap=cmap, vmin=lo, vmax=hi,
                            linewidths=0)
            ax.scatter(x[~ok], y[~ok], s=16, marker="h", color="#bbbbbb", linewidths=0)
            ax.add_patch(Circle((0, 0), radius or a, fill=False, ls="--", lw=0.8, color="k"))
            ax.plot([box[0], box[1], box[1], box[0], box[0]], [box[2], box[2], box[3], box[3], box[2]],
                    color="k", lw=1.0)
            ax.set_aspect("equal")
            ax.grid(False)
            ax.set_title(f"${tex}/P_2$, {title}", fontsize=8)
            if row == 2:
                ax.set_xlabel("$x - x_c$ ($R$)")
            if col == 0:
                ax.set_ylabel("$y - y_c$ ($R$)")
        fig.colorbar(sc, ax=axes[row, :], shrink=0.9, label=f"${tex}/P_2$ (-)")
    fig.suptitle(f"Stresses around the vacancy at $\\varepsilon_y$ = {100 * mp.strain:.1f} %, "
                 f"$P_2$ = {P2:.3e} $E$")
    return fig


@styled
def fig_ring_profiles(result) -> Figure:
    """Ring/sector profiles of sigma_rr, sigma_thth, sigma_rth (folded) against r: simulation
    (points, bars = spread), Kirsch (solid) and the anisotropic hole with the vacancy far-field
    (dash-dot) and perfect-lattice (dotted) tangents, each over the same bins with its fitted a;
    last panel: rms residual per ring (percent of P2, log scale) against r for Kirsch (fitted a,
    a = R, a = 2R) and both anisotropic theories, core and wall rings marked."""
    vac = result.vacancy
    pr = vac.profiles
    P2 = vac.P2
    r = _nan(pr.r_mean)
    sectors = np.array(pr.sector_deg, dtype=float)
    sim = np.array([_nan(v) for v in pr.sim]) / P2
    std = np.array([_nan(v) for v in pr.std]) / P2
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
            kv = np.array([_nan(v) for v in pr.kirsch_fit])[sel][order, c] / P2
            ax.plot(rs, kv, ls="-", color=colour, lw=1.0, label="Kirsch, fitted $a$" if s == 0.0 else None)
            for label, legend, ls in ANISO_STYLES:
                th = _aniso(vac, label)
                if th is not None:
                    av = np.array([_nan(v) for v in th.profiles])[sel][order, c] / P2
                    ax.plot(rs, av, ls=ls, color=colour, lw=1.0, label=legend if s == 0.0 else None)
        ax.axvspan(0, result.params.core_radius, color="#dddddd", alpha=0.5, lw=0)
        ax.set_xlabel("$r$ ($R$)")
        ax.set_ylabel(f"${tex}/P_2$ (-)" + (" (folded)" if key == "rth" else ""))
        ax.set_title(f"${tex}$")
    axes[0].legend(loc="best", ncol=1)
    ax = axes[3]
    rr = vac.ring_residuals
    rm = np.array([x.r_mean for x in rr])
    for hk, hlab, ls in (("fit", "fitted $a$", "-"), ("a1", "$a = R$", "--"), ("a2", "$a = 2R$", ":")):
        v = _nan([getattr(x, f"rms_{hk}_over_P2") for x in rr]) * 100
        ax.plot(rm, v, ls=ls, marker="o", ms=3.5, color="k", label=f"Kirsch, {hlab}")
    for label, legend, ls in ANISO_STYLES:
        th = _aniso(vac, label)
        if th is not None:
            ax.plot(rm, _nan(th.ring_rms_over_P2) * 100, ls=ls, marker="s", ms=3.5, color="#ff7f0e",
                    label=legend)
    for x in rr:
        if x.wall:
            ax.axvline(x.r_mean, color="#9467bd", lw=0.8, alpha=0.6)
    ax.axvspan(0, result.params.core_radius, color="#dddddd", alpha=0.5, lw=0)
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(matplotlib.ticker.FixedLocator([0.5, 1, 2, 5, 10, 20, 50]))
    ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("$r$ ($R$)")
    ax.set_ylabel("rms(simulation - theory) / $P_2$ (%)")
    ax.set_title("residual per ring (grey: core; violet: wall rows)")
    ax.legend(loc="best")
    fig.suptitle(f"Ring profiles at $\\varepsilon_y$ = {100 * vac.strain:.1f} %, "
                 f"fitted $a$ = {vac.fit.a:.2f} ± {vac.fit.a_err:.2f} $R$")
    return fig


@styled
def fig_far_field(result) -> Figure:
    """Left: far-field sigma_xx / sigma_yy against strain (perfect and vacancy lattices, bars =
    spread) with nu, the affine 1/(3 (1 - eps)^2) and the lattice theory's C_xxyy / C_yyyy.
    Middle: -sigma_yy(far) / P and the box mean against m / (m - 1) and 1. Right: the concentration
    factor, measured (two areas), Kirsch and the anisotropic hole (fitted a) over the same
    particles, against 3 - nu."""
    p = result.params
    far = result.far_field
    eps = np.array([r.strain for r in far]) * 100
    nu = p.nu_theory
    fig = Figure(figsize=(10.0, 3.5), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3, width_ratios=(1.2, 1.0, 1.0))
    dx = 0.015 * (eps.max() - eps.min() + 0.1)
    for (lat, colour, mk), off in zip((("perfect", "#1f77b4", "o"), ("vacancy", "#d62728", "s")), (-dx, dx)):
        ax1.errorbar(eps + off, [getattr(r, lat).ratio for r in far], yerr=[getattr(r, lat).ratio_err for r in far],
                     fmt=mk, color=colour, capsize=2, label=f"{lat} (far field)")
        ax1.plot(eps + off, [getattr(r, lat).box_ratio for r in far], mk, mfc="none", color=colour,
                 label=f"{lat} (box mean)")
    ax1.axhline(nu, color="k", lw=1.0, label=f"$\\nu$ = {nu:.4g}")
    ax1.plot(eps, [r.affine_ratio for r in far], "k--", label="affine $1/(3(1-\\varepsilon)^2)$")
    ax1.plot(eps, [r.lattice_lateral_ratio for r in far], "k:", label="lattice $C_{xxyy}/C_{yyyy}$")
    ax1.set_xlabel("strain $\\varepsilon_y$ (%)")
    ax1.set_ylabel("$\\sigma_{xx}/\\sigma_{yy}$ (-)")
    ax1.set_title("lateral stress ratio against $\\nu$")
    ax1.legend(loc="best", fontsize=6.5)
    for (lat, colour, mk), off in zip((("perfect", "#1f77b4", "o"), ("vacancy", "#d62728", "s")), (-dx, dx)):
        ax2.errorbar(eps + off, [getattr(r, lat).syy_over_P for r in far],
                     yerr=[getattr(r, lat).syy_std / getattr(r, lat).P for r in far], fmt=mk, color=colour,
                     capsize=2, label=f"{lat}, far field")
        ax2.plot(eps + off, [getattr(r, f"mean_{lat}").syy_mean_voronoi / -getattr(r, f"mean_{lat}").P for r in far], mk,
                 mfc="none", color=colour, label=f"{lat}, box mean (Voronoi)")
    ax2.axhline(p.side_wall_factor, color="k", ls="--", lw=1.0, label="$m/(m-1)$")
    ax2.axhline(1.0, color="k", lw=1.0, label="$-\\sigma_{yy} = P$")
    ax2.set_xlabel("strain $\\varepsilon_y$ (%)")
    ax2.set_ylabel("$-\\sigma_{yy}/P$ (-)")
    ax2.set_title("vertical stress against the piston load")
    ax2.legend(loc="best", fontsize=6.5)
    conc = result.vacancy.concentration
    labels = ["sim\nlattice $A$", "sim\nVoronoi $A$", "Kirsch\nfitted $a$", "Kirsch\n$a = R$",
              "Kirsch\n$a = 2R$"]
    vals = [conc.lattice, conc.voronoi, conc.kirsch_fit, conc.kirsch_a1, conc.kirsch_a2]
    errs = [conc.lattice_err, conc.voronoi_err, 0.0, 0.0, 0.0]
    colours = ["#d62728", "#ff9896", "#7f7f7f", "#aaaaaa", "#cccccc"]
    for label, short in ((ANISO_STYLES[0][0], "aniso.\nvacancy $C$"), (ANISO_STYLES[1][0], "aniso.\nperfect $C$")):
        th = _aniso(result.vacancy, label)
        if th is not None:
            labels.append(short)
            vals.append(th.concentration_first_shell)
            errs.append(0.0)
            colours.append("#ff7f0e")
    xs = np.arange(len(labels))
    ax3.bar(xs, _nan(vals), yerr=errs, capsize=3, color=colours)
    ax3.axhline(conc.theory, color="k", ls="--", lw=1.0, label=f"$3 - \\nu$ = {conc.theory:.3f} (hole edge)")
    ax3.set_xticks(xs, labels)
    ax3.set_xlabel("estimate (same first-shell particles)")
    ax3.set_ylabel("$\\sigma_{\\theta\\theta}(\\theta = 0, \\pi)/\\sigma_{yy}^{far}$ (-)")
    ax3.set_title(f"concentration factor, first shell ($r$ = {conc.r_mean:.2f} $R$)")
    ax3.legend(loc="upper left", fontsize=6.5)
    return fig


@styled
def fig_anisotropic_passing(result) -> Figure:
    """The passing strain e_P of the vacancy's dislocation pair with the packing's own tangent at
    each strain of the sweep (energy-factor estimate and the exact field along the pair's path,
    symmetric part; perfect lattice and vacancy far field), against the strain itself: the self-consistent estimate is the crossing with the
    diagonal; the paper's sqrt(3)/(8 pi), the isotropic 2D value and the measured split strain
    for reference. Right: C_xxxx / C_yyyy of the same tangents."""
    p = result.passing
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    ax, ax2 = fig.subplots(1, 2)
    pts = () if p is None else p.points
    for source, colour, mk in (("perfect", "#1f77b4", "o"), ("vacancy", "#d62728", "s")):
        sel = [q for q in pts if q.source == source and q.positive_definite]
        eps = np.array([q.strain for q in sel]) * 100
        ax.plot(eps, _nan([q.strain_estimate for q in sel]) * 100, mk + "-", color=colour,
                label=f"$e_P$, {source} tangent")
        ax.plot(eps, _nan([q.strain_pair for q in sel]) * 100, mk + "--", color=colour, mfc="none",
                label=f"exact, pair's path, {source}")
        ax2.plot(eps, [q.anisotropy for q in sel], mk + "-", color=colour, label=f"{source}")
    aff = [q for q in pts if q.source == "affine"]
    ax2.plot(np.array([q.strain for q in aff]) * 100, [q.anisotropy for q in aff], "k^--",
             label="affine (not positive definite)")
    lim = [0.0, 100 * max([q.strain for q in pts] or [0.08])]
    ax.plot(lim, lim, color="k", lw=0.8, label="$e_P = \\varepsilon_y$")
    if p:
        ax.axhline(100 * p.paper, color="#7f7f7f", ls="--", lw=1.0, label="paper $\\sqrt{3}/(8\\pi)$")
        ax.axhline(100 * p.isotropic_2d, color="#7f7f7f", ls=":", lw=1.0,
                   label="isotropic 2D, $K = \\mu(1+\\nu)$")
    crit = result.critical
    split = None if crit is None or crit.eps_split is None else crit.eps_split.strain
    if split:
        ax.axvline(100 * split, color="#2ca02c", lw=1.0, label="measured split")
    ax.set_xlabel("strain $\\varepsilon_y$ where the tangent is taken (%)")
    ax.set_ylabel("passing strain $e_P$ (%)")
    ax.set_title("self-consistent passing estimate")
    ax.legend(loc="best", fontsize=6.5)
    ax2.axhline(1.0, color="k", lw=0.8)
    ax2.set_xlabel("strain $\\varepsilon_y$ (%)")
    ax2.set_ylabel("$C_{xxxx}/C_{yyyy}$ (-)")
    ax2.set_title("anisotropy of the tangent")
    ax2.legend(loc="best", fontsize=6.5)
    return fig
