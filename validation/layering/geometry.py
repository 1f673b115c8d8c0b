"""The layering geometry of the vanishing: how far the piston has moved when the dislocations
vanish, against the strain at which one row fewer fits the box stress-free.

With n rows the stress-free height is H0 = 2 R + (n - 1) sqrt(3) R; n - 1 rows fit when the piston
has come down by sqrt(3) R, at eps_rows = sqrt(3) R / H0. A size-independent critical strain keeps
eps_vanish constant over sizes; a geometric (layering) one keeps eps_vanish / eps_rows constant.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..record import Record


@dataclass(frozen=True)
class Layering(Record):
    """``H0`` (R), ``eps_rows`` (exact), and at the vanishing (None if it is not seen) the piston
    displacement ``displacement`` = eps_vanish H0 (R) and ``ratio`` = eps_vanish / eps_rows, each
    with half its bisection bracket as error."""

    H0: float
    eps_rows: float
    displacement: float | None
    displacement_err: float | None
    ratio: float | None
    ratio_err: float | None


def row_geometry(R: float, n: int) -> tuple[float, float]:
    """(H0, eps_rows) of a box of n rows of particles of radius R."""
    H0 = 2.0 * R + (n - 1) * math.sqrt(3.0) * R
    return H0, math.sqrt(3.0) * R / H0


def layering(result) -> Layering:
    """The :class:`Layering` of an analysis result."""
    H0, e_rows = row_geometry(result.scene["R"], result.scene["n"])
    va = result.eps_vanish
    if not va:
        return Layering(H0, e_rows, None, None, None, None)
    half = 0.5 * (va.bracket[1] - va.bracket[0])
    return Layering(H0, e_rows, va.value * H0, half * H0, va.value / e_rows, half / e_rows)
