"""The bisection resolution of the critical strains: its default and its valid range, in one place
(light: the command line reads it without loading the relaxer)."""

#: default bisection resolution, in strain
DEFAULT_RESOLUTION = 1e-4
#: Bisection resolution of the critical strains: at least 1e-9 (the strain of a push is exact to
#: ~1e-15, and each halving costs a relaxation), at most 1e-2 (coarser than a push: no bisection).
RESOLUTION_RANGE = (1e-9, 1e-2)


def check_resolution(value, name="resolution") -> float:
    """``value`` as a float if it is a strain in RESOLUTION_RANGE, else a ValueError naming ``name``."""
    lo, hi = RESOLUTION_RANGE
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and lo <= value <= hi
    if not ok:
        raise ValueError(f"{name} must be a bisection resolution in strain in [{lo:g}, {hi:g}], "
                         f"got {value!r}")
    return float(value)
