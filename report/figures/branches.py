"""The bifurcation diagram of one scene and the null vectors of its special points: pure functions,
a record of :func:`validation.branches.scene_branches` (validation.branches.records.Branches) in,
a matplotlib ``Figure`` out.

:func:`fig_bifurcation`, panels: (a) the order parameter (the amplitude along the primary
pitchfork's null vector, R) against strain for every continued branch, the Morse index as line
style (0 solid, 1 dashed, 2 dotted, 3 or more dash-dot; the style changes at the located point),
the symmetric branch red, each pitchfork's two tines in one colour, the protocol's stable path a
pale grey band beneath the tine it follows; every located special point marked by
kind (fold triangle, pitchfork circle, other branch point diamond; a cross over a non-smooth one)
and numbered as in the legend; (b) the piston force along the same branches; (c) the lowest
eigenvalue of each isotypic block along the symmetric branch and the lowest of the tines; (d) the
eigenvalue below the stable fold against the distance to it, log-log, with the fitted slope.
``marks``: other strains to draw as vertical lines (the paper's value, a bisected event),
{label: strain} or {label: (lo, hi)} for a bracket. Strains in percent, forces in E R, eigenvalues
in E. (e), (f): panel (a) zoomed on the clusters of located points too close to read at its
scale (:func:`clusters`: the primary pitchfork's first, then fold_stable's), shaded in (a).

:func:`fig_null_modes`: the null vector of each distinct special point as arrows on the particles
(length scaled to the largest), coloured by |v_a|.
"""
from __future__ import annotations

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from validation.branches.records import distinct_points as _distinct  # noqa: E402

from .paper import styled  # noqa: E402

SYMMETRIC_COLOUR, PATH_COLOUR = "#d62728", "#7f7f7f"
TINE_COLOURS = ("#1f4fd6", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
INDEX_STYLES = ("-", "--", ":", "-.")
MARKERS = {"fold": "v", "pitchfork": "o", "branch point": "D"}
MARK_COLOURS = ("#7f7f7f", "#9467bd", "#2ca02c", "#8c564b")
#: the most null vectors drawn
MAX_MODES = 9
#: labels of located points closer than this fraction of the axis' width are stacked
LABEL_GAP = 0.012
#: located points closer than this fraction of the diagram's strain range form a cluster, drawn
#: zoomed (at most MAX_ZOOMS)
CLUSTER_GAP = 0.03
MAX_ZOOMS = 2


def _style(index):
    return INDEX_STYLES[min(3, index)] if index is not None else ":"


def _runs(points, key, breaks=()):
    """Consecutive runs of points with the same Morse index, each run sharing its end point with
    the next so the curve is unbroken: [(index, strains %, values)]. ``breaks``: (strain, value)
    of the located points of this branch; where the index changes between two points with one
    between them, the runs meet there, not at the next point."""
    def meeting(a, b):
        lo, hi = sorted((a.strain, b.strain))
        hit = [(x, y) for x, y in breaks if lo <= x <= hi]
        if not hit:
            return b
        x, y = hit[0]
        return SimpleNamespace(strain=x, morse_index=None, **{key: y})
    out, cur, flag = [], [], object()
    for p in points:
        if cur and p.morse_index != flag:
            mid = meeting(cur[-1], p)
            out.append((flag, cur + [mid]))
            cur = [mid] if mid is not p else []
        cur.append(p)
        flag = p.morse_index
    if cur:
        out.append((flag, cur))
    return [(f, np.array([100 * q.strain for q in run]),
             np.array([np.nan if getattr(q, key) is None else getattr(q, key) for q in run],
                      dtype=float)) for f, run in out]


def distinct_points(record) -> list:
    """Indices of the distinct located points of ``record`` (the legend's numbering)."""
    return _distinct(record.branch_points)


def _tine_rank(record, k) -> int:
    """The rank of located point k among the distinct points tines leave from (their colour:
    copies of one point, e.g. a secondary pitchfork met on both primary tines, share it)."""
    keys = sorted({record.branch_points[b.from_point].identity for b in record.branches
                   if b.from_point is not None}, key=lambda t: (t[1], t[0], t[2]))
    return keys.index(record.branch_points[k].identity)


def _colour(record, k):
    br = record.branches[k]
    if br.symmetric:
        return SYMMETRIC_COLOUR
    if br.from_point is None:
        return PATH_COLOUR
    return TINE_COLOURS[_tine_rank(record, br.from_point) % len(TINE_COLOURS)]


def _value_at(record, p, key):
    """The branch's value of ``key`` nearest the located point p (order parameter, piston)."""
    br = record.branches[p.branch]
    if key == "piston_force":
        return p.piston_force
    q = min(br.points, key=lambda q: abs(q.strain - p.value))
    return q.order_parameter


def _draw_marks(ax, marks):
    for k, (label, m) in enumerate((marks or {}).items()):
        c = MARK_COLOURS[k % len(MARK_COLOURS)]
        if isinstance(m, (tuple, list)):  # a bisected bracket: narrower than a line at this scale
            ax.axvspan(100 * m[0], 100 * m[1], color=c, alpha=0.25, lw=0)
            ax.axvline(50 * (m[0] + m[1]), color=c, lw=0.9, ls="-.",
                       label=f"{label} [{100 * m[0]:.3f}, {100 * m[1]:.3f}] %")
        elif m is not None:
            ax.axvline(100 * m, color=c, lw=0.8, ls=":", label=label)


def _within(points, window):
    """The points of a branch inside the strain window (%), with their neighbours on either side
    (so a curve crossing the window in one step is drawn; the axis clips it), as the list of
    its contiguous pieces."""
    inside = [i for i, q in enumerate(points) if window[0] <= 100 * q.strain <= window[1]]
    keep = sorted({j for i in inside for j in (i - 1, i, i + 1) if 0 <= j < len(points)})
    if not keep:  # one step across the whole window
        keep = [i for i in range(len(points) - 1)
                if min(points[i].strain, points[i + 1].strain) * 100 < window[0]
                and max(points[i].strain, points[i + 1].strain) * 100 > window[1]]
        keep = sorted({j for i in keep for j in (i, i + 1)})
    pieces = []  # a gap in the kept indices breaks the curve
    for j in keep:
        if pieces and j == pieces[-1][-1] + 1:
            pieces[-1].append(j)
        else:
            pieces.append([j])
    return [[points[j] for j in piece] for piece in pieces]


def _branches(ax, record, key, window=None):
    """Every branch of ``record`` (its ``key`` against strain, %), within the strain ``window``
    (%) when given; the protocol's stable path a wide pale band beneath the tine it follows."""
    for k, br in enumerate(record.branches):
        c = _colour(record, k)
        path = br.from_point is None and not br.symmetric
        pieces = [br.points] if window is None else _within(br.points, window)
        breaks = [(p.value, _value_at(record, p, key)) for p in record.branch_points
                  if p.branch == k and p.kind != "fold"]
        for index, x, y in (run for pts in pieces for run in _runs(pts, key, breaks)):
            if np.all(np.isnan(y)):
                continue
            if path:
                ax.plot(x, y, color=c, ls=_style(index), lw=4.0, alpha=0.35, zorder=1)
            else:
                ax.plot(x, y, color=c, ls=_style(index), lw=1.6 if index == 0 else 1.0, zorder=2)


def _specials(ax, record, key, numbered, window=None):
    """Mark and number the located points (``window``: the strain range (%) drawn, None: all);
    labels of points closer than LABEL_GAP of the axis' width are stacked, not overlaid."""
    shown = [(n, record.branch_points[k]) for n, k in enumerate(numbered)]
    shown = [(n, p) for n, p in shown if window is None
             or window[0] <= 100 * p.value <= window[1]]
    lo, hi = window or (min((100 * p.value for _, p in shown), default=0.0),
                        max((100 * p.value for _, p in shown), default=1.0))
    gap, last, level = LABEL_GAP * max(hi - lo, 1e-12), None, 0
    for n, p in sorted(shown, key=lambda t: t[1].value):
        y = _value_at(record, p, key)
        if y is None:
            continue
        level = level + 1 if last is not None and 100 * p.value - last < gap else 0
        last = 100 * p.value
        colour = _colour(record, p.branch)
        ax.plot(100 * p.value, y, MARKERS.get(p.kind, "s"), color=colour, mfc="white", ms=6)
        if p.contact_switch is not None and p.contact_switch.switched:
            ax.plot(100 * p.value, y, "x", color="k", ms=4, mew=0.8)
        ax.annotate(str(n + 1), (100 * p.value, y), xytext=(3, 3 + 7 * (level % 4)),
                    textcoords="offset points", fontsize=6)


def clusters(record, numbered, gap=CLUSTER_GAP) -> list:
    """Strain windows (%) worth a zoom: the distinct located points chained by gaps below
    ``gap`` of the diagram's strain range, as (lo, hi) with a margin, the cluster holding the
    primary pitchfork first, then the one holding fold_stable, then the most crowded others;
    single points are no cluster."""
    xs = sorted(100 * record.branch_points[k].value for k in numbered)
    if len(xs) < 2:
        return []
    step = gap * (xs[-1] - xs[0])
    groups, cur = [], [xs[0]]
    for x in xs[1:]:
        if x - cur[-1] < step:
            cur.append(x)
        else:
            groups.append(cur)
            cur = [x]
    groups.append(cur)
    groups = [g for g in groups if len(g) > 1]
    anchors = [100 * p.value for p in (record.pitchfork, record.fold_stable) if p is not None]

    def rank(g):
        hit = [i for i, a in enumerate(anchors) if g[0] - 1e-9 <= a <= g[-1] + 1e-9]
        return (min(hit) if hit else len(anchors), -len(g), g[0])
    out = []
    for g in sorted(groups, key=rank):
        pad = max(0.3 * (g[-1] - g[0]), 0.02)
        out.append((g[0] - pad, g[-1] + pad))
    return out


def _zoom(ax, record, numbered, window, key="order_parameter"):
    """Panel (a) within the strain window (%): the branches' points inside it, the located
    points numbered as in the legend."""
    _branches(ax, record, key, window)
    _specials(ax, record, key, numbered, window)
    ys = [getattr(q, key) for b in record.branches for q in b.points
          if window[0] <= 100 * q.strain <= window[1] and getattr(q, key) is not None]
    if ys:
        lo, hi = min(ys), max(ys)
        pad = 0.08 * max(hi - lo, 1e-6)
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlim(*window)
    ax.set_xlabel("strain (%)")


def point_label(n, p) -> str:
    """The legend entry of located point number n (1-based)."""
    what = p.kind + (f", {p.criticality}" if p.criticality else "")
    broken = f", breaks {' + '.join(p.broken_symmetry)}" if p.broken_symmetry else ""
    smooth = ", contact switch" if p.contact_switch is not None and p.contact_switch.switched else ""
    return (f"{n}: {100 * p.value:.4f} % {what}{broken}, index {p.morse_index[0]}→"
            f"{p.morse_index[1]}{smooth}")


def number_of(record, numbered, k) -> int | None:
    """The legend's number (1-based) of located point k (a point met on several branches has the
    number of its first copy)."""
    keys = [record.branch_points[j].identity for j in numbered]
    key = record.branch_points[k].identity
    return keys.index(key) + 1 if key in keys else None


def _legend(fig, record, numbered):
    line = matplotlib.lines.Line2D
    handles = [line([], [], color=SYMMETRIC_COLOUR, label="symmetric branch"),
               line([], [], color=PATH_COLOUR, lw=4.0, alpha=0.35,
                    label="stable path (protocol), beneath the tine it follows")]
    sources = {}
    for b in record.branches:
        if b.from_point is not None:
            sources.setdefault(record.branch_points[b.from_point].identity, b.from_point)
    for k in sorted(sources.values(), key=lambda k: _tine_rank(record, k)):
        p = record.branch_points[k]
        handles.append(line([], [], color=TINE_COLOURS[_tine_rank(record, k) % len(TINE_COLOURS)],
                            label=f"tines of {number_of(record, numbered, k)} "
                                  f"({p.kind} {100 * p.value:.4f} %)"))
    handles += [line([], [], color="k", ls=s, label=f"Morse index {i}" + ("+" if i == 3 else ""))
                for i, s in enumerate(INDEX_STYLES)]
    for n, k in enumerate(numbered):
        p = record.branch_points[k]
        handles.append(line([], [], ls="", marker=MARKERS.get(p.kind, "s"),
                            color=_colour(record, p.branch), mfc="white",
                            label=point_label(n + 1, p)))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=5.5, frameon=False)


def _blocks(ax, record):
    sym = next((b for b in record.branches if b.symmetric), None)
    if sym is not None and sym.points and sym.points[0].blocks:
        for i, label in enumerate(sorted(sym.points[0].blocks, key=lambda b: (b != "symmetric", b))):
            x = np.array([100 * q.strain for q in sym.points])
            y = np.array([q.blocks[label][1] if q.blocks else np.nan for q in sym.points])
            ax.plot(x, y, color=TINE_COLOURS[i % len(TINE_COLOURS)], lw=1.0, label=label)
    for k, br in enumerate(record.branches):
        if br.symmetric:
            continue
        x = np.array([100 * q.strain for q in br.points])
        y = np.array([np.nan if q.lowest_eigenvalue is None else q.lowest_eigenvalue
                      for q in br.points])
        ax.plot(x, y, color=_colour(record, k), lw=0.6, alpha=0.5)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_yscale("symlog", linthresh=1e-5)
    ax.legend(frameon=False, fontsize=5.5, loc="lower left")


def _scaling(ax, scaling):
    d = np.array(scaling.distances)
    lam = np.array(scaling.eigenvalues)
    note = "" if scaling.smooth else f"; {scaling.dropped} farther samples not smooth"
    if len(d):
        ax.loglog(100 * d, lam, "o", color=TINE_COLOURS[0], label="continuation (smooth window)")
        ref = lam[-1] * np.sqrt(d / d[-1])
        ax.loglog(100 * d, ref, "k--", lw=0.8, label="slope 1/2")
        ax.legend(frameon=False)
    ax.set_xlabel("distance to the fold, eps_c - eps (%)")
    ax.set_ylabel("lowest eigenvalue (E)")
    if scaling.slope is None:
        ax.set_title(f"(d) no smooth window at the fold{note}")
    else:
        ax.set_title(f"(d) slope {scaling.slope:.4f} ± {scaling.error:.4f}{note}")


@styled
def fig_bifurcation(record, marks=None, title=None) -> Figure:
    """The bifurcation diagram of ``record`` (module docstring)."""
    numbered = distinct_points(record)
    zooms = clusters(record, numbered)[:MAX_ZOOMS]
    fig = Figure(figsize=(12.0, 9.6 if zooms else 6.4), layout="constrained")
    axes = fig.subplots(3 if zooms else 2, 2)
    ax_q, ax_f, ax_l, ax_s = axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]
    has_order = any(q.order_parameter is not None for b in record.branches for q in b.points)
    if has_order:
        _branches(ax_q, record, "order_parameter")
        _specials(ax_q, record, "order_parameter", numbered)
    ax_q.set_ylabel("order parameter a = v₁ · (x − x_c) (R)")
    ax_q.set_title("(a) branches of equilibria" + ("" if has_order else ": no symmetry broken"))
    _branches(ax_f, record, "piston_force")
    _specials(ax_f, record, "piston_force", numbered)
    _draw_marks(ax_f, marks)
    ax_f.set_ylabel("piston force (E R)")
    ax_f.set_title("(b) piston force")
    ax_f.legend(frameon=False, fontsize=5.5, loc="upper left")
    _blocks(ax_l, record)
    ax_l.set_ylabel("lowest eigenvalue of each block (E)")
    ax_l.set_title("(c) the Hessian's blocks along the symmetric branch (thin: tines' lowest)")
    for ax in (ax_q, ax_f, ax_l):
        ax.set_xlabel("strain (%)")
    if record.fold_scaling:
        _scaling(ax_s, record.fold_scaling)
    else:
        ax_s.set_axis_off()
    for j, ax in enumerate(axes[2] if zooms else ()):
        if j < len(zooms) and has_order:
            _zoom(ax, record, numbered, zooms[j])
            ax.set_ylabel("order parameter (R)")
            ax.set_title(f"({'ef'[j]}) (a) zoomed: {zooms[j][0]:.3f} – {zooms[j][1]:.3f} %")
            ax_q.axvspan(*zooms[j], color="#000000", alpha=0.06, lw=0)
        else:
            ax.set_axis_off()
    _legend(fig, record, numbered)
    if title:
        fig.suptitle(title)
    return fig


@styled
def fig_null_modes(record, title=None) -> Figure | None:
    """The null vectors of the distinct special points of ``record`` (at most MAX_MODES, in the
    order located) as arrow maps; None when the record holds none."""
    modes = {m.point: m for m in record.modes}
    shown = [k for k in distinct_points(record) if k in modes][:MAX_MODES]
    if not shown:
        return None
    cols = min(3, len(shown))
    rows = (len(shown) + cols - 1) // cols
    fig = Figure(figsize=(4.0 * cols, 3.6 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, k in zip(axes, shown):
        m, p = modes[k], record.branch_points[k]
        pos, vec = np.array(m.positions), np.array(m.vector)
        size = np.hypot(vec[:, 0], vec[:, 1])
        scale = 2.0 / max(float(size.max()), 1e-300)
        ax.scatter(pos[:, 0], pos[:, 1], s=4, c="#cccccc", lw=0)
        q = ax.quiver(pos[:, 0], pos[:, 1], scale * vec[:, 0], scale * vec[:, 1], size,
                      angles="xy", scale_units="xy", scale=1.0, cmap="viridis", width=0.004)
        if p.localisation is not None:
            cx, cy = p.localisation.centre
            ax.plot(cx, cy, "+", color="#d62728", ms=8)
        ax.set_aspect("equal")
        ax.set_xticks([]), ax.set_yticks([])
        loc = p.localisation
        extra = "" if loc is None else (f"\nPR {loc.participation_ratio:.2f}, mean distance "
                                        f"{loc.mean_distance:.1f} R (uniform "
                                        f"{loc.box_mean_distance:.1f} R)")
        ax.set_title(f"{distinct_points(record).index(k) + 1}: {p.kind} {100 * p.value:.4f} %"
                     + extra, fontsize=7)
        fig.colorbar(q, ax=ax, shrink=0.7, label="|v_a|")
    for ax in axes[len(shown):]:
        ax.set_axis_off()
    if title:
        fig.suptitle(title)
    return fig
