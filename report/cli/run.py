"""``vacfrac run``: one scene's quasi-static compression, written to a run folder."""
from __future__ import annotations

import sys

from report.cli.inputs import add_scene_args, path, restart_command, scene_from_args
from report.cli.interrupts import resumes
from report.cli.output import dumps

#: what the scene key of `vacfrac run` and `vacfrac validate` covers (both print it)
SCENE_KEY_COVERS = ("scene_key: sha256 of the scene's fields as given (Scene.key()), the same from "
                    "`vacfrac run` and `vacfrac validate` for the same scene")
#: the state column of the progress lines
STATES = {True: "minimum (verified)", False: "SADDLE (left along its unstable mode)", None: "not checked"}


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
                   help="print one JSON object: the summary's main keys, the events (energy drops "
                        "with their strains and rows, the stop reason in words), the sites and the "
                        "folder (strains as fractions)")
    r.add_argument("--quiet", action="store_true",
                   help="no progress line (one per push on a terminal, one per 10 pushes otherwise: "
                        "step, strain, energy, iterations, and whether the state is a verified "
                        "minimum)")
    r.set_defaults(func=run, resume=resumes("from the checkpoint of its last finished step"))


def _progress_printer(stream=None):
    stream = stream or sys.stderr
    tty = stream.isatty()

    def show(state):
        s = state.steps[-1]
        line = (f"step {s.step:4d}  strain {s.strain * 100:6.2f} %  energy {s.energy:.6e}  "
                f"iterations {s.n_iter:4d}  {STATES[s.is_minimum]}")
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

    from validation.analysis.run_events import run_events
    scene = scene_from_args(args)  # bad input: ValueError, one line and exit 2 (inputs.guarded)
    out = Path(args.out) if args.out else Path("runs") / f"{safe_filename(scene.name)}-{scene.key()}"
    with RunFolder(out, scene, force=args.force, restart=restart_command(args, out)) as folder:
        state = run_scene(scene, checkpoint=folder.checkpoint(),
                          progress=None if args.quiet else _progress_printer())
        summ = write_outputs(out, scene, state, extra={"events": run_events(scene, state)})
    if args.json:
        keys = ("scene_key", "code_version", "finished", "stop_reason", "n_steps", "wall_s_total",
                "events", "sites")
        print(dumps({k: summ[k] for k in keys} | {"scene_key_covers": SCENE_KEY_COVERS,
                                                  "out": str(out)}, indent=1))
    else:
        for line in event_lines(summ["events"], summ["sites"]):
            print(line)
        print(f"scene key {summ['scene_key']} (the same from `vacfrac validate`)")
        print(f"wrote {out}/summary.json, steps.csv, trajectory.xyz ({summ['n_steps']} steps, "
              f"{summ['wall_s_total']:.2f} s)")
    return 0


def _site(s) -> str:
    (k, j), (x, y) = s["site"], s["position"]
    return f"({k}, {j}) at x = {x:.4g}, y = {y:.4g}"


def event_lines(events: dict, sites: dict) -> list[str]:
    """The text of validation.analysis.run_events.run_events and the sites
    (sim.lattice.sites_summary)."""
    drops = events["energy_drops"]
    out = [f"energy drops: {len(drops) or 'none'}"]
    for d in drops:
        rows = ("" if d["rows_before"] is None else f", rows {d['rows_before']} -> {d['rows_after']}")
        out.append(f"  {100 * d['strain_before']:.3f} % -> {100 * d['strain_after']:.3f} % (step "
                   f"{d['step']}): drop {d['drop']:.4g} E R^(alpha + 1/2){rows}")
    rows = events["rows"]
    out.append(f"rows: {rows['start']} at the start, {rows['end']} at the end")
    out.append(f"stopped: {events['stop']}")
    vac = "; ".join(_site(v) for v in sites["vacancies"]) or "none"
    out.append(f"sites (row k, index j): centre {_site(sites['centre'])}; vacancies {vac}; "
               + ("mirror symmetric" if sites["mirror_symmetric"] else
                  "no mirror symmetry (the vacancies are not symmetric under x -> W - x)"))
    return out
