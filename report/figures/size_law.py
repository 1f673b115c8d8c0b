"""The size law of the critical strains: one pure figure function and one table, a
:class:`validation.scans.size_law.SizeLaw` (or its ``to_json()`` dict) in.

Figure panels: (a) the strains against 1/m, so that m -> infinity is the left edge: the one-point
vacancy's eps_vanish and eps_split and the perfect lattice's first instability, each size's seeds
as dots and their mean with its error, each event's chosen law solid down to 1/m = 0 (its limit
marked there with its error) and the other laws dotted, eps_rows = sqrt(3) R / H0 dashed, the
crossover m* marked; (b) eps / eps_rows against m, log m, with the chosen laws from their
smallest fitted size and, for a layering law, its limit k with its error as a band.
Strains in percent.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from validation.scans.size_law import eps_rows, law_value  # noqa: E402

from .paper import styled  # noqa: E402

SERIES = (("vanish", "eps_vanish (one-point)", "#1f4fd6", "o"),
          ("split", "eps_split (one-point)", "#2ca02c", "^"),
          ("perfect", "first instability (perfect)", "#d62728", "s"))


def _data(law):
    return law.to_json() if hasattr(law, "to_json") else law


@styled
def fig_size_law(law, title=None) -> Figure:
    """The size-law figure of ``law`` (module docstring)."""
    d = _data(law)
    fig = Figure(figsize=(10.0, 4.2))
    ax, bx = fig.subplots(1, 2)
    ms = sorted({p["m"] for key, *_ in SERIES for p in d[key]["points"]})
    if not ms:
        return None
    grid = 1.0 / np.linspace(1e-4, 1.0 / ms[0], 400)
    rows = np.array([eps_rows(float(m)) for m in grid])
    for key, label, colour, marker in SERIES:
        ev = d[key]
        pts = ev["points"]
        if not pts:
            continue
        m = np.array([p["m"] for p in pts], float)
        mean = np.array([p["mean"] for p in pts])
        err = np.array([p["error"] for p in pts])
        for p in pts:
            ax.plot([1.0 / p["m"]] * len(p["values"]), 100 * np.array(p["values"]), marker, ms=3,
                    color=colour, alpha=0.35, mfc="none")
        ax.errorbar(1.0 / m, 100 * mean, 100 * err, fmt=marker, color=colour, ms=5, capsize=2,
                    label=label)
        er = np.array([eps_rows(float(v)) for v in m])
        bx.errorbar(m, mean / er, err / er, fmt=marker + "-", color=colour, ms=5, capsize=2,
                    label=label)
        for fit in ev["fits"]:
            chosen = fit["form"] == ev["chosen"]
            y = law_value(fit["form"], fit["params"], grid)
            lab = None
            if chosen:
                lab = (f"{label}: {fit['form']} law, m >= {fit['m'][0]}: eps_inf = "
                       f"{100 * fit['eps_inf']:.2f} +- {100 * fit['eps_inf_error']:.2f} %")
                if "a" not in fit["params"]:
                    lab = f"{label}: {fit['form']} law, m >= {fit['m'][0]}: eps_inf = 0 by the form"
            ax.plot(1.0 / grid, 100 * y, color=colour, lw=1.6 if chosen else 0.6,
                    ls="-" if chosen else ":", label=lab)
            if chosen:
                ax.errorbar([0.0], [100 * fit["eps_inf"]], [100 * fit["eps_inf_error"]], fmt="*",
                            color=colour, ms=9, capsize=3)
                big = grid[grid >= fit["m"][0]]
                bx.plot(big, law_value(fit["form"], fit["params"], big)
                        / np.array([eps_rows(float(v)) for v in big]), color=colour, lw=1.2)
                if fit["form"] == "layering":
                    k, dk = fit["params"]["k"], fit["errors"]["k"]
                    bx.axhspan(k - dk, k + dk, color=colour, alpha=0.15, lw=0)
                    bx.axhline(k, color=colour, lw=0.8, ls=":", label=f"k = {k:.3f} +- {dk:.3f}")
    ax.plot(1.0 / grid, 100 * rows, "k--", lw=1, label="eps_rows = sqrt(3) R / H0")
    m_star = d["crossover"]["m_star"]
    if m_star is not None and grid[-1] <= m_star:
        ax.axvline(1.0 / m_star, color="#7f7f7f", lw=0.8, ls="-.",
                   label=f"crossover m* = {m_star:.1f}")
    ax.set_xlim(-0.002, 1.05 / ms[0])
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.set_xlabel("1 / m (m columns, n = m - 1 rows; m -> infinity at 0)")
    ax.set_ylabel("critical strain (%)")
    ax.set_title("(a) critical strains and their laws")
    ax.legend(fontsize=6.5, loc="upper left")
    bx.axhline(1.0, color="k", lw=0.8, ls="--")
    bx.set_xscale("log")
    bx.set_xlabel("m")
    bx.set_ylabel("eps / eps_rows")
    bx.set_title("(b) against the row-squeezing strain")
    bx.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def size_law_table(law) -> list[str]:
    """Markdown lines: per size the seeds' means (error) of the three events, eps_rows, and the
    vacancy's lead over the perfect lattice; then each event's fitted laws."""
    d = _data(law)
    by = {key: {p["m"]: p for p in d[key]["points"]} for key, *_ in SERIES}
    ms = sorted(set().union(*(set(v) for v in by.values())))

    def cell(p):
        return "-" if p is None else (f"{100 * p['mean']:.4f} ({100 * p['error']:.4f}, "
                                      f"{len(p['seeds'])} seeds)")
    out = ["| m | eps_vanish (%) | eps_split (%) | perfect, first instability (%) | eps_rows (%) "
           "| vanish - perfect (%) |", "|---|---|---|---|---|---|"]
    for m in ms:
        v, s, p = (by[k].get(m) for k in ("vanish", "split", "perfect"))
        gap = "-" if v is None or p is None else f"{100 * (v['mean'] - p['mean']):+.4f}"
        out.append(f"| {m} | {cell(v)} | {cell(s)} | {cell(p)} | {100 * eps_rows(float(m)):.4f} "
                   f"| {gap} |")
    out += ["", "| event | law | parameters | eps_inf (%) | rms residual (%) | score |",
            "|---|---|---|---|---|---|"]
    for key, label, *_ in SERIES:
        for f in d[key]["fits"]:
            par = ", ".join(f"{k} = {v:.4g} +- {f['errors'][k]:.2g}" for k, v in f["params"].items())
            mark = " (chosen)" if f["form"] == d[key]["chosen"] else ""
            score = "-" if f["score"] is None else f"{f['score']:.3g}"
            out.append(f"| {label} | {f['form']}{mark} | {par} | {100 * f['eps_inf']:.3f} +- "
                       f"{100 * f['eps_inf_error']:.3f} | {100 * f['rms_residual']:.4f} | {score} |")
    out += ["", "Local exponents p = -d ln eps / d ln m between consecutive sizes:", ""]
    for key, label, *_ in SERIES:
        lp = d[key].get("local_p") or []
        out.append(f"- {label}: " + ", ".join(f"{p:.3f} (m ~ {m:.0f})" for m, p in lp))
    return out
