"""Guards on a scene's events: the order the physics imposes, and which event a claim reads.

The dislocations of a vacancy split (``eps_split``) before the vacancy vanishes (``eps_vanish``):
after the vanishing there is no pair left to split. A split bracketed wholly after the vanishing
(seen at m = 12, seeds 0 and 1: 9.897 % after 9.866 %) is the topology reading a healing square
belt as a split; it is flagged (:func:`order_flags`) and a claim of eps_c reads the event that is
defined, the vanishing (:func:`critical_event`).
"""
from __future__ import annotations

#: (earlier, later): pairs of events that must come in this order when both are seen
ORDER = (("split", "vanish"),)


def out_of_order(r, earlier: str, later: str) -> bool:
    """Whether event ``earlier`` of the analysis ``r`` (SceneAnalysis) is bracketed wholly after
    event ``later`` (both seen)."""
    a, b = r.event_value(earlier), r.event_value(later)
    return a is not None and b is not None and a.bracket[0] > b.bracket[1]


def order_flags(r) -> list[str]:
    """One line per pair of :data:`ORDER` that ``r``'s events break (none when in order)."""
    out = []
    for first, then in ORDER:
        if out_of_order(r, first, then):
            a, b = r.event_value(first), r.event_value(then)
            out.append(f"out of order: eps_{first} = {100 * a.value:.3f} % comes after eps_{then} = "
                       f"{100 * b.value:.3f} % (nothing is left to {first} once the vacancy "
                       f"vanished): eps_{first} is not defined here, eps_{then} is used for eps_c")
    return out


def critical_event(r, key: str = "eps_split") -> tuple:
    """(key used, its EventValue or None): the event a claim of eps_c reads, ``key`` unless its
    event is out of order (:data:`ORDER`), then the one it must precede."""
    name = key.removeprefix("eps_")
    for first, then in ORDER:
        if first == name and out_of_order(r, first, then):
            return f"eps_{then}", r.event_value(then)
    return key, r.event_value(name)
