"""Every figure of the report: one pure function per figure, taking analysis results
(validation.analysis.records.SceneAnalysis records), records of validation (``Story``, ``Table1Run``)
or a scene and returning a matplotlib ``Figure``; :mod:`report.figures.catalogue` says which figures the
report draws.

No pyplot and no global state: figures are built on ``matplotlib.figure.Figure`` (rendered by the
Agg canvas when saved) inside one style context (``STYLE``), so they share fonts, sizes and colours.
Colours of the Delaunay pictures follow the paper: five-fold red, seven-fold blue, four-fold
boundary vertices green; energy maps use a sequential map, brighter = more energy.
Lengths are in R, strains in percent, energies in E R^2, eigenvalues in E (Hessian of U, E R^2/R^2).
"""
from __future__ import annotations

import functools
import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from validation.failure import ok  # noqa: E402

from validation.vocabulary import EVENTS  # noqa: E402

from ..format import EVENT_TITLES  # noqa: E402

STYLE = {
    "font.size": 8.5, "axes.titlesize": 9, "axes.labelsize": 8.5, "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5, "ytick.labelsize": 7.5, "axes.grid": True, "grid.alpha": 0.3,
    "grid.linewidth": 0.5, "axes.spines.top": False, "axes.spines.right": False,
    "lines.linewidth": 1.2, "lines.markersize": 4, "savefig.dpi": 150, "figure.dpi": 150,
}
DPI = 150
C5, C7, C4, COTHER = "#d62728", "#1f4fd6", "#2ca02c", "#ff7f0e"
EVENT_COLOURS = {"symmetry_break": "#7f7f7f", "split": "#ff7f0e", "vanish": "#9467bd",
                 "instability": "#000000"}
EVENT_MARKERS = {"symmetry_break": "s", "split": "o", "vanish": "^", "instability": "v"}
SCENE_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf")
ENERGY_CMAP = "inferno"
TRACK_COLOURS = ("#ffd700", "#00bfff")   # the paper's yellow (solid) and blue (dashed) arrows


def styled(func):
    """Build the figure inside the report's style context."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return func(*args, **kwargs)
    return wrapper


def _box(ax, W, H, piston=True):
    ax.plot([0, 0, W, W], [H, 0, 0, H], color="k", lw=1.5, solid_capstyle="butt")
    if piston:
        ax.plot([0, W], [H, H], color="#555555", lw=2.5)
    ax.set_xlim(-0.05 * W, 1.05 * W)
    ax.set_aspect("equal")
    ax.grid(False)


# -- Fig. 1 ---------------------------------------------------------------------------------------
@styled
def fig_scene(scene) -> Figure:
    """The paper's Fig. 1 drawn from ``scene`` (a :class:`validation.paper.stories.Layout`): the box
    [0, W] x [0, H0], the piston, the lattice as circles of radius R and the vacancies (dashed)."""
    W, H = scene.W, scene.H0
    fig = Figure(figsize=(5.2, 5.2 * (H + 6) / (W + 4) + 0.5), layout="constrained")
    ax = fig.add_subplot()
    ax.add_collection(PatchCollection([Circle(p, scene.R) for p in scene.pos], facecolor="#c6dbef",
                                      edgecolor="#2b5d8a", linewidth=0.5))
    if len(scene.vacancy_pos):
        ax.add_collection(PatchCollection([Circle(p, scene.R) for p in scene.vacancy_pos], facecolor="none",
                                          edgecolor=C5, linewidth=1.0, linestyle="--"))
    _box(ax, W, H, piston=False)
    ax.add_patch(Rectangle((0, H), W, 0.6 * scene.R, color="#555555"))
    ax.annotate("", xy=(W / 2, H + 0.7), xytext=(W / 2, H + 3.2),
                arrowprops=dict(arrowstyle="-|>", color="k", lw=1.2))
    ax.text(W / 2 + 0.8, H + 2.0, "piston: H = H0 (1 − ε_y)", va="center", fontsize=7.5)
    ax.set_ylim(-1.5, H + 4.0)
    ax.set_xlabel("x / R")
    ax.set_ylabel("y / R")
    ax.set_title(f"{scene.name}: m = {scene.m}, n = {scene.n} rows, {scene.n_particles} particles, "
                 f"W = 2Rm = {W:g} R, H0 = {H:.3f} R")
    ax.plot([], [], ls="--", color=C5, label="vacancy site(s) (k, j): " + (", ".join(map(str, scene.vacancies)) or "none"))
    ax.plot([], [], color="k", lw=1.5, label="rigid walls x = 0, x = W, floor y = 0")
    fig.legend(loc="outside lower center", ncol=2, frameon=False)
    return fig


# -- Delaunay and energy panels ------------------------------------------------------------------
def _delaunay_panel(ax, story, panel, tracks=()):
    pos = panel.pos
    ax.add_collection(LineCollection(pos[panel.edges], colors="#9a9a9a", linewidths=0.45))
    q = panel.disclination_q
    ii = panel.disclination_i
    ax.scatter(*pos[ii[q == 1]].T, s=16, color=C5, zorder=3, label="5-fold")
    ax.scatter(*pos[ii[q == -1]].T, s=16, color=C7, zorder=3, label="7-fold")
    if np.any(np.abs(q) >= 2):
        ax.scatter(*pos[ii[np.abs(q) >= 2]].T, s=16, color=COTHER, zorder=3, label="|q| ≥ 2")
    ax.scatter(*pos[panel.fourfold_i].T, s=7, color=C4, zorder=3, label="4-fold (wall)")
    for k, t in enumerate(tracks):
        pts = [p for p in t.points if p.step <= panel.step]
        if len(pts) < 2:
            continue
        xy = np.array([[p.x, p.y] for p in pts])
        col = TRACK_COLOURS[k % 2]
        ax.plot(*xy.T, color=col, lw=1.6, ls="-" if k % 2 == 0 else "--", zorder=4)
        ax.annotate("", xy=xy[-1], xytext=xy[-2],
                    arrowprops=dict(arrowstyle="-|>", color=col, lw=1.6), zorder=4)
    _box(ax, story.W, panel.H)
    ax.set_ylim(-0.05 * panel.H, 1.08 * panel.H)


def _energy_panel(fig, ax, story, panel):
    e = panel.e_n
    vmax = float(np.percentile(e, 99.5)) if e.size else 1.0
    pc = PatchCollection([Circle(p, story.R) for p in panel.pos], cmap=ENERGY_CMAP, linewidths=0)
    pc.set_array(e)
    pc.set_clim(0.0, vmax if vmax > 0 else 1.0)
    ax.add_collection(pc)
    _box(ax, story.W, panel.H)
    ax.set_ylim(-0.05 * panel.H, 1.08 * panel.H)
    cb = fig.colorbar(pc, ax=ax, fraction=0.04, pad=0.02)
    cb.set_label("particle energy (E R²)", fontsize=7)
    cb.ax.tick_params(labelsize=6)


@styled
def fig_fractionalization(story, title: str | None = None, energy: bool = True) -> Figure:
    """The paper's Fig. 2 (and Fig. 5) for one :class:`validation.paper.stories.Story`: Delaunay
    triangulations (top row) and per-particle energy maps (bottom row) at the story strains, with
    the glide paths of the dislocations drawn as arrows up to each panel's step."""
    panels, tracks = story.panels, story.tracks
    ncol = max(len(panels), 1)
    nrow = 2 if energy else 1
    aspect = (panels[0].H if panels else story.W) / story.W
    fig = Figure(figsize=(2.75 * ncol, 2.75 * aspect * nrow + 0.9), layout="constrained")
    axes = fig.subplots(nrow, ncol, squeeze=False)
    for c, panel in enumerate(panels):
        ax = axes[0, c]
        _delaunay_panel(ax, story, panel, tracks)
        ax.set_title(f"({chr(97 + c)}) {panel.label}, ε_y = {100 * panel.strain:.1f} %")
        ax.set_xlabel("x / R")
        if c == 0:
            ax.set_ylabel("y / R")
        if energy:
            ax2 = axes[1, c]
            _energy_panel(fig, ax2, story, panel)
            ax2.set_title(f"({chr(97 + ncol + c)}) energy, ε_y = {100 * panel.strain:.1f} %")
            ax2.set_xlabel("x / R")
            if c == 0:
                ax2.set_ylabel("y / R")
    if panels:
        h, lab = axes[0, 0].get_legend_handles_labels()
        extra = []
        if tracks:
            from matplotlib.lines import Line2D
            extra = [Line2D([], [], color=TRACK_COLOURS[0], lw=1.6), Line2D([], [], color=TRACK_COLOURS[1], lw=1.6, ls="--")]
        fig.legend(h + extra, lab + (["glide path", "glide path (partner)"] if extra else []),
                   loc="outside lower center", ncol=6, frameon=False)
    fig.suptitle(title or f"{story.name}, m = {story.m}, n = {story.n}, alpha = {story.alpha:g}")
    return fig


@styled
def fig_delaunay_grid(stories: dict, title: str = "") -> Figure:
    """The paper's Fig. 4: for each :class:`validation.paper.stories.Story` (row; ``stories`` = {row
    title: Story}) the Delaunay triangulations at its story strains (columns), defects coloured as
    in Fig. 2."""
    rows = list(stories.items())
    ncol = max([len(st.panels) for _, st in rows] + [1])
    s0 = rows[0][1] if rows else None
    aspect = s0.panels[0].H / s0.W if s0 and s0.panels else 0.8
    fig = Figure(figsize=(2.6 * ncol, 2.6 * aspect * max(len(rows), 1) + 1.0), layout="constrained")
    axes = fig.subplots(max(len(rows), 1), ncol, squeeze=False)
    for ax in axes.ravel():
        ax.set_visible(False)
    for i, (name, story) in enumerate(rows):
        for c, panel in enumerate(story.panels):
            ax = axes[i, c]
            ax.set_visible(True)
            _delaunay_panel(ax, story, panel, story.tracks)
            ax.set_title(f"({chr(97 + i * ncol + c)}) {name}: {panel.label}, ε_y = {100 * panel.strain:.1f} %",
                         fontsize=7.5)
            ax.set_xlabel("x / R")
            if c == 0:
                ax.set_ylabel("y / R")
    if rows:
        h, lab = axes[0, 0].get_legend_handles_labels()
        fig.legend(h, lab, loc="outside lower center", ncol=5, frameon=False)
    fig.suptitle(title)
    return fig


# -- Fig. 3 ----------------------------------------------------------------------------------------
def _event_band(ax, ev, key, label=True):
    if not ev:
        return
    lo, hi = (100 * v for v in ev.bracket)
    ax.axvspan(lo, hi, color=EVENT_COLOURS[key], alpha=0.25, lw=0)
    ax.axvline(100 * ev.value, color=EVENT_COLOURS[key], lw=0.8, ls=":",
               label=f"{EVENT_TITLES[key]}: {100 * ev.value:.3f} % [{lo:.3f}, {hi:.3f}]"
               if label else None)


@styled
def fig_energy_vs_strain(result) -> Figure:
    """The paper's Fig. 3a: energy against strain with the two quadratic fits (before and after
    the vanishing), the rigidity ratio and the gap (with one-standard-error bounds)."""
    x = np.array([s["strain"] for s in result.steps])
    y = np.array([s["energy"] for s in result.steps])
    fig = Figure(figsize=(5.4, 3.6), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(100 * x, y, "o", ms=2.8, color="#333333", label="relaxed minima (one per push)")
    f = result.fits
    if f:
        e = f["eps_event"]
        for key, col, xs in (("before", "#1f77b4", np.linspace(0, e, 200)),
                             ("after", "#d62728", np.linspace(e, x.max(), 100))):
            b = f[key]
            ax.plot(100 * xs, np.polyval([b["a"], b["b"], b["c"]], xs), color=col,
                    label=f"fit {key}: a = {b['a']:.4g} ± {b['a_err']:.2g} E R² ({b['n']} points)")
        ax.text(0.03, 0.97, f"rigidity ratio a_after / a_before = {f['rigidity_ratio']:.4f} ± "
                            f"{f['rigidity_ratio_err']:.4f}\ngap at ε = {100 * e:.3f} %: "
                            f"{f['gap']:.5g} ± {f['gap_err']:.2g} E R²",
                transform=ax.transAxes, va="top", fontsize=7.5,
                bbox=dict(boxstyle="round", fc="white", ec="#aaaaaa"))
    _event_band(ax, result.eps_split, "split")
    _event_band(ax, result.eps_vanish, "vanish")
    ax.set_xlabel("strain ε_y (%)")
    ax.set_ylabel("energy U (E R²)")
    s = result.scene
    ax.set_title(f"Energy against strain: {s['name']}, m = {s['m']}, n = {s['n']}")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.84), fontsize=6.8)
    return fig


def _series(results):
    """(m, result) sorted by m, skipping failed ones."""
    return sorted(((r.scene["m"], r) for r in results if ok(r)),
                  key=lambda t: t[0])


@styled
def fig_gap_vs_size(results) -> Figure:
    """The paper's Fig. 3b: the energy gap at the vanishing against system size (n = m - 1): the
    gap of the two fits (± one standard error) and the measured drop between the two recorded
    steps around it."""
    ser = _series(results)
    fig = Figure(figsize=(4.6, 3.3), layout="constrained")
    ax = fig.add_subplot()
    fm = [(m, r.fits) for m, r in ser if r.fits]
    if fm:
        ax.errorbar([m for m, _ in fm], [f["gap"] for _, f in fm], yerr=[f["gap_err"] for _, f in fm],
                    fmt="o-", capsize=3, color="#d62728", label="gap of the two quadratic fits (±1 s.e.)")
    dm = [(m, r.energy_drop) for m, r in ser if r.energy_drop is not None]
    if dm:
        ax.plot([m for m, _ in dm], [d for _, d in dm], "s", mfc="none", color="#1f77b4",
                label="drop between the two recorded steps")
    ax.set_xlabel("m (particles in a long row; n = m − 1 rows)")
    ax.set_ylabel("energy gap (E R²)")
    ax.set_title("Energy gap against system size")
    ax.legend(loc="upper left")
    return fig


# -- Fig. 6 ----------------------------------------------------------------------------------------
def _errorbar_events(ax, xs_events, x_of, offset=0.0, events=EVENTS, label_suffix=""):
    """Bracketed events against x: ``xs_events`` = [(x, {event name: EventValue or None})]."""
    for k, e in enumerate(events):
        pts = [(x_of(x), evs[e]) for x, evs in xs_events if evs.get(e)]
        if not pts:
            continue
        xv = np.array([p[0] for p in pts]) * (1 + offset * (k - 1.5)) if offset else np.array([p[0] for p in pts])
        v = np.array([100 * p[1].value for p in pts])
        lo = np.array([100 * p[1].bracket[0] for p in pts])
        hi = np.array([100 * p[1].bracket[1] for p in pts])
        ax.errorbar(xv, v, yerr=[v - lo, hi - v], fmt=EVENT_MARKERS[e] + "-", color=EVENT_COLOURS[e],
                    capsize=2.5, ms=4, lw=0.9, label=EVENT_TITLES[e] + label_suffix)


@styled
def fig_critical_vs_size(results, passing_strain: float | None = None, paper=None,
                         folds=None) -> Figure:
    """The paper's Fig. 6: every bracketed critical strain against system size (n = m - 1), the
    bracket as error bar (it is the bisection resolution, often smaller than the marker), the
    folds located by continuation (``folds``: [(m, fold_stable, fold_symmetric or None)]), the
    theory's passing strain and the paper's value (``paper`` = (m, strain))."""
    ser = _series(results)
    fig = Figure(figsize=(5.4, 3.8), layout="constrained")
    ax = fig.add_subplot()
    _errorbar_events(ax, [(m, {e: r.event_value(e) for e in EVENTS}) for m, r in ser], float)
    fs = [(m, a) for m, a, _ in folds or () if a is not None]
    if fs:
        ax.plot([m + 0.3 for m, _ in fs], [100 * a for _, a in fs], "x", color="#8c564b",
                label="fold of the stable path (continuation)")
    fy = [(m, b) for m, _, b in folds or () if b is not None]
    if fy:
        ax.plot([m + 0.3 for m, _ in fy], [100 * b for _, b in fy], "+", color="#d62728",
                label="fold of the symmetric branch")
    if passing_strain is not None:
        ax.axhline(100 * passing_strain, color="#2ca02c", ls="--",
                   label=f"theory: passing strain {100 * passing_strain:.2f} %")
    if paper is not None:
        ax.plot([paper[0]], [100 * paper[1]], "*", ms=11, color="#e377c2", mec="k", mew=0.5,
                label=f"paper: ~{100 * paper[1]:g} % at m = {paper[0]}")
    ax.set_xlabel("m (particles in a long row; n = m − 1 rows)")
    ax.set_ylabel("critical strain ε_y (%)")
    ax.set_title("One-point vacancy: critical strains against system size")
    ax.legend(loc="upper right", fontsize=7)
    return fig


# -- the lowest eigenvalue -----------------------------------------------------------------------
@styled
def fig_eigenvalues(results: dict, scalings: dict | None = None) -> Figure:
    """The lowest Hessian eigenvalue against strain up to each scene's instability (left, log
    scale) and the continuation's check of the fold (right): lambda_min on the stable side of the
    located fold against eps_c - eps, log-log, with the fitted slope and its standard error beside
    the saddle-node's 1/2 (``scalings``: scene -> validation.branches.records.FoldScaling or None)."""
    fig = Figure(figsize=(7.4, 3.4), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    k = 0
    for name, r in results.items():
        if not ok(r):
            continue
        inst = r.eps_instability
        lim = inst.bracket[0] + 1e-12 if inst else math.inf
        pts = [(s["strain"], s["lowest_eigenvalue"]) for s in r.steps
               if s.get("lowest_eigenvalue") is not None and s["strain"] <= lim]
        col = SCENE_COLOURS[k % len(SCENE_COLOURS)]
        k += 1
        if pts:
            x = np.array([p[0] for p in pts])
            lam = np.array([p[1] for p in pts])
            pos = lam > 0
            a1.semilogy(100 * x[pos], lam[pos], "-", color=col, label=name)
            if inst:
                a1.axvline(100 * inst.value, color=col, ls=":", lw=0.8)
            sb = r.eps_symmetry_break
            if sb and pos.any():
                a1.plot([100 * sb.value], [lam[pos].min()], "s", mfc="none", color=col, ms=5)
        sc = (scalings or {}).get(name)
        if sc and sc.slope is not None:
            d, ev = np.array(sc.distances), np.array(sc.eigenvalues)
            a2.loglog(100 * d, ev, "o", color=col, ms=3.5,
                      label=f"{name}: slope {sc.slope:.4f} ± {sc.error:.4f}")
            coef = np.polyfit(np.log(d), np.log(ev), 1)
            a2.loglog(100 * d, np.exp(np.polyval(coef, np.log(d))), "-", color=col, lw=0.8)
    a1.set_xlabel("strain ε_y (%)")
    a1.set_ylabel("lowest Hessian eigenvalue λ (E)")
    a1.set_title("(a) λ up to the instability (dotted; square: symmetry lost)", fontsize=8)
    a1.legend(fontsize=6.5)
    a2.set_xlabel("distance to the located fold ε_c − ε (%)")
    a2.set_ylabel("λ_min (E)")
    a2.set_title("(b) λ_min ∝ (ε_c − ε)^(1/2) near the fold: fitted slopes", fontsize=8)
    if a2.lines:
        a2.legend(fontsize=6.5)
    return fig


def save(fig: Figure, path) -> None:
    """Write ``fig`` as PNG (Agg) at the report's resolution, with no time stamp in the file."""
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
