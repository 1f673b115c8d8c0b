"""The command line: `vacfrac theory --json` and `vacfrac validate --json` print what other tools
read, and bad input is refused with a message naming the parameter."""
import json
import math
import subprocess
import sys

import pytest

from report.cli import main

THEORY_KEYS = ("nu", "passing_strain", "concentration_factor", "sigma_glide_xx_over_P",
               "sigma_glide_yy_over_P", "sigma_glide_xy_over_P", "resolved_shear_over_P")


def test_theory_json(capsys):
    assert main(["theory", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in THEORY_KEYS:
        assert k in d
    assert d["passing_strain"] == pytest.approx(math.sqrt(3) / (8 * math.pi), rel=1e-14)
    assert d["concentration_factor"] == pytest.approx(3 - 1 / 3, rel=1e-14)
    assert d["sigma_glide_xy_over_P"] == pytest.approx(math.sqrt(3) * (1 / 3 - 1) / 4, rel=1e-14)


def test_theory_other_nu_and_table(capsys):
    assert main(["theory", "--json", "--nu", "0.25"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["nu"] == 0.25
    assert d["passing_strain"] == pytest.approx(1 / (4 * math.sqrt(3) * math.pi * 0.75), rel=1e-13)
    assert main(["theory"]) == 0
    assert "0.0689" in capsys.readouterr().out


def test_theory_bad_nu(capsys):
    assert main(["theory", "--nu", "1.5"]) == 2
    assert "nu" in capsys.readouterr().err


def test_validate_json_keys(capsys):
    """m = 8 one-point vacancy: every key, strains as fractions with brackets that contain them."""
    assert main(["validate", "--scene", "one-point", "--m", "8", "--json"]) == 0
    d = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for k in ("eps_symmetry_break", "eps_split", "eps_vanish", "eps_instability", "energy_drop",
              "rows_before", "rows_after"):
        assert k in d
    for k in ("eps_split", "eps_vanish", "eps_instability"):
        ev = d[k]
        assert set(ev) == {"value", "bracket"}
        lo, hi = ev["bracket"]
        assert 0 < lo <= ev["value"] <= hi < 0.5 and hi - lo <= 1e-4 + 1e-12
    assert d["rows_before"] == 7 and d["rows_after"] == 6
    assert d["energy_drop"] > 0
    assert d["eps_split"]["value"] <= d["eps_vanish"]["value"]


def test_run_bad_scene_name(capsys):
    assert main(["run", "--scene", "four-point"]) == 2
    assert "scene name must be one of" in capsys.readouterr().err


def test_run_seed_selects_the_jitter(capsys, tmp_path):
    """--seed reaches the scene (its key and summary change with it); a negative seed is refused
    naming the parameter; --seed with a TOML file is refused (the file sets its own seed)."""
    out = {}
    for seed in (0, 5):
        d = tmp_path / f"s{seed}"
        assert main(["run", "--scene", "one-point", "--m", "4", "--seed", str(seed), "--out", str(d),
                     "--quiet", "--json"]) == 0
        capsys.readouterr()
        out[seed] = json.loads((d / "summary.json").read_text())["scene"]
    assert out[0]["seed"] == 0 and out[5]["seed"] == 5
    assert main(["run", "--scene", "one-point", "--m", "4", "--seed", "-1", "--quiet"]) == 2
    assert "seed" in capsys.readouterr().err
    toml = tmp_path / "s.toml"
    toml.write_text('base = "one-point"\nm = 4\nn = 3\n')
    assert main(["run", str(toml), "--seed", "1"]) == 2  # one exit code for bad input
    assert "--seed" in capsys.readouterr().err
    assert main(["validate", str(toml), "--seed", "1"]) == 2
    assert "--seed" in capsys.readouterr().err


def test_bench_scaling_needs_two_sizes(capsys, tmp_path):
    """One size cannot give an exponent: refused before any work, naming --max-m and its range."""
    assert main(["bench", "scaling", "--max-m", "11", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--max-m must be >= 23" in err
    assert not any(tmp_path.iterdir())


def test_theory_runs_without_sympy_numba_or_matplotlib():
    """The closed forms and numeric code come from the on-disk cache (filled here if missing)."""
    from theory.summary import theory_numbers
    theory_numbers()
    code = ("import sys; from report.cli import main; main(['theory', '--json']); "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'sympy', 'numba', 'matplotlib'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_console_script_entry_point():
    out = subprocess.run([sys.executable, "-m", "report.cli", "theory", "--json"],
                         capture_output=True, text=True, check=True).stdout
    assert json.loads(out)["nu"] == pytest.approx(1 / 3)
