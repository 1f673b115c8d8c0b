"""The report's first figure, the physical picture: the branches of equilibria of the one-point
vacancy (piston force against strain, minima solid, saddles dashed, the pitchfork and the stable
fold marked) beside the packing's Delaunay triangulation at the key strains of its story (bound
pair, split, vanished...), each strain marked on the diagram. One pure function: a branch record
(validation.branch_records.Branches) and a story (validation.paper.stories.Story) in, a
``Figure`` out. Strains in percent, forces in E R, lengths in R.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .paper import _delaunay_panel, styled  # noqa: E402

STORY_COLOUR = "#555555"
#: the stable path blue, the mirror-symmetric branch red (as in the bifurcation diagrams)
COLOURS = {False: "#1f4fd6", True: "#d62728"}
#: special points: marker, colour, label
POINTS = {"pitchfork": ("o", "#ff7f0e", "pitchfork: the symmetric state turns saddle"),
          "fold_stable": ("v", "#000000", "stable fold: the vacancy vanishes"),
          "fold_symmetric": ("s", "#d62728", "end of the symmetric branch")}


def _stability_split(points):
    """(strain %, piston force, force where a minimum else NaN, force where a saddle else NaN);
    a point where the index changes belongs to both, so the curve stays unbroken."""
    x = np.array([100 * p.strain for p in points])
    y = np.array([np.nan if p.piston_force is None else p.piston_force for p in points], dtype=float)
    st = np.array([p.morse_index == 0 for p in points])
    edge = np.zeros_like(st)
    edge[1:] |= st[1:] != st[:-1]
    edge[:-1] |= st[1:] != st[:-1]
    return x, np.where(st | edge, y, np.nan), np.where(~st | edge, y, np.nan)


@styled
def fig_picture(record, story) -> Figure:
    """(a) the bifurcation diagram of ``record`` with the strains of ``story``'s panels; (b), (c),
    ... the packing at those strains (5-fold red, 7-fold blue, glide paths as arrows)."""
    panels = story.panels
    ncol = max((len(panels) + 1) // 2, 1)  # the packings in two rows beside the diagram
    aspect = (panels[0].H if panels else story.W) / story.W
    fig = Figure(figsize=(5.0 + 2.6 * ncol, max(4.2, 2 * 2.6 * aspect + 0.8)), layout="constrained")
    grid = fig.add_gridspec(2, ncol + 2)
    ax = fig.add_subplot(grid[:, :2])
    key_strains = [100 * p.strain for p in panels] + [100 * sp.value for k in POINTS
                                                      if (sp := record.point(k)) is not None
                                                      and k != "fold_symmetric"]
    x_max = 1.25 * max(key_strains) if key_strains else None
    y_top = 0.0
    for br in record.branches:
        c = COLOURS[bool(br.symmetric)]
        name = "symmetric state" if br.symmetric else "stable path"
        x, y_min, y_saddle = _stability_split(br.points)
        inside = np.isfinite(y_min) | np.isfinite(y_saddle)
        if x_max is not None:
            inside &= x <= x_max
        y_top = max([y_top, *np.fmax(y_min, y_saddle)[inside]])
        ax.plot(x, y_min, color=c, lw=1.3, label=f"{name}, minimum")
        if np.isfinite(y_saddle).any():
            ax.plot(x, y_saddle, color=c, lw=0.9, ls="--", label=f"{name}, saddle")
    for key, (marker, colour, label) in POINTS.items():
        sp = record.point(key)
        if sp is not None:
            ax.plot(100 * sp.value, sp.piston_force, marker, color=colour, ms=6,
                    mfc="white" if key == "fold_symmetric" else colour, label=label)
    for k, panel in enumerate(panels):
        ax.axvline(100 * panel.strain, color=STORY_COLOUR, lw=0.6, ls=":")
        ax.annotate(chr(98 + k), (100 * panel.strain, 1.0), xycoords=("data", "axes fraction"),
                    ha="center", va="bottom", fontsize=7)
    if x_max is not None and y_top > 0:
        ax.set_xlim(0.0, x_max)
        ax.set_ylim(0.0, 1.1 * y_top)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=6, frameon=False, loc="upper left")
    ax.set_xlabel("strain ε_y (%)")
    ax.set_ylabel("piston force (E R)")
    ax.set_title("(a) branches of equilibria", pad=12)
    for k, panel in enumerate(panels):
        pax = fig.add_subplot(grid[k // ncol, 2 + k % ncol])
        _delaunay_panel(pax, story, panel, story.tracks)
        pax.set_title(f"({chr(98 + k)}) {panel.label}, ε_y = {100 * panel.strain:.1f} %", fontsize=7)
        pax.set_xticks([])
        pax.set_yticks([])
    fig.suptitle(f"The picture: a vacancy under compression ({story.name}, m = {story.m}, n = {story.n})")
    return fig
