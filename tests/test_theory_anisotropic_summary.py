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
