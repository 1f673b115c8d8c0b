"""The ``vacfrac`` command line: theory, run, validate, report, bench.

Heavy modules are imported inside each subcommand, so ``vacfrac theory`` never loads numba and
only ``vacfrac report`` loads matplotlib.
"""
from __future__ import annotations

import argparse
import json
import sys


def _progress_printer(total_hint=None, stream=None):
    stream = stream or sys.stderr
    tty = stream.isatty()

    def show(state):
        s = state.steps[-1]
        line = (f"step {s.step:4d}  strain {s.strain * 100:6.2f} %  energy {s.energy:.6e}  "
                f"iterations {s.n_iter:4d}  {'min' if s.is_minimum else ('SADDLE' if s.is_minimum is False else '')}")
        if tty:
            stream.write("\r" + line + ("\n" if state.finished else ""))
            stream.flush()
        elif state.finished or s.step % 10 == 0:
            stream.write(line + "\n")
    return show


def _scene_from_args(args):
    from sim.scene import load_scene_toml, named_scene
    if getattr(args, "scene_file", None) and getattr(args, "scene", None):
        raise SystemExit("error: give either SCENE.toml or --scene NAME, not both")
    if getattr(args, "scene_file", None):
        if getattr(args, "seed", None) is not None:
            raise SystemExit("error: --seed applies to a built-in --scene; set seed in the TOML file")
        return load_scene_toml(args.scene_file)
    if getattr(args, "scene", None):
        seed = getattr(args, "seed", None)
        return named_scene(args.scene, m=args.m, **({} if seed is None else {"seed": seed}))
    raise SystemExit("error: give SCENE.toml or --scene NAME")


def cmd_theory(args) -> int:
    from theory.summary import format_table, theory_numbers
    try:
        numbers = theory_numbers(nu=args.nu, h_over_b=args.h_over_b)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(numbers, indent=1, sort_keys=True))
    else:
        print(format_table(nu=args.nu, h_over_b=args.h_over_b))
    return 0


def cmd_run(args) -> int:
    from pathlib import Path
    from sim.protocol import run
    from sim.store import Checkpoint, write_outputs
    try:
        scene = _scene_from_args(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("runs") / f"{scene.name}-{scene.key()}"
    state = run(scene, checkpoint=Checkpoint(out, scene),
                progress=None if args.quiet else _progress_printer())
    summ = write_outputs(out, scene, state)
    if args.json:
        print(json.dumps({k: summ[k] for k in ("scene_key", "code_version", "finished",
                                                "stop_reason", "n_steps", "wall_s_total")}
                         | {"out": str(out)}, indent=1))
    else:
        print(f"wrote {out}/summary.json, steps.csv, trajectory.xyz ({summ['n_steps']} steps, "
              f"{summ['wall_s_total']:.2f} s, stopped: {summ['stop_reason']})")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="vacfrac", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("theory", help="print the theory's numbers (Kirsch, glide frame, passing strain)")
    t.add_argument("--nu", type=float, default=1.0 / 3.0, help="Poisson's ratio, -1 < nu < 1 (default 1/3)")
    t.add_argument("--h-over-b", type=float, default=1.0, dest="h_over_b",
                   help="dipole height over Burgers vector, > 0 (default 1)")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=cmd_theory)

    r = sub.add_parser("run", help="run one scene's quasi-static compression")
    r.add_argument("scene_file", nargs="?", metavar="SCENE.toml")
    r.add_argument("--scene", help="a built-in case: one-point, two-point, three-point, "
                                   "two-vacancies, stiff-one-point, perfect")
    r.add_argument("--m", type=int, default=None, help="size series: m particles per long row, n = m - 1")
    r.add_argument("--seed", type=int, default=None,
                   help="seed of the symmetry-breaking jitter, an integer >= 0 (default 0; the "
                        "three-point vacancy takes one of two branches depending on it)")
    r.add_argument("--out", help="output folder (default runs/NAME-KEY)")
    r.add_argument("--json", action="store_true")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    r.set_defaults(func=cmd_run)

    from report import commands  # validate, report, bench (added by later modules)
    commands.register(sub)

    args = p.parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
