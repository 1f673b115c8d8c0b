"""Named tolerances of the test suite, each with the reason for its value (append-only)."""

# --- sim.contact / sim.neighbours / sim.forcefield (tests/test_contact.py, test_neighbours.py,
# --- test_forcefield.py) ---------------------------------------------------------------------
#: Hand-written contact-law derivatives against sympy's exact derivatives (the STYLE.md standard for
#: a kernel with its derivatives side by side; the kernel does one power and two products).
CONTACT_SYMPY_RTOL = 1e-10
#: Central-difference step (units of R) for the force-field derivative tests. The truncation error
#: is h^2 U'''/6 with U''' ~ c delta^(alpha - 3) <= ~1e2 for gaps >= FF_FD_CONTACT_GAP, and the
#: round-off is eps |U| / h ~ 1e-10: both far below FF_FD_RTOL.
FF_FD_STEP = 1e-6
#: Configurations for finite differences keep every pair and wall at least this far (units of R)
#: from the contact distance, where the third derivative of U is singular for alpha < 3.
FF_FD_CONTACT_GAP = 1e-4
#: |(-grad U)_FD - f| and |(grad f)_FD + Hessian|, relative to max(1, largest entry): the error
#: budget of FF_FD_STEP (~1e-10) with a safety factor of ~1e3.
FF_FD_RTOL = 1e-7
#: Two evaluations of the same sums in a different order (particle permutation, mirror image,
#: numpy reference against the jitted loop): a few ulps per term times the number of terms.
FF_SUM_ORDER_RTOL = 1e-12
#: Perfect lattice at H0: the diagonal contacts sit at 2R and the top row at R from the piston only
#: to the rounding of sqrt(3) and of y_k = R + k sqrt(3) R, so overlaps of a few ulps of the box
#: size remain (measured up to ~2e-15 for H0 ~ 33, i.e. ~0.3 ulp(H0)). Bound: 16 ulps of max(W, H0);
#: energy and forces are then bounded by the power law at that overlap.
LATTICE_ROUNDOFF_ULPS = 16
#: A lattice contact: pair distance r <= 2R (1 + LATTICE_CONTACT_REL) (the spec's 1e-9 margin).
LATTICE_CONTACT_REL = 1e-9
#: Newton-polished equilibrium used for the equilibrium virial identity: max |f| after polishing
#: (Newton converges quadratically, so this is round-off of forces ~1e-2 over ~30 contacts).
FF_EQUILIBRIUM_FMAX = 1e-12

# --- validation.analysis.defects / validation.analysis.order (tests/test_defects.py) ---
# A planted Volterra edge dislocation (isotropic field, |b| = 2R): the circuit edges around the
# 5-7 core are strained by ~b/(2 pi r) ~ 10 %, so the local mean bond (|b| found) is ~2 % short.
BURGERS_MAGNITUDE_RTOL = 0.10
# Direction of b: the circuit's local lattice is rotated by the core's rotation field (~2 deg seen).
BURGERS_ANGLE_TOL_DEG = 10.0
# The 5-7 midpoint of a planted dislocation lies within one bond of the core point (1.1 R seen);
# allow 1.5 spacings (3 R).
DISLOCATION_CORE_RADIUS = 3.0
# The defects of an (unrelaxed) vacancy sit on its first shell: within 2 spacings (4 R).
VACANCY_DEFECT_RADIUS = 4.0
# Random jitter (uniform, per coordinate, units of R) a triangular lattice must survive without a
# defect: Delaunay flips need the 60-degree rhombi to approach a square, ~0.3 R of displacement.
JITTER_DEFECT_FREE = 0.1
# Gauss-Bonnet sum of the unrounded vertex charges: exact up to floating-point summation.
CHARGE_SUM_ATOL = 1e-9
# psi4 / psi6 of perfect square and triangular neighbourhoods: exact up to rounding.
BOND_ORDER_ATOL = 1e-12

# --- theory (tests/test_theory_*.py) -----------------------------------------------------------
#: Lambdified numpy formulas against the same sympy expression evaluated at 30 digits (STYLE.md:
#: "a hand-written fast version must match sympy to 1e-12"); the formulas are a few dozen flops.
THEORY_SYMPY_RTOL = 1e-12
#: Absolute floor for the same comparison, relative to the scale of the inputs (|P1| + |P2| for
#: Kirsch, |sigma| |b| for Peach-Koehler): entries that vanish by cancellation (sigma_rr at r = a,
#: sigma_x'y' of an isotropic stress) carry round-off of a few ulps of the terms that cancel.
THEORY_SYMPY_ATOL_SCALE = 1e-13
#: Identities of the numeric functions (trace/determinant under rotation, linearity of the
#: Peach-Koehler force, Cartesian == rotated polar Kirsch): a handful of roundings of O(1) terms.
THEORY_IDENTITY_RTOL = 1e-12
#: Central-difference step on the displacement gradient for the lattice tangent check, and the
#: tolerance: truncation h^2 sigma''' / 6 ~ 1e-12, round-off eps |sigma| / h ~ 1e-10 (relative).
LATTICE_FD_STEP = 1e-6
LATTICE_FD_RTOL = 1e-7
#: Bisection tolerance of theory.lattice.compressed_lattice.self_consistent_passing_strain (its default).
SELF_CONSISTENT_ATOL = 1e-10

# --- sim.minimizers.minimize / sim.protocol (tests/sim/minimizers/test_minimize.py, tests/sim/test_protocol.py) ---
#: Absolute max-force tolerance the minimizer comparisons relax to (units E R; contact forces at 2 %
#: strain are ~1e-3, so this is ~1e-9 relative: well inside the energy/position budgets below).
MIN_TOL_ABS = 1e-12
#: Three minimizers from the same start: energy to 1e-10 relative (the spec), positions to 1e-6 R.
#: With residual force f and lowest stiffness lambda ~ 1e-3, |dx| <= f/lambda ~ 1e-9 R.
MIN_SAME_ENERGY_RTOL = 1e-10
MIN_SAME_POS_ATOL = 1e-6
#: Quadratic convergence: r_{k+1} <= C r_k^2 once r_k is small; C bounded by |U'''| / lambda_min^2
#: ~ 1e3..1e5 here. The test checks the order instead: log r_{k+1} / log r_k >= 1.6 (2 in theory).
NEWTON_ORDER_MIN = 1.6
#: Equilibrium virial identity sum_i virial_yy = -H F_piston: residual force 1e-12 times the box
#: size ~10 R over ~50 particles, relative to |virial| ~ 1e-2.
VIRIAL_PISTON_RTOL = 1e-8

# --- validation.stress.linear_regime / report.sections.stress (tests/test_stress.py) ---
#: Voronoi areas (mirror trick) summed over the particles against W H: a sum of N shoelace
#: polygon areas, each exact up to a few roundings of O(R^2) terms.
VORONOI_AREA_SUM_RTOL = 1e-12
#: Affinely strained perfect lattice: every bulk particle has four inclined contacts along
#: (+-1, sqrt(3)(1 - eps)) and no loaded horizontal one, so sigma_xx / sigma_yy = 1/(3 (1 - eps)^2)
#: exactly; only roundings of the bond vectors enter.
AFFINE_RATIO_RTOL = 1e-12
#: ... and that ratio against 1/3: 1/(3 (1 - eps)^2) - 1/3 ~ 2 eps / 3, below 1e-3 for eps <= 1e-3
#: (the brief's tolerance; the test uses eps = 1e-3).
AFFINE_ONE_THIRD_ATOL = 1e-3
#: sum_i sigma_i A_i against the total virial summed independently over pairs and walls: the same
#: terms added in another order.
STRESS_VIRIAL_SUM_RTOL = 1e-12
#: Round-off slack (relative to P) added to the derived equilibrium bound N fmax / W on
#: |mean sigma_yy + P| (virial theorem: sum virial_yy = -H F_piston - sum y_i f_iy, |y_i| < H).
STRESS_MEAN_ROUNDOFF_RTOL = 1e-10
#: Manufactured Kirsch data (per-particle virial = A_i times the exact Kirsch stress of a hole of
#: radius a0): the fit must return a0 up to the solver's tolerances (xtol = ftol = 1e-12).
KIRSCH_FIT_ATOL = 1e-6
#: Measured concentration factor against Kirsch over the same first-shell particles with a = R:
#: within this many propagated spreads (the error bar of the measurement).
CONCENTRATION_SIGMAS = 2.0
#: The core ring (r ~ 2R) deviates from Kirsch by an order-one fraction of the field across one
#: particle; outside the core the residual is a few per cent of P2. The test asks for a factor of
#: at least 3 between the core ring and every non-wall ring outside the core.
CORE_RESIDUAL_FACTOR = 3.0

# --- report (tests/test_report.py) ---
#: A report figure is a real picture, not an empty canvas: an empty 150-dpi Agg PNG of the smallest
#: figure (4.6 x 3.3 in) compresses to ~5 kB; any figure with axes, text and data is > 30 kB.
REPORT_PNG_MIN_BYTES = 10_000
#: Smallest width and height (pixels) of a report figure: the smallest is 4.6 in at 150 dpi = 690 px.
REPORT_PNG_MIN_PX = 300
#: Angle (deg) a traced glide path may deviate from its synthetic 60-degree line: positions are
#: exact in the synthetic data, so only round-off (1e-12 deg) separates them.
REPORT_GLIDE_ANGLE_ATOL = 1e-9

# --- numerical stress tests (tests/test_stability.py) ----------------------------------------------
#: Absolute max-force tolerance (E R) of the stress tests: far below the smallest contact forces they
#: meet (alpha = 6 at 0.2 % strain: ~1e-12), so a start that is already "converged" under the default
#: 1e-9 still gets relaxed and certified; Newton reaches it (the round-off floor is ~1e-17).
STAB_TOL_ABS = 1e-14
#: Energies of runs that differ only by units (E -> lambda E, tolerance scaled alike; R = 2 vs 1):
#: the same arithmetic up to one scaling of each term, i.e. a few ulps (measured <= 7e-16).
STAB_SCALE_ENERGY_RTOL = 1e-12
#: Positions / R of the R = 2 and R = 1 runs at a step where Newton took the same path (same number
#: of iterations): round-off of coordinates ~10 R (measured 0 .. 1e-14 R).
STAB_SCALE_POS_ROUNDOFF = 1e-12
#: Lowest Hessian eigenvalue of a converged state, relative to the highest: a floppy (unjammed)
#: packing has exact zero modes that the residual compressive forces (<= STAB_TOL_ABS) tilt by
#: ~ -f/R ~ -1e-15 against a highest eigenvalue ~1e-5..1e-1, i.e. ~1e-10 relative; a real saddle of
#: a stressed packing is ~1e-4 relative or more.
STAB_MARGINAL_EIG_RTOL = 1e-8
#: Energy floor for comparing two relaxations of one start (permuted order): states with residual
#: forces <= 1e-14 that lie within 1e-6 R of each other differ in energy by <= f dx ~ 1e-20.
STAB_ENERGY_ATOL = 1e-20
#: A mode softer than this fraction of the stiffest (lambda_min / lambda_max) leaves positions
#: undetermined to ~ f_res / lambda_min and beyond (the valley is anharmonic): compare energies only.
STAB_SOFT_MODE_RTOL = 1e-3  # hypothesis found lambda ratios 1e-8..4e-4 at 1e-4 strain (Hertz k ~ overlap^0.5) and unjammed m = 5 packings with several minima

# --- theory.lattice.anisotropic / theory.lattice.anisotropic_glide (tests/test_theory_anisotropic*.py) ---------------
#: Hole field against Kirsch, the traction-free edge, closed forms: the field is a sum of a few
#: O(load) terms of rational functions of mu_k, zeta_k; round-off of order 1e-15, amplified up to
#: 1/|mu_1 - mu_2| ~ 1/DEGENERATE_SPLIT near the double root (measured <= 3e-14 of the load).
ANISO_FIELD_ATOL = 1e-12
#: Interpolated near-degenerate field against 80-digit evaluation of the same expression: the
#: quadratic fit in d^2 through splits 2e-3, 4e-3, 6e-3 (Im mu) leaves ~(6e-3)^6 = 5e-14 times the
#: sixth derivative; round-off eps / 2e-3 ~ 1e-13 times the Lagrange weights (<= 7).
ANISO_DEGENERATE_ATOL = 1e-11
#: Finite-difference equilibrium and compatibility (5-point central stencils, h = 1e-2 a): truncation
#: h^4 f^(5) ~ 1e-8 of the load near the hole, round-off eps / h^2 ~ 1e-12.
ANISO_FD_ATOL = 1e-6

# --- units (tests/test_units.py) ---------------------------------------------------------------
#: energy / (E R^(alpha + 1/2)), piston force / (E R^(alpha - 1/2)) and positions / R of a sweep at
#: E in {1e-6, 1, 1e6}, R in {0.5, 1, 2} against E = R = 1: tolerance, step and skin scale with the
#: units, so every iteration is the same arithmetic up to one scaling of each term (measured: energy
#: <= 4e-15, piston force <= 3.4e-14, positions <= 1.8e-15 R; the same iteration counts).
UNITS_SCALE_RTOL = 1e-12
#: The same at the corners of the accepted ranges (E 1e-12 .. 1e12, R 1e-6 .. 1e6, alpha up to 8)
#: for newton, fire and sd: R^(alpha + 1/2) rounds once more per power (measured <= 4.3e-12).
UNITS_RANGE_RTOL = 1e-10
