"""The benchmark figures: run time against error (accuracy.json), where the suite's sweep spends
its time (costs.json, validation.bench.peers.costs) and the slide against Newton alone
(slide.json)."""
from __future__ import annotations

from matplotlib.figure import Figure

from .paper import SCENE_COLOURS, styled

#: the events in the order of the bars, with their legend labels
LABELS = {"factor_ok": "factorizations", "factor_failed": "failed factorizations (shift ladder)",
          "solve": "solves", "hessian": "Hessian assembly", "pattern": "new sparse patterns",
          "force_eval": "force evaluations (line search)", "other": "other (Python, pair lists, records)"}


@styled
def fig_costs(costs) -> Figure:
    """(a) Per size, the share of the sweep's wall time in each event of ``costs.events``
    (stacked bars; the label above each bar is the wall time); (b) seconds per call of a
    factorization, a solve and a force evaluation against N, beside the fastest converging peer's
    seconds per force evaluation (log-log)."""
    fig = Figure(figsize=(7.6, 3.6), layout="constrained")
    a1, a2 = fig.subplots(1, 2, width_ratios=(1.25, 1))
    rows = costs.rows
    names = [f"m = {r['m']}\nN = {r['N']}" for r in rows]
    bottom = [0.0] * len(rows)
    for k, e in enumerate(costs.events):
        share = [100.0 * r["events"][e]["seconds"] / r["wall_s"] for r in rows]
        colour = "#bbbbbb" if e == "other" else SCENE_COLOURS[k % len(SCENE_COLOURS)]
        a1.bar(names, share, bottom=bottom, color=colour, label=LABELS.get(e, e), width=0.6)
        bottom = [b + s for b, s in zip(bottom, share)]
    for x, r in enumerate(rows):
        a1.text(x, 101, f"{r['wall_s']:.3g} s", ha="center", va="bottom", fontsize=7)
    a1.set_ylim(0, 112)
    a1.set_ylabel("share of the sweep's wall time (%)")
    a1.set_title("(a) where the verified sweep's time goes", fontsize=8)
    a1.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    n = [r["N"] for r in rows]
    for e, marker in (("factor_ok", "s"), ("solve", "o"), ("force_eval", "^")):
        per = [r["events"][e]["seconds_per_call"] for r in rows]
        pts = [(x, y) for x, y in zip(n, per) if y]
        if pts:
            a2.loglog(*zip(*pts), marker + "-", ms=4, label=f"suite: {LABELS[e].split(' (')[0]}")
    peer = [(r["N"], r["peer"]["seconds_per_force_eval"]) for r in rows
            if r.get("peer") and r["peer"].get("seconds_per_force_eval")]
    if peer:
        a2.loglog(*zip(*peer), "kD--", ms=4, label="fastest peer: force evaluation")
    a2.set_xlabel("N (particles)")
    a2.set_ylabel("seconds per call")
    a2.set_title("(b) cost of one call against N", fontsize=8)
    a2.legend(fontsize=6)
    return fig


def fig_slide(slide) -> Figure:
    """Per size (one panel each), the wall time of every push of the verified sweep with Newton
    alone and with ``fire_through`` (slide.json; log scale), and of the peer timed in the same run
    where its run timed each push; a ring marks the pushes that ended in another minimum (|dU/U|
    above the file's agree_rel)."""
    rows = slide.rows
    fig = Figure(figsize=(7.6, 3.5), layout="constrained")
    axes = fig.subplots(1, len(rows), squeeze=False)[0]
    for ax, r in zip(axes, rows):
        eps = [100.0 * e for e in r["strains"]]
        ax.semilogy(eps, r["per_push_default_s"], "o-", ms=2.5, lw=0.8, color=SCENE_COLOURS[0],
                    label=f"Newton alone, {r['median_default_s']:.3g} s")
        ax.semilogy(eps, r["per_push_slide_s"], "s-", ms=2.5, lw=0.8, color=SCENE_COLOURS[1],
                    label=f"fire_through {r['tau']:g}, {r['median_slide_s']:.3g} s")
        peer = r.get("peer_in_run") or {}
        if peer.get("per_push_s") and len(peer["per_push_s"]) == len(eps):
            ax.semilogy(eps, peer["per_push_s"], "^-", ms=2.5, lw=0.8, color="0.55",
                        label=f"{peer['label']} (same run), {peer['wall_s_median']:.3g} s")
        apart = [(x, y) for x, y, d in zip(eps, r["per_push_slide_s"], r["rel_diff"])
                 if d > slide.agree_rel]
        if apart:
            ax.semilogy(*zip(*apart), "o", ms=7, mfc="none", mec="k", mew=0.7,
                        label="another minimum")
        ax.set_title(f"m = {r['m']} (N = {r['N']}): x{r['speedup']:.2f}", fontsize=8)
        ax.set_xlabel("strain (%)")
        # under the panel: the curves fill it from the first push to the last
        ax.legend(fontsize=5.5, loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    axes[0].set_ylabel("wall time of the push (s)")
    return fig


# -- run time against error -----------------------------------------------------------------------
@styled
def fig_bench(accuracy) -> Figure:
    """Run time against error from the benchmark's ``accuracy.json`` (its
    validation.bench.records.AccuracyResult): every setting on the file's
    Pareto axes (run time, error; log-log), coloured by minimizer, the Pareto front joined.
    Errors of exactly 0 (the reference) are drawn at the axis floor 1e-16."""
    ax_t, ax_e = (accuracy.pareto_axes or ["wall_s_median", "energy_rel_error_max"])[:2]
    fig = Figure(figsize=(5.6, 3.8), layout="constrained")
    ax = fig.add_subplot()
    groups = {}
    for e in accuracy.entries:
        t, err = e.get(ax_t), e.get(ax_e)
        if t is None or err is None:
            continue
        key = e.get("minimizer", "?") + (" (verified)" if e.get("verify") else "")
        groups.setdefault(key, []).append((max(float(err), 1e-16), float(t), e))
    for k, (key, pts) in enumerate(sorted(groups.items())):
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o", color=SCENE_COLOURS[k % 7], label=key, ms=4.5)
    front = sorted((max(float(e[ax_e]), 1e-16), float(e[ax_t])) for e in accuracy.entries
                   if e.get("pareto") and e.get(ax_e) is not None and e.get(ax_t) is not None)
    if front:
        ax.loglog(*zip(*front), "k-", lw=0.8, label="Pareto front")
    ax.set_xlabel(f"{ax_e} (relative)")
    ax.set_ylabel(f"{ax_t} (s)")
    ax.set_title("Run time against error (one sweep per setting)")
    ax.legend(fontsize=7)
    return fig
