"""Numerical continuation of F(x, p) = 0 and its bifurcations, generic (nothing here knows about
particles): :mod:`.base` the system, its points and the corrector; :mod:`.singular` the location of
singular points by the minimally augmented system; :mod:`.stepper` marching along a branch.
The names users need are imported here."""
from .base import (BlockFactor, Branch, Point, SymmetricLDL, System, check_step, corrector, morse_index,
                   make_point, max_abs, newton_fixed)
from .singular import Special, bordered_test, fold_between, locate_singular, refine_zero
from .stepper import continue_branch, march, point_at

__all__ = ["BlockFactor", "Branch", "Point", "Special", "SymmetricLDL", "System", "bordered_test",
           "check_step", "continue_branch", "corrector", "fold_between", "locate_singular",
           "make_point", "march", "max_abs", "morse_index", "newton_fixed", "point_at", "refine_zero"]
