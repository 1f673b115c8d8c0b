"""The readings of the paper's relaxation a scene may choose (issue 26): how the piston is
pushed and the order of the steepest descent's individual sweep, with the check of a scene's
choice (:func:`check_readings`, called by :class:`sim.scene.Scene`)."""
from __future__ import annotations

#: how the piston is pushed: every y rescaled by H_new / H_old, the particles with it ("affine",
#: today's default), or only the piston moves and the particles stay where the last relaxation
#: left them ("piston", the paper's words: "the piston is pushed downward by a small displacement
#: at each time, and the system is then relaxed")
PUSHES = ("affine", "piston")
#: the order of the steepest descent's individual (Gauss-Seidel) sweep (sim.minimizers.descent):
#: particle index order (rows from the floor up, left to right: mirror-asymmetric), its reverse,
#: a seeded random permutation drawn anew for every sweep, or no individual sweep ("collective":
#: every particle moves at once, which keeps an exact mirror symmetry to round-off)
SD_ORDERS = ("index", "reversed", "random", "collective")


def check_readings(push, sd_order, predictor, minimizer) -> None:
    """A ValueError naming the field and its valid values unless ``push`` and ``sd_order`` are
    valid and fit the scene's ``predictor`` and ``minimizer``."""
    if push not in PUSHES:
        raise ValueError(f"push must be one of {PUSHES}, got {push!r}")
    if push == "piston" and predictor != "affine":
        raise ValueError(f"push: \"piston\" starts each relaxation where the last one ended, so "
                         f"it takes no predictor; set predictor = \"affine\" (the default), got "
                         f"predictor {predictor!r}")
    if sd_order not in SD_ORDERS:
        raise ValueError(f"sd_order must be one of {SD_ORDERS}, got {sd_order!r}")
    if sd_order != "index" and minimizer != "sd":
        raise ValueError(f"sd_order: set only with minimizer = \"sd\" (the order of its "
                         f"individual sweep), got minimizer {minimizer!r}")
