"""The theory's numbers for a given orthotropic in-plane stiffness (``vacfrac theory --moduli``): the
anisotropic hole's concentration factors, the box's far field in the glide frame, the energy
factor and the passing stress and strain (``theory.lattice.anisotropic``, ``theory.lattice.anisotropic_glide``).

Moduli (C_xxxx, C_yyyy, C_xxyy, C_xyxy) in units of E (any common unit: only their ratios enter
the dimensionless numbers; stresses over P, energy factors and passing stresses in the unit of
the moduli). The box: rigid side walls, so sigma_xx / sigma_yy = C_xxyy / C_yyyy.
"""
from __future__ import annotations

import math

import numpy as np

from theory.lattice import anisotropic as an
from theory.lattice import stiffness
from theory.lattice import anisotropic_glide as ag
from theory.tools import checks
from theory.summary import H_OVER_B_RANGE

#: key -> meaning, in table order
MEANINGS = {
    "C_xxxx": "stiffness (Voigt C11)", "C_yyyy": "stiffness (Voigt C22)",
    "C_xxyy": "stiffness (Voigt C12)", "C_xyxy": "stiffness (Voigt C66)",
    "mu_1_re": "characteristic root mu_1, real part", "mu_1_im": "mu_1, imaginary part",
    "mu_2_re": "characteristic root mu_2, real part", "mu_2_im": "mu_2, imaginary part",
    "E_x": "Young modulus along x, 1/a11", "E_y": "Young modulus along y, 1/a22",
    "G_xy": "shear modulus, 1/a66", "nu_yx": "-e_xx/e_yy under a load along y",
    "concentration_factor_uniaxial_y": "sigma_thth(a, 0) / sigma_yy(far), load along y only",
    "concentration_factor_uniaxial_y_closed_form":
        "1 + sqrt(2 (sqrt(Ey/Ex) - nu_yx) + Ey/Gxy) (Lekhnitskii)",
    "concentration_factor_uniaxial_x": "sigma_thth(a, 90 deg) / sigma_xx(far), load along x only",
    "lateral_ratio": "sigma_xx / sigma_yy of the box, C_xxyy / C_yyyy",
    "concentration_factor": "sigma_thth(a, 0) / sigma_yy(far), the box's load",
    "sigma_glide_xx_over_P": "sigma_x'x' / P, box, glide frame at phi = pi/3",
    "sigma_glide_yy_over_P": "sigma_y'y' / P, box, glide frame at phi = pi/3",
    "sigma_glide_xy_over_P": "sigma_x'y' / P (signed), box, glide frame at phi = pi/3",
    "energy_factor_x": "K of an edge dislocation, b along x (Hirth & Lothe)",
    "energy_factor_y": "K, b along y",
    "energy_factor_glide": "K(pi/3) = K_x/4 + 3 K_y/4, b along the glide direction",
    "passing_stress_estimate": "K(pi/3) b / (8 pi h)",
    "passing_stress_pair": "max shear of one dislocation on its partner's path (vacancy pair, exact field)",
    "passing_stress_largest": "largest |sigma_x'y'| lobe on the planes +-h (any direction)",
    "passing_strain": "|e_yy| of the box at |tau| = K(pi/3) b / (8 pi h)",
    "passing_strain_exact": "|e_yy| at |tau| = passing_stress_pair",
    "passing_strain_largest": "|e_yy| at |tau| = passing_stress_largest",
    "critical_P": "P at the passing strain, C_yyyy e_P",
    "passing_strain_paper": "the paper's sqrt(3)/(8 pi) (isotropic, nu = 1/3, mu/(1 - nu))",
}


def parse_moduli(text: str, name: str = "--moduli") -> np.ndarray:
    """'CXXXX,CYYYY,CXXYY,CXYXY' -> the validated Voigt stiffness (3, 3) (ValueError naming ``name``)."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"{name} must be four numbers C_xxxx,C_yyyy,C_xxyy,C_xyxy separated by commas, "
                         f"got {text!r}") from None
    return stiffness.orthotropic_stiffness(values, name)


#: The largest |modulus|, in any unit. The numbers are computed for the moduli over their scale
#: (a power of two, so exactly; the physics is scale-free) and those in the unit of the moduli are
#: scaled back: within a factor 1e14 of the scale for every stiffness the checks admit
#: (``theory.lattice.stiffness.MIN_EIGEN_RATIO``, ``theory.summary.H_OVER_B_RANGE``), so within this
#: range none overflows or underflows (float64 ends at 1.8e308 and, normal, 2.2e-308).
MODULI_SCALE_RANGE = (1e-250, 1e250)
#: the numbers in the unit of the moduli (the others are dimensionless)
DIMENSIONAL = ("E_x", "E_y", "G_xy", "energy_factor_x", "energy_factor_y", "energy_factor_glide",
               "passing_stress_estimate", "passing_stress_pair", "passing_stress_largest",
               "critical_P")


def _checked_moduli(moduli, name):
    C = parse_moduli(moduli, name) if isinstance(moduli, str) else stiffness.orthotropic_stiffness(moduli, name)
    top = float(np.abs(C).max())
    lo, hi = MODULI_SCALE_RANGE
    if not lo <= top <= hi:
        raise ValueError(f"{name}: the largest modulus must lie in [{lo:g}, {hi:g}] (any unit: "
                         f"the numbers do not depend on it), got {top:g}")
    if C[0, 1] >= C[1, 1]:
        raise ValueError(f"{name}: C_xxyy must be < C_yyyy (else the box's load resolves no shear on "
                         f"the glide planes), got {C[0, 1]} >= {C[1, 1]}")
    return C


def anisotropic_numbers(moduli, h_over_b: float = 1.0, name: str = "--moduli") -> dict:
    """The numbers of the module for the orthotropic ``moduli`` (four numbers or the string
    'CXXXX,CYYYY,CXXYY,CXYXY'), dipole height h/b in ``theory.summary.H_OVER_B_RANGE``; a dict of
    floats keyed as ``MEANINGS`` plus h_over_b. ValueError naming ``name`` for bad moduli (wrong
    count, non-finite, not positive definite or nearly singular, the largest outside
    MODULI_SCALE_RANGE, or C_xxyy >= C_yyyy: no resolved shear). Scale-free: moduli times a power
    of two give the same dimensionless numbers to the bit and the others times it.

    >>> out = anisotropic_numbers("3,3,1,1")       # isotropic, nu = 1/3
    >>> round(out['concentration_factor_uniaxial_y'], 10), round(out['concentration_factor'], 10)
    (3.0, 2.6666666667)
    >>> round(out['passing_strain'], 6), round(out['passing_strain_paper'], 6)
    (0.061259, 0.068916)
    """
    given = _checked_moduli(moduli, name)
    h_over_b = float(checks.closed_interval("h_over_b", h_over_b, *H_OVER_B_RANGE))
    e = stiffness.binary_exponent(given)
    C = np.ldexp(given, -e)  # the moduli in a unit of their own scale, exactly
    mu1, mu2 = an.characteristic_roots(C)
    comp = np.linalg.inv(C)
    rho = C[0, 1] / C[1, 1]
    ky, kx = an.orthotropic_concentration_closed_form(C)
    glide = ag.box_glide_frame(C)
    exact = ag.passing_strain_exact(C, ag.GLIDE_ANGLE, h_over_b)
    out = {
        "mu_1_re": mu1.real, "mu_1_im": mu1.imag, "mu_2_re": mu2.real, "mu_2_im": mu2.imag,
        "E_x": 1.0 / comp[0, 0], "E_y": 1.0 / comp[1, 1], "G_xy": 1.0 / comp[2, 2],
        "nu_yx": -comp[0, 1] / comp[1, 1],
        "concentration_factor_uniaxial_y": an.concentration_factor(C, [[0.0, 0.0], [0.0, 1.0]]),
        "concentration_factor_uniaxial_y_closed_form": ky,
        "concentration_factor_uniaxial_x": float(
            an.hole_stress_polar(1.0, math.pi / 2, 1.0, [[1.0, 0.0], [0.0, 0.0]], C)[1, 1]),
        "lateral_ratio": rho,
        "concentration_factor": an.concentration_factor(C, [[-rho, 0.0], [0.0, -1.0]]),
        "sigma_glide_xx_over_P": glide[0, 0], "sigma_glide_yy_over_P": glide[1, 1],
        "sigma_glide_xy_over_P": glide[0, 1],
        "energy_factor_x": ag.energy_factor(C, 0.0), "energy_factor_y": ag.energy_factor(C, math.pi / 2),
        "energy_factor_glide": ag.energy_factor(C, ag.GLIDE_ANGLE),
        "passing_stress_estimate": exact["tau_estimate"],
        "passing_stress_pair": exact["tau_pair"], "passing_stress_largest": exact["tau_largest"],
        "passing_strain": exact["strain_estimate"],
        "passing_strain_exact": exact["strain_pair"],
        "passing_strain_largest": exact["strain_largest"],
        "critical_P": C[1, 1] * exact["strain_estimate"],
        "passing_strain_paper": math.sqrt(3.0) / (8.0 * math.pi),
    }
    assert abs(kx - out["concentration_factor_uniaxial_x"]) < 1e-9 * max(1.0, kx)
    result = {"C_xxxx": given[0, 0], "C_yyyy": given[1, 1], "C_xxyy": given[0, 1], "C_xyxy": given[2, 2]}
    result.update({key: float(np.ldexp(value, e)) if key in DIMENSIONAL else float(value)
                   for key, value in out.items()})
    result = {key: float(result[key]) for key in MEANINGS}
    result["h_over_b"] = h_over_b
    return result


def format_anisotropic_table(out: dict) -> str:
    """An aligned text table (quantity, value, meaning) of an ``anisotropic_numbers`` result.

    >>> print(format_anisotropic_table(anisotropic_numbers("3,3,1,1")).splitlines()[0])
    anisotropic theory numbers for C_xxxx, C_yyyy, C_xxyy, C_xyxy = 3, 3, 1, 1 (h/b = 1)
    """
    rows = [(key, f"{out[key]:.6g}", MEANINGS[key]) for key in MEANINGS]
    widths = [max(len(r[i]) for r in rows + [("quantity", "value", "")]) for i in range(2)]
    lines = [f"anisotropic theory numbers for C_xxxx, C_yyyy, C_xxyy, C_xyxy = "
             f"{out['C_xxxx']:.6g}, {out['C_yyyy']:.6g}, {out['C_xxyy']:.6g}, {out['C_xyxy']:.6g} "
             f"(h/b = {out['h_over_b']:.6g})",
             f"{'quantity'.ljust(widths[0])}  {'value'.ljust(widths[1])}  meaning",
             f"{'-' * widths[0]}  {'-' * widths[1]}  -------"]
    lines += [f"{k.ljust(widths[0])}  {v.ljust(widths[1])}  {m}" for k, v, m in rows]
    return "\n".join(lines)
