"""The events of one sweep as data (what ``vacfrac run`` ends with and writes to summary.json):
every energy drop with its strains and the rows of the packing around it, the rows at the start
and the end, and why the sweep stopped, in words.
"""
from __future__ import annotations

from sim.evaluation import energy_drops

from .order import count_rows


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
