"""``vacfrac branches``: a scene's equilibrium branches by continuation, its symmetries and every
special point, located and classified."""
from __future__ import annotations

import math
import re
import sys

from report.cli.inputs import add_scene_args, real, scene_from_args
from report.cli.interrupts import starts_again
from report.cli.output import dumps

POINTS = ("fold_stable", "pitchfork", "fold_symmetric")
#: --ds, the continuation's arclength step (weighted norm, about sqrt(2) x the strain increment).
#: Measured on the built-in scenes (one-point at m = 6, 8, 10, 12, 20, 40 and every other case at
#: m = 20, default strain_max 0.6): every step in this range finds the same fold_stable and
#: pitchfork (each located exactly, to 1e-9 in strain, whatever the step); fold_symmetric can
#: depend on it where the symmetric branch has a fold pair within one step (m = 12: 21.918 % at
#: 1e-3, 18.644 % at 4e-3). Below it a branch's 400-point cap
#: (sim.continuation) can end the branch before its fold (one-point m = 8 loses its symmetric
#: fold at 46.9 % with 2.5e-4, m = 20 with 3e-5; 1e-300 gave 400 points at one strain); above it a
#: step can pass over the symmetric fold unseen (m = 40 at 6e-3, m = 20 at 0.02).
DS_RANGE = (1e-3, 4e-3)
#: the strain the continuation may explore (validation.branches.STRAIN_LIMITS)
STRAIN_MAX_RANGE = (0.0, 0.9)
#: the stop reason of a branch that ran into the continuation's cap of points (sim.continuation)
CAPPED = "max_steps"


def register(sub) -> None:
    b = sub.add_parser("branches", help="equilibrium branches by continuation: the symmetric "
                                        "branch, the tines of its pitchforks, every special point "
                                        "located and classified")
    add_scene_args(b, "a built-in case (default one-point)")
    b.add_argument("--ds", type=real("continuation step, arclength", *DS_RANGE), default=None,
                   help=f"continuation step (arclength, about sqrt(2) x strain), in [{DS_RANGE[0]:g}, "
                        f"{DS_RANGE[1]:g}] (default validation.branches.DEFAULT_STEP, 0.004; "
                        "report/cli/branches.py says why)")
    b.add_argument("--strain-max", type=real("largest strain continued to", *STRAIN_MAX_RANGE,
                                             lo_open=True, hi_open=True),
                   default=0.6, help="largest strain continued to, in (0, 0.9) and above the "
                                     "scene's strain step (default 0.6)")
    b.add_argument("--json", action="store_true",
                   help="print one JSON object (strains as fractions; a special point not found, "
                        "or a number that is not finite, is null)")
    b.set_defaults(func=run, resume=starts_again())


def _row(name, p):
    if p is None:
        return f"  {name:15s} none"
    err = "—" if p.error is None else f"{p.error:.1e}"
    return (f"  {name:15s} {100 * p.value:.9f} %   error {err}   "
            f"energy {p.energy:.10g}   residual {p.residual:.1e}")


def point_line(k, p) -> str:
    """One located point: number, strain, kind, broken symmetry, criticality, Morse index before
    -> after, a contact switch near it, where its null vector lives."""
    broken = ", ".join(p.broken_symmetry) or "-"
    crit = p.criticality or "-"
    sw = p.contact_switch
    contact = ("contact switch" if sw is not None and sw.switched else "smooth") + (
        ", corner" if p.corner else "")
    loc = p.localisation
    where = "" if loc is None else (f"   PR {loc.participation_ratio:.2f}, mean distance "
                                    f"{loc.mean_distance:.1f} R (uniform {loc.box_mean_distance:.1f})")
    tines = f", {p.tines} tines" if p.tines else ""
    return (f"  [{k:2d}] {100 * p.value:.7f} %  {p.kind:12s} breaks {broken:32s} {crit:13s} "
            f"index {p.morse_index[0]} -> {p.morse_index[1]}  branch {p.branch}{tines}; "
            f"{contact}{where}")


#: the continuation's stop reasons (sim.continuation.stepper.march), read with p the strain
_STOPS = (
    (re.compile(r"branch point \(index (\d+) -> (\d+)\) at p = (\S+)"),
     lambda m: f"a branch point at {_pct(m[3])}: the Morse index goes from {m[1]} to {m[2]}"),
    (re.compile(r"p left \[(\S+), (\S+)\]"),
     lambda m: f"the strain left the range it was continued over, [{_pct(m[1])}, {_pct(m[2])}]"),
    (re.compile(r"step below ds_min \((\S+)\) at p = (\S+)"),
     lambda m: f"the arclength step fell below its smallest, {m[1]}, at {_pct(m[2])} "
               f"(the corrector no longer converges there)"),
    (re.compile(r"monitor (\S+) changed sign at p = (\S+)"),
     lambda m: f"the monitored quantity {m[1]} changed sign at {_pct(m[2])}"),
    (re.compile(r"max_steps \((\d+)\)"),
     lambda m: f"at its cap of {m[1]} points, before a fold"),
    (re.compile(r"(\d+) fold\(s\) passed"),
     lambda m: f"after {m[1]} fold{'s' if m[1] != '1' else ''}, as asked"),
)


def _pct(p: str) -> str:
    v = float(p)
    return f"{v}" if math.isinf(v) else f"{100 * v:.4f} %"


def stop_in_words(reason: str) -> str:
    """A continued branch's stop reason (sim.continuation.stepper's, p the strain) in words,
    strains in percent; a reason it does not know is returned as it is."""
    for pattern, words in _STOPS:
        m = pattern.fullmatch(reason)
        if m:
            return words(m)
    return reason


def capped_branches(res) -> list[str]:
    """One warning per branch that stopped at the continuation's cap of points (not at a fold
    or a branch point), with the strain it reached."""
    out = []
    for br in res.branches:
        if br.stop_reason.startswith(CAPPED) and br.points:
            kind = ("the symmetric branch" if br.symmetric else "a branch of the stable path"
                    if br.from_point is None else f"the tine of point {br.from_point}")
            out.append(f"warning: {kind} stopped at its cap of {len(br.points)} points at strain "
                       f"{100 * max(p.strain for p in br.points):.3f} % before a fold; a larger --ds "
                       f"(up to {DS_RANGE[1]:g}) reaches further")
    return out


def run(args) -> int:
    from validation.branches import DEFAULT_STEP, check_strain_range, scene_branches
    scene = scene_from_args(args, default="one-point")  # bad input: exit 2 (inputs.guarded)
    try:
        check_strain_range(scene.strain_step, args.strain_max)
    except ValueError as exc:
        raise ValueError(f"--strain-max: {exc}") from None
    res = scene_branches(scene, ds=DEFAULT_STEP if args.ds is None else args.ds,
                         strain_max=args.strain_max)
    for line in capped_branches(res):
        print(line, file=sys.stderr)
    if args.json:
        print(dumps(res.to_json()))
        return 0
    print(f"scene {scene.name}: m = {scene.m}, n = {scene.n}, alpha = {scene.alpha}, "
          f"vacancies {list(scene.vacancies)}, jitter seed {scene.seed}; symmetries: "
          f"{', '.join(res.symmetry) or 'none'}")
    for name in POINTS:
        print(_row(name, res.point(name)))
    for k, f in enumerate(res.folds):
        print(_row(f"fold {k + 1} (path)", f))
    print("  branch points:")
    for k, p in enumerate(res.branch_points):
        print(point_line(k, p))
    for k, br in enumerate(res.branches):
        pts = br.points
        kind = ("symmetric" if br.symmetric else "stable path" if br.from_point is None else
                f"tine {'+' if br.tine > 0 else '-'} of point {br.from_point}")
        idx = sorted({p.morse_index for p in pts if p.morse_index is not None})
        keeps = f", keeps {', '.join(br.symmetry)}" if br.symmetry else ""
        print(f"  branch {k} ({kind}{keeps}): {len(pts)} points, strain "
              f"{100 * min(p.strain for p in pts):.3f} -> {100 * max(p.strain for p in pts):.3f} %, "
              f"Morse indices {idx}; stopped: {stop_in_words(br.stop_reason)}")
    if res.closure is not None:
        print(f"  protocol minima on the tine: largest distance {res.closure:.1e} R")
    print(f"  {res.wall_s:.2f} s")
    return 0
