"""Section 9 of the report from the benchmark files (``BENCH_DIR/*.json``, written by ``vacfrac
bench``): accuracy against run time, one full sweep, scaling with N, the N = 1e5 push and the peers.
Pure string builders over the files' records (validation.bench.records.read_bench); run times are
as recorded by the benchmark."""
from __future__ import annotations

from validation.bench.peers.budget import TARGET, budget
from validation.bench.peers.costs import cost_growth, with_peers
from validation.bench.records import (AccuracyResult, CostsResult, PeersResult, PeersSizes, ScalingResult,
                                      SlideResult, SweepSet)
from validation.bench.suite.verdicts import SWEEP_TARGET_S, default_setting, sweep_target  # noqa: F401 (SWEEP_TARGET_S re-exported for tests)

from ..format import g as _g
from ..format import pct, table


def default_setting_paragraph(d) -> list[str]:
    """Which setting the suite uses by default and why, from the
    :class:`validation.bench.suite.verdicts.DefaultSetting` ``d`` (nothing when it is None)."""
    if d is None:
        return []
    lo, hi = d.lo, d.hi
    text = (f"**Default: Newton, tol_abs = 1e-9 E R, every minimum verified** (sim.scene defaults). It sits between "
            f"the rows `newton tol_abs=1e-08 verified` ({_g(lo.get('wall_s_median'))} s, energy error "
            f"{_g(lo.get('energy_rel_error_max'))}) and `newton tol_abs=1e-10 verified` ({_g(hi.get('wall_s_median'))} s, "
            f"{_g(hi.get('energy_rel_error_max'))}), both on the Pareto front: tightening the force tolerance from 1e-8 "
            f"to 1e-10 costs {100 * d.extra_time:.0f} % more time and takes the energy error to round-off"
            + (", and ε_vanish does not move." if d.vanish_unchanged else "."))
    if d.fastest_other is not None:
        best = d.fastest_other
        text += (f" The fastest other method within ten times that energy error is `{best['label']}` at "
                 f"{_g(best.get('wall_s_median'))} s, {d.fastest_ratio:.0f}x slower.")
    if d.saddles is not None:
        few, most, label = d.saddles
        text += (f" Without verification every minimizer leaves some of the 100 recorded states on saddles "
                 f"({few} to {most} of them, e.g. `{label}`), which is why the default verifies.")
    return [text, ""]


def bench_markdown(bench: dict) -> list[str]:
    """Section 9 from the benchmark files: {file stem: record} (validation.bench.records.read_bench
    of each file). Known files (accuracy, sweep, scaling, peers) get their tables; any other file
    a list of its scalar fields. Run times are as recorded by the benchmark (median of its
    repeats, wall seconds)."""
    out = []
    acc = bench.get("accuracy")
    if isinstance(acc, AccuracyResult):
        ax = acc.pareto_axes or ["wall_s_median", "energy_rel_error_max"]
        sc = acc.scene
        out += [f"### Accuracy against run time (`accuracy.json`)", "",
                f"One sweep of {sc.get('name', '?')}, m = {sc.get('m', '?')}, n = {sc.get('n', '?')} per setting, "
                f"errors against the reference run; {acc.repeat} timed repeats (median). "
                f"Pareto axes: {', '.join(ax)}.", ""]
        rows = [[e.get("label"), _g(e.get("wall_s_median")), _g(e.get("energy_rel_error_max")),
                 _g(e.get("energy_rel_error_fixed_max")), _g(e.get("position_error_max_same_branch")),
                 ("—" if e.get("eps_vanish") is None else
                  f"{pct(e['eps_vanish'], 1)} ± {100 * (e.get('eps_vanish_error') or 0):.1f}"),
                 _g(e.get("n_unconverged")), _g(e.get("n_not_minima")),
                 "yes" if e.get("pareto") else ("reference" if e.get("is_reference") else "")]
                for e in acc.entries]
        out += table(("setting", "run time (s)", "max rel. energy error", "rel. energy error at fixed strains",
                      "max position error, same branch (R)", "ε_vanish", "unconverged", "not minima",
                      "Pareto front"), rows) + [""]
        out += default_setting_paragraph(default_setting(acc.entries))
    sw = bench.get("sweep")
    if isinstance(sw, SweepSet) and sw.runs:
        out += ["### One full sweep (`sweep.json`)", ""]
        out += table(("configuration", "run time (s)", "steps", "iterations", "force evaluations", "ε_vanish",
                      "all minima", "bit-identical repeats"),
                     [[k, _g(v.wall_s_median), _g(v.steps), _g(v.iterations),
                       _g(v.force_evaluations), pct(v.eps_vanish, 1), _g(v.all_minima),
                       _g(v.bit_identical_repeats)] for k, v in sw.runs.items()]) + [""]
        target = sweep_target(sw)
        if target is not None:
            out += [f"Target: the verified sweep of the main scene under {target.target_s:g} s "
                    f"on one core, ten times faster than LAMMPS FIRE's ~0.9 s: {_g(target.wall_s)} s, "
                    f"{'met' if target.met else 'not met'}.", ""]
    scl = bench.get("scaling")
    if isinstance(scl, ScalingResult):
        out += ["### Scaling with the number of particles (`scaling.json`)", ""]
        rows = []
        for r in scl.rows:
            rel = r.get("relax") or {}
            rows.append([_g(r.get("N")), _g(r.get("force_eval_s")), _g(r.get("cell_list_s"))]
                        + [f"{_g((rel.get(k) or {}).get('wall_s'))} ({_g((rel.get(k) or {}).get('n_iter'))} it.)"
                           for k in ("fire", "newton")])
        out += table(("N", "force evaluation (s)", "cell list (s)", "relaxation, fire (s)", "relaxation, newton (s)"),
                     rows) + [""]
        fits = scl.fits
        if fits:
            out += table(("quantity", "exponent (time ∝ N^p)", "prefactor"),
                         [[k, _g(v.get("exponent")), _g(v.get("prefactor"))] for k, v in fits.items()]) + [""]
        big = scl.big_relaxation
        if big:
            out += [f"Largest relaxation: N = {_g(big.get('N'))}, {big.get('minimizer')}, {_g(big.get('wall_s'))} s, "
                    f"converged: {_g(big.get('converged'))} ({big.get('reason')}), max force {_g(big.get('fmax'))} "
                    f"E R (target {_g(big.get('tol_abs'))}).", ""]
            fac = big.get("newton_one_factorization")
            if fac:
                out += [f"One Newton factorization at this N ({fac.get('factorization', fac.get('kind'))}), "
                        f"from scratch (Hessian assembly, ordering and symbolic analysis included): "
                        f"{_g(fac.get('wall_s'))} s; the Hessian of the start has "
                        f"{_g(fac.get('n_negative_eigenvalues'))} negative eigenvalues (counted by "
                        f"{fac.get('inertia_by', 'LDL^T')} in {_g(fac.get('inertia_wall_s'))} s).", ""]
        if scl.big_push is not None:
            out += push_markdown(scl.big_push)
    prs = bench.get("peers")
    if isinstance(prs, PeersResult):
        out += peers_markdown(prs)
    sizes = bench.get("peers-sizes")
    if isinstance(sizes, PeersSizes):
        out += sizes_markdown(sizes)
    done = {"accuracy", "sweep", "scaling", "costs", "slide"}
    for stem, rec in bench.items():
        if stem.startswith("peers") and isinstance(rec, (PeersResult, PeersSizes)):
            if stem not in ("peers", "peers-sizes"):
                out += peers_markdown(rec, f"{stem}.json")
            continue
        if stem in done:
            continue
        out += [f"### `{stem}.json`", ""]
        data = rec.to_json()
        if isinstance(data, dict):  # any benchmark's JSON, or an unknown file's
            items = []
            for k, v in sorted(data.items()):  # the order of the written file
                if isinstance(v, dict) and "status" in v:
                    items.append(f"- {k}: {v['status']}")
                elif isinstance(v, (str, int, float, bool)) or v is None:
                    items.append(f"- {k}: {_g(v)}")
            out += (items or ["(no scalar fields)"]) + [""]
        else:
            out += ["(not a JSON object)", ""]
    costs = bench.get("costs")
    if isinstance(costs, CostsResult):
        out += costs_markdown(with_peers(costs, bench))
    slide = bench.get("slide")
    if isinstance(slide, SlideResult):
        out += slide_markdown(slide)
    return out


def slide_markdown(d: SlideResult) -> list[str]:
    """FIRE through each rearrangement against Newton alone, per size (``slide.json``,
    validation.bench.peers.slide): both sweeps' times, the speedup, where they end in other minima, and
    the ratio to the fastest converging peer either way."""
    out = ["### FIRE through the rearrangements (`slide.json`)", "",
           f"The same sweeps with `fire_through = {d.tau:g}` (a scene field): at the first Hessian of a "
           "relaxation that is not positive definite, FIRE slides on to that max force and Newton "
           "finishes; every minimum is still certified by Cholesky. Both kinds run alternately in one "
           "process. Pushes whose energies differ by more than "
           f"{d.agree_rel:g} (relative) ended in different minima: after an instability the minimum "
           "reached depends on the path (FIRE is inertial, Newton's steps descend).", ""]
    rows = []
    for r in d.rows:
        p = r.get("peer")
        rows.append([_g(r["m"]), _g(r["N"]), f"0-{100 * r['strain_max']:g} %", _g(r["repeat"]),
                     _g(r["median_default_s"]), _g(r["median_slide_s"]), f"{r['speedup']:.2f}x",
                     f"{r['pushes_apart']} of {r['pushes']} ({r['slide_lower']} lower)",
                     _g(r["max_rel_diff"]),
                     "yes" if r["all_minima_default"] and r["all_minima_slide"] else "no",
                     f"{p['label']}, {_g(p['wall_s'])} s" if p else "—",
                     f"{r['ratio_default']:.1f}x / {r['ratio_slide']:.1f}x" if p else "—",
                     f"{r['ratio_slide_in_peers_run']:.1f}x" if p else "—",
                     _in_run(r)])
    out += table(("m", "N", "sweep", "runs", "Newton alone (s)", "fire_through (s)", "speedup",
                  "pushes in another minimum", "max |ΔU/U|", "all minima", "fastest peer (its file)",
                  "ratio, Newton / fire_through", "fire_through, scaled to the peers' run",
                  "that peer in this run: time, ratio Newton / fire_through"),
                 rows) + [""]
    return out + budget_markdown(d)


def budget_markdown(d: SlideResult) -> list[str]:
    """What the 10x target would take at each size with a peer timed in the same run
    (validation.bench.peers.budget): the budget, the best of both kinds per push, the floor of a sweep
    without hard pushes, and the slowest pushes that alone exceed the budget."""
    rows = []
    for b in filter(None, (budget(r) for r in d.rows)):
        over = (f"{len(b.over_budget_strains)} of {b.pushes}: "
                + ", ".join(pct(s, 1) for s in b.over_budget_strains)
                + f" ({_g(b.over_budget_s)} s)") if b.over_budget_strains else "none"
        under = "—" if b.per_push_ratio is None else f"{len(b.under_target)} of {b.pushes}"
        if b.under_target:
            under += ": " + ", ".join(f"{pct(e, 1)} {q:.1f}x" for e, q in b.under_target[:4])
            under += ", ..." if len(b.under_target) > 4 else ""
        rows.append([_g(b.m), _g(b.N), f"{b.peer_label}, {_g(b.peer_s)} s", _g(b.budget_s),
                     f"{_g(b.best_s)} s ({b.best_ratio:.1f}x)", "yes" if b.met else "no",
                     f"{_g(b.floor_s)} s ({100 * b.floor_share:.0f} %)", over, under])
    if not rows:
        return []
    return [f"What {TARGET:g}x would take: the budget is the peer's time in this run over {TARGET:g}. "
            "*Best of both*: each push at the faster of the two kinds, summed. *Floor*: every push as "
            "fast as the sweep's fastest push, each still relaxed and its minimum certified by one "
            "Cholesky (its share of the budget). *Pushes over budget*: the fewest of the slowest "
            "pushes, each at its best, whose times alone exceed the budget. *Pushes under "
            f"{TARGET:g}x*: the peer's time of a push over the suite's best of it, where the peer's run "
            "timed each push (the lowest first).", ""] + table(
        ("m", "N", "peer in this run", f"budget at {TARGET:g}x (s)", "best of both", "met",
         "floor", "pushes over budget", f"pushes under {TARGET:g}x"), rows) + [""]


def _in_run(r: dict) -> str:
    p = r.get("peer_in_run")
    if not p:
        return "—"
    if "ratio_slide_in_run" not in r:
        return f"{p['label']}: {p.get('status')}" + ("" if p.get("all_converged", True) else ", not converged")
    return (f"{_g(p['wall_s_median'])} s: {r['ratio_default_in_run']:.1f}x / "
            f"{r['ratio_slide_in_run']:.1f}x")


def push_markdown(p: dict) -> list[str]:
    """The protocol's own relaxation at 2 % of the N = 1e5 scene (``big_push`` of scaling.json,
    validation.benchmarks.quasi_static_push_record): the time of that push, beside the cost of the
    sweep that led to it."""
    pr = p.get("preparation") or {}
    walls = pr.get("wall_s") or []
    strains = pr.get("strain") or []
    slow = sorted(zip(walls, strains), reverse=True)[:3]
    out = [f"The relaxation at {pct(p.get('strain'), 1)} as the protocol performs it (N = {_g(p.get('N'))}, "
           f"m = {_g(p.get('m'))}): start {p.get('start')}; Newton to a max force of {_g(p.get('tol_abs'))} E R, "
           f"the minimum verified by Cholesky. Run time {_g(p.get('wall_s'))} s "
           f"(target {_g(p.get('target_s'))} s: {'met' if p.get('meets_target') else 'not met'}), "
           f"{_g(p.get('n_iter'))} iterations, {_g(p.get('force_evaluations'))} force evaluations, "
           f"converged: {_g(p.get('converged'))}, minimum: {_g(p.get('is_minimum'))}, saddle escapes: "
           f"{_g(p.get('saddle_escapes'))}. Its chord operator (the previous minimum's Hessian factor, which a "
           f"running sweep has from verifying that minimum) took {_g(p.get('chord_factor_s'))} s, not counted.", ""]
    re = p.get("rearrangement")
    if isinstance(re, dict):
        out += [f"What the push does: rows {_g(re.get('rows_before'))} → {_g(re.get('rows_after'))} "
                f"({_g(re.get('rows_at_start'))} in the built lattice); of the {_g(p.get('N'))} particles "
                f"{_g(re.get('moved_over_half_R'))} move more than R/2 and {_g(re.get('moved_over_tenth_R'))} "
                f"more than R/10 (at most {_g(re.get('max_move_R'))} R); the energy goes from "
                f"{_g(re.get('energy_before_push'))} at the previous minimum to {_g(p.get('energy'))} E R². A push "
                f"that squeezes a row out is a collective rearrangement of the whole box.", ""]
    if walls:
        out += [f"The sweep to it ({_g(pr.get('steps'))} pushes of {pct(p.get('strain_step'), 1)}, all verified minima: "
                f"{_g(pr.get('all_minima'))}): {_g(pr.get('wall_s_sum'))} s in all, median push "
                f"{_g(pr.get('wall_s_median'))} s; the slowest pushes, at the rearrangements: "
                + ", ".join(f"{pct(e, 1)} {_g(w)} s" for w, e in slow) + ".", ""]
    return out


def sizes_markdown(d: PeersSizes) -> list[str]:
    """The comparison across sizes from ``peers-sizes.json`` (validation.bench.peers.sizes): per size the
    suite's sweep against the fastest converging peer setting, and the cost exponents in N."""
    out = ["### The peers across sizes (`peers-sizes.json`)", "",
           f"Per size one run of `vacfrac bench peers` (the peers' settings as in the tables below); "
           f"ratio = the fastest converging peer setting's time over the suite's whole verified sweep "
           f"(target {d.target_ratio:g}x).", ""]
    rows = [[_g(r["m"]), _g(r["N"]), f"0-{100 * r['strain_max']:g} %", _g(r["pushes"]), _g(r["suite_s"]),
             _g(r["peer"]), _g(r["peer_s"]), "—" if r["ratio"] is None else f"{r['ratio']:.1f}x",
             "—" if r["met"] is None else ("met" if r["met"] else "not met"),
             ", ".join(f"{x:g}" for x in (r.get("load_average") or []))]
            for r in d.rows]
    out += table(("m", "N", "sweep", "pushes", "suite (s)", "fastest converging peer", "peer (s)",
                  "ratio", "target", "load average at the start"), rows) + [""]
    if d.fits:
        out += ["Cost per push against N (least-squares exponent over the sizes): "
                + "; ".join(f"{k.replace('_per_push', '')} ∝ N^{v['exponent']:.2f}" for k, v in d.fits.items())
                + ".", ""]
    return out


def peers_markdown(d: dict, name: str = "peers.json") -> list[str]:
    """The peers table from ``name`` (the PeersResult of validation.bench.peers.benchmark.peers_benchmark):
    one row per peer run (or its status when missing), with the suite's own sweep in the first row."""
    su = d.suite
    tol = d.agree_rel
    timed = ("one timed sweep each (the first)" if su.get("repeat") == 0 else
             f"median of {_g(su.get('repeat'))} timed sweeps after a warm-up")
    if su.get("wall_s_all_after"):
        reps = [r.get("repeats") for e in d.peers.values() for r in e.get("runs") or []
                if r.get("status") == "ok"]
        timed = (f"for the suite the median of {len(su['wall_s_all'])} timed sweeps "
                 f"({len(su['wall_s_all_before'])} before and {len(su['wall_s_all_after'])} after the "
                 "peers, each set after a warm-up), for each peer setting the median of "
                 f"{_g(reps[0]) if reps else '?'} after a warm-up")
    out = [f"### Peers on the identical scene (`{name}`: m = {_g(d.m)}, N = {_g(d.n_particles)})", "",
           f"The same scene, start coordinates, pushes and force tolerance ({_g((su.get('tolerances') or {}).get('tol_abs'))} "
           f"E R, max force per particle) for every code; run time = {timed} "
           f"(0 to {100 * d.strain_max:g} %). Agreement: pushes whose relaxed energy is within {tol:g} (relative) of the "
           "suite's.", ""]
    rows = [[f"suite ({su.get('minimizer', '?')}, verified minima)", su.get("minimizer", "?"),
             _g(su.get("wall_s_median")), _g(su.get("force_evaluations")), "1", "—", "—", "—"]]
    for r in d.rows:
        if r.get("status") != "ok":
            rows.append([r.get("label"), _g(r.get("min_style")), r.get("status"), "—", "—",
                         _g(r.get("note")), "—", "—"])
            continue
        fd = r.get("first_disagreement_strain")
        rows.append([r.get("label"), r.get("min_style"), _g(r.get("wall_s_median")), _g(r.get("force_evaluations")),
                     _g(r.get("ratio_to_suite")), f"{r.get('n_agree')}/{r.get('n_steps')}",
                     _g(r.get("first_push_rel_diff"), 4),
                     "none" if fd is None else f"{pct(fd, 1)} ({_g(r.get('first_disagreement_rel_diff'), 4)})"])
    out += table(("code", "minimizer", "run time (s)", "force evaluations", "time / suite",
                  "pushes agreeing", "first push: rel. energy difference", "first disagreement (rel. difference)"),
                 rows) + [""]
    notes = []
    for peer, e in d.peers.items():
        if e.get("version"):
            notes.append(f"- {peer}: " + ", ".join(f"{k} {v}" for k, v in e["version"].items()
                                                   if not isinstance(v, (list, dict))) + ".")
        tab = e.get("tabulation_error") or {}
        scan = tab.get("table_pair_write_scan") or {}
        if scan:
            st = e.get("settings") or {}
            notes.append(f"- {peer} tables: pair_style table spline {_g(st.get('pair_table_n'))} (RSQ, r from "
                         f"{_g(st.get('pair_rlo'))} to 2R), fix wall/table spline {_g(st.get('wall_table_n'))}: "
                         f"max pair force error {_g(scan.get('pair_force_abs_error_max'))} E R over "
                         f"{_g(scan.get('pair_n_scan'))} distances (pair_write), max wall force error "
                         f"{_g(scan.get('wall_force_abs_error_max'))} E R; below the tolerances: "
                         f"{_g(tab.get('below_tolerance'))}.")
        for style, v in tab.items():
            if isinstance(v, dict) and "energy_rel_error_max" in v:
                notes.append(f"- {peer} {style}: at the suite's minima the energy differs by at most "
                             f"{_g(v['energy_rel_error_max'])} (relative) and a force component by "
                             f"{_g(v['force_abs_error_max'])} E R.")
        for r in e.get("runs") or []:
            if r.get("status") != "ok":
                continue
            nu = r.get("n_unconverged") or 0
            stopped = (f"stopped at the budget of {_g(d.budget_s)} s after push {_g(r.get('steps'))} of "
                       f"{_g(su.get('steps'))}; " if r.get("over_budget") else "")
            notes.append(f"- {r.get('label')}: {stopped}" + (
                ("each push it did converged" if stopped else "every push converged") if nu == 0 else
                f"{nu} of {r.get('steps')} pushes ended above the tolerance (largest max force "
                f"{_g(r.get('max_fmax'))} E R)") + f"; stop reasons: {', '.join(r.get('stop_reasons') or [])}; "
                f"ε_vanish {pct((r.get('agreement') or {}).get('eps_vanish_peer'), 1)} (suite {pct(su.get('eps_vanish'), 1)}).")
            for run in (r.get("agreement") or {}).get("disagreeing_runs") or []:
                lam = run.get("peer_lowest_eigenvalue_at_start")
                where = (f"push {run['from_step']} ({pct(run['from_strain'], 1)}) differs" if run["from_step"] == run["to_step"]
                         else f"pushes {run['from_step']}-{run['to_step']} ({pct(run['from_strain'], 1)}-"
                              f"{pct(run['to_strain'], 1)}) differ")
                notes.append(f"  - {where} by up to {_g(run['rel_diff_max'], 4)} (peer "
                             f"{'above' if run.get('peer_above_suite') else 'below'} the suite at its first push); "
                             f"lowest Hessian eigenvalue of the peer's state there {_g(lam)}"
                             f"{' (a saddle the suite left)' if lam is not None and lam < 0 else ''}.")
    if notes:
        out += notes + [""]
    return out


def costs_markdown(d: CostsResult) -> list[str]:
    """Where the suite's sweep spends its time, per size (``costs.json``, validation.bench.peers.costs),
    beside the fastest converging peer's cost per force evaluation."""
    out = ["### Where the suite's time goes (`costs.json`)", "",
           "One instrumented run of each size's comparison sweep (the same scene and pushes as the "
           "peers' tables): every factorization, solve, Hessian assembly, new sparse pattern and "
           "line-search force evaluation counted and timed (the instrumentation changes no number). "
           "Each cell: count, seconds per call, share of the sweep's wall time.", ""]
    head = ["m", "N", "sweep", "wall (s)"] + [e.replace("_", " ") for e in d.events]
    rows = []
    for r in d.rows:
        cells = [_g(r["m"]), _g(r["N"]), f"0-{100 * r['strain_max']:g} %", _g(r["wall_s"])]
        for e in d.events:
            ev = r["events"][e]
            share = f"{100.0 * ev['seconds'] / r['wall_s']:.0f} %" if r["wall_s"] > 0 else "—"
            if ev["count"] is None:
                cells.append(share)
            else:
                per = ev["seconds_per_call"]
                cells.append(f"{ev['count']} × {_g(per) if per else '—'} s, {share}")
        rows.append(cells)
    out += table(head, rows) + [""]
    lines = []
    for r in d.rows:
        p = r.get("peer")
        ev = r["events"]
        if not p or not p.get("seconds_per_force_eval"):
            continue
        iters = ev["solve"]["count"] or 1
        lines.append(
            f"- m = {r['m']}: the peer ({p['label']}) needs {p['force_evaluations']} force evaluations "
            f"at {_g(p['seconds_per_force_eval'])} s each ({_g(p['wall_s'])} s); the suite "
            f"{ev['solve']['count']} solves at {_g(ev['solve']['seconds_per_call'])} s and "
            f"{ev['factor_ok']['count'] + ev['factor_failed']['count']} factorizations "
            f"({ev['factor_failed']['count']} failed) at {_g(ev['factor_ok']['seconds_per_call'])} s: "
            f"{p['force_evaluations'] / iters:.0f} peer evaluations per suite solve, and one solve "
            f"costs {ev['solve']['seconds_per_call'] / p['seconds_per_force_eval']:.1f} peer evaluations.")
    if lines:
        out += ["Against the peer, per size (the peers file of the same sweep):", "", *lines, ""]
        gr = cost_growth(d)
        names = (("factor_ok", "a factorization"), ("solve", "a solve"),
                 ("force_eval", "the suite's force evaluation"),
                 ("peer_force_eval", "the peer's force evaluation"))
        grow = [f"{label} as N^{gr[k]:.2f}" for k, label in names if k in gr]
        per = gr["peer_evals_per_solve"]
        if grow and len(per) >= 2:
            out += ["Why the lead shrinks with N: over these sizes " + ", ".join(grow) + "; the peer's "
                    "force evaluations per suite solve go " + " → ".join(f"{v:.0f}" for _, v in sorted(per.items()))
                    + " (m = " + ", ".join(str(m) for m in sorted(per)) + "): the suite's sparse "
                    "factorization and solve grow faster than a force evaluation, and each of its "
                    "iterations stands for fewer of the peer's.", ""]
    worst = [max(r["per_push"], key=lambda q: q["wall_s"]) for r in d.rows if r["per_push"]]
    if worst:
        out += ["The slowest push of each sweep: " + "; ".join(
            f"m = {r['m']} at {pct(q['strain'], 1)}: {_g(q['wall_s'])} s of {_g(r['wall_s'])} s, "
            f"{q['n_iter']} iterations, {q['solve']} solves, {q['factor_ok']} + {q['factor_failed']} "
            "factorizations (good + failed)"
            for r, q in zip([r for r in d.rows if r["per_push"]], worst)) + ".", ""]
    return out
