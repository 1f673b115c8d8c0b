"""Height and width apart: one pure figure function and one table, the EventScale records of
:mod:`validation.layering.box_scale` (or their ``to_json()`` dicts) in.

Figure panels: (a) eps / eps_rows (eps_rows = sqrt(3) R / H0) against the aspect ratio W / H0 for
every box of the scans, the vacancy's eps_vanish and the perfect lattice's first row drop, with
each one's two-length law (a function of W / H0 alone once divided by eps_rows) and the aspect
ratio of the size series n = m - 1 marked; (b) eps against H0 at fixed widths; (c) eps against W
at fixed heights, log-log, with the slopes -1 and 0 for reference. Strains in percent, lengths
in R.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter, ScalarFormatter  # noqa: E402

from .paper import styled  # noqa: E402

SQRT3 = math.sqrt(3.0)
SERIES = (("one-point", "eps_vanish", "one-point: vanish", "#1f4fd6", "o"),
          ("perfect", "eps_vanish", "perfect: first row drop", "#d62728", "s"))
#: W / H0 of the size series n = m - 1 for m -> infinity
SERIES_ASPECT = 2.0 / SQRT3


def _d(rec):
    return rec.to_json() if hasattr(rec, "to_json") else rec


def _find(scales, base, key):
    return next((s for s in map(_d, scales) if s["base"] == base and s["key"] == key), None)


@styled
def fig_box_scale(scales, cut_m=(20, 40), cut_n=(19, 39)) -> Figure | None:
    """The figure of ``scales`` (module docstring); None when no series is there."""
    if not any(_find(scales, b, k) for b, k, *_ in SERIES):
        return None
    fig = Figure(figsize=(13.0, 4.4), layout="constrained")
    ax, bx, cx = fig.subplots(1, 3)
    for base, key, label, colour, marker in SERIES:
        s = _find(scales, base, key)
        if s is None:
            continue
        pts = s["points"]
        asp = np.array([p["W"] / p["H0"] for p in pts])
        ratio = np.array([p["eps"] * p["H0"] / SQRT3 for p in pts])
        ax.plot(asp, ratio, marker, color=colour, ms=4, mfc="none", label=label)
        t = s["two_length"]
        if t is not None:
            g = np.geomspace(asp.min() / 1.2, asp.max() * 1.2, 200)
            law = (t["a"] ** t["s"] + (t["c"] / (SQRT3 * g)) ** t["s"]) ** (1.0 / t["s"])
            ax.plot(g, law, "-", color=colour, lw=1.2,
                    label=f"a = {t['a']:.3f}, c = {t['c']:.3f}, s = {t['s']:.2f} (rms {100 * t['rms']:.0f} %)")
        for m, ls in zip(cut_m, ("-", "--")):
            c = sorted((p for p in pts if p["m"] == m), key=lambda p: p["H0"])
            if c:
                bx.plot([p["H0"] for p in c], [100 * p["eps"] for p in c], marker + ls, color=colour,
                        ms=4, mfc="none", label=f"{label}, m = {m}")
        for n, ls in zip(cut_n, ("-", "--")):
            c = sorted((p for p in pts if p["n"] == n), key=lambda p: p["W"])
            if c:
                cx.plot([p["W"] for p in c], [100 * p["eps"] for p in c], marker + ls, color=colour,
                        ms=4, mfc="none", label=f"{label}, n = {n}")
    ax.axvline(SERIES_ASPECT, color="0.5", ls=":", lw=1.0)
    ax.annotate("n = m - 1", (SERIES_ASPECT, 0.98), xycoords=("data", "axes fraction"),
                rotation=90, va="top", ha="right", fontsize=7, color="0.4")
    ax.set_xscale("log")
    ax.set_xlabel("W / H0")
    ax.set_ylabel(r"$\varepsilon / \varepsilon_{rows}$,  $\varepsilon_{rows} = \sqrt{3}R/H_0$")
    ax.legend(fontsize=6.5)
    h = np.geomspace(15, 150, 10)
    bx.plot(h, 100 * SQRT3 / h, ":", color="0.4", label=r"$\varepsilon_{rows}$ (slope -1)")
    w = np.geomspace(14, 170, 10)
    for x, lab in ((bx, "H0 (R)"), (cx, "W (R)")):
        x.set_xscale("log")
        x.set_yscale("log")
        for axis in (x.xaxis, x.yaxis):
            axis.set_major_formatter(ScalarFormatter())
            axis.set_minor_formatter(NullFormatter())
        x.set_xlabel(lab)
        x.set_ylabel(r"$\varepsilon$ (%)")
        x.legend(fontsize=6.5)
    cx.plot(w, np.full_like(w, 100 * SQRT3 / 33.18), ":", color="0.4", lw=0.8)
    cx.plot(w, 100 / w, "-.", color="0.4", lw=0.8, label="R / W (slope -1)")
    cx.legend(fontsize=6.5)
    ax.set_title("(a) collapse on the aspect ratio", fontsize=9)
    bx.set_title("(b) fixed width, height varied", fontsize=9)
    cx.set_title("(c) fixed height, width varied", fontsize=9)
    return fig


def _fit_text(f):
    if f is None:
        return "—", "—", "—"
    return (f"{f['p'][0]:.3f} ± {f['p_err'][0]:.3f}", f"{f['p'][1]:.3f} ± {f['p_err'][1]:.3f}",
            f"{100 * f['rms']:.1f} %")


def box_scale_table(scales) -> str:
    """Markdown: per scene and event the exponents against H0 and W over all, the wide (W/H0 >=
    1.5) and the tall (W/H0 <= 0.6) boxes, and the two-length law."""
    out = ["| scene | event | boxes | p_H0 | p_W | rms | two-length a, c, s (rms) |",
           "|---|---|---|---|---|---|---|"]
    for s in map(_d, scales):
        t = s["two_length"]
        law = "—" if t is None else (f"{t['a']:.3f} ± {t['a_err']:.3f}, {t['c']:.3f} ± "
                                     f"{t['c_err']:.3f}, {t['s']:.2f} ± {t['s_err']:.2f} "
                                     f"({100 * t['rms']:.0f} %)")
        for name, f in (("all", s["power_all"]), ("wide", s["power_wide"]), ("tall", s["power_tall"])):
            n = "—" if f is None else f["n_points"]
            out.append(f"| {s['base']} | {s['key']} | {name} ({n}) | " + " | ".join(_fit_text(f))
                       + f" | {law if name == 'all' else ''} |")
    return "\n".join(out)

