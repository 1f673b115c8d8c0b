"""validation.stress.linear_regime and report.sections.stress: simulated stresses in the linear regime against
the theory (paper, Sec. "Stress analysis of vacancy structure").

Identities run on small scenes (m = 8..10); the Kirsch comparison needs rings outside the core
and off the walls, which only the paper's box (m = 20, n = 19) has, so one module-scoped
``stress_analysis`` of it (~2 s) serves those tests and the report tests.
"""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tests.reference import affine_lattice, synthetic_analysis
from sim.contact import pair_potential, wall_potential
from sim.contact import Law
from sim.neighbours import cell_list_pairs
from sim.scene import named_scene
from theory.isotropic.kirsch import kirsch_cartesian
from theory.dislocation.passing import passing_stress_over_mu, resolved_shear_over_P
from tests.tolerances import (AFFINE_ONE_THIRD_ATOL, AFFINE_RATIO_RTOL, CONCENTRATION_SIGMAS,
                        CORE_RESIDUAL_FACTOR, KIRSCH_FIT_ATOL, STRESS_MEAN_ROUNDOFF_RTOL,
                        STRESS_VIRIAL_SUM_RTOL, VORONOI_AREA_SUM_RTOL)
from validation.stress import hole_fit, linear_regime as stress
from validation.stress import particles as ps
from validation.analysis.records import EventValue


@pytest.fixture(scope="module")
def paper_result():
    return stress.stress_analysis(passing=False)


def _relaxed(name, m, eps):
    sc = named_scene(name, m=m)
    st, = stress.relaxed_states(sc, [eps])
    return sc, st


# ---------------------------------------------------------------- per-particle stress

def test_voronoi_areas_partition_the_box():
    """Mirror-closed Voronoi cells of a jittered, compressed lattice are positive and sum to W H;
    on a regular grid of 2 x 3 points every cell is exactly W H / 6."""
    pos, _, W, H = affine_lattice(8, 7, eps=0.01, vacancies=((3, 3),))
    pos = pos + 0.05 * np.random.default_rng(3).uniform(-1, 1, pos.shape)
    area = ps.voronoi_areas(pos, W, H)
    assert np.all(area > 0)
    assert area.sum() == pytest.approx(W * H, rel=VORONOI_AREA_SUM_RTOL)
    grid = np.array([[x, y] for x in (1.0, 3.0) for y in (1.0, 3.0, 5.0)])
    np.testing.assert_allclose(ps.voronoi_areas(grid, 4.0, 6.0), 4.0, rtol=VORONOI_AREA_SUM_RTOL)


def test_voronoi_rejects_centres_outside_the_box():
    with pytest.raises(ValueError, match="inside the box"):
        ps.voronoi_areas(np.array([[1.0, 1.0], [5.0, 1.0]]), 4.0, 2.0)


def test_affine_lattice_loads_only_the_inclined_contacts():
    """Affine uniaxial strain of the perfect lattice: each bulk particle carries four inclined
    contacts along (+-1, sqrt(3)(1 - eps)) and the horizontal ones stay tangential, so
    sigma_xx / sigma_yy = 1/(3 (1 - eps)^2) per particle, -> 1/3 (to 1e-3 at eps = 1e-3)."""
    eps = 1e-3
    sc = named_scene("perfect", m=10)
    st = stress.affine_state(sc, eps)
    ff = ps.far_field(st, sc.W)
    exact = 1.0 / (3.0 * (1.0 - eps) ** 2)
    assert ff["ratio"] == pytest.approx(exact, rel=AFFINE_RATIO_RTOL)
    assert abs(ff["ratio"] - 1.0 / 3.0) <= AFFINE_ONE_THIRD_ATOL
    x, y = st["pos_n2"].T
    bulk = (np.minimum(x, sc.W - x) >= ps.WALL_CLEARANCE) & (np.minimum(y, st["H"] - y)
                                                                 >= ps.WALL_CLEARANCE)
    v = st["virial_n22"][bulk]
    np.testing.assert_allclose(v[:, 0, 0] / v[:, 1, 1], exact, rtol=AFFINE_RATIO_RTOL)
    np.testing.assert_allclose(v[:, 0, 1], 0.0, atol=AFFINE_RATIO_RTOL * np.abs(v[:, 1, 1]).max())


def test_sigma_times_area_sums_to_the_total_virial():
    """sum_i sigma_i A_i (Voronoi A_i) equals the total virial summed independently over the
    pairs (r_ij (x) f_ij) and the walls (h V_pw'(h) on the normal component)."""
    sc, st = _relaxed("one-point", 10, 0.005)
    law = Law.from_scene(sc)
    pos, H = st["pos_n2"], st["H"]
    area = ps.voronoi_areas(pos, sc.W, H)
    total = (ps.particle_stress(st["virial_n22"], area) * area[:, None, None]).sum(axis=0)
    i_p, j_p = cell_list_pairs(pos, sc.W, H, 2.0 * sc.R + 0.3)
    ref = np.zeros((2, 2))
    for i, j in zip(i_p, j_p):
        d = pos[j] - pos[i]
        r = math.hypot(*d)
        if r < 2.0 * sc.R:
            dphi = pair_potential(r, sc.R, sc.alpha, law.c_pp)[1]
            ref += np.outer(d, dphi / r * d)
    for h_n, comp in ((pos[:, 0], 0), (sc.W - pos[:, 0], 0), (pos[:, 1], 1), (H - pos[:, 1], 1)):
        for h in h_n:
            ref[comp, comp] += h * wall_potential(h, sc.R, sc.alpha, law.c_pw)[1]
    np.testing.assert_allclose(total, ref, rtol=STRESS_VIRIAL_SUM_RTOL,
                               atol=STRESS_VIRIAL_SUM_RTOL * np.abs(ref).max())


@pytest.mark.parametrize("name", ["perfect", "one-point"])
def test_mean_sigma_yy_is_minus_the_piston_pressure(name):
    """The Voronoi-weighted box mean of sigma_yy is -P = -F_piston / W within the equilibrium
    bound N fmax / W (virial theorem), and the areas sum to W H."""
    sc = named_scene(name, m=10)
    for st in stress.relaxed_states(sc, [0.002, 0.005]):
        chk = ps.mean_stress_check(st, sc.W)
        assert chk["area_sum"] == pytest.approx(chk["box_area"], rel=VORONOI_AREA_SUM_RTOL)
        assert abs(chk["syy_mean_voronoi"] + chk["P"]) <= (chk["bound"]
                                                          + STRESS_MEAN_ROUNDOFF_RTOL * chk["P"])


def test_relaxed_ratio_exceeds_the_affine_one_once_horizontal_contacts_load():
    """In the relaxed perfect box the horizontal contacts carry load (pushed by the inclined ones)
    and the bulk ratio rises above the affine 1/(3 (1 - eps)^2); they carry a far larger share in
    the vacancy lattice."""
    for eps in (0.005, 0.01):
        sc, st = _relaxed("perfect", 10, eps)
        law = Law.from_scene(sc)
        ff = ps.far_field(st, sc.W)
        cp = ps.contact_families(st, sc.W, law)
        assert ff["ratio"] > 1.0 / (3.0 * (1.0 - eps) ** 2)
        assert 0.0 < cp["xx_share_h"] < 0.05
        _, sv = _relaxed("one-point", 10, eps)
        cv = ps.contact_families(sv, sc.W, law)
        assert cv["xx_share_h"] > 3 * cp["xx_share_h"]


# ---------------------------------------------------------------- Kirsch machinery

def test_hole_radius_fit_recovers_manufactured_kirsch_data():
    """Per-particle virials set to A_i times the exact Cartesian Kirsch stress of a hole of radius
    a0 = 1.4 R: the ring/sector profiles equal the polar Kirsch averages (the polar rotation and
    the sigma_rtheta folding are consistent) and the fit returns a0."""
    a0, P1, P2 = 1.4, 0.35, 1.0
    sc = named_scene("one-point", m=20)
    pos, _, W, H = affine_lattice(sc.m, sc.n, eps=0.0, vacancies=sc.vacancies)
    centre = stress.vacancy_centre(sc, pos, H)
    area = ps.voronoi_areas(pos, W, H)
    d = pos - centre
    vir = kirsch_cartesian(d[:, 0], d[:, 1], a0, P1, P2) * area[:, None, None]
    bins = ps.ring_profiles(pos, vir, area, centre, W, H)
    np.testing.assert_allclose(bins["sim"], hole_fit.kirsch_profiles(bins, pos, area, centre, a0, P1, P2),
                               rtol=1e-12, atol=1e-12)
    fit = hole_fit.fit_hole_radius(bins, pos, area, centre, P1, P2)
    assert fit["a"] == pytest.approx(a0, abs=KIRSCH_FIT_ATOL)
    assert fit["rms_over_P2"] < 1e-6


def test_folded_sectors_avoid_lattice_directions():
    """The first shells' directions (0, 30, 60, 90 deg and mirrors) fall inside sectors, never on
    an edge: 0 -> sector 0, 30 and 60 -> sector 1 (45 deg), 90 -> sector 2."""
    th = np.radians([0, 30, 60, 90, 120, 150, 180, -30, -60, -90])
    assert ps.folded_sector(th).tolist() == [0, 1, 1, 2, 1, 1, 0, 1, 1, 2]


# ---------------------------------------------------------------- the paper's box

def test_kirsch_residual_falls_outside_the_core(paper_result):
    """Per-ring rms(simulation - Kirsch): the core ring is CORE_RESIDUAL_FACTOR times worse than
    any ring outside the core; outside it the residual falls with r (negative log-log slope) for
    the fitted a and for a = R, until the rings that hold the wall rows, which deviate again."""
    rows = paper_result.vacancy.ring_residuals
    outside = [r for r in rows if not r.core and not r.wall]
    core1 = rows[0]
    assert core1.core and len(outside) >= 3
    for key in ("rms_fit_over_P2", "rms_a1_over_P2"):
        vals = np.array([getattr(r, key) for r in outside])
        rs = np.array([r.r_mean for r in outside])
        assert getattr(core1, key) > CORE_RESIDUAL_FACTOR * vals.max()
        assert np.polyfit(np.log(rs), np.log(vals), 1)[0] < 0
    walls = [r for r in rows if r.wall]
    assert walls and min(r.rms_fit_over_P2 for r in walls) > max(r.rms_fit_over_P2 for r in outside)


def test_concentration_factor_is_kirsch_at_the_first_shell_not_3_minus_nu(paper_result):
    """sigma_thth of the side neighbours over sigma_yy(far): 3 - nu is the hole-edge value (r = a),
    but the first shell sits at r ~ 2R ~ 2a, where Kirsch with a = R gives ~1.23. The measured
    factor (lattice area) agrees with that, within CONCENTRATION_SIGMAS error bars, and lies many
    error bars below 3 - nu; the Voronoi value is lower (the cells take in part of the hole)."""
    c = paper_result.vacancy.concentration
    assert c.n == 2 and c.r_mean == pytest.approx(2.0, abs=0.05)
    assert abs(c.lattice - c.kirsch_a1) <= CONCENTRATION_SIGMAS * c.lattice_err
    assert c.lattice < c.theory - 10 * c.lattice_err
    assert c.voronoi < c.lattice
    assert c.theory == pytest.approx(3.0 - 1.0 / 3.0)


def test_far_field_of_the_box(paper_result):
    """Perfect lattice far field: sigma_xx/sigma_yy within its spread of the affine ratio and of the
    lattice theory's C_xxyy/C_yyyy; the box mean of sigma_yy is -P; the bulk carries
    -sigma_yy/P ~ m/(m - 1) (the side-wall particles carry less), above 1 for both lattices."""
    p = paper_result.params
    for row in paper_result.far_field:
        fp = row.perfect
        assert abs(fp.ratio - row.affine_ratio) <= fp.ratio_err
        assert abs(fp.ratio - row.lattice_lateral_ratio) <= fp.ratio_err
        assert fp.syy_over_P == pytest.approx(p.side_wall_factor, abs=fp.syy_std / fp.P)
        assert row.vacancy.syy_over_P > 1.0
        mv = row.mean_vacancy
        assert abs(mv.syy_mean_voronoi + mv.P) <= mv.bound + STRESS_MEAN_ROUNDOFF_RTOL * mv.P


def test_glide_frame_stresses(paper_result):
    """The two dislocations of the bound pair have b at +-60 deg (mod 180) and, mirror images,
    the same resolved shears; the far field's resolved shear is (sigma_yy - sigma_xx)(far) sqrt(3)/4
    with the sign of the theory's sqrt(3)(nu - 1) P / 4."""
    vac = paper_result.vacancy
    g = vac.glide
    assert len(g) == 2
    for d in g:
        assert min(abs(((d.angle_deg - t + 90) % 180) - 90) for t in (60, -60)) < 1.0
        ff = vac.far_field
        phi = math.radians(d.angle_deg)
        expect = 0.5 * (ff.syy - ff.sxx) * math.sin(2 * phi) + ff.sxy * math.cos(2 * phi)
        assert d.tau_far == pytest.approx(expect, rel=1e-9)
        assert np.sign(d.tau_far) == np.sign(d.tau_theory)
    assert g[0].tau_core == pytest.approx(g[1].tau_core, rel=1e-3)


def test_critical_load_against_the_passing_estimate():
    """On a synthetic sweep with P linear in strain, the load before the event is read on the
    pre-event branch (not across the drop) and P_c = mu / (2 sqrt(3) pi (1 - nu)^2) (h = b)."""
    sc = named_scene("one-point")
    steps = [dict(strain=e, piston_force=sc.W * (1.0 + 10.0 * e)) for e in (0.01, 0.02, 0.03)]
    steps.append(dict(strain=0.04, piston_force=0.0))                     # after a drop
    crit = synthetic_analysis(sc.to_dict(), steps=tuple(steps), eps_split=EventValue(0.035, (0.03, 0.04)))
    nu = 1.0 / 3.0
    out = stress.critical_load(crit, sc, nu, c_pp=1.0)
    e = out.eps_split
    assert e.P == pytest.approx(1.35, rel=1e-12)
    assert e.P_passing == pytest.approx(e.mu_lattice / (2 * math.sqrt(3) * math.pi * (1 - nu) ** 2),
                                           rel=1e-12)
    assert e.tau_passing == pytest.approx(float(passing_stress_over_mu(nu)) * e.mu_lattice)
    assert e.tau == pytest.approx(float(resolved_shear_over_P(nu)) * 1.35)
    assert out.eps_vanish is None


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="strains"):
        stress.relaxed_states(named_scene("perfect", m=8), [0.0025])
    with pytest.raises(ValueError, match="nu_theory"):
        stress.stress_analysis(nu_theory=1.5)
    with pytest.raises(ValueError, match="far_radius"):
        sc, st = _relaxed("one-point", 8, 0.002)
        ps.far_field(st, sc.W, centre_2=np.array([sc.W / 2, st["H"] / 2]), far_radius=8.0)


# ---------------------------------------------------------------- report

def test_result_is_json(paper_result):
    back = json.loads(json.dumps(paper_result.to_json(), allow_nan=False))
    assert back["params"]["m"] == 20 and len(back["far_field"]) == 3


def test_result_reads_back_unchanged(paper_result):
    """to_json -> from_json -> to_json is the identity on the analysis (the cache entry), with a
    critical load and a passing record in it too."""
    from validation.stress import anisotropic as an_s
    from validation.stress.records import CriticalLoad, EventLoad, StressAnalysis
    tans = {e: (an_s.Tangent.of("vacancy", e, _iso_tangent()),) for e in (0.05, 0.06)}
    load = EventLoad(0.06, 1.3, 0.4, 2.0, 0.05, 0.2, 6.5, 0.9)
    full = replace(paper_result, passing=an_s.anisotropic_passing(tans, 20, 19),
                   critical=CriticalLoad(0.066, load, None))
    for res in (paper_result, full):
        data = json.loads(json.dumps(res.to_json()))
        assert StressAnalysis.from_json(data).to_json() == data


def test_markdown_quotes_the_numbers(paper_result):
    from report.sections.stress import stress_markdown
    text = stress_markdown(paper_result)
    assert text.startswith("## 7. Theory against simulation in the linear regime")
    fit = paper_result.vacancy.fit
    assert f"{fit.a:.3f} ± {fit.a_err:.3f}" in text
    c = paper_result.vacancy.concentration
    assert f"{c.lattice:.3f} ± {c.lattice_err:.3f}" in text
    assert "nan" not in text.lower().replace("nanometre", "")
    a = paper_result.vacancy.anisotropic
    assert "### 7.4 The solid this packing is: the anisotropic hole" in text
    kir, vac = a.theories[0], next(t for t in a.theories if t.label == "anisotropic, vacancy, symmetric")
    assert f"{100 * kir.long_range_rms_over_P2:.2f} %" in text
    assert f"{vac.concentration_first_shell:.3f}" in text
    assert "### 7.5" not in text          # the fixture skips the passing sweep


def test_markdown_renders_the_passing_estimate(paper_result):
    """With a passing record (an isotropic tangent at three strains) section 7.5 quotes its
    self-consistent value and the paper's."""
    from report.sections.stress import stress_markdown
    from validation.stress import anisotropic as an_s
    tans = {e: (an_s.Tangent.of("vacancy", e, _iso_tangent()),) for e in (0.05, 0.06, 0.07)}
    res = replace(paper_result, passing=an_s.anisotropic_passing(tans, 20, 19))
    text = stress_markdown(res)
    assert "### 7.5 The passing estimate with the packing's own tangent" in text
    assert "**6.13 %** with the vacancy far-field tangent" in text and "6.89 %" in text


@pytest.mark.parametrize("name", ["fig_stress_maps", "fig_ring_profiles", "fig_far_field",
                                  "fig_anisotropic_passing"])
def test_figures_have_labelled_axes(paper_result, name):
    import report.sections.stress as sec
    fig = getattr(sec, name)(paper_result)
    axes = fig.get_axes()
    assert axes
    for ax in axes:
        if hasattr(ax, "_colorbar"):
            assert ax.get_ylabel() or ax.get_xlabel()
            continue
        if not ax.get_visible():
            continue
        shared_x = ax.get_xlabel() or any(o.get_xlabel() for o in ax.get_shared_x_axes().get_siblings(ax))
        shared_y = ax.get_ylabel() or any(o.get_ylabel() for o in ax.get_shared_y_axes().get_siblings(ax))
        assert shared_x and shared_y, f"{name}: unlabelled axes {ax.get_title()!r}"
        assert "(" in (ax.get_ylabel() or "(") and "(" in (ax.get_xlabel() or "("), "units in labels"


# ---------------------------------------------------------------- the anisotropic solid

def _iso_tangent(lam=1.0, mu=1.0):
    from theory.lattice.stiffness import voigt_to_tensor
    return voigt_to_tensor([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


def test_symmetric_stiffness_choices():
    """The symmetric part of a symmetric tensor is itself; 'lateral' takes C_xxyy, 'transposed'
    C_yyxx; a shear coupling is dropped and reported."""
    from validation.stress.anisotropic import symmetric_stiffness
    C = _iso_tangent()
    V, dropped = symmetric_stiffness(C)
    np.testing.assert_allclose(V, [[3, 1, 0], [1, 3, 0], [0, 0, 1]], atol=1e-15)
    assert dropped == 0
    C = C.copy()
    C[0, 0, 1, 1] += 0.2
    C[0, 0, 0, 1] += 0.03
    assert symmetric_stiffness(C, "lateral")[0][0, 1] == pytest.approx(1.2)
    assert symmetric_stiffness(C, "transposed")[0][0, 1] == pytest.approx(1.0)
    assert symmetric_stiffness(C, "symmetric")[0][0, 1] == pytest.approx(1.1)
    assert symmetric_stiffness(C)[1] == pytest.approx(0.03 / 2 / 2 / 3)


def test_affine_tangent_is_a_mechanism():
    """Under affine uniaxial strain the horizontal Hertz contacts stay at zero overlap (zero
    stiffness), so only two bond families carry stiffness: the bond (Born) part of the tangent has
    the zero-energy normal strain e_xx = -3 e_yy, det of its normal block = 0; the prestress tips it
    below zero, so no anisotropic hole solution exists for the affine tangent."""
    from theory.lattice.compressed_lattice import box_lattice_state
    from theory.lattice.lattice_moduli import lattice_tangent
    from validation.stress.anisotropic import symmetric_stiffness
    e1, e2, f3, k3 = box_lattice_state(0.005)
    born, _ = symmetric_stiffness(lattice_tangent(e1, e2, 0 * f3, k3))
    assert abs(born[0, 0] * born[1, 1] - born[0, 1] ** 2) <= 1e-12 * born[1, 1] ** 2
    full, _ = symmetric_stiffness(lattice_tangent(e1, e2, f3, k3))
    assert full[0, 0] * full[1, 1] - full[0, 1] ** 2 < 0


def test_anisotropic_comparison_with_an_isotropic_tangent_is_kirsch(paper_result):
    """The comparison's pipeline with an isotropic tangent reproduces the Kirsch entry (same fitted
    a, profiles, residuals, concentration factors), and its Kirsch entry is the section's fit."""
    from validation.stress import anisotropic as an_s
    sc = named_scene("one-point", m=20, n=19)
    st, = stress.relaxed_states(sc, [0.005])
    pos, vir, H = st["pos_n2"], st["virial_n22"], st["H"]
    c = stress.vacancy_centre(sc, pos, H)
    area = ps.voronoi_areas(pos, sc.W, H)
    ff = ps.far_field(st, sc.W, c)
    P1, P2 = -ff["sxx"], -ff["syy"]
    bins = ps.ring_profiles(pos, vir, area, c, sc.W, H)
    conc = paper_result.vacancy.concentration.to_json()
    tan = an_s.Tangent.of("vacancy", 0.005, _iso_tangent(0.7, 1.3))
    hole = hole_fit.BinnedHole(bins, pos, vir, area, c, P1, P2)
    comp = an_s.anisotropic_comparison(hole, (tan,), conc, hole_fit.kirsch_field(P1, P2))
    kir, iso = comp.theories[0], comp.theory("anisotropic, vacancy, symmetric")
    assert kir.a == pytest.approx(paper_result.vacancy.fit.a, rel=1e-12)
    assert iso.a == pytest.approx(kir.a, rel=1e-8)
    np.testing.assert_allclose(np.array(iso.profiles, float), np.array(kir.profiles, float), atol=1e-10 * P2)
    assert iso.concentration_first_shell == pytest.approx(kir.concentration_first_shell, rel=1e-8)
    assert iso.long_range_rms_over_P2 == pytest.approx(kir.long_range_rms_over_P2, rel=1e-6)
    back = json.loads(json.dumps(comp.to_json(), allow_nan=False))
    assert back["theories"][0]["label"] == "Kirsch"


def test_section_compares_kirsch_and_the_anisotropic_hole(paper_result):
    """Every tangent and symmetric choice gets a theory; the affine ones are refused as not
    positive definite, the measured ones fit a hole radius between R and 2R and give a finite
    long-range residual."""
    a = paper_result.vacancy.anisotropic
    labels = [t.label for t in a.theories]
    assert labels[0] == "Kirsch" and len(labels) == 1 + 3 * 3
    for t in a.theories[1:]:
        if t.source == "affine":
            assert "not positive definite" in t.reason
        else:
            assert t.reason is None and 1.0 < t.a < 2.0
            assert 0 < t.long_range_rms_over_P2 < 0.1


def test_passing_fixed_point_and_isotropic_tangents():
    """The self-consistent crossing of a manufactured e_P(eps) = 0.02 + 0.5 eps is eps = 0.04; an
    isotropic tangent gives the 2D isotropic passing strain 1/(3 sqrt(3) pi) at every strain."""
    from validation.stress import anisotropic as an_s
    assert an_s._crossing([0.01, 0.03, 0.05], [0.025, 0.035, 0.045]) == pytest.approx(0.04)
    assert an_s._crossing([0.01, 0.03], [0.0, 0.01]) is None
    tans = {e: (an_s.Tangent.of("vacancy", e, _iso_tangent()),) for e in (0.05, 0.06, 0.07)}
    out = an_s.anisotropic_passing(tans, 20, 19)
    for p in out.points:
        assert p.strain_estimate == pytest.approx(1 / (3 * math.sqrt(3) * math.pi), rel=1e-12)
        assert p.concentration_factor_box == pytest.approx(3 - 1 / 3, abs=1e-11)
    assert out.value("vacancy") == pytest.approx(1 / (3 * math.sqrt(3) * math.pi), rel=1e-12)
    json.dumps(out.to_json(), allow_nan=False)


def test_anisotropic_passing_strain_on_a_small_box():
    """The sweep driver on m = 12 at two strains: every source at every strain, the affine tangent
    not positive definite, the measured ones give passing strains of a few per cent."""
    out = stress.anisotropic_passing_strain(m=12, n=11, strains=(0.01, 0.02), far_radius=4.0)
    assert {(p.source, p.strain) for p in out.points} == {(s, e) for s in ("affine", "perfect", "vacancy")
                                                          for e in (0.01, 0.02)}
    for p in out.points:
        assert p.positive_definite == (p.source != "affine")
        if p.positive_definite:
            assert 0.005 < p.strain_estimate < 0.2


def test_glide_table_has_the_anisotropic_shear(paper_result):
    """Each dislocation's entry carries the anisotropic box's uniform sigma_x'y' (sigma_xx/sigma_yy =
    C12/C22 of the vacancy far-field tangent) and, outside the fitted hole, the anisotropic hole
    field's sigma_x'y' at the core; far from the hole the latter would tend to the former."""
    from theory.lattice.anisotropic_glide import box_glide_frame
    from validation.stress.anisotropic import symmetric_stiffness
    a = paper_result.vacancy.anisotropic
    tan = next(t for t in a.tangents if t.source == "vacancy")
    V, _ = symmetric_stiffness(np.array(tan.C_2222).reshape(2, 2, 2, 2))
    for d in paper_result.vacancy.glide:
        want = box_glide_frame(V, math.radians(d.angle_deg))[0, 1] * paper_result.vacancy.P
        assert d.tau_theory_anisotropic == pytest.approx(want, rel=1e-12)
        assert d.tau_anisotropic is None or math.isfinite(d.tau_anisotropic)
