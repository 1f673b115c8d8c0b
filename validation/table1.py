"""The paper's Table 1 rerun: eps_c against the termination tolerance tau and the step size s of
its steepest descent (m = 20, n = 19, one-point vacancy), beside the converged minimizer.

The paper reports eps_c in whole per cent and keeps "the variation of the height ... within 1 %
in each push", so its observable is read here as: the strain of the first push after which the
vacancy is gone (the rows have dropped), with pushes of ``PAPER_PUSH`` = 1 %. The same scenes are
also bisected (bracket below one push) to separate the push discretisation from the relaxation.
"""
from __future__ import annotations

from sim.scene import named_scene

#: The paper's Table 1 (m = 20, n = 19): tau (at s = 0.001) and s (at tau = 0.001) against eps_c.
#: (Its s column lists 0.001 and 0.005 twice, with different eps_c; the first of each is kept.)
PAPER_TABLE1_TAU = {0.001: 0.07, 0.005: 0.08, 0.01: 0.09, 0.05: 0.09, 0.1: 0.10}
PAPER_TABLE1_S = {0.0005: 0.08, 0.001: 0.09, 0.005: 0.08}

PAPER_PUSH = 0.01
#: cap on iterations of one steepest-descent relaxation; a relaxation stopped by it is recorded
#: (allow_unconverged) and counted in the table, never hidden.
SD_MAX_ITER = 20000


def table1_scenes(m: int = 20, push: float = PAPER_PUSH) -> dict:
    """name -> Scene: sd at each tau (s = 0.001) and each s (tau = 0.001), and newton (tol_abs 1e-9)
    at the same push."""
    base = dict(m=None if m == 20 else m, strain_step=push, strain_max=0.25, stop="after_drop",
                stop_after=3)
    out = {}
    for tau in PAPER_TABLE1_TAU:
        out[f"table1-tau{tau:g}"] = named_scene(
            "one-point", minimizer="sd", tol_abs=None, tol_rel=tau, step_size=0.001,
            allow_unconverged=True, max_iter=SD_MAX_ITER, **base)
    for s in PAPER_TABLE1_S:
        if s == 0.001:
            continue  # the tau = 0.001 scene already has s = 0.001
        out[f"table1-s{s:g}"] = named_scene(
            "one-point", minimizer="sd", tol_abs=None, tol_rel=0.001, step_size=s,
            allow_unconverged=True, max_iter=SD_MAX_ITER, **base)
    out["table1-newton"] = named_scene("one-point", **base)
    return out


def paper_protocol_scene(m: int):
    """The size series (one-point vacancy, n = m - 1, 0.1 % pushes) relaxed as the paper did:
    steepest descent with s = 1e-3 R stopped at tau = 1e-3, no check that a state is a minimum.
    It tells whether the size dependence of eps_c comes from the relaxation protocol."""
    return named_scene("one-point", m=m, minimizer="sd", tol_abs=None, tol_rel=0.001,
                       step_size=0.001, verify=False, allow_unconverged=True)


def first_push_gone(result) -> float | None:
    """Strain of the first recorded push whose state has fewer rows than the start (the vacancy
    has vanished), or None."""
    steps = result["steps"]
    if not steps:
        return None
    r0 = steps[0].get("n_rows")
    for s in steps:
        if s.get("n_rows") is not None and s["n_rows"] < r0:
            return s["strain"]
    return None


def table1_rows(results: dict) -> list[dict]:
    """One row per scene of :func:`table1_scenes` found in ``results`` (any keys): minimizer, tau, s,
    push, the paper's eps_c, the first push at which the vacancy is gone, the bisected bracket of
    the vanishing, and how many relaxations hit the iteration cap."""
    rows = []
    for r in results.values():
        sc = r["scene"]
        if sc["name"] != "one-point" or abs(sc["strain_step"] - PAPER_PUSH) > 1e-12:
            continue
        tau, s = sc["tol_rel"], sc["step_size"]
        paper = None
        if sc["minimizer"] == "sd":
            if s == 0.001 and tau in PAPER_TABLE1_TAU:
                paper = PAPER_TABLE1_TAU[tau]
            elif tau == 0.001 and s in PAPER_TABLE1_S:
                paper = PAPER_TABLE1_S[s]
        va = r.get("eps_vanish")
        rows.append(dict(
            minimizer=sc["minimizer"], tau=tau if sc["minimizer"] == "sd" else None,
            s=s if sc["minimizer"] == "sd" else None, tol_abs=sc["tol_abs"], push=sc["strain_step"],
            paper=paper, first_push_gone=first_push_gone(r),
            vanish_bracket=None if va is None else va["bracket"],
            capped=sum(1 for x in r["steps"] if x.get("n_iter", 0) >= sc["max_iter"]),
            n_steps=len(r["steps"])))
    rows.sort(key=lambda x: (x["minimizer"] != "sd", x["s"] or 0, x["tau"] or 0))
    return rows
