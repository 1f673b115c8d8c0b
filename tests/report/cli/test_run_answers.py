"""What the command line answers (issue 28): every flag has help text; `vacfrac run` ends with the
events of its sweep (energy drops with their strains and rows, the rows at both ends, why it
stopped, in words) and the scene's sites with their positions, and writes them to summary.json
and --json; `run` and `validate` print the same scene key for the same TOML; event states are
words ("not applicable: the scene has no mirror symmetry"); the README's TOML example is centred
where it says."""
import argparse
import json
import math
import re
import tomllib

from report.cli import main, parser
from report.cli.validate import event_state
from sim.lattice import centre_site, site_position
from sim.scene import named_scene
from sim.scene_file import scene_from_dict
from tests import REPO
from tests.reference import bracketed, synthetic_analysis
from validation.analysis.topology import mirror_permutation

SCENE_TOML = 'base = "one-point"\nm = 8\nn = 7\nobservables = ["positions"]\n'


def _parsers(p, path=("vacfrac",)):
    yield path, p
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                yield from _parsers(sub, path + (name,))


def test_every_flag_of_every_command_has_help_text():
    missing = [f"{' '.join(path)} {a.option_strings or a.dest}"
               for path, p in _parsers(parser()) for a in p._actions
               if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))
               and not (a.help or "").strip()]
    assert missing == []


def test_run_ends_with_its_events_and_sites_and_writes_them(tmp_path, capsys):
    """m = 8: the sweep's one energy drop (rows 7 -> 6, read from the recorded positions) with its
    strains, the stop reason with the drop's strain, the centre site with its position; the same
    in summary.json and --json; the drop is the energy difference of its two steps."""
    toml = tmp_path / "s.toml"
    toml.write_text(SCENE_TOML)
    out = tmp_path / "run"
    assert main(["run", str(toml), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    summ = json.loads((out / "summary.json").read_text())
    ev, sites = summ["events"], summ["sites"]
    (drop,) = ev["energy_drops"]
    steps = {s["step"]: s for s in summ["steps"]}
    k = drop["step"]
    assert drop["strain_before"] == steps[k - 1]["strain"] and drop["strain_after"] == steps[k]["strain"]
    assert math.isclose(drop["drop"], steps[k - 1]["energy"] - steps[k]["energy"], rel_tol=1e-12)
    assert (drop["rows_before"], drop["rows_after"]) == (7, 6) and ev["rows"] == {"start": 7, "end": 6}
    assert ev["stop"] == f"50 pushes after the last energy drop, at {100 * drop['strain_after']:.3f} % (stop = \"after_drop\")"
    kc, jc = centre_site(8, 7)
    assert sites["centre"] == {"site": [kc, jc], "position": list(site_position(kc, jc, 8))}
    assert sites["vacancies"] == [sites["centre"]] and sites["mirror_symmetric"] is True
    assert "row k from the floor" in sites["convention"]
    lines = text.splitlines()
    assert lines[0] == "energy drops: 1"
    assert re.fullmatch(rf"  {100 * drop['strain_before']:.3f} % -> {100 * drop['strain_after']:.3f} % "
                        rf"\(step {k}\): drop [0-9.e-]+ E R\^\(alpha \+ 1/2\), rows 7 -> 6", lines[1])
    assert lines[2] == "rows: 7 at the start, 6 at the end" and lines[3] == f"stopped: {ev['stop']}"
    assert lines[4].startswith(f"sites (row k, index j): centre ({kc}, {jc}) at x = 8, y = ")
    assert lines[4].endswith("mirror symmetric")
    assert main(["run", str(toml), "--out", str(out), "--quiet", "--json"]) == 0  # resumed: done
    got = json.loads(capsys.readouterr().out)
    assert got["events"] == ev and got["sites"] == sites and "scene_key_covers" in got
    assert main(["validate", str(toml), "--json"]) == 0
    val = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert val["scene_key"] == got["scene_key"] == summ["scene_key"]
    assert val["analysed_scene_key"] != val["scene_key"] and "analysed_scene_key" in val["scene_key_covers"]
    assert set(val["event_states"].values()) == {"seen"}
    assert val["energy_gap"] > 0 and len(val["energy_definitions"]) == 2


def test_event_states_in_words():
    """An off-centre vacancy has no mirror symmetry: its symmetry break is "not applicable", not
    "not seen"; a centred one that never broke it is "not seen up to" the sweep's last strain."""
    off = named_scene("one-point", m=8, vacancies=((3, 2),))
    on = named_scene("one-point", m=8)
    assert mirror_permutation(off) is None and mirror_permutation(on) is not None
    res = synthetic_analysis(off.to_dict(), steps=({"strain": 0.15},), eps_split=bracketed(0.1, 0.1001))
    assert event_state(off, res, "symmetry_break", mirror_permutation).startswith(
        "not applicable: the scene has no mirror symmetry")
    assert event_state(on, res, "symmetry_break", mirror_permutation) == "not seen up to 15.00 % (the sweep's last step)"
    assert event_state(off, res, "split", mirror_permutation) == "seen"


def test_the_readme_toml_example_is_centred():
    """The README's scene file puts its vacancy on the centre site (a site off the centre has no
    mirror symmetry, silently)."""
    text = (REPO / "README.md").read_text()
    block = re.search(r"\n(    base = \"one-point\"\n(?:    .*\n)+)", text).group(1)
    sc = scene_from_dict(tomllib.loads("\n".join(ln[4:] for ln in block.splitlines())))
    assert sc.vacancies == (centre_site(sc.m, sc.n),)
    assert mirror_permutation(sc) is not None
