"""``vacfrac run``: one scene's quasi-static compression, written to a run folder."""
from __future__ import annotations

import sys

from report.cli.inputs import add_scene_args, path, restart_command, scene_from_args
from report.cli.interrupts import resumes
from report.cli.output import dumps


def register(sub) -> None:
    r = sub.add_parser("run", help="run one scene's quasi-static compression")
    add_scene_args(r)
    r.add_argument("--out", type=path("output folder"),
                   help="output folder (default runs/NAME-KEY); refused when it holds another "
                        "scene's run or files that are not a run, unless --force")
    r.add_argument("--force", action="store_true",
                   help="replace the run in --out (another scene's, or a checkpoint that cannot "
                        "be resumed) and start afresh")
    r.add_argument("--json", action="store_true",
                   help="print the summary's main keys and the folder as one JSON object")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    r.set_defaults(func=run, resume=resumes("from the checkpoint of its last finished step"))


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


def run(args) -> int:
    from pathlib import Path
    from sim.protocol import run as run_scene
    from sim.store.outputs import write_outputs
    from sim.store.run_folder import RunFolder, safe_filename
    scene = scene_from_args(args)  # bad input: ValueError, one line and exit 2 (inputs.guarded)
    out = Path(args.out) if args.out else Path("runs") / f"{safe_filename(scene.name)}-{scene.key()}"
    with RunFolder(out, scene, force=args.force, restart=restart_command(args, out)) as folder:
        state = run_scene(scene, checkpoint=folder.checkpoint(),
                          progress=None if args.quiet else _progress_printer())
        summ = write_outputs(out, scene, state)
    if args.json:
        keys = ("scene_key", "code_version", "finished", "stop_reason", "n_steps", "wall_s_total")
        print(dumps({k: summ[k] for k in keys} | {"out": str(out)}, indent=1))
    else:
        print(f"wrote {out}/summary.json, steps.csv, trajectory.xyz ({summ['n_steps']} steps, "
              f"{summ['wall_s_total']:.2f} s, stopped: {summ['stop_reason']})")
    return 0
