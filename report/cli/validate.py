"""``vacfrac validate``: one scene's critical strains and its rows of the comparison table."""
from __future__ import annotations

import json
import sys

KEYS = ("eps_symmetry_break", "eps_split", "eps_vanish", "eps_instability", "energy_drop",
        "rows_before", "rows_after")


def register(sub) -> None:
    v = sub.add_parser("validate", help="critical strains of a scene, bracketed, and the claims table")
    v.add_argument("scene_file", nargs="?", metavar="SCENE.toml")
    v.add_argument("--scene", help="a built-in case (default one-point)")
    v.add_argument("--m", type=int, default=None, help="size series: m per long row, n = m - 1")
    v.add_argument("--seed", type=int, default=None,
                   help="seed of the symmetry-breaking jitter, an integer >= 0 (default 0)")
    v.add_argument("--resolution", type=float, default=1e-4,
                   help="bisection resolution in strain (fraction), > 0 (default 1e-4)")
    v.add_argument("--force", action="store_true", help="recompute even if cached")
    v.add_argument("--json", action="store_true",
                   help="print one JSON object per scene (strains as fractions)")
    v.set_defaults(func=run)


def _fmt(ev):
    if ev is None:
        return "not seen"
    return f"{100 * ev['value']:.3f} %  [{100 * ev['bracket'][0]:.3f}, {100 * ev['bracket'][1]:.3f}]"


def run(args) -> int:
    from sim.scene import load_scene_toml, named_scene
    from validation.analysis import analyse_scene
    from validation.claims import claims_table
    try:
        if args.scene_file and args.scene:
            raise ValueError("give either SCENE.toml or --scene NAME, not both")
        if not args.resolution > 0:
            raise ValueError(f"resolution must be a strain > 0, got {args.resolution}")
        if args.scene_file and args.seed is not None:
            raise ValueError("--seed applies to a built-in --scene; set seed in the TOML file")
        seed = {} if args.seed is None else {"seed": args.seed}
        scene = (load_scene_toml(args.scene_file) if args.scene_file
                 else named_scene(args.scene or "one-point", m=args.m, **seed))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    res = analyse_scene(scene, resolution=args.resolution, force=args.force)
    if args.json:
        out = {k: res[k] for k in KEYS}
        out.update(scene=scene.name, scene_key=res["scene_key"], code_version=res["code_version"],
                   all_minima=res["all_minima"])
        print(json.dumps(out))
        return 0
    print(f"scene {scene.name}: m = {scene.m}, n = {scene.n}, alpha = {scene.alpha}, "
          f"vacancies {list(scene.vacancies)}, minimizer {scene.minimizer}, "
          f"jitter seed {scene.seed}")
    for k in KEYS[:4]:
        print(f"  {k:20s} {_fmt(res[k])}")
    print(f"  energy_drop          {res['energy_drop']}")
    print(f"  rows                 {res['rows_before']} -> {res['rows_after']}")
    print(f"  every state a verified minimum: {res['all_minima']}")
    rows = [r for r in claims_table({"scene": res}, main_m=scene.m) if r["verdict"] != "not computed"]
    if rows:
        w = max(len(r["claim"]) for r in rows)
        print("\n" + f"{'claim':{w}s}  {'paper':>14s}  {'suite':>22s}  {'bracket/error':>22s}  verdict")
        for r in rows:
            print(f"{r['claim']:{w}s}  {str(r['paper']):>14s}  {str(r['suite']):>22s}  "
                  f"{str(r['bracket_or_error']):>22s}  {r['verdict']}")
    return 0
