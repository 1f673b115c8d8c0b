"""What a speed target would take, from the per-push times of ``vacfrac bench slide``.

Each size of slide.json has both kinds of the suite's sweep timed push by push (Newton alone and
``fire_through``) and the fastest converging peer setting timed in the same run. The target
ratio (TARGET, 10x) turns the peer's time into a budget for the suite's whole sweep. Against it:

best
    each push at the faster of the two kinds, summed: what choosing the kind per push, knowing
    the answer, would give (``best_ratio``: the peer's time over it).
floor
    every push as fast as the fastest push of the sweep at its best (``pushes`` times it): a
    sweep with no hard push at all, each push still relaxed and its minimum certified by one
    Cholesky; ``floor_share`` is its part of the budget.
over_budget
    the fewest of the slowest pushes, each at its best, whose times alone exceed the budget (their
    strains; empty when no such set leaves the rest of the sweep anything: when even all pushes
    together fit, or the excess is spread over the sweep rather than in a few hard pushes, i.e.
    more than half the pushes are needed).
per_push_ratio
    where the peer's run recorded its per-push times: the peer's time of each push over the
    suite's best of that push; ``under_target``: the pushes below the target, as (strain, ratio),
    the lowest ratio first.

A row without a peer timed in the same run has no budget (None).
"""
from __future__ import annotations

from dataclasses import dataclass

from ...record import Record

#: the speed ratio over the fastest converging peer that the suite is to reach at every size
TARGET = 10.0


@dataclass(frozen=True)
class Budget(Record):
    """A size's sweep against the budget ``budget_s`` = peer_s / target (module docstring); times in
    seconds, ``over_budget_strains`` as fractions (0.006 = 0.6 %)."""

    TUPLES = ("over_budget_strains", "per_push_ratio", "under_target")

    m: int
    N: int
    strain_max: float
    pushes: int
    target: float
    peer_label: str
    peer_s: float
    budget_s: float
    best_s: float
    best_ratio: float
    floor_s: float
    floor_share: float
    over_budget_strains: tuple
    over_budget_s: float
    per_push_ratio: tuple | None = None
    under_target: tuple = ()

    @property
    def met(self) -> bool:
        return self.best_s <= self.budget_s


def budget(row: dict, target: float = TARGET) -> Budget | None:
    """The :class:`Budget` of one row of slide.json (validation.bench.peers.slide), None without a
    converged peer timed in the same run."""
    p = row.get("peer_in_run")
    if not p or p.get("wall_s_median") is None or not p.get("all_converged", True):
        return None
    best = [min(a, b) for a, b in zip(row["per_push_default_s"], row["per_push_slide_s"])]
    peer_s = float(p["wall_s_median"])
    cap = peer_s / target
    total = sum(best)
    slowest = sorted(range(len(best)), key=lambda i: best[i], reverse=True)
    over, acc = [], 0.0
    for i in slowest:
        if acc > cap:
            break
        over.append(i)
        acc += best[i]
    if acc <= cap or len(over) > len(best) // 2:
        over, acc = [], 0.0
    floor = len(best) * min(best)
    ratio, under = None, ()
    peer_push = p.get("per_push_s")
    if peer_push and len(peer_push) == len(best):
        ratio = tuple(a / b for a, b in zip(peer_push, best))
        under = tuple(sorted(((e, q) for e, q in zip(row["strains"], ratio) if q < target),
                             key=lambda u: u[1]))
    return Budget(row["m"], row["N"], row["strain_max"], len(best), target, p["label"], peer_s,
                  cap, total, peer_s / total, floor, floor / cap,
                  tuple(row["strains"][i] for i in sorted(over)), acc, ratio, under)
