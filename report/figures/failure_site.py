"""Where a packing fails first: one pure figure function and one table, the FailureSite records
of :mod:`validation.layering.failure_site` (or their ``to_json()`` dicts) in.

Figure: one panel per box, the state just before its first rearrangement, each particle coloured
by its share of the failing mode |v_i|^2 / sum |v|^2 (log scale; the fold's null vector, or the
unstable mode past a branch point), the jump's displacements as arrows (scaled to be seen), the
vacancy sites as rings, and the particle of largest mode weight marked. Lengths in R.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .paper import _box, styled  # noqa: E402


def _d(rec):
    return rec.to_json() if hasattr(rec, "to_json") else rec


@styled
def fig_failure_sites(sites, columns=4) -> Figure | None:
    """The figure of ``sites`` (module docstring); None without sites."""
    sites = [_d(s) for s in sites]
    if not sites:
        return None
    rows = -(-len(sites) // columns)
    fig = Figure(figsize=(3.6 * columns, 3.4 * rows), layout="constrained")
    axes = np.atleast_2d(fig.subplots(rows, columns, squeeze=False))
    sc = None
    for ax, s in zip(axes.ravel(), sites):
        pos = np.array(s["pos"])
        field = np.array(s["mode"] and s["mode_n2"] or s["jump_n2"])
        w = np.sum(field * field, axis=1)
        w = np.maximum(w / w.sum(), 1e-8)
        sc = ax.scatter(pos[:, 0], pos[:, 1], c=w, s=4.0 * 400 / max(len(pos), 400), cmap="viridis",
                        norm=LogNorm(1e-6, 1e-1))
        jump = np.array(s["jump_n2"])
        big = np.hypot(*jump.T) > 0.05
        if np.any(big):
            ax.quiver(pos[big, 0], pos[big, 1], jump[big, 0], jump[big, 1], angles="xy",
                      scale_units="xy", scale=0.2, width=0.004, color="#d62728")
        for v in s["vacancies"]:
            ax.plot(*v, "o", ms=7, mfc="none", mec="k", mew=1.2)
        site = s["mode"] or s["jump"]
        ax.plot(site["peak"][1], site["peak"][2], "*", ms=10, color="#ff7f0e", mec="k", mew=0.5)
        _box(ax, s["W"], s["H"])
        ax.set_ylim(-0.05 * s["H"], 1.05 * s["H"])
        kind = s["end_kind"] or "jump (bisected)"
        ax.set_title(f"{s['name']}, {s['m']} × {s['n']}: {kind} at {100 * s['bracket'][0]:.3f} %\n"
                     f"{site['dominant']}, PR {site['participation']:.2f}, rows "
                     f"{s['rows'][0]} → {s['rows'][1]}", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes.ravel()[len(sites):]:
        ax.set_visible(False)
    if sc is not None:
        fig.colorbar(sc, ax=axes, shrink=0.6, label=r"mode weight $|v_i|^2 / \sum |v|^2$")
    return fig


def failure_sites_table(sites) -> str:
    """Markdown: per box the first failure (kind, strain), the rows before and after, and the
    shares of the mode in the side walls and corners, at the floor and piston, at the vacancy and
    in the bulk, each beside its share of the particles, the participation and the largest move."""
    out = ["| scene | m × n | first failure | rows | walls + corners | floor + piston | vacancy | "
           "bulk | participation | largest move (R) |", "|---|---|---|---|---|---|---|---|---|---|"]

    def share(site, *names):
        return (f"{100 * sum(site['shares'][n] for n in names):.0f} % "
                f"({100 * sum(site['areas'][n] for n in names):.0f} %)")
    for s in map(_d, sites):
        site = s["mode"] or s["jump"]
        kind = s["end_kind"] or "jump"
        out.append(f"| {s['name']} | {s['m']} × {s['n']} | {kind} at {100 * s['bracket'][0]:.4f} % | "
                   f"{s['rows'][0]} → {s['rows'][1]} | {share(site, 'side walls', 'corners')} | "
                   f"{share(site, 'floor', 'piston')} | {share(site, 'vacancy')} | "
                   f"{share(site, 'bulk')} | {site['participation']:.2f} | {s['max_move']:.2f} |")
    return "\n".join(out)
