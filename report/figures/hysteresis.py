"""The layering transition loaded and unloaded: one pure figure function and one table, the loops
of :mod:`validation.layering.hysteresis` (records or their ``to_json()`` dicts) in.

Figure: one column per loop. Top: the energy against strain, drawn as U - c eps^(5/2) with c
fitted to the loading path's n-row states (Hertz contacts make U ~ eps^(5/2) under homogeneous
compression, so the n-row branch lies near zero and the (n-1)-row branch crosses it at the
Maxwell strain); loading path (filled, n rows; open, n - 1 rows) and unloading path (crosses),
the loop's ends and the Maxwell strain marked. Bottom: the piston force against strain, where the
loop is a loop. Strains in percent, energies in E R^(alpha + 1/2), forces in E R^(alpha - 1/2).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from validation.layering.hysteresis import Hysteresis  # noqa: E402

from .paper import styled  # noqa: E402

LOAD, UNLOAD = "#1f4fd6", "#d62728"


def _loop(rec) -> Hysteresis:
    return rec if isinstance(rec, Hysteresis) else Hysteresis.from_json(rec)


def hertz_reference(loop: Hysteresis) -> float:
    """c of U = c eps^(5/2) fitted (least squares) to the loading path's n-row states."""
    s, u, _, r = loop.loading.arrays()
    sel = r == loop.rows[0]
    x = s[sel] ** 2.5
    return float(x @ u[sel] / (x @ x))


@styled
def fig_hysteresis(loops, title=None) -> Figure | None:
    """The figure of ``loops`` (module docstring); None without loops."""
    loops = [_loop(r) for r in loops]
    if not loops:
        return None
    fig = Figure(figsize=(4.2 * len(loops), 7.0), layout="constrained")
    axes = fig.subplots(2, len(loops), squeeze=False)
    for col, lp in enumerate(loops):
        ax, bx = axes[0, col], axes[1, col]
        c = hertz_reference(lp)
        s, u, p, r = lp.loading.arrays()
        su, uu, pu, ru = lp.unloading.arrays()
        n_rows, m_rows = lp.rows
        for sel, fill, lab in ((r == n_rows, LOAD, f"loading, {n_rows} rows"),
                               (r != n_rows, "none", f"loading, {m_rows} rows")):
            ax.plot(100 * s[sel], u[sel] - c * s[sel] ** 2.5, "o", ms=3, color=LOAD, mfc=fill,
                    label=lab)
            bx.plot(100 * s[sel], p[sel], "o", ms=3, color=LOAD, mfc=fill, label=lab)
        ax.plot(100 * su, uu - c * su ** 2.5, "x", ms=4, color=UNLOAD, label="unloading")
        bx.plot(100 * su, pu, "x", ms=4, color=UNLOAD, label="unloading")
        ax.plot(100 * su, uu - c * su ** 2.5, "-", lw=0.6, color=UNLOAD, alpha=0.5)
        bx.plot(100 * su, pu, "-", lw=0.6, color=UNLOAD, alpha=0.5)
        marks = [("up", lp.up.best, LOAD, "--"), ("Maxwell", lp.maxwell, "k", ":")]
        if lp.down is not None:
            marks.append(("down", lp.down.best, UNLOAD, "--"))
        for name, eps, colour, ls in marks:
            if eps is None:
                continue
            for a in (ax, bx):
                a.axvline(100 * eps, color=colour, ls=ls, lw=1.0)
            ax.annotate(f"{name} {100 * eps:.3f} %", (100 * eps, 1.0), xycoords=("data", "axes fraction"),
                        rotation=90, va="top", ha="right", fontsize=7, color=colour)
        ax.axhline(0.0, color="0.6", lw=0.6)
        width = "" if lp.width is None else f", width {100 * lp.width:.2f} %"
        ax.set_title(f"{lp.name}, m = {lp.m}, n = {lp.n}{width}", fontsize=9)
        ax.set_ylabel(r"$U - c\,\varepsilon^{5/2}$")
        bx.set_ylabel("piston force")
        bx.set_xlabel(r"$\varepsilon_y$ (%)")
        lo = 100 * min(float(su.min()), lp.down.best if lp.down else lp.up.best) - 0.5
        hi = 100 * float(s.max()) + 0.3
        for a in (ax, bx):
            a.set_xlim(max(lo, 0.0), hi)
        if col == 0:
            ax.legend(fontsize=7, loc="lower left")
    if title:
        fig.suptitle(title)
    return fig


def hysteresis_table(loops) -> str:
    """Markdown: per loop the loading end (fold by continuation where located, else the
    bracket's midpoint), the unloading end, the Maxwell strain, the width, the energy released at
    the loading end and where the rows come back on unloading."""
    rows = ["| scene | m x n | up (%) | down (%) | Maxwell (%) | width (%) | up / Maxwell | "
            "gap at up | rows back at (%) |", "|---|---|---|---|---|---|---|---|---|"]
    for lp in map(_loop, loops):
        down = "—" if lp.down is None else f"{100 * lp.down.best:.4f}"
        mx = "—" if lp.maxwell is None else f"{100 * lp.maxwell:.4f} ± {100 * lp.maxwell_error:.1g}"
        ratio = "—" if lp.maxwell is None else f"{lp.up.best / lp.maxwell:.3f}"
        width = "—" if lp.width is None else f"{100 * lp.width:.3f}"
        back = "—" if lp.rows_back is None else f"{100 * lp.rows_back:.1f}"
        rows.append(f"| {lp.name} | {lp.m} × {lp.n} | {100 * lp.up.best:.4f} | {down} | {mx} | "
                    f"{width} | {ratio} | {lp.gap_up:.4g} | {back} |")
    return "\n".join(rows)
