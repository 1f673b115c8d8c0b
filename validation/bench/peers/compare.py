"""A peer's run checked against the suite's, push by push (the definitions of rel_diff,
exact_rel_diff, agree, first_disagreement, split and disagreeing_runs are
:mod:`validation.bench.peers.benchmark`'s): the energies each code reports, the suite's force field
at the peer's positions, and the lowest Hessian eigenvalue where a run of disagreeing pushes
starts; and a peer force field's tabulation error at the suite's own minima."""
from __future__ import annotations

import math

import numpy as np

from sim.evaluation import evaluate
from sim.linalg.factor import hessian, lowest_mode
from sim.neighbours import cell_list_pairs
from sim.protocol import energy_drops


#: Relative energy agreement asked of a peer: the same minimum to round-off of the energy sums.
AGREE_REL = 1e-9


def _evaluate(scene, law, pos, H):
    pos = np.asarray(pos, dtype=np.float64)
    i_p, j_p = cell_list_pairs(pos, scene.W, H, 2.0 * scene.R + scene.skin)
    return evaluate(pos, i_p, j_p, scene.W, H, *law.args())


def _lowest_eigenvalue(scene, law, pos, H):
    """Lowest eigenvalue of the suite's Hessian at pos (sim.linalg.factor), or None."""
    pos = np.asarray(pos, dtype=np.float64)
    i_p, j_p = cell_list_pairs(pos, scene.W, H, 2.0 * scene.R + scene.skin)
    fac_s, shift = hessian(pos, i_p, j_p, scene.W, H, *law.args()).factor_shifted()
    if fac_s is None:
        return None
    lam, _ = lowest_mode(fac_s, shift=shift)
    return float(lam)


def check_state_errors(scene, law, checks, peer_checks) -> dict:
    """Energy and force error of a peer's force field at the suite's own minima: max relative
    energy error and max absolute force component error over the check states."""
    out = {}
    for style, rows in (peer_checks or {}).items():
        e_rel, f_abs = [], []
        for c, p in zip(checks, rows):
            ev = _evaluate(scene, law, c["pos"], c["H"])
            e_rel.append(abs(p["energy"] - ev.energy) / abs(ev.energy))
            f_abs.append(float(np.max(np.abs(np.asarray(p["f_n2"]) - ev.f_n2))))
        out[style] = dict(n_states=len(rows), steps=[c["step"] for c in checks],
                          energy_rel_error_max=float(max(e_rel)), force_abs_error_max=float(max(f_abs)))
    return out


def compare_run(scene, law, run, suite_steps, suite_frames) -> dict:
    """Per-push agreement of one peer run with the suite (definitions in the module docstring)."""
    E = np.array([s.energy for s in suite_steps])
    pos_suite = {f.step: f.pos_n2 for f in suite_frames}
    steps = run["steps"]
    n = min(len(steps), len(E))
    Ep = np.array([s["energy"] for s in steps[:n]])
    with np.errstate(invalid="ignore"):
        rel = np.abs(Ep - E[:n]) / np.abs(E[:n])
    exact_rel, dx, fmax_exact = [], [], []
    for s in steps[:n]:
        H = suite_steps[s["step"] - 1].H
        pos = np.asarray(s["pos"])
        if not np.all(np.isfinite(pos)):
            exact_rel.append(math.nan)
            dx.append(math.nan)
            fmax_exact.append(math.nan)
            continue
        ev = _evaluate(scene, law, pos, H)
        exact_rel.append(abs(ev.energy - E[s["step"] - 1]) / abs(E[s["step"] - 1]))
        dx.append(float(np.max(np.hypot(*(pos - pos_suite[s["step"]]).T))))
        fmax_exact.append(float(np.max(np.hypot(ev.f_n2[:, 0], ev.f_n2[:, 1]))))
    bad = ~(rel <= AGREE_REL)  # NaN counts as disagreement
    first = int(np.argmax(bad)) if bad.any() else None
    split = None
    if bad.any():
        k = n
        while k > 0 and bad[k - 1]:
            k -= 1
        split = k if k < n else None  # index of the first push of the final disagreeing run
    out = dict(
        agree_rel=AGREE_REL, n_steps=int(n), n_agree=int((~bad).sum()),
        first_disagreement=None if first is None else dict(
            step=int(first + 1), strain=float(suite_steps[first].strain), rel_diff=float(rel[first]),
            peer_energy=float(Ep[first]), suite_energy=float(E[first])),
        split=None if split is None else dict(
            step=int(split + 1), strain=float(suite_steps[split].strain), rel_diff=float(rel[split]),
            peer_energy=float(Ep[split]), suite_energy=float(E[split])),
        disagreeing_steps_before_split=[int(i + 1) for i in np.nonzero(bad[: split if split is not None else n])[0]],
        rel_diff_max_before_split=(float(np.max(before)) if len(before := rel[: split if split is not None else n])
                                   else None),
        rel_diff=[float(v) for v in rel], exact_rel_diff=[float(v) for v in exact_rel],
        position_diff_max=[float(v) for v in dx], fmax_exact=[float(v) for v in fmax_exact],
        first_push=dict(step=1, strain=float(suite_steps[0].strain), peer_energy=float(Ep[0]),
                        suite_energy=float(E[0]), rel_diff=float(rel[0]), exact_rel_diff=float(exact_rel[0]),
                        position_diff_max=float(dx[0]), peer_fmax_exact=float(fmax_exact[0]),
                        agrees=bool(rel[0] <= AGREE_REL)),
        eps_vanish_peer=_eps_vanish([s["energy"] for s in steps[:n]], [st.strain for st in suite_steps[:n]]),
    )
    runs = []  # maximal runs of disagreeing pushes, with the peer's lowest eigenvalue at the start
    i = 0
    while i < n:
        if bad[i]:
            j = i
            while j + 1 < n and bad[j + 1]:
                j += 1
            lam = (_lowest_eigenvalue(scene, law, steps[i]["pos"], suite_steps[i].H)
                   if np.all(np.isfinite(steps[i]["pos"])) else None)
            runs.append(dict(from_step=int(i + 1), to_step=int(j + 1),
                             from_strain=float(suite_steps[i].strain), to_strain=float(suite_steps[j].strain),
                             rel_diff_first=float(rel[i]), rel_diff_max=float(np.nanmax(rel[i:j + 1])),
                             peer_above_suite=bool(Ep[i] > E[i]),
                             peer_lowest_eigenvalue_at_start=lam,
                             suite_saddle_escape_at_start=bool(suite_steps[i].saddle_escapes)))
            i = j + 1
        else:
            i += 1
    out["disagreeing_runs"] = runs
    return out


def _eps_vanish(energies, strains):
    drops = energy_drops(strains, energies)
    return drops[0][1] if drops else None
