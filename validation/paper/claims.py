"""The comparison table: each claim of the paper, the theory's value, this suite's value with
its bracket or error, and a verdict with its reason.

Input: a mapping of analysis results (validation.analysis.records.SceneAnalysis records, any keys);
each result is recognised by its scene (name, size, contact exponent, minimizer), so callers may
name them as they like. Rows are plain dicts (CSV/JSON-ready) with the keys of ``validation.vocabulary.CLAIM_COLUMNS``.
Nothing is tuned to agree: a verdict is computed from the numbers by the rule stated in
``reason``. The paper's strains (the five cases and Table 1's ten values) are judged with the
paper's own resolution against every reading of their case that was run
(:mod:`validation.paper.evidence`: the committed scans and this report's runs): "agrees" when
some reading reproduces the value at every seed, and the last column says which ("reproduced
by: ...") or lists every reading run ("not reproduced by any of: ...").

Which simulated event is the paper's "critical strain"? The paper says the vacancy "fissions"
at eps_c (Fig. 2b, "fractionalization ... occurs when eps_y reaches about 6 %") and the
dislocations then glide and vanish "in response to a small change of the external strain". The
suite separates them: ``eps_split`` (the two dislocations separate beyond a bound pair) is
compared with the paper's fission strain; ``eps_vanish`` (rows drop, energy drops) is reported
beside it.
"""
from __future__ import annotations

import math

from theory.summary import theory_numbers

from ..claim import claim_row, complete
from ..vocabulary import ABOUT_RTOL, about
from ..analysis.consistency import critical_event, order_flags
from ..analysis.glide import glide_summary, tracks_before_vanishing
from ..failure import ok
from .evidence import paper_evidence, paper_numbers, runs_of_results, table1_whole_claim
from .stories import belt
from .table1 import table1_rows





def _sc(r):
    return r.scene


def _is(r, name, m=None, alpha=None, default_min=True, seed=0):
    """Whether result ``r`` is of the scene ``name`` (size m, exponent alpha; the default
    minimizer unless ``default_min`` is False); ``seed``: the jitter seed (None: any). The
    claims read seed 0, the scenes' default; other seeds only give the spread of a claim."""
    s = _sc(r)
    if s["name"] != name:
        return False
    if seed is not None and s.get("seed", 0) != seed:
        return False
    if m is not None and s["m"] != m:
        return False
    if alpha is not None and abs(s["alpha"] - alpha) > 1e-12:
        return False
    if default_min and s["minimizer"] == "sd":
        return False
    return True


def _find(results, **kw):
    for r in results.values():
        if _is(r, **kw):
            return r
    return None


def _ev(r, key):
    return None if r is None else getattr(r, key)


def _pct(v):
    return None if v is None else 100.0 * v


def _bracket_text(ev):
    if ev is None:
        return "event not seen"
    lo, hi = ev.bracket
    return f"[{100 * lo:.3f}, {100 * hi:.3f}] %"


def _size_spread(values):
    """(spread, verdict) of a size series: "weakly dependent" = spread below 20 % of the mean."""
    spread = max(values) - min(values)
    return spread, "agrees" if spread <= 0.2 * (sum(values) / len(values)) else "differs"


def seed_values(results, key="eps_split", **kw):
    """[(seed, value or None)] of ``key`` over every jitter seed of the scene selected by ``kw``
    (as :func:`_is`), sorted by seed, one per seed."""
    out = {}
    for r in results.values():
        if _is(r, seed=None, **kw):
            seed = _sc(r).get("seed", 0)
            ev = critical_event(r, key)[1]  # the defined event (validation.analysis.consistency)
            out.setdefault(seed, None if ev is None else ev.value)
    return sorted(out.items())


def _seed_spread(values):
    """(text for the bracket column, text for the reason): the distinct values over the seeds
    (to 0.01 %) and how many seeds gave each."""
    vals = [v for _, v in values]
    if len(vals) < 2:
        return "", ""
    seen = [v for v in vals if v is not None]
    groups = {}
    for v in seen:
        groups[round(100 * v, 2)] = groups.get(round(100 * v, 2), 0) + 1
    n_none = len(vals) - len(seen)
    span = (f"; seeds {values[0][0]}-{values[-1][0]}: "
            + (f"{100 * min(seen):.3f}-{100 * max(seen):.3f} %" if seen else "event not seen"))
    parts = [f"{c} at {g:.2f} %" for g, c in sorted(groups.items())]
    if n_none:
        parts.append(f"{n_none} without the event")
    reason = (f"; over {len(vals)} jitter seeds (the symmetry-breaking noise): " + ", ".join(parts)
              + ("" if len(groups) + (n_none > 0) == 1 else
                 " - the state selects a branch at the first pushes, so the event strain "
                 "depends on the seed"))
    return span, reason


def _strain_claim(evidence, r, key="eps_split", theory=None, also="eps_vanish", seeds=()):
    """The row of a paper strain: this report's run ``r`` (seed 0, the other ``seeds`` as the
    spread) in the suite columns; the verdict and the last column from ``evidence``
    (validation.paper.evidence.Evidence: every reading of the case run, with the value's
    resolution)."""
    claim, paper = evidence.number.label, evidence.number.value
    rule = (f"the paper's value read as {evidence.resolution_text()}; agrees when a reading "
            "reproduces it at every seed")
    if r is None and not evidence.readings:
        return claim_row(claim, f"~{100 * paper:g} %", theory, None, None, "not computed",
                         "no run of this case", evidence.text())
    flags = [] if r is None else order_flags(r)
    key, ev = (key, None) if r is None else critical_event(r, key)
    val = None if ev is None else ev.value
    other = None if also == key else _ev(r, also)
    extra = (f"; {also} = {100 * other.value:.3f} % {_bracket_text(other)}" if other else "")
    extra += "".join(f"; {f}" for f in flags)
    span, seed_reason = _seed_spread(seeds)
    here = "" if r is None else f"; this report's run (seed 0): {key}{extra}{seed_reason}"
    return claim_row(claim, f"~{100 * paper:g} %", theory,
                     None if val is None else f"{100 * val:.3f} %",
                     (_bracket_text(ev) + span) if r is not None else None, evidence.verdict,
                     rule + here, evidence.text())


def claims_table(results: dict, main_m: int = 20, nu: float = 1.0 / 3.0,
                 evidence=None) -> list[dict]:
    """Rows of the comparison table (see the module docstring). ``evidence``: the
    validation.paper.evidence.Evidence of the paper's numbers (validation.paper.findings reads
    the committed scans and these results); None: from these results alone."""
    th = theory_numbers(nu)
    rows = []
    if evidence is None:
        evidence = paper_evidence(runs_of_results(results), paper_numbers(main_m))
    by_label = {e.number.label: e for e in evidence}
    main = _find(results, name="one-point", m=main_m, alpha=2.5)
    tp = f"{100 * th['passing_strain']:.2f} % (passing strain)"
    r = _strain_claim(by_label["eps_c, one-point vacancy (alpha = 5/2)"], main, theory=tp,
                      seeds=seed_values(results, name="one-point", m=main_m, alpha=2.5))
    if main is not None and main.eps_split:
        d = main.eps_split.value - th["passing_strain"]
        r["reason"] += f"; suite - theory = {100 * d:+.2f} % (theory is an order-of-magnitude estimate)"
    rows.append(r)
    for name, label in (("two-point", "eps_c, two-point vacancy"),
                        ("three-point", "eps_c, three-point vacancy"),
                        ("two-vacancies", "eps_c, two one-point vacancies")):
        rows.append(_strain_claim(by_label[label], _find(results, name=name, m=main_m),
                                  seeds=seed_values(results, name=name, m=main_m)))
    tv = _find(results, name="two-vacancies", m=main_m)
    if tv is not None:
        d = tv.energy_drops
        last = tv.steps[-1] if tv.steps else {}
        left = last.get("n_dislocations", 0)
        both = left == 0 and len(d) >= 2
        rows.append(claim_row("two one-point vacancies fission one after the other", "consecutive", None,
                         f"{len(d)} energy drops at " + ", ".join(f"{100 * x.strain:.1f} %" for x in d)
                         + f"; {left} dislocations left at {100 * last.get('strain', 0):.1f} %",
                         f"step {100 * tv.scene['strain_step']:g} %",
                         "agrees" if both else "differs",
                         "both gone = no dislocation proper (b != 0) left at the last step; an energy "
                         "drop alone can be the square belt healing"))
    rows.append(_strain_claim(by_label["eps_c, stiffer contact alpha = 7/2"],
                              _find(results, name="stiff-one-point", m=main_m),
                              seeds=seed_values(results, name="stiff-one-point", m=main_m)))
    # size dependence
    by_m = {}
    for r in results.values():  # the size series: default protocol (0.1 % pushes), one per m
        sc = r.scene
        if (_is(r, "one-point", alpha=2.5) and sc["n"] == sc["m"] - 1
                and abs(sc["strain_step"] - 1e-3) < 1e-12):
            by_m.setdefault(sc["m"], r)
    sizes = sorted(by_m.items(), key=lambda kv: kv[0])
    vals = [(m, ev.value) for m, r in sizes if (ev := critical_event(r)[1])]  # defined events
    if len(vals) >= 2:
        spread, verdict = _size_spread([x for _, x in vals])
        v = [x for _, x in vals]
        rows.append(claim_row("eps_c depends weakly on size (n = m - 1)", "weakly dependent", None,
                         f"{100 * min(v):.2f} .. {100 * max(v):.2f} % over m = {vals[0][0]}..{vals[-1][0]}",
                         f"spread {100 * spread:.2f} %", verdict,
                         "weak = spread below 20 % of the mean"))
    # the same series relaxed by the paper's protocol (validation.paper.table1.paper_protocol_scene)
    sd_by_m = {}
    for r in results.values():
        sc = r.scene
        if (_is(r, "one-point", alpha=2.5, default_min=False) and sc["minimizer"] == "sd"
                and sc["n"] == sc["m"] - 1 and abs(sc["strain_step"] - 1e-3) < 1e-12
                and sc["tol_rel"] == 1e-3 and sc["step_size"] == 1e-3 and r.eps_vanish):
            sd_by_m.setdefault(sc["m"], r)
    sd_vals = sorted((m, r.eps_vanish.value) for m, r in sd_by_m.items())
    if len(sd_vals) >= 2:
        spread, verdict = _size_spread([x for _, x in sd_vals])
        rows.append(claim_row("eps_c depends weakly on size, with the paper's own relaxation "
                         "(steepest descent s = 1e-3, tau = 1e-3, no minimum check)", "weakly dependent",
                         None, ", ".join(f"m={m}: {100 * x:.2f} %" for m, x in sd_vals),
                         f"spread {100 * spread:.2f} %; bisected to "
                         f"{100 * max(r.eps_vanish.bracket[1] - r.eps_vanish.bracket[0] for r in sd_by_m.values()):.2f} %",
                         verdict,
                         "vanishing strain (the paper's eps_c); the strong size dependence does not come "
                         "from the minimizer or from verifying minima"))
    gaps = [(m, r.fits["gap"], r.fits["gap_err"]) for m, r in sizes if r.fits]
    if len(gaps) >= 2:
        g = [x[1] for x in gaps]
        e = [x[2] for x in gaps]
        falls = [(gaps[i][0], gaps[i + 1][0]) for i in range(len(g) - 1)
                 if g[i + 1] < g[i] - 2.0 * math.hypot(e[i], e[i + 1])]
        grows = g[-1] > g[0] + 2.0 * math.hypot(e[0], e[-1]) and not falls
        rows.append(claim_row("energy gap grows with size", "grows", None,
                         ", ".join(f"m={m}: {x:.4g}" for m, x, _ in gaps),
                         "max fit error " + f"{max(e):.2g}",
                         "agrees" if grows else "differs",
                         "grows = larger at the largest than at the smallest size and no fall between "
                         "neighbouring sizes beyond two standard errors"
                         + ("" if not falls else f"; falls between m = {falls}")))
    if main is not None and main.fits:
        f = main.fits
        ratio = f["rigidity_ratio"]
        rows.append(claim_row("rigidity rises ~70 % once the vacancy is gone", "+70 %", None,
                         f"{100 * (ratio - 1):+.1f} %", f"+- {100 * f['rigidity_ratio_err']:.1f} %",
                         "agrees" if abs(ratio - 1.7) <= 0.1 * 1.7 else "differs",
                         "quadratic coefficients of E(eps) after / before the vanishing "
                         "(fit windows: every step before; after, up to 10 steps ending at the next rearrangement)"))
        rows.append(claim_row("energy drop at the vanishing", "abrupt drop", None,
                         f"{f['gap']:.5g} E R^2", f"+- {f['gap_err']:.2g}",
                         "agrees" if f["gap"] > 0 else "differs", "gap of the two fits at eps_vanish"))
    if main is not None:
        rb, ra = main.rows_before, main.rows_after
        n = main.scene["n"]
        rows.append(claim_row("layering transition n -> n - 1 rows", f"{n} -> {n - 1}", None,
                         f"{rb} -> {ra}", "exact count", "agrees" if (rb, ra) == (n, n - 1) else "differs",
                         "rows counted by clustering y in vertical strips"))
        bt = belt(main)
        rows.append(claim_row("square-lattice belt appears, then heals", "appears, heals", None,
                         f"max {bt.max_square} particles; last step {bt.last_square}",
                         "particle count", "agrees" if bt.heals else "differs",
                         "particles in locally square order after the vanishing"))
        sb = main.eps_symmetry_break
        rows.append(claim_row("mirror symmetry of the compressed vacancy", "not discussed", None,
                         None if sb is None else f"lost at {100 * sb.value:.3f} %",
                         _bracket_text(sb), "new", "the symmetric state turns into a saddle "
                         "(pitchfork): a precise minimizer must leave it"))
    # Table 1: each printed value against every reading run at its (tau, s); the suite column
    # is this report's rerun (sd with the minimum check, 1 % pushes): its first push without
    # the vacancy
    t1 = {(r["tau"], r["s"]): r for r in table1_rows(results) if r["minimizer"] == "sd"}
    for e in evidence:
        if e.number.tau is None:
            continue
        r = t1.get((e.number.tau, e.number.s))
        fp = None if r is None else r["first_push_gone"]
        br = None if r is None else r["vanish_bracket"]
        rows.append(claim_row(
            e.number.label, f"{100 * e.number.value:g} %", None,
            None if fp is None else f"{100 * fp:g} % (this report's rerun with the minimum check: "
                                    "first push without the vacancy)",
            None if br is None else f"bisected [{100 * br[0]:.2f}, {100 * br[1]:.2f}] %",
            e.verdict, f"the paper's value read as {e.resolution_text()}; agrees when a "
                       "reading reproduces it at every seed", e.text()))
    whole = table1_whole_claim(evidence)
    if whole is not None:
        rows.append(whole)
    return rows


PASSING_CLAIM = "passing-strain estimate of eps_c (h = b)"


def passing_claim(passing, main) -> dict | None:
    """The passing-strain row: the paper's sqrt(3)/(8 pi) beside the isotropic 2D value with the
    right energy factor and the anisotropic estimates with the packing's own tangent
    (``passing``: validation.stress.linear_regime.anisotropic_passing_strain's record), against the one-point
    vacancy's eps_split and eps_vanish. The paper puts the 2D nu = 1/3 into the plane-strain
    energy factor mu / (1 - nu); for a 2D solid it is mu (1 + nu) = mu / (1 - nu') (nu' the
    plane-strain ratio), 9/8 smaller at nu = 1/3. Verdict: the paper's value against the
    isotropic value with the right factor (within 10 %)."""
    if not passing:
        return None
    paper, iso = passing.paper, passing.isotropic_2d
    est, pair = passing.value("vacancy", "estimate"), passing.value("vacancy", "pair")
    aniso = "; ".join(f"{lab} {100 * v:.2f} %" for lab, v in
                      (("anisotropic, energy factor K(60°)", est), ("anisotropic, exact pair field", pair))
                      if v is not None) or "anisotropic: no self-consistent crossing"
    sp = None if main is None else main.eps_split
    va = None if main is None else main.eps_vanish
    suite = ", ".join(f"{k} {100 * e.value:.3f} %" for k, e in (("eps_split", sp), ("eps_vanish", va))
                      if e) or None
    near = [(lab, v) for lab, v in (("isotropic 2D", iso), ("energy factor", est), ("exact field", pair))
            if v is not None]
    dist = "" if not (sp and near) else "; eps_split lies " + ", ".join(
        f"{100 * (sp.value - v) / v:+.1f} % from the {lab} value" for lab, v in near)
    return claim_row(PASSING_CLAIM, f"sqrt(3)/(8 pi) = {100 * paper:.2f} %",
                f"isotropic 2D, K = mu (1 + nu): 1/(3 sqrt(3) pi) = {100 * iso:.2f} %; {aniso} "
                f"(m = {passing.m}, symmetric part of the tangent)", suite, "estimates, no error bar",
                "agrees" if about(iso, paper) else "differs",
                f"the paper's value against the isotropic one with the 2D energy factor (within "
                f"{int(ABOUT_RTOL * 100)} %): paper / isotropic = {paper / iso:.4f}" + dist
                + "; the edge energy factor of a 2D isotropic solid is K = mu (1 + nu) with the 2D Poisson "
                "ratio nu, i.e. mu / (1 - nu') with the plane-strain ratio nu'; the paper puts the 2D "
                "nu = 1/3 into mu / (1 - nu) and so "
                f"overstates K by 9/8 = {paper / iso:.4f}: with the right K the isotropic passing strain "
                f"is {100 * iso:.2f} %, not {100 * paper:.2f} %",
                _run_text("agrees" if about(iso, paper) else "differs",
                          "the theory's isotropic and anisotropic estimates (this report)"))


GLIDE_CLAIM = "dislocations glide along ±60° (one-point)"


def glide_claim(main) -> dict:
    """The row of the paper's ±60° glide from the main one-point result: the line angle of each
    traced dislocation path (first to last point) and of its Burgers vector
    (:func:`validation.analysis.glide.glide_summary`), agreeing within max(2 std, 10°)."""
    g = glide_summary(tracks_before_vanishing(main))
    if g is None:
        return claim_row(GLIDE_CLAIM, "±60°", "60° (b at π/3)", None, "no traced glide", "differs",
                    "no dislocation with b ≠ 0 moved ≥ 1 R")
    return claim_row(GLIDE_CLAIM, "±60°", "60° (b at π/3)",
                f"{g.move_mean:.1f}° (path), {g.burgers_mean:.1f}° (b)",
                f"± {g.move_std:.1f}° / ± {g.burgers_std:.1f}° (std over {g.n_tracks} tracks)",
                "agrees" if g.along_60 else "differs",
                "line angle of each traced dislocation path (first to last point) and of its Burgers "
                "vector; agrees within max(2 std, 10°)")


def _run_text(verdict, runs) -> str | None:
    """The last column of a row judged on one set of runs (``runs``, words): "reproduced by:
    runs" (agrees), "not reproduced by any of: runs" (differs, partly), None (new, not computed)."""
    if verdict == "agrees":
        return f"reproduced by: {runs}"
    if verdict in ("differs", "partly"):
        return f"not reproduced by any of: {runs}"
    return None


def headline_rows(results: dict, main_m: int, exclude=(), evidence=None, extra=()) -> list[dict]:
    """The report's headline table: :func:`claims_table` of the results (those that did not fail,
    less the labels ``exclude``: the newton runs at the paper's 1 % pushes, which it would read as
    size-series points) with ``evidence`` (its argument), the glide row of the main one-point
    result, then the rows ``extra`` (the branch study's and the passing strain's, decided
    elsewhere in validation). A row judged on this report's runs alone names them in its last
    column: the runs of its "this suite" column."""
    done = {k: v for k, v in results.items() if ok(v) and k not in exclude}
    rows = claims_table(done, main_m=main_m, evidence=evidence)
    main = results.get("one-point")
    if ok(main) and GLIDE_CLAIM not in {r["claim"] for r in rows}:
        rows.append(glide_claim(main))
    rows += [complete(r) for r in extra if r is not None]
    for r in rows:
        if not r.get("reproduced_by"):
            r["reproduced_by"] = _run_text(r["verdict"], "this report's runs of its suite column "
                                                         "(the scenes' default protocol)")
    return rows
