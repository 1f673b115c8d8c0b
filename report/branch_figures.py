"""The bifurcation diagram of one scene: one pure function, a record of
:func:`validation.branches.scene_branches` (validation.branch_records.Branches) in, a matplotlib
``Figure`` out.

Panels: (a) piston force against strain for every continued branch, minima (Morse index 0)
solid, saddles dashed, the stable path in blue, the mirror-symmetric branch in red, the located
folds and the pitchfork marked; (b) the lowest Hessian eigenvalue along the same branches; (c) the
eigenvalue below the stable fold against the distance to it, log-log, with the fitted slope and its
standard error beside the slope 1/2 of a fold. ``marks``: other strains to draw as vertical lines
(the paper's value, a bisected event), {label: strain} or {label: (lo, hi)} for a bracket.
Strains in percent, forces in E R, eigenvalues in E.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .figures.paper import styled  # noqa: E402

BRANCH_COLOURS = {False: "#1f4fd6", True: "#d62728"}
SPECIAL = {"fold_stable": ("v", "#000000", "fold (stable path)"),
           "pitchfork": ("o", "#ff7f0e", "pitchfork"),
           "fold_symmetric": ("s", "#d62728", "fold (symmetric)")}
MARK_COLOURS = ("#7f7f7f", "#9467bd", "#2ca02c", "#8c564b")


def _runs(points, key):
    """Consecutive runs of points with the same stability (index 0 or not), each run sharing its
    end point with the next so the curve is unbroken: [(stable, strains, values)]."""
    out, cur, flag = [], [], None
    for p in points:
        st = p.morse_index == 0
        if flag is not None and st != flag:
            out.append((flag, cur + [p]))
            cur = []
        cur.append(p)
        flag = st
    if cur:
        out.append((flag, cur))
    return [(f, np.array([100 * q.strain for q in run]),
             np.array([np.nan if getattr(q, key) is None else getattr(q, key) for q in run],
                      dtype=float))
            for f, run in out]


def _draw_marks(ax, marks):
    for k, (label, m) in enumerate((marks or {}).items()):
        c = MARK_COLOURS[k % len(MARK_COLOURS)]
        if isinstance(m, (tuple, list)):  # a bisected bracket: narrower than a line at this scale
            ax.axvspan(100 * m[0], 100 * m[1], color=c, alpha=0.25, lw=0)
            ax.axvline(50 * (m[0] + m[1]), color=c, lw=0.9, ls="-.",
                       label=f"{label} [{100 * m[0]:.3f}, {100 * m[1]:.3f}] %")
        elif m is not None:
            ax.axvline(100 * m, color=c, lw=0.8, ls=":", label=label)


@styled
def fig_bifurcation(record, marks=None, title=None) -> Figure:
    """The bifurcation diagram of ``record`` (module docstring)."""
    scaling = record.fold_scaling
    fig = Figure(figsize=(10.5, 4.0), layout="constrained")
    axes = fig.subplots(1, 3 if scaling else 2)
    ax_f, ax_l = axes[0], axes[1]
    for br in record.branches:
        c = BRANCH_COLOURS[bool(br.symmetric)]
        name = "symmetric branch" if br.symmetric else "stable path"
        for key, ax in (("piston_force", ax_f), ("lowest_eigenvalue", ax_l)):
            for stable, x, y in _runs(br.points, key):
                if np.all(np.isnan(y)):
                    continue
                ax.plot(x, y, color=c, ls="-" if stable else "--", lw=1.2 if stable else 0.9,
                        label=f"{name}, {'minimum' if stable else 'saddle'}")
    for key, (marker, colour, label) in SPECIAL.items():
        sp = record.point(key)
        if sp is None:
            continue
        ax_f.plot(100 * sp.value, sp.piston_force, marker, color=colour, ms=6,
                  mfc="white" if key == "fold_symmetric" else colour,
                  label=f"{label} {100 * sp.value:.4f} %")
        ax_l.axvline(100 * sp.value, color=colour, lw=0.6, alpha=0.6)
    _draw_marks(ax_f, marks)
    ax_l.axhline(0.0, color="k", lw=0.6)
    ax_f.set_xlabel("strain (%)")
    ax_f.set_ylabel("piston force (E R)")
    ax_l.set_xlabel("strain (%)")
    ax_l.set_ylabel("lowest Hessian eigenvalue (E)")
    ax_l.set_yscale("symlog", linthresh=1e-5)
    handles, labels = ax_f.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    # below the panels: inside (a) it hid the stable path's upper part
    fig.legend(uniq.values(), uniq.keys(), loc="outside lower center", ncol=5, fontsize=6.5,
               frameon=False)
    ax_f.set_title("(a) branches of equilibria")
    ax_l.set_title("(b) stability along them")
    if scaling:
        ax_s = axes[2]
        d = np.array(scaling.distances)
        lam = np.array(scaling.eigenvalues)
        ax_s.loglog(100 * d, lam, "o", color=BRANCH_COLOURS[False], label="continuation")
        ref = lam[-1] * np.sqrt(d / d[-1])
        ax_s.loglog(100 * d, ref, "k--", lw=0.8, label="slope 1/2")
        ax_s.set_xlabel("distance to the fold, eps_c - eps (%)")
        ax_s.set_ylabel("lowest eigenvalue (E)")
        ax_s.set_title(f"(c) slope {scaling.slope:.4f} +- {scaling.error:.4f}")
        ax_s.legend(frameon=False)
    if title:
        fig.suptitle(title)
    return fig
