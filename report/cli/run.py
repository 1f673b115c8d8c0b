"""``vacfrac run``: one scene's quasi-static compression, written to a run folder."""
from __future__ import annotations

import json
import sys


def register(sub) -> None:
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
    r.set_defaults(func=run)


def _progress_printer(stream=None):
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
    if args.scene_file and args.scene:
        raise SystemExit("error: give either SCENE.toml or --scene NAME, not both")
    if args.scene_file:
        if args.seed is not None:
            raise SystemExit("error: --seed applies to a built-in --scene; set seed in the TOML file")
        return load_scene_toml(args.scene_file)
    if args.scene:
        return named_scene(args.scene, m=args.m, **({} if args.seed is None else {"seed": args.seed}))
    raise SystemExit("error: give SCENE.toml or --scene NAME")


def run(args) -> int:
    from pathlib import Path
    from sim.protocol import run as run_scene
    from sim.store import Checkpoint, write_outputs
    try:
        scene = _scene_from_args(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("runs") / f"{scene.name}-{scene.key()}"
    state = run_scene(scene, checkpoint=Checkpoint(out, scene),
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
