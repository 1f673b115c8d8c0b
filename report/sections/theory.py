"""The report's "Theory" section as Markdown (pure function: no file I/O, no plotting).

Formulas are printed with ``sympy.latex`` from the same expressions that ``theory`` evaluates; the
numbers come from ``theory.summary`` and ``theory.lattice.compressed_lattice``.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from theory.dislocation import glide, passing
from theory.isotropic import kirsch, uniform
from theory.lattice import lattice_moduli
from theory.lattice import compressed_lattice as cl
from theory.summary import theory_numbers
from theory.tools.symbols import a, b, f, h, k, nu

#: Strains of the nu_eff table (alpha = 5/2).
TABLE_STRAINS = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10)
TABLE_ALPHA = 2.5


def _flipped(expr, var, const):
    """``expr`` with every (var - const) replaced by -(const - var), the latter kept as one atom."""
    atom = sp.Symbol(rf"\left({sp.latex(const)} - {sp.latex(var)}\right)", positive=True)
    return sp.sympify(expr).xreplace({var - const: -atom})


def _tex(expr) -> str:
    """LaTeX of ``expr`` with nu - 1 written as -(1 - nu), the paper's way."""
    return sp.latex(_flipped(expr, nu, 1))


def _eq(lhs: str, expr) -> str:
    return f"$$ {lhs} = {_tex(expr)} $$"


def _pct(value: float) -> str:
    return f"{100 * value:.2f} %"


def _formulas() -> list[str]:
    s_u = uniform.uniform_stress_expr()
    u_u = uniform.uniform_strain_expr()
    paper = kirsch.kirsch_paper_expr()
    g = glide.paper_glide_frame_expr()
    K_p, mu_p, nu_p, E_p = lattice_moduli.precompressed_moduli_expr()
    K_l, mu_l, nu_l, E_l = lattice_moduli.linear_spring_moduli_expr()
    return [
        "### Uniform compression of the box",
        "Piston load $P$ per unit length ($P > 0$ compresses), rigid shear-free side walls "
        "($u_{xx} = 0$); 2D isotropic Hooke law. Stresses are tension-positive.",
        _eq(r"\sigma", s_u),
        _eq(r"u_{yy}", sp.factor(u_u[1, 1])) + f"  (and $u_{{xx}} = {_tex(u_u[0, 0])}$, "
        f"$u_{{xy}} = {_tex(u_u[0, 1])}$)",
        "### Hole of radius $a$ (Kirsch), $P_1 = \\nu P$, $P_2 = P$",
        "All components come from one Airy stress function (the tests prove it biharmonic, that it "
        "reproduces the paper's Eqs. (sigma1)-(sigma3) exactly, that the hole is traction free, that "
        "the field is in equilibrium and tends to the uniform solution far away):",
        _eq(r"\phi(r, \theta)", kirsch.airy_expr()),
        _eq(r"\sigma_{rr}", paper[0, 0]),
        _eq(r"\sigma_{\theta\theta}", paper[1, 1]),
        _eq(r"\sigma_{r\theta}", paper[0, 1]),
        _eq(r"\sigma_{\theta\theta}(a, 0) / \sigma_{yy}(\infty)", kirsch.concentration_factor_expr()),
        "### Glide frame and Peach-Koehler force",
        "$x'$ along the Burgers vector at angle $\\varphi = \\pi/3$, $y'$ = $x'$ turned by $+\\pi/2$; "
        "$f_i = -\\epsilon_{il}\\sigma_{lm} b_m$ ($\\epsilon_{xy} = +1$); the glide component "
        "(along $\\mathbf{b}$) is $-|b|\\,\\sigma_{x'y'}$, the climb component $|b|\\,\\sigma_{x'x'}$; "
        "the partner with $-\\mathbf{b}$ is pushed the opposite way.",
        _eq(r"\sigma_{x'x'}", g[0, 0]),
        _eq(r"\sigma_{y'y'}", g[1, 1]),
        _eq(r"\sigma_{x'y'}", g[0, 1]),
        "### Resolved shear, passing stress, passing strain",
        _eq(r"|\tau|", passing.resolved_shear_magnitude_expr()),
        _eq(r"\tau_P", sp.factor(passing.passing_stress_expr())) + "  with $\\mu = E/(2(1+\\nu))$",
        _eq(r"P_c", sp.factor(passing.critical_pressure_expr())),
        _eq(r"|u_{yy,P}|", passing.passing_strain_closed_form_expr())
        + f"  ($= {_tex(passing.passing_strain_expr().subs({nu: sp.Rational(1, 3), h: b}))}$ at "
        "$\\nu = 1/3$, $h = b$; sympy proves the chain of substitutions equals this closed form)",
        "### Elastic constants of the triangular contact lattice (lattice sum)",
        "Three nearest-neighbour bonds per particle, spacing $a$, bond force $f$ ($> 0$ compressed), "
        "stiffness $k = -dF/dr$; Cauchy (virial) stress "
        "$\\sigma = -\\frac{1}{A}\\sum_{b=1}^{3} f(r_b)\\,\\mathbf{r}_b\\otimes\\mathbf{r}_b/|\\mathbf{r}_b|$, "
        "$A = \\frac{\\sqrt{3}}{2}a^2$ of the deformed lattice; moduli = incremental Cauchy-stress "
        "moduli $d\\sigma/d\\varepsilon$ about the prestressed state (one particle per cell, so the "
        "affine deformation is exact). Linear springs ($f = 0$):",
        f"$$ K = {_tex(K_l)}, \\quad \\mu = {_tex(mu_l)}, \\quad \\nu = {_tex(nu_l)}, \\quad "
        f"E = {_tex(E_l)} $$",
        "Pre-compressed, equal bonds (hydrostatic prestress $-\\sqrt{3}f/a$; the tangent is then "
        "exactly isotropic and fully symmetric):",
        f"$$ K = {_tex(K_p)}, \\quad \\mu = {_tex(mu_p)}, \\quad \\nu = {_tex(nu_p)} $$",
        "These agree with the brief's claim (checked symbolically). With unequal bond forces the "
        "prestress is anisotropic and the tangent loses minor symmetry (a rigid rotation turns the "
        "prestress) and major symmetry (the volume change scales it); below, such a tangent is "
        "summarized by its isotropic projection on symmetric strain increments.",
    ]


def _numbers_table(nu_value: float) -> list[str]:
    out = theory_numbers(nu=nu_value)
    rows = [("passing strain $\\lvert u_{yy,P}\\rvert$ ($h = b$)", _pct(out["passing_strain"]),
             out["passing_strain_closed_form"]),
            ("passing strain, paper ($\\nu = 1/3$, $h = b$)", _pct(out["passing_strain_paper"]),
             out["passing_strain_paper_closed_form"]),
            ("concentration factor", f"{out['concentration_factor']:.4f}",
             out["concentration_factor_closed_form"]),
            ("$\\sigma_{x'x'}/P$", f"{out['sigma_glide_xx_over_P']:.4f}", out["sigma_glide_xx_over_P_closed_form"]),
            ("$\\sigma_{y'y'}/P$", f"{out['sigma_glide_yy_over_P']:.4f}", out["sigma_glide_yy_over_P_closed_form"]),
            ("$\\sigma_{x'y'}/P$", f"{out['sigma_glide_xy_over_P']:.4f}", out["sigma_glide_xy_over_P_closed_form"]),
            ("$\\lvert\\tau\\rvert/P$", f"{out['resolved_shear_over_P']:.4f}", out["resolved_shear_over_P_closed_form"]),
            ("$\\tau_P/\\mu$ ($h = b$)", f"{out['passing_stress_over_mu']:.4f}",
             out["passing_stress_over_mu_closed_form"]),
            ("$P_c/E$ ($h = b$)", f"{out['critical_P_over_E']:.4f}", out["critical_P_over_E_closed_form"]),
            ("lattice $E/k$, $\\nu$, $\\mu/k$ (linear springs)",
             f"{out['lattice_E_over_k']:.4f}, {out['lattice_nu']:.4f}, {out['lattice_mu_over_k']:.4f}",
             f"{out['lattice_E_over_k_closed_form']}, {out['lattice_nu_closed_form']}, "
             f"{out['lattice_mu_over_k_closed_form']}")]
    lines = [f"### Numbers at $\\nu = {nu_value:.4g}$", "",
             "| quantity | value | closed form |", "|---|---|---|"]
    lines += [f"| {q} | {v} | `{c}` |" for q, v, c in rows]
    return lines


def _compressed_table() -> list[str]:
    eps = np.array(TABLE_STRAINS)
    t_sym = sp.Symbol("t", real=True)
    t_expr = _flipped(sp.factor(cl.force_ratio_expr()), cl.eps_b, 1)
    nu_t = _flipped(sp.factor(sp.simplify(
        lattice_moduli.precompressed_moduli_expr()[2].subs(f, t_sym * k * a))), t_sym, 3)
    t = eps / ((TABLE_ALPHA - 1) * (1 - eps))
    nu_iso = cl.nu_eff(eps, TABLE_ALPHA)
    u_iso = cl.passing_strain_compressed(eps, TABLE_ALPHA)
    box = cl.box_moduli(np.maximum(eps, 1e-9), TABLE_ALPHA)
    u_box = passing.passing_strain(box["nu"])
    lines = ["### Passing strain with the compressed lattice's Poisson ratio ($\\alpha = 5/2$)", "",
             "A lattice-sum estimate, not a simulation. *Isotropic*: every bond shortened by the "
             "strain $\\varepsilon$ (overlap $\\delta = 2R\\varepsilon$); for the Hertz law "
             f"$t = f/(k\\,l) = {_tex(t_expr)}$, independent of the prefactor $c$, and "
             f"$\\nu_\\mathrm{{eff}} = {_tex(nu_t)}$. The Hertz lattice's $E$ grows with compression "
             "($k \\propto \\delta^{1/2}$) but cancels from the passing strain, which depends on "
             "$\\nu$ only; using the local tangent $\\nu$ in the linear formula is the estimate. "
             "*Box*: the paper's uniaxial "
             "compression $\\varepsilon_y$ with rigid side walls; the horizontal bonds stay exactly "
             "tangential (no force, no stiffness), the prestress is uniaxial and the tangent anisotropic: "
             "its isotropic projection $\\nu_\\mathrm{box}$, the incremental lateral ratio "
             "$C_{xxyy}/C_{yyyy}$ (equal to $\\nu$ for an isotropic solid) and the relative minor-symmetry "
             "defect of the tangent are listed.", "",
             "| strain $\\varepsilon$, $\\varepsilon_y$ | $t$ (isotropic) | $\\nu_\\mathrm{eff}$ (isotropic) | $u_{yy,P}(\\nu_\\mathrm{eff})$ | "
             "$\\nu_\\mathrm{box}$ | $C_{xxyy}/C_{yyyy}$ | asymmetry | $u_{yy,P}(\\nu_\\mathrm{box})$ |",
             "|---|---|---|---|---|---|---|---|"]
    for i, e in enumerate(eps):
        lines.append(f"| {100 * e:.0f} % | {t[i]:.4f} | {nu_iso[i]:.4f} | {_pct(u_iso[i])} | "
                     f"{box['nu'][i]:.4f} | {box['lateral_ratio'][i]:.4f} | "
                     f"{box['minor_asymmetry'][i]:.3f} | {_pct(u_box[i])} |")
    star = cl.self_consistent_passing_strain(TABLE_ALPHA)
    lines += ["", f"Compression raises $\\nu_\\mathrm{{eff}}$ above 1/3 and so the passing strain above "
              f"6.89 %; the strain at which $\\varepsilon = u_{{yy,P}}(\\nu_\\mathrm{{eff}}(\\varepsilon))$ "
              f"(isotropic state) is {_pct(star)}. The shear modulus of the isotropic state vanishes at "
              f"$\\varepsilon = (\\alpha - 1)/(\\alpha + 2) = {float(cl.max_bond_strain(TABLE_ALPHA)):.3f}$."]
    return lines


def theory_markdown(nu=1.0 / 3.0) -> str:
    """The Markdown "Theory" section: formulas (LaTeX), numbers at ``nu`` (h = b), the lattice
    moduli and the nu_eff table for alpha = 5/2. nu in (-1, 1) (ValueError otherwise).

    >>> text = theory_markdown()
    >>> text.splitlines()[0], "6.89 %" in text
    ('## Theory', True)
    """
    out = theory_numbers(nu=nu)   # validates nu
    nu_value = out["nu"]
    lines = ["## Theory", "",
             "Continuum elasticity of the compressed box, the Kirsch field of a hole, the glide force "
             "on the vacancy's dislocations and the passing-stress estimate of the critical strain "
             f"(paper, Sec. II). At $\\nu = 1/3$ and $h = b$ the passing strain is "
             f"{_pct(out['passing_strain_paper'])}; at $\\nu = {nu_value:.4g}$ it is "
             f"{_pct(out['passing_strain'])}, the concentration factor is "
             f"{out['concentration_factor']:.4f} ($3 - \\nu$).", ""]
    for line in _formulas():          # one paragraph per formula or sentence
        lines += [line, ""]
    lines += _numbers_table(nu_value) + [""] + _compressed_table()
    return "\n".join(lines) + "\n"
