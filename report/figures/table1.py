"""The Table 1 figure: the paper's steepest-descent events rerun against its tolerance tau and
step s (:class:`validation.paper.table1.Table1Run` records; brackets as error bars), beside the
paper's values."""
from __future__ import annotations

from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from .paper import EVENT_COLOURS, _errorbar_events, styled


# -- Table 1 -------------------------------------------------------------------------------------
@styled
def fig_table1(grid, references=(), paper_tau=None, paper_s=None) -> Figure:
    """The paper's Table 1 as two panels: the steepest descent's bisected split, vanish and
    instability strains (brackets as error bars) and its first push without the vacancy, against
    tau (at s = 0.001) and against s (at tau = 0.001), with the paper's values (stars) and the
    converged newton runs as horizontal bands (brackets). ``grid``, ``references``:
    :class:`validation.paper.table1.Table1Run`."""
    fig = Figure(figsize=(7.2, 4.1), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    panels = (("τ (relative force tolerance)", [(r.tau, r) for r in grid if abs(r.s - 0.001) < 1e-12], paper_tau),
              ("s (step size, R)", [(r.s, r) for r in grid if abs(r.tau - 0.001) < 1e-12], paper_s))
    ls = ("--", ":")
    for ax, (xlabel, pts, paper) in zip(axes, panels):
        ok = [(x, r) for x, r in pts if r.ok]
        _errorbar_events(ax, [(x, r.events) for x, r in ok], float, events=("split", "vanish", "instability"),
                         label_suffix=" (sd)")
        fp = [(x, r.first_push_gone) for x, r in ok if r.first_push_gone is not None]
        if fp:
            ax.plot([x for x, _ in fp], [100 * v for _, v in fp], "D", mfc="none", color="#17becf", ms=6,
                    label="first push without the vacancy (sd)")
        bad = [x for x, r in pts if not r.ok]
        if bad:
            ax.plot(bad, [0.04] * len(bad), "x", color="k", ms=7, mew=1.5, label="run failed (no value)",
                    transform=ax.get_xaxis_transform(), clip_on=False)
        if paper:
            ax.plot(list(paper), [100 * v for v in paper.values()], "*", ms=10, color="#e377c2",
                    mec="k", mew=0.5, label="paper, Table 1")
        for k, ref in enumerate(references):
            if not ref.ok:
                continue
            for e in ("split", "vanish"):
                ev = ref.event(e)
                if ev:
                    ax.axhspan(100 * ev.bracket[0], 100 * ev.bracket[1], color=EVENT_COLOURS[e], alpha=0.3)
                    ax.axhline(100 * ev.value, color=EVENT_COLOURS[e], ls=ls[k % 2], lw=0.8,
                               label=f"newton {e} ({ref.label}): {100 * ev.value:.3f} %")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(xlabel)
    handles = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=2,
               frameon=False, fontsize=6.8)
    axes[0].set_ylabel("critical strain ε_y (%)")
    axes[0].set_title("(a) against τ at s = 0.001")
    axes[1].set_title("(b) against s at τ = 0.001")
    return fig
