"""Rotation of 2x2 tensors between Cartesian frames (one place for the formula).

A frame rotated by angle t has unit vectors e_x' = (cos t, sin t) and e_y' = (-sin t, cos t)
(e_y' is e_x' turned by +pi/2). With Q(t) the matrix whose rows are e_x', e_y', a tensor's
components in the rotated frame are sigma' = Q sigma Q^T. The polar basis (e_r, e_theta) at angle
theta is the frame rotated by theta.
"""
from __future__ import annotations

import sympy as sp


def rotation_matrix_expr(t) -> sp.Matrix:
    """Q(t), rows e_x' = (cos t, sin t), e_y' = (-sin t, cos t)."""
    return sp.Matrix([[sp.cos(t), sp.sin(t)], [-sp.sin(t), sp.cos(t)]])


def rotate_tensor_expr(tensor: sp.Matrix, t) -> sp.Matrix:
    """Components Q(t) T Q(t)^T of the 2x2 tensor T in the frame rotated by t.

    >>> import sympy as sp
    >>> rotate_tensor_expr(sp.Matrix([[1, 0], [0, 0]]), sp.pi / 2)
    Matrix([
    [0, 0],
    [0, 1]])
    """
    Q = rotation_matrix_expr(t)
    return Q * tensor * Q.T
