"""theory.anisotropic_summary: the numbers of ``vacfrac theory --moduli`` (isotropic values, the
orthotropic closed form, refused moduli named --moduli)."""
import math

import pytest

from theory import summary
from theory.anisotropic_summary import MEANINGS, anisotropic_numbers, format_anisotropic_table

REQUIRED = ("concentration_factor_uniaxial_y", "concentration_factor", "sigma_glide_xx_over_P",
            "sigma_glide_yy_over_P", "sigma_glide_xy_over_P", "passing_strain")


def test_isotropic_moduli_give_the_isotropic_numbers():
    """Isotropic moduli (lambda = mu = 1: nu = 1/3): 3, 3 - nu, the isotropic glide frame of
    theory.summary, and the passing strain with K = mu (1 + nu) (the paper's is 9/8 higher)."""
    out = anisotropic_numbers("3,3,1,1")
    assert set(REQUIRED) <= set(out) and set(MEANINGS) <= set(out)
    assert out["concentration_factor_uniaxial_y"] == pytest.approx(3.0, abs=1e-11)
    iso = summary.theory_numbers(nu=1.0 / 3.0)
    for key in ("concentration_factor", "sigma_glide_xx_over_P", "sigma_glide_yy_over_P",
                "sigma_glide_xy_over_P"):
        assert out[key] == pytest.approx(iso[key], abs=1e-11), key
    assert out["passing_strain"] == pytest.approx(iso["passing_strain"] * 8 / 9, rel=1e-12)
    assert out["passing_strain_paper"] == pytest.approx(math.sqrt(3) / (8 * math.pi), rel=1e-15)


def test_orthotropic_numbers_match_the_closed_form_and_are_scale_free():
    """The box lattice's relaxed tangent (ratios of section 7): the concentration factor equals the
    closed form; scaling the moduli changes no dimensionless number."""
    a = anisotropic_numbers([0.18465, 1.0, 0.34013, 0.3357])
    b = anisotropic_numbers([0.18465e-3, 1.0e-3, 0.34013e-3, 0.3357e-3])
    assert a["concentration_factor_uniaxial_y"] == pytest.approx(a["concentration_factor_uniaxial_y_closed_form"],
                                                                 rel=1e-11)
    for key in ("concentration_factor", "concentration_factor_uniaxial_y", "passing_strain",
                "passing_strain_exact", "lateral_ratio", "sigma_glide_xy_over_P"):
        assert a[key] == pytest.approx(b[key], rel=1e-9), key
    assert a["concentration_factor"] < 3 - a["lateral_ratio"]   # soft along x: less than Kirsch


@pytest.mark.parametrize("bad, words", [
    ("1,2,3", "four numbers"), ("1,2,0.5,0.3,9", "four numbers"), ("1,x,0.5,0.3", "four numbers"),
    ("1,nan,0.5,0.3", "finite"), ("1,inf,0.5,0.3", "finite"), ("1,1,1.2,0.3", "positive definite"),
    ("1,1,0.2,-0.3", "positive definite"), ("4,1,1,1", "C_xxyy must be < C_yyyy"),
])
def test_bad_moduli_raise_naming_the_option(bad, words):
    with pytest.raises(ValueError, match="--moduli") as err:
        anisotropic_numbers(bad)
    assert words in str(err.value)
    assert "\n" not in str(err.value)


def test_table_lists_every_quantity():
    text = format_anisotropic_table(anisotropic_numbers("0.33417,1,0.33997,0.33553"))
    for key in MEANINGS:
        assert key in text


def test_cli_theory_moduli_json_and_table(capsys):
    import json

    from report.cli import main
    assert main(["theory", "--moduli", "3,3,1,1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["concentration_factor"] == pytest.approx(3 - 1 / 3, abs=1e-10)
    assert main(["theory", "--moduli", "0.33417,1,0.33997,0.33553"]) == 0
    assert "concentration_factor_uniaxial_y" in capsys.readouterr().out


@pytest.mark.parametrize("bad", ["1,2,3", "1,1,1.2,0.3", "1,nan,0.2,0.3"])
def test_cli_theory_bad_moduli_exit_2_one_line(capsys, bad):
    from report.cli import main
    assert main(["theory", "--moduli", bad]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --moduli") and "\n" not in err and "Traceback" not in err


# ---------------------------------------------------------------- ranges (issue 23)
import warnings  # noqa: E402

import numpy as np  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from theory.lattice import anisotropic as an  # noqa: E402
from theory.lattice import stiffness  # noqa: E402
from theory.anisotropic_summary import DIMENSIONAL, MODULI_SCALE_RANGE  # noqa: E402


@st.composite
def admitted(draw):
    """An orthotropic stiffness the checks admit, down to the smallest eigenvalue ratio 1e-6."""
    c = [1.0, 1.0, 1.0]
    c[draw(st.integers(0, 2))] = 10.0 ** draw(st.floats(-5.9, 0.0))
    cxx, cyy, css = c
    cxy = draw(st.floats(-0.9, 0.9).filter(lambda t: t == 0 or abs(t) > 1e-3)) * math.sqrt(cxx * cyy)
    return [3.0 * cxx, 3.0 * cyy, min(cxy, 0.9 * 3.0 * cyy), css]


@settings(max_examples=40, deadline=None)
@given(moduli=admitted(), k=st.sampled_from([-800, -300, -1, 1, 300, 800]),
       hb=st.sampled_from([1e-6, 1.0, 1e6]))
def test_numbers_are_scale_free_to_the_bit(moduli, k, hb):
    """The physics is scale-free and so are the numbers: moduli times 2^k (k up to 800, which
    overflows or underflows any product of two moduli) give the same dimensionless numbers to
    the bit and the dimensional ones times 2^k, all finite and non-zero, with no warning."""
    try:
        ref = anisotropic_numbers(moduli, h_over_b=hb)
    except ValueError as exc:  # the Mandel ratio of a few draws is under 1e-6
        assert "nearly singular" in str(exc)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = anisotropic_numbers([math.ldexp(v, k) for v in moduli], h_over_b=hb)
    for key, value in ref.items():
        scaled = math.ldexp(value, k) if key in DIMENSIONAL or key.startswith("C_") else value
        assert out[key] == scaled and math.isfinite(out[key]), key
        assert (out[key] == 0) == (value == 0), key  # nothing underflows to zero


def test_the_issue_s_moduli():
    """1e308-sized moduli gave overflow warnings then "Eigenvalues did not converge"; 1e200-scaled
    ones were "not positive definite" by overflow; an all-positive stiffness was a "zero-energy
    strain" by an unstated 1e-12 threshold."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        big = anisotropic_numbers("3e200,3e200,1e200,1e200")
        with pytest.raises(ValueError, match="nearly singular, its smallest eigenvalue 2e-308"):
            anisotropic_numbers("1e308,1e308,1,1")
        with pytest.raises(ValueError, match=r"largest modulus must lie in \[1e-250, 1e\+250\]"):
            anisotropic_numbers("3e300,3e300,1e300,1e300")
    unit = anisotropic_numbers("3,3,1,1")
    assert big["concentration_factor"] == pytest.approx(unit["concentration_factor"], rel=1e-15)
    assert big["E_x"] == pytest.approx(1e200 * unit["E_x"], rel=1e-15)
    with pytest.raises(ValueError) as exc:
        anisotropic_numbers("1e12,1,0,1")
    assert "zero" not in str(exc.value) and "1e-12 of its largest" in str(exc.value)
    assert MODULI_SCALE_RANGE == (1e-250, 1e250)


@settings(max_examples=60, deadline=None)
@given(moduli=admitted(), turn=st.floats(0.0, math.pi))
def test_the_eigenvalue_threshold_keeps_nine_digits_and_does_not_depend_on_the_frame(moduli, turn):
    """MIN_EIGEN_RATIO's reason, checked: at every admitted stiffness the numeric Lekhnitskii
    concentration factor equals its closed form to 1e-9; the check uses the Mandel eigenvalues,
    so the stiffness turned by any angle passes or fails with it."""
    try:
        C = stiffness.orthotropic_stiffness(moduli)
    except ValueError:
        with pytest.raises(ValueError, match="nearly singular"):
            stiffness.voigt_stiffness(stiffness.rotate_stiffness(_voigt(moduli), turn))
        return
    ky, _ = an.orthotropic_concentration_closed_form(C)
    assert an.concentration_factor(C, [[0.0, 0.0], [0.0, 1.0]]) == pytest.approx(ky, rel=1e-9)
    stiffness.voigt_stiffness(stiffness.rotate_stiffness(C, turn))  # admitted in every frame


def _voigt(m):
    cxx, cyy, cxy, css = m
    return np.array([[cxx, cxy, 0.0], [cxy, cyy, 0.0], [0.0, 0.0, css]])


def test_a_singular_or_indefinite_stiffness_is_named_as_such():
    with pytest.raises(ValueError, match="must be positive definite.*zero or negative energy"):
        stiffness.voigt_stiffness(_voigt([1.0, 1.0, 1.0, -0.5]))
    with pytest.raises(ValueError, match="nearly singular"):
        stiffness.voigt_stiffness(_voigt([1.0, 1.0, 0.0, 1e-7]))
    assert stiffness.MIN_EIGEN_RATIO == 1e-6
    stiffness.voigt_stiffness(_voigt([1.0, 1.0, 0.0, 1.01e-6]))  # just inside: the Mandel 2 C66 = 2e-6
