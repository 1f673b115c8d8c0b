"""``vacfrac validate`` and ``vacfrac studies``: validation from the command line.

``vacfrac validate``: one scene's critical strains and its rows of the comparison table.

``vacfrac studies``: rerun the studies of the layering transition (validation.layering.studies)
into scans/results, where the report reads them.

    vacfrac studies [NAME ...] [--out DIR] [--tables DIR] [--force] [--list] [--quiet]
    vacfrac studies --summary [--out DIR] [--json]   the headline numbers of the files in DIR

Without NAME every study runs, in the listed order (2.5 CPU minutes, 10 minutes on 2 busy
shared cores). A file a study would replace in DIR is refused before any work, in one line
naming it, unless --force (the committed results are replaced only when asked). Progress goes
to stderr: a line as each study starts and ends (with its time), and one per unit of work for
the studies that have several (the hysteresis loops, the failure sites). Each study's file is
written atomically as it ends, so an interrupt (Ctrl-C: one line, exit code 130) keeps the
studies already written. Exit codes: 0 done; 2 bad input (an unknown NAME, a file that exists without --force, a folder
that cannot be written), before any work; 130 interrupted.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from report import paths
from report.cli.inputs import (InputError, add_scene_args, path, real, scene_from_args,
                               writable_folder)
from report.cli.interrupts import starts_again
from report.cli.output import dumps
from validation.vocabulary import RESOLUTION_RANGE

KEYS = ("eps_symmetry_break", "eps_split", "eps_vanish", "eps_instability", "energy_drop",
        "rows_before", "rows_after")


def register(sub) -> None:
    v = sub.add_parser("validate", help="critical strains of a scene, bracketed, and the claims table")
    add_scene_args(v, "a built-in case (default one-point)")
    v.add_argument("--resolution", type=real("bisection resolution in strain", *RESOLUTION_RANGE),
                   default=1e-4, help="bisection resolution in strain (fraction), in "
                                      f"[{RESOLUTION_RANGE[0]:g}, {RESOLUTION_RANGE[1]:g}] (default 1e-4)")
    v.add_argument("--force", action="store_true", help="recompute even if cached")
    v.add_argument("--json", action="store_true",
                   help="print one JSON object per scene (strains as fractions; an event not seen, "
                        "or a number that is not finite, is null, and event_states says why in "
                        "words)")
    v.set_defaults(func=run, resume=starts_again("nothing is cached before the analysis ends"))
    register_studies(sub)


def event_state(scene, res, name: str, mirror_permutation) -> str:
    """Event ``name`` of the analysis ``res`` in words: "seen", "not applicable: ..." (a
    symmetry break in a scene without the mirror symmetry: ``mirror_permutation(scene)`` None,
    validation.analysis.topology) or "not seen up to X %"."""
    if res.event_value(name) is not None:
        return "seen"
    if name == "symmetry_break" and mirror_permutation(scene) is None:
        return ("not applicable: the scene has no mirror symmetry (its vacancies are not "
                "symmetric under x -> W - x)")
    last = res.steps[-1]["strain"] if res.steps else 0.0
    return f"not seen up to {100 * last:.2f} % (the sweep's last step)"


#: the two energy drops a scene's analysis gives, each defined
DROP_STEP = ("energy_drop: U(step before) - U(step after) across the push where the vacancy "
             "vanished (E R^(alpha + 1/2)), at this scene's push size")
DROP_GAP = ("energy_gap: the gap at eps_vanish between the fits of E(eps) before and after it, "
            "+- its fit error (the claims table's 'energy drop at the vanishing')")


def _fmt(ev, state):
    if ev is None:
        return state
    return f"{100 * ev.value:.3f} %  [{100 * ev.bracket[0]:.3f}, {100 * ev.bracket[1]:.3f}]"


def run(args) -> int:
    from report.cli.run import SCENE_KEY_COVERS
    from validation.analysis.consistency import order_flags
    from validation.analysis.scene import analyse_scene
    from validation.analysis.topology import mirror_permutation
    from validation.paper.claims import claims_table
    scene = scene_from_args(args, default="one-point")  # bad input: exit 2 (inputs.guarded)
    res = analyse_scene(scene, resolution=args.resolution, cache_dir=paths.DEFAULT_CACHE,
                        force=args.force)
    names = [k.removeprefix("eps_") for k in KEYS[:4]]
    states = {n: event_state(scene, res, n, mirror_permutation) for n in names}
    gap = (res.fits or {}).get("gap"), (res.fits or {}).get("gap_err")
    flags = order_flags(res)
    if args.json:
        d = res.to_json()
        out = {k: d[k] for k in KEYS}
        out.update(scene=scene.name, scene_key=scene.key(), analysed_scene_key=d["scene_key"],
                   scene_key_covers=SCENE_KEY_COVERS + "; analysed_scene_key: the scene as the "
                   "analysis runs it (positions and eigenvalues recorded, stop at strain_max)",
                   code_version=d["code_version"], all_minima=d["all_minima"],
                   event_states=states, energy_gap=gap[0], energy_gap_err=gap[1],
                   energy_definitions=[DROP_STEP, DROP_GAP], flags=flags)
        print(dumps(out))
        return 0
    print(f"scene {scene.name}: m = {scene.m}, n = {scene.n}, alpha = {scene.alpha}, "
          f"vacancies {list(scene.vacancies)}, minimizer {scene.minimizer}, "
          f"jitter seed {scene.seed}; scene key {scene.key()} (the same from `vacfrac run`)")
    for k, n in zip(KEYS[:4], names):
        print(f"  {k:20s} {_fmt(getattr(res, k), states[n])}")
    drop = "not seen" if res.energy_drop is None else f"{res.energy_drop:.4g} E R^(alpha + 1/2)"
    print(f"  energy_drop          {drop}   (step drop across the vanishing push)")
    if gap[0] is not None:
        print(f"  energy_gap           {gap[0]:.4g} +- {gap[1]:.2g} E R^(alpha + 1/2)   (the gap "
              "of the branch fits at eps_vanish: the claims' 'energy drop at the vanishing')")
    print(f"  rows                 {res.rows_before} -> {res.rows_after}")
    print(f"  every state a verified minimum: {res.all_minima}")
    for f in flags:
        print(f"  warning: {f}")
    rows = [r for r in claims_table({"scene": res}, main_m=scene.m) if r["verdict"] != "not computed"]
    if rows:
        w = max(len(r["claim"]) for r in rows)
        print("\n" + f"{'claim':{w}s}  {'paper':>14s}  {'suite':>22s}  {'bracket/error':>22s}  verdict")
        for r in rows:
            print(f"{r['claim']:{w}s}  {str(r['paper']):>14s}  {str(r['suite']):>22s}  "
                  f"{str(r['bracket_or_error']):>22s}  {r['verdict']}")
    return 0


# -- vacfrac studies ------------------------------------------------------------------------------
def register_studies(sub) -> None:
    p = sub.add_parser("studies", help="rerun the layering studies (box scale, hysteresis, ...) "
                                       "into scans/results")
    p.add_argument("names", nargs="*", metavar="NAME", type=path("a study", noun="name"),
                   help="studies to run (default all; --list names them: box-scale, hysteresis, "
                        "failure-sites, ...)")
    p.add_argument("--out", type=path("output folder"), default=None, metavar="DIR",
                   help="where the result files go (default scans/results, where the report reads "
                        "them); a file there is replaced only with --force")
    p.add_argument("--tables", type=path("folder of the scan tables"), default=None, metavar="DIR",
                   help="where box-scale and passing-range read their scan tables (default "
                        "scans/results)")
    p.add_argument("--force", action="store_true", help="replace the result files in --out")
    p.add_argument("--list", action="store_true", help="list the studies and exit")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--summary", action="store_true",
                   help="run nothing: print the headline numbers of the result files in --out (the "
                        "exponents against H0 and W, the loops' widths and Maxwell strains)")
    p.add_argument("--json", action="store_true", help="with --summary: one JSON object (the "
                   "picture's numbers, validation.layering.picture.Picture; strains as fractions)")
    p.set_defaults(func=run_studies, resume=starts_again("the studies finished before it are written"))


def _studies_plan(args):
    """The studies to run, refused (InputError) before any work when a file they write exists
    without --force, a scan table they read is missing, or --out cannot be written."""
    from validation.layering.studies import NAMES, STUDIES, study
    bad = [n for n in args.names if n not in NAMES]  # here, not in the parser: NAMES loads numba
    if bad:
        raise InputError(f"NAME must be one of {', '.join(NAMES)} (a study), got {bad[0]!r}")
    todo = [study(n) for n in dict.fromkeys(args.names)] if args.names else list(STUDIES)
    out = Path(args.out) if args.out else paths.SCAN_RESULTS
    source = Path(args.tables) if args.tables else paths.SCAN_RESULTS
    writable_folder(out, "--out")
    if not args.force:
        there = [str(out / s.file) for s in todo if (out / s.file).exists()]
        if there:
            more = f" (and {len(there) - 1} more)" if len(there) > 1 else ""
            raise InputError(f"--force: {there[0]} exists{more}"
                             + "; give --force to replace the committed results, or another --out")
    for s in todo:
        missing = [t for t in s.reads if not (source / f"{t}.json").is_file()]
        if missing:
            raise InputError(f"--tables: {source} has no {missing[0]}.json, which the {s.name} study "
                             f"reads (vacfrac sweep scans/{missing[0]}.toml --out {source})")
    return todo, out, source


def _pm(v, e):
    return f"{v:.3f} ± {e:.3f}"


def studies_summary(args) -> int:
    """The headline numbers of the studies in --out (nothing is computed)."""
    from validation.layering.evidence import read_evidence
    from validation.layering.picture import picture
    p = picture(read_evidence(Path(args.out) if args.out else paths.SCAN_RESULTS))
    if args.json:
        print(dumps(p.to_json()))
        return 0
    for label, f in (("wide boxes (W/H0 >= 1.5)", p.wide), ("tall boxes (W/H0 <= 0.6)", p.tall)):
        if f is not None:
            print(f"eps_vanish, one-point, {label}: p_H0 = {_pm(f.p_H0, f.p_H0_err)}, "
                  f"p_W = {_pm(f.p_W, f.p_W_err)} ({f.n_boxes} boxes, rms {100 * f.rms:.1f} %)")
    for lp in p.loops:
        print(f"m = {lp.m}: up {100 * lp.up:.4f} %, down {100 * lp.down:.4f} %, width "
              f"{100 * lp.width:.4f} ± {100 * lp.width_error:.4f} %, Maxwell {100 * lp.maxwell:.4f} "
              f"± {100 * lp.maxwell_error:.0e} % ({lp.maxwell_over_rows:.3f} eps_rows); perfect "
              f"lattice: width {100 * lp.perfect_width:.4f} %, Maxwell {100 * lp.perfect_maxwell:.4f} "
              f"± {100 * (lp.perfect_maxwell_error or 0):.1g} %")
    return 0


def run_studies(args) -> int:
    if args.json and not args.summary:
        raise InputError("--json applies to --summary")
    if args.summary:
        return studies_summary(args)
    if args.list:
        from validation.layering.studies import STUDIES
        for s in STUDIES:
            print(f"{s.name:17s} {s.file:22s} {s.cost:>7s}  {s.what}")
        return 0
    todo, out, source = _studies_plan(args)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda text: None) if args.quiet else (lambda text: print(text, file=sys.stderr, flush=True))
    t_all = time.perf_counter()
    for k, s in enumerate(todo, 1):
        say(f"[{k}/{len(todo)}] {s.name} ({s.cost}): {s.what}")
        t0 = time.perf_counter()
        s.run(out, source, lambda text, name=s.name: say(f"    {name}: {text}"))
        say(f"[{k}/{len(todo)}] {s.name}: wrote {out / s.file} in {time.perf_counter() - t0:.1f} s")
    print(f"wrote {len(todo)} studies into {out} in {time.perf_counter() - t_all:.1f} s")
    return 0
