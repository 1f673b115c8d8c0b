"""The report's picture (its first paragraph) and its size-law section on what sets eps_c: every
number from the studies' records (validation.layering.picture.Picture,
validation.layering.evidence.Evidence, read from scans/results), each with its bracket or
error. Pure string builders; ``img(name)`` gives a written figure's Markdown (or "")."""
from __future__ import annotations

from ..figures.box_scale import box_scale_table
from ..figures.failure_site import failure_sites_table
from ..figures.hysteresis import hysteresis_table
from ..format import pct


def _pm(value, err, digits=3):
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def _br(lo, hi, digits=3):
    return f"[{100 * lo:.{digits}f}, {100 * hi:.{digits}f}] %"


def _scale_sentence(p) -> str:
    w, t, tl = p.wide, p.tall, p.two_length
    if w is None:
        return ""
    out = (f"**How it scales.** Height and width taken apart (scans/heights, widths, aspect), the "
           f"vanishing strain goes as H0^−p_H W^−p_W with p_H = {_pm(w.p_H0, w.p_H0_err)} and "
           f"p_W = {_pm(w.p_W, w.p_W_err)} in the {w.n_boxes} wide boxes (W/H0 ≥ 1.5)")
    if p.wide_ratio is not None:
        out += (f", where ε_vanish = ({_pm(p.wide_ratio[0], p.wide_ratio[1])}) ε_rows "
                f"(ε_rows = √3 R/H0, the strain at which n − 1 stress-free rows fit; the perfect "
                f"lattice: {_pm(p.wide_ratio[2], p.wide_ratio[3])})")
    if t is not None:
        out += (f", and p_H = {_pm(t.p_H0, t.p_H0_err)}, p_W = {_pm(t.p_W, t.p_W_err)} in the "
                f"{t.n_boxes} tall ones (W/H0 ≤ 0.6): the height sets the event in wide boxes, the "
                f"width in tall ones")
    if tl is not None:
        a, ae, c, ce, s, se, rms, n, h_rms, w_rms = tl
        out += (f". One two-length law, ε = ((a ε_rows)^s + (c R/W)^s)^(1/s), fits the perfect "
                f"lattice's {n} boxes to {100 * rms:.1f} % rms (a = {_pm(a, ae)}, c = {_pm(c, ce)}, "
                f"s = {s:.2f} ± {se:.2f}; the height alone leaves {100 * h_rms:.0f} %, the width "
                f"alone {100 * w_rms:.0f} %)")
    out += (f"; the size series n = m − 1 (W/H0 → 2/√3 = {p.series_aspect:.3f}) sits in the "
            f"crossover, so its law in m is a property of that aspect ratio")
    if p.vanish_ratio is not None:
        out += f" (ε_vanish falls by a factor {p.vanish_ratio:.3f} from m = 20 to 40)"
    return out + "."


def _loop_text(lp) -> str:
    return (f"up {pct(lp.up, 3)} (bisected {_br(*lp.up_bracket)}), down "
            f"{pct(lp.down, 3)} ({_br(*lp.down_bracket)}), Maxwell {pct(lp.maxwell, 3)} "
            f"(± {100 * lp.maxwell_error:.0e} %) = {lp.maxwell_over_rows:.3f} ε_rows, width "
            f"{pct(lp.width, 3)} ± {100 * lp.width_error:.3f} %")


def picture_markdown(p) -> str:
    """The first paragraph: the picture and its evidence (None -> "")."""
    if p is None:
        return ""
    parts = []
    lp = p.loop(20)
    if lp is not None and lp.down is not None and lp.maxwell is not None:
        s = ("**What sets ε_c in this box.** The vacancy's vanishing (the paper's ε_c) is the upper "
             "spinodal of a first-order layering transition from n to n − 1 rows, set by the box, "
             f"not by the vacancy's local shear: at m = 20 its loop is {_loop_text(lp)}")
        l40 = p.loop(40)
        if l40 is not None and l40.down is not None and l40.maxwell is not None:
            s += f"; at m = 40, {_loop_text(l40)}"
        parts.append(s + " (`vacfrac studies hysteresis`, scans/results/hysteresis.json).")
    parts.append(_scale_sentence(p))
    per = next((f for f in p.failures if f.name == "perfect"), None)
    vac = next((f for f in p.failures if f.name == "one-point"), None)
    if per is not None and vac is not None and lp is not None:
        s = (f"**What the vacancy changes.** The perfect {per.m} × {per.n} lattice first gives way "
             f"by a {per.kind} at {_br(*per.bracket, 4)}, localized at its {per.region} "
             f"(participation {per.participation:.2f}) with all {per.rows[0]} rows still there; the "
             f"vacancy removes that failure, and its first failure is the row drop itself "
             f"({vac.rows[0]} → {vac.rows[1]}) by a {vac.kind} at {_br(*vac.bracket, 4)}, a "
             f"box-wide mode (participation {vac.participation:.2f}). So it widens the loop "
             f"{lp.width / lp.perfect_width:.1f}-fold (perfect lattice: {pct(lp.perfect_width)}) "
             f"while the Maxwell strain stays near the perfect lattice's ({pct(lp.maxwell)} against "
             f"{pct(lp.perfect_maxwell)} ± {100 * (lp.perfect_maxwell_error or 0):.1g} %, read on "
             "its unloading grid)")
        if p.placement_span is not None and p.placement_perfect is not None:
            s += (f"; moved off the centre it gives ε_vanish {pct(p.placement_span[0])} to "
                  f"{pct(p.placement_span[1])} (perfect lattice {pct(p.placement_perfect)}): the "
                  "vacancy shifts the box's spinodal, it does not set it")
        parts.append(s + ".")
    if p.passing_range is not None:
        lo, hi = p.passing_range
        s = (f"**What the passing estimate predicts.** Over its readings (dipole height h = b or "
             f"√3 R, the 2D isotropic and the anisotropic energy factors) the paper's estimate "
             f"spans {pct(lo, 2)} to {pct(hi, 2)}, independent of the box (for Hertz contacts the "
             f"resolved shear and the modulus scale together)")
        sp = dict((m, v) for m, v, _ in p.splits)
        if 20 in sp and 40 in sp:
            s += (f": it brackets ε_split at m = 20 ({pct(sp[20])}) but not at m = 40 "
                  f"({pct(sp[40])})")
        if p.two_point_ratio is not None and p.three_point_ratio is not None:
            s += (f"; its 1/n_v for larger vacancies fails: the two-point split is "
                  f"{p.two_point_ratio[0]:.3f} of the one-point one (predicted 0.5), the "
                  f"three-point {p.three_point_ratio[0]:.3f}-{p.three_point_ratio[1]:.3f} over the "
                  f"seeds (predicted 0.333)")
        parts.append(s + ".")
    return "\n\n".join(x for x in parts if x)


def placement_table(pl) -> str:
    """Markdown: each placement's box, site, position, split and vanish (bisected brackets) and
    eps_vanish over the centred vacancy's and over the perfect lattice's of the same box."""
    out = ["| box | site (k, j) | x, y (R) | split | vanish | / centred | / perfect |",
           "|---|---|---|---|---|---|---|"]
    for m, n in pl.boxes():
        c, per = pl.centre(m, n), pl.perfect_vanish(m, n)
        for q in (x for x in pl.points if (x.m, x.n) == (m, n)):
            def cell(e):
                return "—" if e is None else f"{100 * e[0]:.3f} % [{100 * e[1]:.3f}, {100 * e[2]:.3f}]"
            rc = "—" if c is None or not (c.vanish and q.vanish) else f"{q.vanish[0] / c.vanish[0]:.3f}"
            rp = "—" if per is None or not q.vanish else f"{q.vanish[0] / per:.3f}"
            out.append(f"| {m} × {n} | {q.site}{' centre' if q.centred else ''} | {q.x:.0f}, "
                       f"{q.y:.2f} | {cell(q.split)} | {cell(q.vanish)} | {rc} | {rp} |")
        if per is not None:
            out.append(f"| {m} × {n} | perfect lattice | — | — | {pct(per)} (first row drop) | — | 1 |")
    return "\n".join(out)


def layering_markdown(ev, img) -> str:
    """The size-law section on what sets eps_c (None evidence -> "")."""
    if ev is None:
        return ""
    out = ["### What sets ε_c: height and width apart, placement, hysteresis, the failure site", "",
           "Studies rerun by `vacfrac studies` (`make studies`) into scans/results, each from its "
           "scans (scans/heights, widths, aspect, placement, layers) or its own continuation; "
           "strains in %, brackets from the bisection (6.25e-5 wide), ± one standard error of the "
           "fit with the covariance scaled by the scatter (the lattice's discreteness, 3-5 % in ε, "
           "dominates every bracket).", ""]
    if ev.box_scale:
        out += ["**Height and width apart.** ln ε = ln c − p_H0 ln H0 − p_W ln W over all boxes, the "
                "wide (W/H0 ≥ 1.5) and the tall (W/H0 ≤ 0.6) ones, and the two-length law "
                "ε = ((a √3R/H0)^s + (c R/W)^s)^(1/s); the collapse: ε / ε_rows against W/H0.", "",
                box_scale_table(ev.box_scale), "", img("fig_box_scale")]
    if ev.placement is not None:
        out += ["", "**Placement.** The one-point vacancy off the centre (along its row towards a "
                "side wall, across the rows towards the floor): the event follows the box, the "
                "position moves it within the ratios below.", "", placement_table(ev.placement)]
    if ev.loops:
        out += ["", "**Is ε_vanish a spinodal?** Each size's n-row state loaded to its end (up, a "
                "fold located by continuation inside the bisected bracket), the (n − 1)-row state "
                "unloaded from past it to its own end (down), and the Maxwell strain where the two "
                "have equal energy (Brent on the relaxed states, 1e-9; the perfect lattice on the "
                "grid where its unloading jumps between grid points). Gap at up: U_n − U_(n−1) at "
                "fixed strain, E R³.", "", hysteresis_table(ev.loops), "", img("fig_hysteresis")]
    if ev.sites is not None:
        out += ["", "**Where the lattice fails first.** The first jump (> 0.2 R beyond the affine "
                "map) of each loading path, its branch continued to the end; the end's mode split "
                "over regions (share of |v|², in brackets the region's share of particles).", "",
                failure_sites_table(ev.sites.sites), "", img("fig_failure_sites")]
    return "\n".join(out).rstrip()
