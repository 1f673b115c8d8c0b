"""The words validation's layers share, each defined once: the events a sweep is read for, the
minimizers, the special points of the branch study, the paper's push and its "about", the
bisection resolution and the columns of the claims table.

Light on purpose (only sim.scene, which imports numpy alone): the command line reads it before
any work.
"""
from __future__ import annotations

from sim.scene import MINIMIZERS  # noqa: F401 (the minimizers a scene may ask for, sim.scene)

#: the bracketed events of a sweep, in the order they happen (validation.analysis.critical)
EVENTS = ("symmetry_break", "split", "vanish", "instability")
#: the events a scan table's row keeps, by their field names (eps_<event>)
EVENT_KEYS = ("eps_symmetry_break", "eps_split", "eps_vanish")
#: the special points of a scene's branches (validation.branches): the fold that ends the stable
#: path, the pitchfork where the mirror symmetry is lost, the fold of the symmetric branch
SPECIAL_POINTS = ("fold_stable", "pitchfork", "fold_symmetric")
#: the paper's push, its strain resolution (Table 1; each push within 1 %)
PAPER_PUSH = 0.01
#: "about x %" read as x within 10 % of itself (the paper quotes one or two digits)
ABOUT_RTOL = 0.10
#: the columns of the claims table (validation.paper.claims; also the scans' and the size law's)
CLAIM_COLUMNS = ("claim", "paper", "theory", "suite", "bracket_or_error", "verdict", "reason",
                 "reproduced_by")
#: default bisection resolution, in strain
DEFAULT_RESOLUTION = 1e-4
#: Bisection resolution of the critical strains: at least 1e-9 (the strain of a push is exact to
#: ~1e-15, and each halving costs a relaxation), at most 1e-2 (coarser than a push: no bisection).
RESOLUTION_RANGE = (1e-9, 1e-2)


def about(paper: float, value) -> bool:
    """Whether ``value`` is "about" the paper's ``paper``: within ABOUT_RTOL of it.

    >>> about(0.06, 0.065), about(0.06, 0.067), about(0.06, None)
    (True, False, False)
    """
    return value is not None and abs(value - paper) <= ABOUT_RTOL * paper


def check_resolution(value, name="resolution") -> float:
    """``value`` as a float if it is a strain in RESOLUTION_RANGE, else a ValueError naming ``name``."""
    lo, hi = RESOLUTION_RANGE
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and lo <= value <= hi
    if not ok:
        raise ValueError(f"{name} must be a bisection resolution in strain in [{lo:g}, {hi:g}], "
                         f"got {value!r}")
    return float(value)
