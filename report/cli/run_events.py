"""What ``vacfrac run`` says at the end: the events of its sweep (every energy drop with its strains
and the rows of the packing around it), the rows at the start and the end, why it stopped, in
words, and the scene's sites (centre and vacancies, with positions). :func:`run_events` goes into
summary.json (``events``) and ``--json``; :func:`event_lines` is the text.
"""
from __future__ import annotations

from sim.evaluation import energy_drops
from validation.analysis.order import count_rows

#: what the scene key of `vacfrac run` and `vacfrac validate` covers (both print it)
SCENE_KEY_COVERS = ("scene_key: sha256 of the scene's fields as given (Scene.key()), the same from "
                    "`vacfrac run` and `vacfrac validate` for the same scene")


def _rows(pos_n2, R):
    return None if pos_n2 is None else int(count_rows(pos_n2, R))


def stop_in_words(scene, state, drops) -> str:
    """Why the sweep ended, in words (sim.protocol's reasons, with the strains they refer to)."""
    reason = state.stop_reason
    if not state.finished:
        return "not finished (interrupted: run the same command again to resume)"
    if reason == "strain_max":
        return f"reached strain_max = {100 * scene.strain_max:g} % ({len(state.steps)} pushes)"
    if reason.endswith("after the energy drop") and drops:
        last = drops[-1]
        return (f"{scene.stop_after} pushes after the last energy drop, at "
                f"{100 * last['strain_after']:.3f} % (stop = \"after_drop\")")
    return reason


def run_events(scene, state) -> dict:
    """The sweep's events, JSON-ready: ``energy_drops`` (each: ``step`` after it,
    ``strain_before``, ``strain_after`` (fractions), ``drop`` (E R^(alpha + 1/2)), ``rows_before``,
    ``rows_after``: the rows counted in the recorded positions of those steps, None where the
    positions were not recorded: observables = ["positions"]), ``rows`` at the ``start`` (the
    lattice's n) and the ``end``, ``stop`` in words."""
    steps = state.steps
    pos = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    step_at = {s.strain: s.step for s in steps}
    drops = []
    for d in energy_drops([s.strain for s in steps], [s.energy for s in steps]):
        k = step_at[d.strain_after]
        drops.append({"step": k, **d._asdict(), "rows_before": _rows(pos.get(k - 1), scene.R),
                      "rows_after": _rows(pos.get(k), scene.R)})
    return {"energy_drops": drops,
            "rows": {"start": scene.n, "end": _rows(state.pos_n2, scene.R) if steps else scene.n},
            "stop": stop_in_words(scene, state, drops)}


def _site(s) -> str:
    (k, j), (x, y) = s["site"], s["position"]
    return f"({k}, {j}) at x = {x:.4g}, y = {y:.4g}"


def event_lines(events: dict, sites: dict) -> list[str]:
    """The text of :func:`run_events` and the sites (sim.lattice.sites_summary)."""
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
