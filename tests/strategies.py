"""Hypothesis strategies shared by the theory tests."""
from hypothesis import strategies as st

#: below this magnitude a drawn load is taken as 0: the closed forms multiply the load by factors
#: down to (a / r)^4 ~ 1e-7 and, in sympy's evaluation, by squares of it, so a load near 1e-305
#: underflows into subnormals midway and loses digits (a float-range artefact, not physics;
#: hypothesis found p2 = 1.8e-305 for Kirsch and a subnormal P for the uniform state)
TINY_LOAD = 1e-100


def loads(lo: float, hi: float):
    """Finite loads in [lo, hi], with magnitudes below TINY_LOAD drawn as 0."""
    return st.floats(lo, hi, allow_subnormal=False).map(lambda p: 0.0 if abs(p) < TINY_LOAD else p)
