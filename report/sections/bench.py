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
from .peers import _in_run, peers_markdown, push_markdown, sizes_markdown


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
        out += accuracy_markdown(acc)
    sw = bench.get("sweep")
    if isinstance(sw, SweepSet) and sw.runs:
        out += sweep_markdown(sw)
    scl = bench.get("scaling")
    if isinstance(scl, ScalingResult):
        out += scaling_markdown(scl)
    prs = bench.get("peers")
    if isinstance(prs, PeersResult):
        out += peers_markdown(prs)
    sizes = bench.get("peers-sizes")
    if isinstance(sizes, PeersSizes):
        out += sizes_markdown(sizes)
    out += other_files_markdown(bench)
    costs = bench.get("costs")
    if isinstance(costs, CostsResult):
        out += costs_markdown(with_peers(costs, bench))
    slide = bench.get("slide")
    if isinstance(slide, SlideResult):
        out += slide_markdown(slide)
    return out


def accuracy_markdown(acc: AccuracyResult) -> list[str]:
    """Accuracy against run time (``accuracy.json``): one row per setting, and the default's reason."""
    ax = acc.pareto_axes or ["wall_s_median", "energy_rel_error_max"]
    sc = acc.scene
    out = [f"### Accuracy against run time (`accuracy.json`)", "",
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
    return out


def sweep_markdown(sw: SweepSet) -> list[str]:
    """One full sweep per configuration (``sweep.json``) and the sweep's time target."""
    out = ["### One full sweep (`sweep.json`)", ""]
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
    return out


def scaling_markdown(scl: ScalingResult) -> list[str]:
    """Scaling with N (``scaling.json``): times per N, their power-law fits, the largest relaxation
    and push."""
    out = ["### Scaling with the number of particles (`scaling.json`)", ""]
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
    return out


def other_files_markdown(bench: dict) -> list[str]:
    """The peers files other than ``peers`` and ``peers-sizes``, and a list of the scalar fields of
    every file with no section of its own."""
    out = []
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


def fold_line(d) -> str:
    """One line of text for ``vacfrac bench fold`` (a validation.bench.records.FoldResult)."""
    b, c = d.bisection, d.continuation
    return (f"{d.scene['name']} m={d.scene['m']}: continuation {100 * c['value']:.9f} % "
            f"(error {c['error']:.1e}, residual {c['residual']:.1e}) in {c['wall_s_median']:.3f} s; "
            f"bisection [{100 * b['bracket'][0]:.4f}, {100 * b['bracket'][1]:.4f}] % in "
            f"{b['wall_s_median']:.3f} s ({b['trials']} trials); fold in bracket: "
            f"{d.fold_in_bracket}; {d.speedup:.1f}x faster; sweep {d.sweep_s:.3f} s")
