"""Section 9's peers (``peers.json``, ``peers-sizes.json``, the peers files of larger sweeps) and
the N = 1e5 push, as Markdown lines from the benchmark files' records (pure string builders;
:mod:`report.sections.bench` composes the section)."""
from __future__ import annotations

from validation.bench.records import PeersSizes

from ..format import g as _g
from ..format import pct, table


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
