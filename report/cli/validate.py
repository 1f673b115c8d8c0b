"""``vacfrac validate``: one scene's critical strains and its rows of the comparison table."""
from __future__ import annotations

from report import paths
from report.cli.inputs import add_scene_args, real, scene_from_args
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
