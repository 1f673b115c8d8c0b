"""The claims rows the layering studies decide (validation.layering.verdicts): their words here,
their numbers and verdicts from the Verdict records. :func:`study_rows` gives the rows;
:func:`supersede` puts each in place of the headline row it recomputes (same claim) and appends
the others."""
from __future__ import annotations

from validation.claim import claim_row
from validation.paper.claims import GLIDE_CLAIM

from ..format import pct

#: the headline rows (validation.paper.claims) the studies recompute, by verdict key
RIGIDITY_CLAIM = "rigidity rises ~70 % once the vacancy is gone"
GAP_CLAIM = "energy gap grows with size"


def _k(s):
    return "—" if s is None else f"{s[0]:.3f} ± {s[1]:.3f}"


def _rigidity(v):
    n = v.numbers
    one = {k: x for k, x in n.items() if k.startswith("one-point")}
    main = n.get("one-point m=20") or next(iter(one.values()))
    suite = f"dP/dε after / before the jump: {main['ratio']:.3f} ± {main['ratio_err']:.3f} (m = 20)"
    parts = []
    for key, x in n.items():
        txt = (f"{key}: jump at {pct(x['jump'], 1)}, k after {_k(x['after'])}, k before (fold's "
               f"square root fitted out) {_k(x['before'])}, ratio "
               + ("—" if x["ratio"] is None else f"{x['ratio']:.3f} ± {x['ratio_err']:.3f}"))
        if x["ratio_equal"] is not None:
            txt += (f"; at the Maxwell strain {pct(x['maxwell'])}: k_n {_k(x['equal_n'])}, k_(n-1) "
                    f"{_k(x['equal_n1'])}, ratio {x['ratio_equal']:.3f} ± {x['ratio_equal_err']:.3f}")
        parts.append(txt)
    return claim_row(
        RIGIDITY_CLAIM, "+70 %", None, suite, "± half the range over fit windows of 5-10 points",
        v.verdict,
        "rigidity = slope of the piston force dP/dε (E R^(α−1/2) per unit strain) on either side "
        "of the row drop, not a quadratic fitted to an energy that goes as ε^(5/2); agrees when "
        "the ratio lies within 10 % (+ 2 errors) of 1.7. The perfect lattice after its own row "
        "drop is the comparison: is the stiffening the vacancy's, or the loading of the "
        "horizontal contacts? " + "; ".join(parts))


def _passing_range(v):
    n = v.numbers
    lo, hi = n["range"]
    sp = n["split"]
    ests = "; ".join(f"{h}: " + ", ".join(f"{k} {pct(x, 2)}" for k, x in vals.items() if x is not None)
                     for h, vals in n["estimates"].items())
    inside = ", ".join(f"m = {m}: {'inside' if ok else 'outside'}" for m, ok in n["inside"].items())
    paper = n["estimates"].get("h = b", {}).get("paper mu/(1-nu)")
    return claim_row(
        "passing estimate of eps_c over its readings (h = b or sqrt(3) R, 2D energy factors)",
        f"{pct(paper, 2)} (h = b, K = mu/(1-nu))", f"{pct(lo, 2)} - {pct(hi, 2)}",
        ", ".join(f"eps_split {pct(x[0])} (m = {m})" for m, x in sp.items()),
        "range over the readings; splits over the seeds", v.verdict,
        f"a local passing-stress criterion gives a box-independent strain (for Hertz contacts the "
        f"resolved shear and the modulus both scale with the load); agrees when the measured "
        f"split lies in the range (widened by 10 %) at every size: {inside}. Estimates, "
        f"m = {n['m']}: {ests}")


def _passing_nv(v):
    rs = v.numbers["ratios"]
    cells = [f"{r['base']} m = {r['m']}: {r['measured'][0]:.3f}"
             + (f"-{r['measured'][1]:.3f}" if r["measured"][1] != r["measured"][0] else "")
             + f" (1/n_v = {r['predicted']:.3f})" for r in rs]
    return claim_row(
        "passing estimate for n_v vacancy sites: eps_P ~ 1 / n_v (h scales with n_v)",
        "4.8 % two- and three-point, 4 % two vacancies", "eps(n_v) / eps(1) = 1 / n_v",
        "; ".join(cells), "split / one-point split at the same size, over the seeds", v.verdict,
        "the missing area of n_v sites makes the dipole n_v times higher, so the estimate falls as "
        "1 / n_v (two one-point vacancies read n_v = 1 each); agrees when every measured ratio "
        "lies within 10 % of 1 / n_v")


def _modulus(v):
    ev = v.numbers["events"]
    lines = []
    for base, es in ev.items():
        per = ", ".join(f"E = {e}: " + "/".join("—" if x is None else f"{100 * x[0]:.4f}"
                                                   for x in evs.values()) for e, evs in es.items())
        lines.append(f"{base} ({per} %)")
    a = ev.get("stiff-one-point", {}).get("1", {}).get("eps_vanish")
    b = ev.get("one-point", {}).get("1", {}).get("eps_vanish")
    ratio = "" if not (a and b) else f"; alpha = 7/2 against 5/2 at m = 20: ε_vanish {a[0] / b[0]:.3f} x"
    return claim_row(
        "alpha = 7/2 raises eps_c through a higher Young's modulus", "higher E -> higher eps_c",
        "E cancels from every equilibrium strain", "events identical at E = 0.01, 1, 100" + ratio,
        "symmetry / split / vanish, bisected to 6.25e-5", v.verdict,
        "the particle-particle and particle-wall prefactors both scale as E, so E drops out of the "
        "force balance and from every equilibrium strain (the unit tests show energies and forces "
        "scale as E R^(α+1/2), E R^(α−1/2)); whatever 7/2 changes is the shape of the force law. "
        "Agrees only if some event moves with E beyond its bracket: " + "; ".join(lines))


def _gap(v):
    n = v.numbers
    series = ", ".join(f"m={m}: {g:.4f}" for m, g in zip(n["m"], n["gap"]))
    flat = ("" if n["flat_from"] is None else
            f"; within ±{100 * n['rtol']:.0f} % of their mean from m = {n['flat_from']} on "
            f"({n['flat_span'][0]:.4f}-{n['flat_span'][1]:.4f})")
    return claim_row(
        GAP_CLAIM, "grows", None, series + " E R³",
        "exact: U_n − U_(n−1) at fixed strain at the loading end (relaxed to 1e-11)", v.verdict,
        "the energy released at the spinodal at fixed strain (validation.layering.hysteresis), not "
        "a gap between two fits; grows = rises beyond 10 % and never flat from some size on; partly "
        "= rises, then flat" + flat)


def _split(v):
    parts = []
    for m, s in v.numbers["sizes"].items():
        th = ", ".join(f"{k} spacings {'at the vanishing ' if float(k) in s['at_vanish'] else ''}"
                       f"[{100 * b[0]:.3f}, {100 * b[1]:.3f}] %" for k, b in s["thresholds"].items() if b)
        txt = f"m = {m}: {th}; glide {'steady' if s['steady'] else 'with jumps'}"
        if s["match_span"]:
            txt += (f"; no coexisting minima in [{100 * s['match_span'][0]:.3f}, "
                    f"{100 * s['match_span'][1]:.3f}] % ({s['n_matches']} strains: the 1 % grid's "
                    f"state relaxed there lands within {s['match_distance']:.0e} R and an energy within "
                    f"{s['match_energy']:.0e}, of the small-push minimum)")
        parts.append(txt)
    pushes = "; ".join(f"m = {m}: " + ", ".join(
        f"{100 * float(k):g} % pushes {'—' if x['split'] is None else pct(x['split'][0])}"
        for k, x in sorted(ps.items(), key=lambda kv: -float(kv[0]))) for m, ps in v.numbers["pushes"].items())
    return claim_row(
        "the vacancy fissions at a critical strain (an event, not a threshold)", "fissions at eps_c",
        None, "eps_split by push size: " + pushes, "bisection brackets", v.verdict,
        "eps_split is where the farthest dislocation passes a distance threshold (3 spacings); "
        "along the path the pair glides steadily through minima that follow the load, so the "
        "split moves with the threshold and with the push (1 % pushes record no state between "
        "the crossing and the vanishing and read the split at the vanishing): " + "; ".join(parts))


def _glide(v):
    tr = v.numbers["tracks"]
    suite = "; ".join(f"m = {m}: " + ", ".join(f"{t['path_angle']:.2f}°" for t in ts)
                      for m, ts in tr.items())
    burg = "; ".join(f"m = {m}: Burgers " + ", ".join(f"{t['burgers_mean']:.2f}°" for t in ts)
                     + ", compressed bond " + ", ".join(f"{t['lattice_angle']:.2f}°" for t in ts)
                     for m, ts in tr.items())
    return claim_row(
        GLIDE_CLAIM, "±60°", "60° (b at π/3)", "paths " + suite,
        "each track's value (two tracks at m = 20: two values, not a std)", v.verdict,
        f"each traced path's line angle (first to last point) within {v.numbers['tol']:g}° of 60°; "
        f"beside it the Burgers vector's mean angle and the bond of the lattice compressed by the "
        f"track's mean strain, atan(√3 (1 − ε)): {burg}")


def _sectors(v):
    rows = []
    for c in v.numbers["comparisons"]:
        cells = ", ".join(f"{a:g}°: {100 * r:+.1f} / {100 * t:+.1f}"
                          for a, r, t in zip(c["centres"], c["rr"], c["thth"]))
        rows.append(f"{c['theory']} (sectors {'/'.join(f'{a:g}' for a in c['centres'])}, a = "
                    f"{c['a']:.3f} R, long-range rms {100 * c['rms']:.2f} %): {cells}")
    return claim_row(
        "Kirsch / anisotropic hole against the far field, by sectors on the lattice's directions",
        "not discussed", "Kirsch; anisotropic hole with the vacancy's tangent",
        f"best in the 60° sector: {v.numbers['best_at_60']}", "mean (sim − theory) / P2 per sector",
        v.verdict,
        "sectors centred on 0, 30, 60 and 90° (the 45° sectors straddle the 60° characteristics); "
        "σ_rr / σ_θθ deviations in % of P2, m = 20, ε = 0.5 %: " + "; ".join(rows))


ROWS = {"rigidity": _rigidity, "passing-range": _passing_range, "passing-nv": _passing_nv,
        "modulus": _modulus, "gap": _gap, "split": _split, "glide": _glide, "sectors": _sectors}


def study_rows(verdicts) -> list:
    """The claims rows of the Verdicts (validation.layering.verdicts.study_verdicts); a verdict
    "not computed" gives a row saying so."""
    out = []
    for v in verdicts:
        if v.verdict == "not computed":
            out.append(claim_row(f"study {v.key}", None, None, None, None, "not computed",
                                 "its study file lacks the numbers (vacfrac studies)"))
        else:
            out.append(ROWS[v.key](v))
    return out


def supersede(rows, new) -> list:
    """``rows`` with each row of ``new`` in place of the row with the same claim, the rest of
    ``new`` appended (in order)."""
    by = {r["claim"]: r for r in new}
    out = [by.pop(r["claim"], r) for r in rows]
    return out + [r for r in new if r["claim"] in by]
