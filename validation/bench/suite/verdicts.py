"""Verdicts read off the benchmark files: which minimizer setting is the default and why (from
accuracy.json), and whether the main sweep meets its run-time target (from sweep.json). Frozen
records with ``to_json``; the report renders them."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ...record import Record

#: the main sweep's run-time target, seconds on one core (ten times faster than LAMMPS FIRE's ~0.9 s)
SWEEP_TARGET_S = 0.09
#: the two measured Newton rows around the default tolerance tol_abs = 1e-9 E R
DEFAULT_BRACKET = ("newton tol_abs=1e-08 verified", "newton tol_abs=1e-10 verified")


@dataclass(frozen=True)
class DefaultSetting(Record):
    """The default (Newton, tol_abs = 1e-9, verified) between the accuracy rows ``lo`` (1e-8) and
    ``hi`` (1e-10): ``extra_time`` = hi / lo run time - 1, ``vanish_unchanged`` (the same eps_vanish
    in both); ``fastest_other`` the quickest non-Newton row within ten times hi's energy error
    (None if none) and its time ratio to hi; ``saddles`` = (fewest, most, the row with most) of the
    states the unverified rows leave on saddles (None if none do)."""

    TUPLES = ("saddles",)

    lo: dict
    hi: dict
    extra_time: float
    vanish_unchanged: bool
    fastest_other: dict | None
    fastest_ratio: float | None
    saddles: tuple | None


def default_setting(entries) -> DefaultSetting | None:
    """The :class:`DefaultSetting` of accuracy.json's entries; None without the two Newton rows."""
    def find(label):
        return next((e for e in entries if e.get("label") == label), None)
    lo, hi = (find(label) for label in DEFAULT_BRACKET)
    if not (lo and hi):
        return None
    err = hi.get("energy_rel_error_max")
    others = [e for e in entries if not str(e.get("label", "")).startswith("newton")
              and e.get("energy_rel_error_max") is not None and err is not None
              and e["energy_rel_error_max"] <= max(err, 1e-300) * 10]
    best = min(others, key=lambda e: e.get("wall_s_median") or math.inf) if others else None
    unverified = [e for e in entries if "verified" not in str(e.get("label", ""))
                  and (e.get("n_not_minima") or 0) > 0]
    worst = max(unverified, key=lambda e: e.get("n_not_minima") or 0) if unverified else None
    return DefaultSetting(
        lo=lo, hi=hi, extra_time=hi["wall_s_median"] / lo["wall_s_median"] - 1,
        vanish_unchanged=lo.get("eps_vanish") == hi.get("eps_vanish"), fastest_other=best,
        fastest_ratio=None if best is None else best["wall_s_median"] / hi["wall_s_median"],
        saddles=None if worst is None else (min(e["n_not_minima"] for e in unverified),
                                            worst["n_not_minima"], worst["label"]))


@dataclass(frozen=True)
class SweepTarget(Record):
    """The verified main sweep on one BLAS thread (``wall_s``) against SWEEP_TARGET_S; ``met`` also
    needs every state a verified minimum."""

    wall_s: float
    target_s: float
    met: bool


def sweep_target(sweep) -> SweepTarget | None:
    """The :class:`SweepTarget` of sweep.json (validation.bench.records.SweepSet: its
    ``verify_blas_1`` run), or None without that run."""
    ver = sweep.runs.get("verify_blas_1")
    if ver is None:
        return None
    t = ver.wall_s_median
    return SweepTarget(t, SWEEP_TARGET_S, bool(t < SWEEP_TARGET_S and ver.all_minima))
