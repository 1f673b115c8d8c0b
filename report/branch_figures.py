"""The bifurcation diagram of one scene and the null vectors of its special points: pure functions,
a record of :func:`validation.branches.scene_branches` (validation.branches.records.Branches) in,
a matplotlib ``Figure`` out.

:func:`fig_bifurcation`, panels: (a) the order parameter (the amplitude along the primary
pitchfork's null vector, R) against strain for every continued branch, the Morse index as line
style (0 solid, 1 dashed, 2 dotted, 3 or more dash-dot), the symmetric branch red, each pitchfork's
two tines in one colour, the protocol's stable path grey; every located special point marked by
kind (fold triangle, pitchfork circle, other branch point diamond; a cross over a non-smooth one)
and numbered as in the legend; (b) the piston force along the same branches; (c) the lowest
eigenvalue of each isotypic block along the symmetric branch and the lowest of the tines; (d) the
eigenvalue below the stable fold against the distance to it, log-log, with the fitted slope.
``marks``: other strains to draw as vertical lines (the paper's value, a bisected event),
{label: strain} or {label: (lo, hi)} for a bracket. Strains in percent, forces in E R, eigenvalues
in E.

:func:`fig_null_modes`: the null vector of each distinct special point as arrows on the particles
(length scaled to the largest), coloured by |v_a|.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .figures.paper import styled  # noqa: E402

SYMMETRIC_COLOUR, PATH_COLOUR = "#d62728", "#7f7f7f"
TINE_COLOURS = ("#1f4fd6", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
INDEX_STYLES = ("-", "--", ":", "-.")
MARKERS = {"fold": "v", "pitchfork": "o", "branch point": "D"}
MARK_COLOURS = ("#7f7f7f", "#9467bd", "#2ca02c", "#8c564b")
#: the most null vectors drawn
MAX_MODES = 6


def _style(index):
    return INDEX_STYLES[min(3, index)] if index is not None else ":"


def _runs(points, key):
    """Consecutive runs of points with the same Morse index, each run sharing its end point with
    the next so the curve is unbroken: [(index, strains %, values)]."""
    out, cur, flag = [], [], object()
    for p in points:
        if cur and p.morse_index != flag:
            out.append((flag, cur + [p]))
            cur = []
        cur.append(p)
        flag = p.morse_index
    if cur:
        out.append((flag, cur))
    return [(f, np.array([100 * q.strain for q in run]),
             np.array([np.nan if getattr(q, key) is None else getattr(q, key) for q in run],
                      dtype=float)) for f, run in out]


def distinct_points(record):
    """Indices of the located points that differ (a point met on both tines of a pitchfork, or on
    the stable path and a tine, is the same point: same kind, strain within 1e-9), in order."""
    seen, out = [], []
    for k, p in enumerate(record.branch_points):
        key = (p.kind, round(p.value, 9), tuple(p.morse_index))
        if key not in seen:
            seen.append(key)
            out.append(k)
    return out


def _colour(record, k):
    br = record.branches[k]
    if br.symmetric:
        return SYMMETRIC_COLOUR
    if br.from_point is None:
        return PATH_COLOUR
    tines = sorted({b.from_point for b in record.branches if b.from_point is not None})
    return TINE_COLOURS[tines.index(br.from_point) % len(TINE_COLOURS)]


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


def _branches(ax, record, key):
    for k, br in enumerate(record.branches):
        c = _colour(record, k)
        for index, x, y in _runs(br.points, key):
            if np.all(np.isnan(y)):
                continue
            ax.plot(x, y, color=c, ls=_style(index), lw=1.6 if index == 0 else 1.0,
                    alpha=0.8 if br.from_point is None and not br.symmetric else 1.0)


def _specials(ax, record, key, numbered):
    for n, k in enumerate(numbered):
        p = record.branch_points[k]
        y = _value_at(record, p, key)
        if y is None:
            continue
        colour = _colour(record, p.branch)
        ax.plot(100 * p.value, y, MARKERS.get(p.kind, "s"), color=colour, mfc="white", ms=6)
        if p.contact_switch is not None and p.contact_switch.switched:
            ax.plot(100 * p.value, y, "x", color="k", ms=4, mew=0.8)
        ax.annotate(str(n + 1), (100 * p.value, y), xytext=(3, 3), textcoords="offset points",
                    fontsize=6)


def point_label(n, p) -> str:
    """The legend entry of located point number n (1-based)."""
    what = p.kind + (f", {p.criticality}" if p.criticality else "")
    broken = f", breaks {' + '.join(p.broken_symmetry)}" if p.broken_symmetry else ""
    smooth = ", contact switch" if p.contact_switch is not None and p.contact_switch.switched else ""
    return (f"{n}: {100 * p.value:.4f} % {what}{broken}, index {p.morse_index[0]}→"
            f"{p.morse_index[1]}{smooth}")


def _legend(fig, record, numbered):
    handles = [matplotlib.lines.Line2D([], [], color=SYMMETRIC_COLOUR, label="symmetric branch"),
               matplotlib.lines.Line2D([], [], color=PATH_COLOUR, label="stable path")]
    handles += [matplotlib.lines.Line2D([], [], color="k", ls=s, label=f"Morse index {i}"
                                        + ("+" if i == 3 else "")) for i, s in enumerate(INDEX_STYLES)]
    for n, k in enumerate(numbered):
        p = record.branch_points[k]
        handles.append(matplotlib.lines.Line2D([], [], ls="", marker=MARKERS.get(p.kind, "s"),
                                               color=_colour(record, p.branch), mfc="white",
                                               label=point_label(n + 1, p)))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=5.5, frameon=False)


def _blocks(ax, record):
    sym = next((b for b in record.branches if b.symmetric), None)
    if sym is not None and sym.points and sym.points[0].blocks:
        for i, label in enumerate(sym.points[0].blocks):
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
    scaling = record.fold_scaling
    fig = Figure(figsize=(12.0, 6.4), layout="constrained")
    axes = fig.subplots(2, 2)
    ax_q, ax_f, ax_l, ax_s = axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]
    numbered = distinct_points(record)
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
    if scaling:
        _scaling(ax_s, scaling)
    else:
        ax_s.set_axis_off()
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
