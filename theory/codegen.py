"""The one code-generation helper: a sympy expression becomes a vectorized numpy function.

``numeric(expr_fn, args)`` calls ``expr_fn()`` (a zero-argument function returning a sympy scalar or
Matrix), lambdifies it over the symbols ``args`` with ``modules='numpy'`` and caches the result, so
each formula is compiled once per process. The returned function broadcasts its array arguments like
numpy does and returns an array of shape ``broadcast(args) + expr.shape`` (``expr.shape`` is dropped
for a scalar expression). Every entry is broadcast, so constant entries of a Matrix come back as full
arrays too.
"""
from __future__ import annotations

import functools
from typing import Callable, Sequence

import numpy as np
import sympy as sp


@functools.lru_cache(maxsize=None)
def _compiled(expr_fn: Callable[[], sp.Basic], args: tuple[sp.Symbol, ...]):
    expr = expr_fn()
    if isinstance(expr, sp.MatrixBase):
        shape = tuple(expr.shape)
        entries = list(expr)
    else:
        shape = ()
        entries = [sp.sympify(expr)]
    free = set().union(*(e.free_symbols for e in entries))
    missing = free - set(args)
    if missing:
        raise ValueError(f"args must include every free symbol of {expr_fn.__name__}(); missing "
                         f"{sorted(map(str, missing))}")
    fn = sp.lambdify(args, entries, modules="numpy", cse=True)
    return fn, shape


def numeric(expr_fn: Callable[[], sp.Basic], args: Sequence[sp.Symbol]) -> Callable[..., np.ndarray]:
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

    def evaluate(*values):
        if len(values) != len(args):
            raise ValueError(f"expected {len(args)} arguments {tuple(map(str, args))}, got {len(values)}")
        arrays = [np.asarray(v, dtype=np.float64) for v in values]
        out = fn(*arrays)
        out = np.broadcast_arrays(*arrays, *[np.asarray(o, dtype=np.float64) for o in out])[len(arrays):]
        stacked = np.stack(out, axis=-1)
        return stacked.reshape(stacked.shape[:-1] + shape)

    evaluate.__name__ = f"numeric_{expr_fn.__name__}"
    evaluate.__doc__ = f"Numeric {expr_fn.__name__}() over {tuple(map(str, args))} (see theory.codegen)."
    return evaluate
