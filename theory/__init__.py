"""vacfrac.theory: the continuum and lattice theory of the paper, symbolic first.

Every formula is one sympy expression built by one ``*_expr()`` function (cached); numbers come from
one code-generation helper, :func:`theory.codegen.numeric`. Stresses are tension-positive; the load
P > 0 is a compression. This package imports only sympy, numpy and the standard library.

Modules: ``symbols`` (the shared sympy symbols), ``codegen`` (expr -> vectorized numpy),
``checks`` (input validation), ``frames`` (rotation of 2x2 tensors), ``uniform`` (compressed box),
``kirsch`` (hole in a biaxially loaded plate), ``glide`` (glide frame and Peach-Koehler force),
``passing`` (resolved shear, passing stress and strain), ``lattice_moduli`` (elastic constants of the
triangular contact lattice from the lattice sum), ``compressed_lattice`` (Hertz contacts, nu_eff of
the pre-compressed lattice), ``roots`` (fixed points by grid scan and bisection), ``closed_forms``
(the simplified closed forms the summary quotes), ``compiled`` (the summary's numeric code and closed
forms cached on disk, so it runs without sympy), ``summary`` (the numbers the report quotes).
"""


import importlib as _importlib

#: the public names of the package and the module each comes from (imported on first use, so
#: that importing the package loads no heavy dependency; PEP 562)
_WHERE = {
    "theory_numbers": ".summary",
    "format_table": ".summary",
    "passing_strain": ".passing",
    "passing_stress_over_mu": ".passing",
    "critical_pressure_over_E": ".passing",
    "kirsch_polar": ".kirsch",
    "kirsch_cartesian": ".kirsch",
    "rotate_stress": ".glide",
}
__all__ = sorted(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(_importlib.import_module(_WHERE[name], __name__), name)
