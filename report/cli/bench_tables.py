"""The plain-text tables ``vacfrac bench`` prints (the report's Markdown tables are in
report.sections.bench): one function per benchmark record of validation.bench.records."""
from __future__ import annotations

from validation.bench.peers.budget import budget
from validation.bench.records import CheckpointResult, CostsResult, SlideResult


def peers_table(d) -> str:
    """Plain-text table of :func:`peers_benchmark`'s rows (stdout of ``vacfrac bench peers``): every
    setting, converged or not, its largest energy deviation from the suite's minima, and the
    fastest setting that converged."""
    s = d.suite
    lines = [f"m = {d.m} (N = {d.n_particles}), 0-{100 * d.strain_max:g} %: "
             f"suite ({s['minimizer']}, verify={s['verify']}): median {s['wall_s_median']:.3f} s, "
             f"{s['force_evaluations']} force evaluations, eps_vanish {s['eps_vanish']}",
             f"{'peer setting':<40s} {'time s':>8s} {'evals':>9s} {'x suite':>8s} {'conv':>5s} "
             f"{'max dE/E':>9s} {'agree':>7s} {'split at':>9s}"]
    for r in d.rows:
        if r.get("status") != "ok":
            lines.append(f"{r['label']:<40s} {r['status']}: {r.get('note')}")
            continue
        sp = r["split_strain"]
        dev = r.get("rel_energy_deviation_max")
        conv = ("yes" if r["all_converged"] else
                f"{r.get('pushes_done', r['n_steps'])}p" if r.get("over_budget") else "no")
        lines.append(f"{r['label']:<40s} {r['wall_s_median']:8.3f} {r['force_evaluations']:9d} "
                     f"{r['ratio_to_suite']:8.1f} {conv:>5s} "
                     f"{'-' if dev is None else format(dev, '.1e'):>9s} {r['n_agree']:>3d}/{r['n_steps']:<3d} "
                     f"{'-' if sp is None else f'{100 * sp:.1f} %':>9s}")
    f = d.fastest_peer
    lines.append("fastest converging peer setting: " + (
        "none" if f is None else f"{f['label']}, {f['wall_s_median']:.3f} s, "
                                 f"{f['ratio_to_suite']:.1f}x the suite's time"))
    return "\n".join(lines)


def costs_table(d: CostsResult) -> str:
    """Plain-text table: per size the wall time and each event's count and share of it."""
    lines = []
    for r in d.rows:
        ev = r["events"]
        parts = []
        for e in d.events:
            share = 100.0 * ev[e]["seconds"] / r["wall_s"] if r["wall_s"] > 0 else 0.0
            n = ev[e]["count"]
            parts.append(f"{e} {'' if n is None else f'{n} '}{share:.0f} %")
        lines.append(f"m={r['m']} N={r['N']} 0-{100 * r['strain_max']:g} %: {r['wall_s']:.3f} s; "
                     + ", ".join(parts))
    return "\n".join(lines)


def slide_table(d: SlideResult) -> str:
    """Plain text: per size both medians, the speedup, the agreement, the peer ratios and, with
    a peer timed in the run, the 10x budget (validation.bench.peers.budget)."""
    lines = []
    for r in d.rows:
        line = (f"m={r['m']} (N={r['N']}), 0-{100 * r['strain_max']:g} %: Newton alone "
                f"{r['median_default_s']:.3g} s, fire_through {r['tau']:g} {r['median_slide_s']:.3g} s "
                f"(x{r['speedup']:.2f}); {r['pushes_apart']} of {r['pushes']} pushes in another "
                f"minimum ({r['slide_lower']} lower), max |dU/U| {r['max_rel_diff']:.2g}")
        if r.get("peer"):
            line += (f"; {r['peer']['label']} {r['peer']['wall_s']:.3g} s: x{r['ratio_default']:.1f} "
                     f"and x{r['ratio_slide']:.1f} (x{r['ratio_slide_in_peers_run']:.1f} scaled to "
                     f"the peers' run)")
        p = r.get("peer_in_run")
        if p:
            line += (f"; in this run {p['label']} {p['wall_s_median']:.3g} s: "
                     f"x{r['ratio_default_in_run']:.1f} and x{r['ratio_slide_in_run']:.1f}"
                     if "ratio_slide_in_run" in r else f"; in this run {p['label']}: {p['status']}")
        b = budget(r)
        if b is not None:
            line += (f"; {b.target:g}x budget {b.budget_s:.3g} s: best of both per push "
                     f"{b.best_s:.3g} s (x{b.best_ratio:.1f}), floor {100 * b.floor_share:.0f} % of it")
        lines.append(line)
    return "\n".join(lines)


def checkpoint_table(data: CheckpointResult) -> str:
    """The benchmark as a plain table, one line per number of pushes."""
    lines = [f"{'pushes':>7} {'compute s':>10} {'with saves s':>13} {'save ms first':>14} "
             f"{'save ms last':>13} {'B/save first':>13} {'B/save last':>12} {'folder kB':>10}"]
    for r in data.rows:
        def b(v):
            return "?" if v is None else f"{v:.0f}"
        lines.append(f"{r['pushes']:>7} {r['compute_s']:>10.2f} {r['checkpointed_s']:>13.2f} "
                     f"{r['save_s_first'] * 1e3:>14.3f} {r['save_s_last'] * 1e3:>13.3f} "
                     f"{b(r['bytes_first']):>13} {b(r['bytes_last']):>12} "
                     f"{r['folder_bytes'] / 1e3:>10.1f}")
    return "\n".join(lines)


def sweep_line(d) -> str:
    return (f"{d.scene['name']} m={d.scene['m']} {d.minimizer} verify={d.verify} "
            f"blas threads={d.blas_threads_requested or 'as loaded'}: "
            f"median {d.wall_s_median:.3f} s (min {d.wall_s_min:.3f} s, {d.repeat} runs), "
            f"{d.steps} steps, {d.force_evaluations} force evaluations, "
            f"eps_vanish {d.eps_vanish}, final energy {d.final_energy:.10g}")


def sizes_table(d) -> str:
    lines = [f"{'m':>4s} {'N':>7s} {'sweep':>7s} {'suite s':>9s} {'fastest peer':<28s} "
             f"{'peer s':>9s} {'ratio':>6s}  target {d.target_ratio:g}x"]
    for r in d.rows:
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.1f}"
        peer_s = "-" if r["peer_s"] is None else f"{r['peer_s']:.3f}"
        lines.append(f"{r['m']:4d} {r['N']:7d} {100 * r['strain_max']:5g} % {r['suite_s']:9.3f} "
                     f"{str(r['peer']):<28s} {peer_s:>9s} {ratio:>6s}  "
                     f"{'met' if r['met'] else 'not met'}")
    for k, f in d.fits.items():
        lines.append(f"cost per push ~ N^{f['exponent']:.2f} ({k}, N = {f['sizes']})")
    return "\n".join(lines)


def accuracy_table(d) -> str:
    lines = [f"accuracy: {d.scene['name']} m={d.scene['m']} n={d.scene['n']}, "
             f"reference {d.reference['label']} (eps_vanish {d.reference['eps_vanish']})",
             f"{'setting':<32s} {'time s':>8s} {'min s':>7s} {'evals':>9s} {'max dE/E':>9s} "
             f"{'dE/E@fix':>9s} {'max dx':>9s} {'d eps_v':>8s}  pareto"]
    for e in d.entries:
        dv = e["eps_vanish_error"]
        fx = e["energy_rel_error_fixed_max"]
        lines.append(f"{e['label']:<32s} {e['wall_s_median']:8.3f} {e['wall_s_min']:7.3f} "
                     f"{e['force_evaluations']:9d} {e['energy_rel_error_max']:9.2e} "
                     f"{'-' if fx is None else f'{fx:9.2e}':>9s} {e['position_error_max']:9.2e} "
                     f"{'none' if dv is None else f'{dv:+.3f}':>8s}  "
                     f"{'*' if e['pareto'] else ''}{'' if e['all_converged'] else ' (unconverged)'}")
    return "\n".join(lines)


def scaling_table(d) -> str:
    lines = [f"{'N':>7s} {'force eval ms':>14s} {'cell list ms':>13s} "
             + " ".join(f"{'relax ' + mz + ' s':>14s}" for mz in ("fire", "newton"))]
    for r in d.rows:
        rel = " ".join(f"{r['relax'][mz]['wall_s']:14.3f}" if mz in r["relax"] else f"{'-':>14s}"
                       for mz in ("fire", "newton"))
        lines.append(f"{r['N']:7d} {r['force_eval_s'] * 1e3:14.4f} {r['cell_list_s'] * 1e3:13.4f} "
                     + rel)
    lines.append("log-log exponents: " + ", ".join(f"{k} {v['exponent']:.2f}" for k, v in d.fits.items()))
    b = d.big_relaxation
    lines.append(f"N = {b['N']} relaxation at {b['strain'] * 100:g} % ({b['minimizer']}): "
                 f"{b['wall_s']:.1f} s, {b['n_iter']} iterations, {b['reason']} "
                 f"(target < {b['target_s']:g} s: {'met' if b['meets_target'] else 'NOT met'}; "
                 f"max force {b['fmax']:.3g} from {b['fmax_initial']:.3g})")
    nf = b.get("newton_one_factorization")
    if nf:
        lines.append(f"  one Newton factorization at that N: {nf['wall_s']:.1f} s ({nf['kind']})")
    p = d.big_push
    if p:
        pr = p["preparation"]
        lines.append(f"N = {p['N']} push to {p['strain'] * 100:g} % (the protocol's relaxation, "
                     f"from the verified minimum at {(p['strain'] - p['strain_step']) * 100:g} %): "
                     f"{p['wall_s']:.1f} s, {p['n_iter']} iterations, {p['reason']}, minimum "
                     f"{p['is_minimum']} (target < {p['target_s']:g} s: "
                     f"{'met' if p['meets_target'] else 'NOT met'}); sweep to it "
                     f"{pr['wall_s_sum']:.0f} s, median push {pr['wall_s_median']:.1f} s")
    return "\n".join(lines)
