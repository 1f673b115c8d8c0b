"""The report: `vacfrac report --quick` builds REPORT.md, index.html and figures/*.png from the
analysed scenes; what it prints is what the data say (events, brackets, fits), every figure is a
real PNG referenced from both documents, a warm rebuild recomputes nothing and changes nothing,
and the HTML pages are checked in tests/report/test_pages.py. The quick report is built once per
test session (tests/report/conftest.py: two builds, cold and warm)."""
import json
import math
import re
import struct
from pathlib import Path

import pytest

from validation.vocabulary import EVENTS

from report.sections import bench as bench_text, tables
from report.sections import headline as H
from report import format as M
from sim.store.entry import read_json_entry
from sim.protocol import energy_drops
from tests import tolerances as T
from tests.reference import file_hashes, synthetic_analysis
from validation.analysis.glide import glide_summary, glide_tracks
from validation.layering.geometry import layering
from validation.analysis.records import EventValue, SceneAnalysis

SECTIONS = ("## 1. Headline", "## 2. The scene", "## 3. Fractionalization", "## 4. Energy against strain",
            "## 5. Other vacancies", "## 6. The paper's Table 1", "## 7. Theory against simulation",
            "## 8. Lowest Hessian eigenvalue", "## 9. How it was computed")
#: what moved to pages of their own: the benchmarks (section 9 before) and the appendices
BENCH_SECTIONS = ("## Accuracy against run time", "## One full sweep", "## Scaling with the number of particles",
                  "## Peers on the identical scene")
APPENDIX_SECTIONS = ("## A. The scenes' parameters and keys", "## B. The theory, derived in sympy",
                     "### Uniform compression of the box", "### Hole of radius")


def _png_size(path: Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _headline_rows(md: str):
    sec = md.split("## 1. Headline", 1)[1].split("\n## ", 1)[0]
    first = next(b for b in sec.split("\n\n") if b.startswith("|"))  # the paper's claims
    lines = first.splitlines()
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = [[c.strip() for c in re.split(r"(?<!\\)\|", ln.strip()[1:-1])] for ln in lines[2:]]
    return head, rows


def _cached_results(cache: Path) -> dict:
    """The analyse_scene results of jitter seed 0 in the cache, by (name, m, minimizer, tau, s,
    strain step)."""
    out = {}
    for p in cache.glob("*.json"):
        if p.name.startswith("stress-") or p.name.endswith("-failed.json"):
            continue
        r = SceneAnalysis.from_json(read_json_entry(p))
        sc = r.scene
        if sc.get("seed", 0) != 0:
            continue
        out[(sc["name"], sc["m"], sc["minimizer"], sc["tol_rel"], sc["step_size"], sc["strain_step"])] = r
    return out


def test_every_section_present(built):
    out, _, _, md, _, _ = built
    text = (out / "REPORT.md").read_text()
    for s in SECTIONS:
        assert s in text, s
    pos = [text.index(s) for s in SECTIONS]
    assert pos == sorted(pos), "sections out of order"


def test_benchmarks_and_appendices_are_pages_of_their_own(built):
    """The benchmark tables and the appendices are on their own pages, linked from the report,
    and no longer in it."""
    out = built[0]
    report, bench, appendix = ((out / n).read_text() for n in ("REPORT.md", "BENCHMARKS.md", "APPENDIX.md"))
    for s in BENCH_SECTIONS:
        assert s in bench and s.lstrip("#") not in report, s
    for s in APPENDIX_SECTIONS:
        assert s in appendix and s.lstrip("#").strip() not in report, s
    assert "(BENCHMARKS.md)" in report and "(APPENDIX.md#a-the-scenes-parameters-and-keys)" in report
    assert "| scene key |" in appendix.split("## B.")[0]


def test_figures_are_real_pngs_referenced_twice(built):
    """Every figure is a real PNG, shown on one of the Markdown pages and on its HTML page."""
    out, info, _, _, _, _ = built
    md = "".join((out / n).read_text() for n in ("REPORT.md", "BENCHMARKS.md", "APPENDIX.md"))
    html = "".join((out / n).read_text() for n in ("index.html", "benchmarks.html", "appendix.html"))
    pngs = sorted((out / "figures").glob("*.png"))
    assert {p.stem for p in pngs} == set(info["figures"])
    for name in ("fig1_scene", "fig2_one_point", "fig3a_energy", "fig3b_gap_vs_size",
                 "fig6_critical_vs_size", "fig_table1", "fig8_eigenvalues"):
        assert name in info["figures"], name
    for p in pngs:
        w, h = _png_size(p)
        assert p.stat().st_size > T.REPORT_PNG_MIN_BYTES, p.name
        assert w > T.REPORT_PNG_MIN_PX and h > T.REPORT_PNG_MIN_PX, (p.name, w, h)
        assert f"(figures/{p.name})" in md, p.name
        assert f'src="figures/{p.name}"' in html, p.name


def test_headline_numbers_carry_brackets(built):
    """The headline's cells are short (at most CELL_MAX characters); every bracketed strain is an
    ordered interval that holds its value, and it is the claims file's number rounded to what its
    bracket supports (the value to its last printed digit, the bracket rounded outwards); every
    note a row points to is there."""
    out, _, _, md, _, _ = built
    head, rows = _headline_rows(md)
    assert head == ["claim", "paper", "this suite [bracket]", "verdict", "note"]
    assert len(rows) >= 10
    for r in rows:
        assert r[3] in ("agrees", "differs", "not computed", "partly"), r
        assert all(len(c) <= H.CELL_MAX for c in r), [c for c in r if len(c) > H.CELL_MAX]
        if r[4].startswith("["):
            assert f"\n{r[4].strip('[]')}. " in md, r[4]
    claims = {H.claim_cell(c["claim"])[0]: c for c in json.loads((out / "claims.json").read_text())}
    n_brackets = 0
    for r in rows:
        m = re.search(r"([-\d.]+) % \[([-\d.]+), ([-\d.]+)\]$", r[2])
        if not m:
            continue
        v, lo, hi = map(float, m.groups())
        assert lo <= v <= hi, r
        c = claims[r[0]]
        fv = float(re.search(r"([-\d.]+) %$", c["suite"]).group(1))
        flo, fhi = map(float, re.search(r"\[([-\d.]+), ([-\d.]+)\] %", c["bracket_or_error"]).groups())
        digits = len(m.group(1).partition(".")[2])
        assert abs(v - fv) <= 0.5 * 10.0 ** -digits + 1e-9, (r, c["suite"])
        assert lo <= flo + 1e-9 and fhi <= hi + 1e-9, (r, c["bracket_or_error"])
        n_brackets += 1
    assert n_brackets >= 3


def test_report_prints_the_data(built):
    """The events of the main case in REPORT.md are the cached analysis numbers, and the Table-1
    reference row is the converged one-point run (newton), not a steepest-descent one."""
    out, _, _, md, _, cache = built
    res = _cached_results(cache)
    main_r = res[("one-point", 8, "newton", None, 0.001, 0.001)]
    row = next(ln for ln in md.splitlines() if ln.startswith("| one-point | 8 × 7 |"))
    for e in EVENTS:
        assert M.event_cell(main_r.event_value(e)) in row, e
    ref = md.split("Converged default beside it", 1)[1].split("\n\n", 2)[1]
    assert M.event_cell(main_r.eps_split) in ref
    f = main_r.fits
    assert M.value_err(f["rigidity_ratio"], f["rigidity_ratio_err"]) in md
    for sc, minim in ((("two-point", 8), "newton"), (("three-point", 8), "newton")):
        r = res[(sc[0], sc[1], minim, None, 0.001, 0.001)]
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {sc[0]} | 8 × 7 |"))
        assert M.event_cell(r.eps_instability) in line


def test_warm_build_recomputes_nothing_and_changes_nothing(built):
    out, info1, info2, md1, html1, _ = built
    assert len(info1["computed"]) + len(info1["failed"]) >= 1 or info1["n_scenes"] > 0
    assert info2["computed"] == [], info2["computed"]
    assert (out / "REPORT.md").read_text() == md1
    assert (out / "index.html").read_text() == html1
    # every file byte for byte but the run-time files (git ignores them: report.build.TIMING_FILES),
    # so that `make report` with unchanged results leaves the committed tree clean
    from report.build import TIMING_FILES
    before, after = info1["files"], file_hashes(out)
    assert set(before) == set(after) and set(TIMING_FILES) <= set(after)
    changed = sorted(k for k in after if before[k] != after[k])
    assert set(changed) <= set(TIMING_FILES), changed


def _disl(x, y, bx=1.0, by=math.sqrt(3.0)):
    return dict(position=[x, y], burgers=[bx, by], b=math.hypot(bx, by),
                angle_deg=math.degrees(math.atan2(by, bx)))


def test_glide_tracks_follow_60_degree_paths():
    """Two dislocations with opposite b gliding apart along the 60-degree line, one bond (2 R) per
    push, plus a b = 0 artefact: two tracks, both at 60 degrees, the artefact ignored."""
    c = (20.0, 15.0)
    u = (math.cos(math.radians(60)), math.sin(math.radians(60)))
    steps = []
    for k in range(6):
        d = 1.0 + 2.0 * k
        steps.append(dict(step=k + 1, strain=0.001 * (k + 1), dislocations=[
            _disl(c[0] + d * u[0], c[1] + d * u[1]),
            _disl(c[0] - d * u[0], c[1] - d * u[1], -1.0, -math.sqrt(3.0)),
            dict(position=[5.0, 5.0], burgers=[0.0, 0.0], b=0.0, angle_deg=None)]))
    tracks = glide_tracks(steps)
    assert len(tracks) == 2 and all(len(t.points) == 6 for t in tracks)
    g = glide_summary(tracks)
    assert g.move_mean == pytest.approx(60.0, abs=T.REPORT_GLIDE_ANGLE_ATOL)
    assert g.burgers_mean == pytest.approx(60.0, abs=T.REPORT_GLIDE_ANGLE_ATOL)
    assert g.max_length == pytest.approx(10.0, rel=1e-12)
    assert g.along_60 and g.to_json()["n_tracks"] == 2
    # a jump longer than max_jump starts a new track: no path survives the cut at 1 step
    assert glide_tracks(steps, max_jump=1.0) == ()


def test_step_readouts():
    """Energy drops are exactly the pushes after which U falls, with their size."""
    e = [0.0, 1.0, 2.0, 1.5, 2.5, 2.0]
    strain = [0.01 * (k + 1) for k in range(6)]
    assert energy_drops(strain, e) == [(0.03, 0.04, 0.5), (0.05, 0.06, 0.5)]


def test_size_scaling_reads_the_layering_geometry():
    """eps_rows = sqrt(3) R / H0 is the strain at which n - 1 stress-free rows fit: H0 (1 - eps_rows)
    = 2 R + (n - 2) sqrt(3) R. A vanishing exactly there prints the ratio 1.000 and the piston
    displacement sqrt(3) R = 1.732 R."""
    n = 19
    H0 = 2.0 + (n - 1) * math.sqrt(3.0)
    e_rows = math.sqrt(3.0) / H0
    assert H0 * (1 - e_rows) == pytest.approx(2.0 + (n - 2) * math.sqrt(3.0), rel=1e-15)
    ev = EventValue(e_rows, (e_rows - 5e-5, e_rows + 5e-5))
    r = synthetic_analysis({"m": 20, "n": n, "R": 1.0}, eps_split=ev, eps_vanish=ev)
    line = tables.size_scaling_table([("m = 20", r, layering(r))])[2]
    assert "| 1.732 ± 0.002 |" in line and "| 1.000 ± 0.001 |" in line and M.pct(e_rows) in line


def test_claims_table_written_as_csv_and_json(built):
    """The comparison table is also written as claims.csv and claims.json, the same rows as the
    headline table, with the columns of validation.paper.claims.COLUMNS."""
    import csv
    from validation.vocabulary import CLAIM_COLUMNS as COLUMNS
    out = built[0]
    rows = json.loads((out / "claims.json").read_text())
    assert rows and all(tuple(r) == COLUMNS for r in rows)
    with open(out / "claims.csv") as fh:
        rd = list(csv.DictReader(fh))
    assert [r["claim"] for r in rd] == [r["claim"] for r in rows]
    md = (out / "REPORT.md").read_text()
    for r in rows:
        assert H.claim_cell(r["claim"])[0] in md or r["claim"].startswith("Table 1"), r["claim"]


def test_default_setting_paragraph_quotes_the_measured_rows():
    """Section 9 says which setting is the default and why, with numbers from accuracy.json: the
    two Newton rows around the default tolerance, the fastest other method at that accuracy and
    its time ratio, and how many states the unverified settings leave on saddles."""
    entries = [
        dict(label="newton tol_abs=1e-08 verified", wall_s_median=0.1, energy_rel_error_max=1e-10,
             eps_vanish=0.066, n_not_minima=None),
        dict(label="newton tol_abs=1e-10 verified", wall_s_median=0.12, energy_rel_error_max=2e-14,
             eps_vanish=0.066, n_not_minima=None),
        dict(label="fire tol_abs=1e-12 verified", wall_s_median=2.4, energy_rel_error_max=5e-14),
        dict(label="fire tol_abs=1e-06", wall_s_median=0.3, energy_rel_error_max=0.03, n_not_minima=7),
        dict(label="sd s=0.001 tau=0.1", wall_s_median=0.4, energy_rel_error_max=0.3, n_not_minima=40),
    ]
    from validation.bench.suite.verdicts import default_setting
    text = bench_text.default_setting_paragraph(default_setting(entries))[0]
    assert "tol_abs = 1e-9" in text and "verified" in text
    assert "20 % more time" in text and "does not move" in text
    assert "`fire tol_abs=1e-12 verified` at 2.4 s, 20x slower" in text
    assert "7 to 40 of them" in text
    assert default_setting(entries[2:]) is None and bench_text.default_setting_paragraph(None) == []


def test_size_series_with_the_papers_own_relaxation(built):
    """The claims table has the size series relaxed by the paper's steepest descent (no minimum
    check) beside the default one, with a value per size; its note carries the spread and the
    bisection resolution."""
    _, _, _, md, _, _ = built
    head, rows = _headline_rows(md)
    row = next(r for r in rows if r[0].startswith("ε_c depends weakly on size, with the paper's own"))
    assert "m=6:" in row[2] and "m=8:" in row[2]
    note = md.split(f"\n{row[4].strip('[]')}. ", 1)[1].splitlines()[0]
    assert "spread" in note and "bisected to" in note and "steepest descent" in note
    assert row[3] in ("agrees", "differs")


def test_progress_hears_every_scene_from_its_start(tmp_path):
    """compute_scenes tells the progress display when each scene starts, after each of its
    pushes, when its sweep is done and its bisections begin, and when it is done (in this
    order), and the display shows the scenes done and started."""
    import io

    from report.progress import PhaseProgress
    from sim.scene import named_scene
    from validation.paper.scenes import compute_scenes
    scenes = {"small": named_scene("one-point", m=4), "same": named_scene("one-point", m=4)}
    events = []
    stream = io.StringIO()
    bar = PhaseProgress("scenes", 1, "scenes", stream, plain=True)

    def hear(event, label):
        events.append((event, label))
        bar(event, label)
    results, computed = compute_scenes(scenes, tmp_path, jobs=1, progress=hear)
    bar.close()
    assert results["small"] is results["same"] and computed == {"small": True, "same": True}
    names = [e for e, _ in events]
    assert names[0] == "started" and names[-1] == "done" and names.count("done") == 1
    assert names.count("step") > 0 and "step" not in names[:1]
    assert names.count("phase") == 1 and "step" not in names[names.index("phase"):]
    assert bar.status() == "1/1 scenes done, 1 started"
    assert stream.getvalue().splitlines()[-1].startswith("report: scenes done: 1/1 scenes in ")


def test_figure_list_is_explicit_and_each_name_once():
    """Every figure of the report is listed once, with a caption; the stress figures are the
    functions of report.sections.stress, named after them."""
    from report.sections import stress as stress_section
    from report.figures.catalogue import FIGURES
    names = [f.name for f in FIGURES]
    assert len(names) == len(set(names)) and all(f.caption.endswith(".") for f in FIGURES)
    stress = [n for n in names if n.startswith("stress_")]
    assert stress and all(callable(getattr(stress_section, n.removeprefix("stress_"))) for n in stress)


def test_table1_comparison_reads_the_observable():
    """Two grid points whose first push without the vacancy is the paper's value and one that is
    one push off: 2 of 3 agree; the split strain closest to the paper's values is named; a
    reference run gives the sd - newton ranges."""
    from validation.paper.table1 import Table1Run, compare_table1
    ev = lambda v: EventValue(v, (v - 1e-4, v + 1e-4))  # noqa: E731

    def run(tau, s, paper, first, split, vanish):
        return Table1Run(f"{tau}-{s}", tau, s, paper, None, push=0.01, first_push_gone=first,
                         events={"symmetry_break": None, "split": ev(split), "vanish": ev(vanish),
                                 "instability": ev(vanish)}, capped=0, n_steps=10)
    grid = (run(0.001, 0.001, 0.07, 0.07, 0.068, 0.072), run(0.005, 0.001, 0.08, 0.08, 0.079, 0.083),
            run(0.01, 0.001, 0.09, 0.10, 0.085, 0.095))
    ref = Table1Run("1 % pushes", None, None, None, None, push=0.01, first_push_gone=0.07,
                    events={"split": ev(0.064), "vanish": ev(0.066)})
    c = compare_table1(grid, (ref,))
    assert (c.n_points, c.n_same_push, c.push) == (3, 2, 0.01)
    assert c.closest == "split" and c.deviations["split"] == pytest.approx((0.002 + 0.001 + 0.005) / 3)
    (sp, va) = c.spans
    assert sp.event == "split" and sp.moves and sp.spread == pytest.approx(0.017)
    (r,) = c.references
    assert r.closer_to_six == "split" and r.differences["split"] == pytest.approx((0.004, 0.021))


def test_report_opens_with_the_picture_from_the_studies(built):
    """The first paragraph under the title is the picture (report.sections.layering), its
    exponents those of scans/results/box-scale.json; the size-law section holds the studies'
    tables and figures."""
    from tests import REPO
    md = built[3]
    first = md.split("\n\n")[1]
    assert first.startswith("**What sets ε_c in this box.**")
    vac = next(s for s in json.loads((REPO / "scans" / "results" / "box-scale.json").read_text())
               if (s["base"], s["key"]) == ("one-point", "eps_vanish"))
    p, e = vac["power_wide"]["p"], vac["power_wide"]["p_err"]
    assert f"p_H = {p[0]:.3f} ± {e[0]:.3f}" in md.split("\n## ", 1)[0]
    for name in ("fig_box_scale", "fig_hysteresis", "fig_failure_sites"):
        assert f"(figures/{name}.png)" in md
