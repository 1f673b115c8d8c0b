"""The command line: `vacfrac theory --json` and `vacfrac validate --json` print what other tools
read, and bad input is refused with a message naming the parameter."""
import inspect
import json
import math
import re
import subprocess
import sys

import pytest

import sim.continuation.stepper as stepper
from report.cli import main
from report.cli.branches import stop_in_words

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
    assert "argument --scene: must be one of" in capsys.readouterr().err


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
    assert "argument --max-m: must be an integer in [23, 1000]" in err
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


def test_branches_ds_range_ends_find_the_same_special_points(capsys):
    """--ds's range (report/cli/branches.py DS_RANGE) holds the default, and at both ends the
    continuation of the main scene finds the same stable fold and pitchfork (each located
    exactly: to 1e-9 in strain whatever the step). The symmetric branch's end is located at both
    ends too, but where it lies depends on the step at m = 12 (measured: 21.918 % at ds 1e-3,
    18.644 % at 4e-3, the same before and after the march options became a record): there the
    symmetric branch meets a pair of folds within a step of 4e-3, so whether its small loop is
    passed (sim.continuation.stepper fold_window, in points) is resolved only by the finer step."""
    from report.cli.branches import DS_RANGE
    from validation.branches import DEFAULT_STEP
    assert DS_RANGE[0] <= DEFAULT_STEP <= DS_RANGE[1]
    found = []
    for ds in DS_RANGE:
        assert main(["branches", "--m", "12", "--ds", str(ds), "--json"]) == 0
        cap = capsys.readouterr()
        assert "warning" not in cap.err, cap.err
        found.append(json.loads(cap.out))
    for name in ("fold_stable", "pitchfork"):
        a, b = (f[name]["value"] for f in found)
        assert a == pytest.approx(b, abs=1e-9), name
    ends = [f["fold_symmetric"] for f in found]
    assert all(e is not None and e["converged"] and e["residual"] < 1e-10 for e in ends)
    assert min(e["value"] for e in ends) == pytest.approx(0.18643559, abs=1e-7)


def test_a_branch_stopped_at_its_cap_of_points_is_warned_about():
    from types import SimpleNamespace as NS

    from report.cli.branches import capped_branches
    pts = [NS(strain=0.001 * k) for k in range(1, 401)]
    res = NS(branches=[NS(stop_reason="max_steps (400)", points=pts, symmetric=True),
                       NS(stop_reason="1 fold(s) passed", points=pts, symmetric=False)])
    (line,) = capped_branches(res)
    assert line.startswith("warning: the symmetric branch stopped at its cap of 400 points at "
                           "strain 40.000 % before a fold")
    assert "--ds" in line


@pytest.mark.parametrize("reason, words", [
    ("branch point (index 0 -> 1) at p = 0.0112",
     "a branch point at 1.1200 %: the Morse index goes from 0 to 1"),
    ("p left [-inf, 0.076]", "the strain left the range it was continued over, [-inf, 7.6000 %]"),
    ("step below ds_min (1e-06) at p = 0.0655987",
     "the arclength step fell below its smallest, 1e-06, at 6.5599 % (the corrector no longer "
     "converges there)"),
    ("monitor x-odd changed sign at p = 0.02246", "the monitored quantity x-odd changed sign at 2.2460 %"),
    ("max_steps (400)", "at its cap of 400 points, before a fold"),
    ("1 fold(s) passed", "after 1 fold, as asked"),
    ("2 fold(s) passed", "after 2 folds, as asked"),
    ("something new", "something new"),
])
def test_branch_stop_reasons_in_words(reason, words):
    """Every stop reason sim.continuation.stepper.march writes reads as words, strains in %."""
    assert stop_in_words(reason) == words


def test_every_stop_reason_of_the_stepper_has_its_words():
    """The stepper's reason templates (found in its source) are each matched by a pattern, so a
    new reason there fails here until it has words."""
    src = inspect.getsource(stepper.march)
    made = re.findall(r'reason = f"([^"]+)"', src)
    assert len(made) >= 6
    samples = {"max_steps": "max_steps (400)", "step below": "step below ds_min (1e-06) at p = 0.01",
               "branch point": "branch point (index 0 -> 1) at p = 0.01",
               "monitor": "monitor m changed sign at p = 0.01", "p left": "p left [0, 0.1]",
               "fold(s)": "3 fold(s) passed"}
    for template in made:
        key = next(k for k in samples if k in template)
        assert stop_in_words(samples[key]) != samples[key], template
