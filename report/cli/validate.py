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
                        "or a number that is not finite, is null)")
    v.set_defaults(func=run, resume=starts_again("nothing is cached before the analysis ends"))


def _fmt(ev):
    if ev is None:
        return "not seen"
    return f"{100 * ev.value:.3f} %  [{100 * ev.bracket[0]:.3f}, {100 * ev.bracket[1]:.3f}]"


def run(args) -> int:
    from validation.analysis.scene import analyse_scene
    from validation.paper.claims import claims_table
    scene = scene_from_args(args, default="one-point")  # bad input: exit 2 (inputs.guarded)
    res = analyse_scene(scene, resolution=args.resolution, cache_dir=paths.DEFAULT_CACHE,
                        force=args.force)
    if args.json:
        d = res.to_json()
        out = {k: d[k] for k in KEYS}
        out.update(scene=scene.name, scene_key=d["scene_key"], code_version=d["code_version"],
                   all_minima=d["all_minima"])
        print(dumps(out))
        return 0
    print(f"scene {scene.name}: m = {scene.m}, n = {scene.n}, alpha = {scene.alpha}, "
          f"vacancies {list(scene.vacancies)}, minimizer {scene.minimizer}, "
          f"jitter seed {scene.seed}")
    for k in KEYS[:4]:
        print(f"  {k:20s} {_fmt(getattr(res, k))}")
    print(f"  energy_drop          {res.energy_drop}")
    print(f"  rows                 {res.rows_before} -> {res.rows_after}")
    print(f"  every state a verified minimum: {res.all_minima}")
    rows = [r for r in claims_table({"scene": res}, main_m=scene.m) if r["verdict"] != "not computed"]
    if rows:
        w = max(len(r["claim"]) for r in rows)
        print("\n" + f"{'claim':{w}s}  {'paper':>14s}  {'suite':>22s}  {'bracket/error':>22s}  verdict")
        for r in rows:
            print(f"{r['claim']:{w}s}  {str(r['paper']):>14s}  {str(r['suite']):>22s}  "
                  f"{str(r['bracket_or_error']):>22s}  {r['verdict']}")
    return 0
