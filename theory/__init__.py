"""vacfrac.theory: the continuum and lattice theory of the paper, symbolic first.

Every formula is one sympy expression built by one ``*_expr()`` function (cached); numbers come from
one code-generation helper, :func:`theory.tools.codegen.numeric`. Stresses are tension-positive; the
load P > 0 is a compression. This package imports only sympy, numpy and the standard library.

Subpackages, each importing only those before it:

- ``tools``: ``symbols`` (the shared sympy symbols), ``codegen`` (expr -> vectorized numpy),
  ``checks`` (input validation), ``frames`` (rotation of 2x2 tensors), ``roots`` (fixed points by
  grid scan and bisection);
- ``isotropic``: ``uniform`` (the compressed box), ``kirsch`` (hole in a biaxially loaded plate);
- ``dislocation``: ``glide`` (glide frame and Peach-Koehler force), ``passing`` (resolved shear,
  passing stress and strain of the vacancy's dislocation pair);
- ``lattice``: ``lattice_moduli`` (elastic constants of the triangular contact lattice from the
  lattice sum), ``compressed_lattice`` (Hertz contacts, nu_eff of the pre-compressed lattice),
  ``stiffness`` (the in-plane stiffness, Voigt form), ``anisotropic`` (Lekhnitskii's hole in an
  anisotropic solid), ``anisotropic_glide`` (its glide force and passing estimate).

On top, the numbers the report quotes: ``closed_forms`` (the simplified closed forms the summary
quotes), ``compiled`` (the summary's numeric code and closed forms cached on disk, so it runs
without sympy), ``summary`` (the numbers the report quotes), ``anisotropic_summary`` (the same for
a given orthotropic stiffness, ``vacfrac theory --moduli``).
"""


import importlib as _importlib

#: the public names of the package and the module each comes from (imported on first use, so
#: that importing the package loads no heavy dependency; PEP 562)
_WHERE = {
    "theory_numbers": ".summary",
    "format_table": ".summary",
    "passing_strain": ".dislocation.passing",
    "passing_stress_over_mu": ".dislocation.passing",
    "critical_pressure_over_E": ".dislocation.passing",
    "kirsch_polar": ".isotropic.kirsch",
    "kirsch_cartesian": ".isotropic.kirsch",
    "rotate_stress": ".dislocation.glide",
}
__all__ = sorted(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(_importlib.import_module(_WHERE[name], __name__), name)
