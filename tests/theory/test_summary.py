"""theory.summary: the numbers the report quotes, and their closed forms."""
import json
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from tests.tolerances import THEORY_IDENTITY_RTOL
from theory import compiled
from theory.summary import format_table, theory_numbers

REQUIRED = ("nu", "passing_strain", "passing_strain_closed_form", "concentration_factor",
            "sigma_glide_xx_over_P", "sigma_glide_yy_over_P", "sigma_glide_xy_over_P",
            "resolved_shear_over_P", "passing_stress_over_mu", "critical_P_over_E",
            "lattice_E_over_k", "lattice_nu", "lattice_mu_over_k")
#: closed forms that are formulas in nu, b, h (the self-consistent one is an equation)
FORMULA_KEYS = [key for key in REQUIRED if not key.endswith("closed_form") and key != "nu"]


def _parse(text, nu_value, h_over_b):
    nu, b, h = sp.symbols("nu b h")
    expr = sp.sympify(text, locals={"nu": nu, "b": b, "h": h})
    return float(expr.subs({nu: nu_value, b: 1, h: h_over_b}))


def test_papers_numbers_at_one_third():
    out = theory_numbers()
    s3 = math.sqrt(3)
    assert out["passing_strain"] == pytest.approx(s3 / (8 * math.pi), rel=1e-13)
    assert round(out["passing_strain"], 4) == 0.0689
    assert out["concentration_factor"] == pytest.approx(3 - 1 / 3, rel=1e-13)
    assert out["sigma_glide_xx_over_P"] == pytest.approx(-(3 + 1 / 3) / 4, rel=1e-13)
    assert out["sigma_glide_yy_over_P"] == pytest.approx(-(3 / 3 + 1) / 4, rel=1e-13)
    assert out["sigma_glide_xy_over_P"] == pytest.approx(s3 * (1 / 3 - 1) / 4, rel=1e-13)
    assert out["resolved_shear_over_P"] == pytest.approx(s3 * (2 / 3) / 4, rel=1e-13)
    assert out["lattice_E_over_k"] == pytest.approx(2 / s3, rel=1e-13)
    assert out["lattice_nu"] == pytest.approx(1 / 3, rel=1e-13)
    assert out["lattice_mu_over_k"] == pytest.approx(s3 / 4, rel=1e-13)
    assert out["passing_strain_closed_form"] == "(b/h)/(4*sqrt(3)*pi*(1 - nu))"


@settings(max_examples=15, deadline=None)
@given(st.floats(-0.95, 0.95), st.floats(0.2, 5.0))
def test_values_equal_their_closed_forms(nu_value, h_over_b):
    out = theory_numbers(nu_value, h_over_b)
    assert set(REQUIRED) <= set(out)
    for key in FORMULA_KEYS:
        assert out[key] == pytest.approx(_parse(out[key + "_closed_form"], nu_value, h_over_b),
                                         rel=THEORY_IDENTITY_RTOL, abs=1e-15), key


def test_json_serializable_plain_types():
    out = theory_numbers(0.2, 1.5)
    assert all(isinstance(v, (float, str)) and not isinstance(v, np.floating) for v in out.values())
    assert json.loads(json.dumps(out)) == out


def test_table_lists_every_number_aligned():
    text = format_table(0.25, 2.0)
    out = theory_numbers(0.25, 2.0)
    lines = text.splitlines()
    for key in FORMULA_KEYS:
        row = next(line for line in lines if line.startswith(key + " "))
        assert f"{out[key]:.6g}" in row and out[key + "_closed_form"] in row
    header = lines[1]
    starts = {header.index("closed form")}
    for line in lines[3:]:
        form = out[line.split()[0] + "_closed_form"]
        starts.add(line.index(form, len(line.split()[0]) + 2 + len(line.split()[1])))
    assert len(starts) == 1


@pytest.mark.parametrize("kwargs, message", [
    ({"nu": 1.0}, r"^nu must lie in \[-0.999999, 0.999999\]"),
    ({"nu": -1.2}, r"^nu must lie in \[-0.999999, 0.999999\]"),
    ({"nu": 1 - 1e-7}, r"^nu must lie in \[-0.999999, 0.999999\]"),
    ({"nu": float("nan")}, r"^nu must be finite"),
    ({"h_over_b": 0.0}, r"^h_over_b must lie in \[1e-06, 1e\+06\]"),
    ({"h_over_b": 5e-324}, r"^h_over_b must lie in \[1e-06, 1e\+06\]"),
    ({"h_over_b": float("inf")}, r"^h_over_b must be finite"),
    ({"nu": [0.1, 0.2]}, r"^nu must be a scalar"),
])
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        theory_numbers(**kwargs)
    with pytest.raises(ValueError, match=message):
        format_table(**kwargs)


def test_self_consistent_strain_present_only_when_it_exists():
    """h = b: eps = u_P(nu_eff(eps)) has a root (8.23 % for alpha = 5/2); h = b/2: the passing
    strain outruns the shear instability of the isotropic state and the key is left out."""
    key = "self_consistent_passing_strain_alpha_2_5"
    assert theory_numbers()[key] == pytest.approx(0.0823, abs=1e-4)
    assert key not in theory_numbers(h_over_b=0.5)


@settings(max_examples=15, deadline=None)
@given(st.floats(-0.95, 0.95), st.floats(0.2, 5.0))
def test_compiled_numbers_equal_the_theory_modules_bit_for_bit(nu_value, h_over_b):
    """The cached printed code and the sympy path give the same floats and closed forms exactly."""
    ref = compiled.reference()
    assert theory_numbers(nu_value, h_over_b) == theory_numbers(nu_value, h_over_b, fn=ref)
    assert format_table(nu_value, h_over_b) == format_table(nu_value, h_over_b, fn=ref)


def test_compiled_cache_is_keyed_by_the_theory_source(tmp_path, monkeypatch):
    """A fresh cache folder is filled on first use; the file name carries the source key and
    loading it again gives the same numbers."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    compiled.load.cache_clear()
    try:
        out = theory_numbers(0.3, 1.2)
        (path,) = (tmp_path / "vacfrac" / "theory").iterdir()
        assert path.name == f"summary-{compiled.source_key()}.py"
        compiled.load.cache_clear()
        assert theory_numbers(0.3, 1.2) == out
    finally:
        compiled.load.cache_clear()


@pytest.mark.parametrize("damage", ["truncate", "edit", "unsealed"])
def test_a_damaged_compiled_cache_is_reported_and_built_again(tmp_path, monkeypatch, capsys, damage):
    """A cache file cut short, edited, or without its sha256 line is never run: one line on stderr
    names it, the module is built again, and the numbers are the sympy path's."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    compiled.load.cache_clear()
    try:
        out = theory_numbers(0.3, 1.2)
        path = compiled.cache_path()
        sealed = path.read_text()
        body = sealed.partition("\n")[2]
        path.write_text({"truncate": sealed[: len(sealed) // 2],
                         "edit": sealed.replace("SHAPES =", "SHAPES = None #", 1),
                         "unsealed": body}[damage])
        compiled.load.cache_clear()
        capsys.readouterr()
        assert theory_numbers(0.3, 1.2) == out == theory_numbers(0.3, 1.2, fn=compiled.reference())
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0] and "sha256 does not match" in err[0]
        assert path.read_text() == sealed  # built again, sealed
    finally:
        compiled.load.cache_clear()
