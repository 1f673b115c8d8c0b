"""The sympy symbols shared by every expression of ``theory`` (created once, here).

Assumptions are kept minimal and physical: lengths are positive, angles, loads, stresses and the
Poisson ratio are real. Symbols with the same name but different assumptions are different objects in
sympy, so every module takes its symbols from this one place.
"""
from __future__ import annotations

import sympy as sp

# geometry
r, a = sp.symbols("r a", positive=True)          # polar radius, hole radius (or lattice spacing)
x, y = sp.symbols("x y", real=True)              # Cartesian coordinates, origin at the hole centre
theta = sp.Symbol("theta", real=True)            # polar angle from the x axis
phi = sp.Symbol("phi", real=True)                # angle of the Burgers vector from the x axis

# loads and materials
P, P1, P2 = sp.symbols("P P_1 P_2", real=True)   # compressions per unit length (P > 0 compresses)
nu = sp.Symbol("nu", real=True)                  # 2D Poisson ratio
E = sp.Symbol("E", positive=True)                # 2D Young's modulus
mu = sp.Symbol("mu", positive=True)              # shear modulus

# dislocations
b, h = sp.symbols("b h", positive=True)          # Burgers vector length, dipole height
bx, by = sp.symbols("b_x b_y", real=True)        # Burgers vector components

# a general (not necessarily symmetric) 2x2 stress
sxx, sxy, syx, syy = sp.symbols("sigma_xx sigma_xy sigma_yx sigma_yy", real=True)

# lattice: one bond's force f (> 0 repulsive) and stiffness k = -dF/dr; per-bond versions
k, f = sp.symbols("k f", real=True)
k_b = sp.symbols("k_0 k_1 k_2", real=True)
f_b = sp.symbols("f_0 f_1 f_2", real=True)
# current lattice vectors e1 = (e1x, e1y), e2 = (e2x, e2y); bonds e1, e2, e2 - e1
e1x, e1y, e2x, e2y = sp.symbols("e_1x e_1y e_2x e_2y", real=True)
# displacement gradient H_kl = d u_k / d x_l of the homogeneous increment
hxx, hxy, hyx, hyy = sp.symbols("H_xx H_xy H_yx H_yy", real=True)

# Hertz-type pair law V = c delta^alpha; contact distance d0 = 2R; bond strain eps_b = delta / d0
c, delta, alpha = sp.symbols("c delta alpha", positive=True)
d0 = sp.Symbol("d_0", positive=True)
eps_b = sp.Symbol("epsilon_b", nonnegative=True)

# placeholders of the isotropic projection: 2D bulk and shear moduli of a tangent
K_t, mu_t = sp.symbols("K mu_t", real=True)
