"""``vacfrac branches``: a scene's equilibrium branches by continuation, and their special points."""
from __future__ import annotations

import json
import math
import sys

from report.cli.inputs import add_scene_args, scene_from_args
from report.cli.interrupts import starts_again

POINTS = ("fold_stable", "pitchfork", "fold_symmetric")


def register(sub) -> None:
    b = sub.add_parser("branches", help="equilibrium branches by continuation: folds and the "
                                        "pitchfork, located exactly")
    add_scene_args(b, "a built-in case (default one-point)")
    b.add_argument("--ds", type=float, default=None,
                   help="continuation step (arclength, about sqrt(2) x strain), > 0 (default 0.004)")
    b.add_argument("--strain-max", type=float, default=0.6,
                   help="largest strain continued to, in (0, 0.9) (default 0.6)")
    b.add_argument("--json", action="store_true", help="print one JSON object (strains as fractions)")
    b.set_defaults(func=run, resume=starts_again())


def _row(name, p):
    if p is None:
        return f"  {name:15s} none"
    return (f"  {name:15s} {100 * p.value:.9f} %   error {p.error:.1e}   "
            f"energy {p.energy:.10g}   residual {p.residual:.1e}")


def run(args) -> int:
    from validation.branches import DEFAULT_STEP, check_strain_range, scene_branches
    try:
        ds = DEFAULT_STEP if args.ds is None else args.ds
        if not (math.isfinite(ds) and ds > 0):
            raise ValueError(f"--ds (continuation step) must be finite and > 0, got {ds}")
        scene = scene_from_args(args, default="one-point")
        try:
            check_strain_range(scene.strain_step, args.strain_max)
        except ValueError as exc:
            raise ValueError(f"--strain-max: {exc}") from None
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    res = scene_branches(scene, ds=ds, strain_max=args.strain_max)
    if args.json:
        print(json.dumps(res.to_json()))
        return 0
    print(f"scene {scene.name}: m = {scene.m}, n = {scene.n}, alpha = {scene.alpha}, "
          f"vacancies {list(scene.vacancies)}, jitter seed {scene.seed}")
    for name in POINTS:
        print(_row(name, res.point(name)))
    for k, f in enumerate(res.folds):
        print(_row(f"fold {k + 1} (path)", f))
    for br in res.branches:
        pts = br.points
        kind = "symmetric" if br.symmetric else "stable path"
        idx = sorted({p.morse_index for p in pts if p.morse_index is not None})
        print(f"  branch ({kind}): {len(pts)} points, strain {100 * pts[0].strain:.3f} -> "
              f"{100 * max(p.strain for p in pts):.3f} %, Morse indices {idx}")
    print(f"  {res.wall_s:.2f} s")
    return 0
