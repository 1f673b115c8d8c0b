"""``vacfrac studies``: bad input exits 2 naming the flag or the name before any work; a file
there is refused without --force; a study rerun into another folder writes the committed
numbers (box-scale: the exponents against H0 and W are the same, bit for bit)."""
import json

from report.cli import main
from tests import REPO
from validation.layering.studies import NAMES, STUDIES

RESULTS = REPO / "scans" / "results"


def test_every_study_writes_a_committed_file():
    assert len(set(NAMES)) == len(NAMES) == len(STUDIES)
    assert all((RESULTS / s.file).is_file() for s in STUDIES)


def test_unknown_study_is_refused_naming_the_studies(capsys):
    assert main(["studies", "hysteresys"]) == 2
    err = capsys.readouterr().err
    assert "NAME" in err and "hysteresis" in err and "\n" == err[-1] and err.count("\n") == 1


def test_an_existing_file_is_refused_without_force(tmp_path, capsys):
    (tmp_path / "box-scale.json").write_text("[]\n")
    assert main(["studies", "box-scale", "--out", str(tmp_path), "--tables", str(RESULTS)]) == 2
    err = capsys.readouterr().err
    assert "--force" in err and "box-scale.json" in err
    assert (tmp_path / "box-scale.json").read_text() == "[]\n"  # nothing written


def test_missing_scan_tables_are_refused_naming_the_flag(tmp_path, capsys):
    assert main(["studies", "box-scale", "--out", str(tmp_path / "o"), "--tables", str(tmp_path)]) == 2
    assert "--tables" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_box_scale_rerun_gives_the_committed_exponents(tmp_path, capsys):
    assert main(["studies", "box-scale", "--out", str(tmp_path), "--tables", str(RESULTS)]) == 0
    err = capsys.readouterr().err
    assert "[1/1] box-scale" in err and "wrote" in err  # progress on stderr
    assert json.loads((tmp_path / "box-scale.json").read_text()) == \
        json.loads((RESULTS / "box-scale.json").read_text())
    assert main(["studies", "box-scale", "--out", str(tmp_path), "--tables", str(RESULTS),
                 "--force", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_list_names_every_study(capsys):
    assert main(["studies", "--list"]) == 0
    out = capsys.readouterr().out
    assert all(n in out for n in NAMES)


def test_summary_prints_the_files_numbers(capsys):
    """--summary computes nothing: its exponents and loop widths are box-scale.json's and
    hysteresis.json's."""
    assert main(["studies", "--summary", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    vac = next(s for s in json.loads((RESULTS / "box-scale.json").read_text())
               if (s["base"], s["key"]) == ("one-point", "eps_vanish"))
    assert [got["wide"]["p_H0"], got["wide"]["p_W"]] == vac["power_wide"]["p"]
    loops = {(lp["name"], lp["m"]): lp for lp in json.loads((RESULTS / "hysteresis.json").read_text())["loops"]}
    assert [lp["width"] for lp in got["loops"]] == [loops[("one-point", m)]["width"] for m in (20, 40)]
    assert main(["studies", "--summary"]) == 0
    text = capsys.readouterr().out
    assert f"p_H0 = {vac['power_wide']['p'][0]:.3f}" in text and "m = 40: up" in text
    assert main(["studies", "--json"]) == 2
    assert "--json" in capsys.readouterr().err
