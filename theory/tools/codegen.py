"""The one code-generation helper: a sympy expression becomes a vectorized numpy function.

``numeric(expr_fn, args)`` calls ``expr_fn()`` (a zero-argument function returning a sympy scalar or
Matrix), lambdifies it over the symbols ``args`` with ``modules='numpy'`` and caches the result, so
each formula is compiled once per process. The returned function broadcasts its array arguments like
numpy does and returns an array of shape ``broadcast(args) + expr.shape`` (``expr.shape`` is dropped
for a scalar expression). Every entry is broadcast, so constant entries of a Matrix come back as full
arrays too.

``printed(expr, args, name)`` gives the same lambdified function as Python source (for the on-disk
cache of :mod:`theory.compiled`) and ``vectorize`` wraps a function of that source like ``numeric``
does. sympy is imported only when an expression is lambdified, so loading printed code needs none.
"""
from __future__ import annotations

import functools
import inspect
from typing import Callable, Sequence

import numpy as np


def _lambdify(expr, args):
    """(lambdified function returning the list of entries, shape) of a sympy scalar or Matrix."""
    import sympy as sp
    if isinstance(expr, sp.MatrixBase):
        shape = tuple(expr.shape)
        entries = list(expr)
    else:
        shape = ()
        entries = [sp.sympify(expr)]
    free = set().union(*(e.free_symbols for e in entries))
    missing = free - set(args)
    if missing:
        raise ValueError(f"missing {sorted(map(str, missing))}")
    return sp.lambdify(args, entries, modules="numpy", cse=True), shape


@functools.lru_cache(maxsize=None)
def _compiled(expr_fn: Callable, args: tuple):
    try:
        return _lambdify(expr_fn(), args)
    except ValueError as exc:
        raise ValueError(f"args must include every free symbol of {expr_fn.__name__}(); {exc}") from None


def printed(expr, args: Sequence, name: str) -> tuple[str, set[str], tuple[int, ...]]:
    """(source of ``def name(*args)``, the numpy names it uses, shape) of the lambdified ``expr``.

    The source is exactly what ``numeric`` runs, so its numbers are bit for bit the same.

    >>> import sympy as sp
    >>> t = sp.Symbol('t')
    >>> src, names, shape = printed(sp.Matrix([[sp.cos(t), 1]]), (t,), 'f')
    >>> src.splitlines()[0], sorted(names), shape
    ('def f(t):', ['cos'], (1, 2))
    """
    import numpy
    fn, shape = _lambdify(expr, tuple(args))
    source = inspect.getsource(fn).replace(f"def {fn.__name__}(", f"def {name}(", 1)
    names = set()
    for used in fn.__code__.co_names:
        if used not in fn.__globals__:      # a builtin
            continue
        if used != "numpy" and getattr(numpy, used, None) is not fn.__globals__[used]:
            raise ValueError(f"{name}: the printed code uses {used!r}, which is not a numpy name")
        names.add(used)
    return source, names, shape


def vectorize(fn: Callable, arg_names: Sequence[str], shape: tuple[int, ...], name: str):
    """``fn`` (a lambdified function returning its entries as a list) broadcast over numpy arrays,
    returning shape ``broadcast(args) + shape``."""
    arg_names = tuple(arg_names)

    def evaluate(*values):
        if len(values) != len(arg_names):
            raise ValueError(f"expected {len(arg_names)} arguments {arg_names}, got {len(values)}")
        arrays = [np.asarray(v, dtype=np.float64) for v in values]
        out = fn(*arrays)
        out = np.broadcast_arrays(*arrays, *[np.asarray(o, dtype=np.float64) for o in out])[len(arrays):]
        stacked = np.stack(out, axis=-1)
        return stacked.reshape(stacked.shape[:-1] + shape)

    evaluate.__name__ = f"numeric_{name}"
    evaluate.__doc__ = f"Numeric {name}() over {arg_names} (see theory.tools.codegen)."
    return evaluate


def numeric(expr_fn: Callable, args: Sequence) -> Callable[..., np.ndarray]:
    """Vectorized float64 numpy function of ``expr_fn()`` over the symbols ``args`` (cached).

    Parameters
    ----------
    expr_fn : zero-argument callable returning a sympy expression or Matrix (one ``*_expr`` function).
    args : the symbols, in call order; must cover every free symbol of the expression.

    Returns
    -------
    function ``g(*arrays) -> ndarray`` of shape ``np.broadcast_shapes(*arrays) + expr.shape``.

    >>> import sympy as sp
    >>> t = sp.Symbol('t')
    >>> def square_expr():
    ...     return sp.Matrix([[t**2, 1]])
    >>> numeric(square_expr, (t,))([1.0, 2.0, 3.0]).tolist()
    [[[1.0, 1.0]], [[4.0, 1.0]], [[9.0, 1.0]]]
    """
    return _numeric(expr_fn, tuple(args))


@functools.lru_cache(maxsize=None)
def _numeric(expr_fn, args):
    fn, shape = _compiled(expr_fn, args)
    return vectorize(fn, tuple(map(str, args)), shape, expr_fn.__name__)
