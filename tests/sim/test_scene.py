"""Bad input refused before any work, with one line naming the field or file and its valid range:
scene fields, scene files (missing, a folder, binary, empty, garbage) and sizes the machine cannot
hold."""
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim.scene import MAX_SITES, Scene, n_sites, named_scene
from sim.scene_file import load_scene_toml, scene_from_dict

# field -> (bad value, words the message must hold: the field and its range)
BAD_FIELDS = [
    (dict(E=1e308), ["E", "1e+12"]),
    (dict(E=0.0), ["E"]),
    (dict(E=True), ["E", "real number"]),
    (dict(alpha=1e308), ["alpha", "(2, 8]"]),
    (dict(alpha=2.0), ["alpha", "(2, 8]"]),
    (dict(R=1e-300), ["R", "1e-06"]),
    (dict(R=float("nan")), ["R"]),
    (dict(nu=1.0), ["nu", "(-1, 1)"]),
    (dict(m=10 ** 6, n=10 ** 6 - 1), ["m, n", "sites"]),
    (dict(m=10 ** 12), ["m", "[2, "]),
    (dict(n=0), ["n", "[1, "]),
    (dict(strain_step=1e-300), ["strain_step", "pushes"]),
    (dict(strain_step=0.2, strain_max=0.1), ["strain_step", "strain_max"]),
    (dict(strain_step=float("inf")), ["strain_step"]),
    (dict(tol_rel=0.5), ["tol_rel", "0.1"]),
    (dict(tol_abs=None, tol_rel=None), ["tol_abs and tol_rel"]),
    (dict(max_iter=10 ** 12), ["max_iter"]),
    (dict(observables=("p",)), ["observables", "positions"]),
    (dict(observables=5), ["observables"]),
    (dict(name="../escaped"), ["name", "A-Z"]),
    (dict(name="a\x00b"), ["name"]),
    (dict(name=""), ["name"]),
    (dict(vacancies=((99, 0),)), ["vacancies", "outside"]),
]


@pytest.mark.parametrize("bad, words", BAD_FIELDS, ids=[repr(b) for b, _ in BAD_FIELDS])
def test_bad_field_is_refused_naming_field_and_range(bad, words):
    with pytest.raises(ValueError) as exc:
        Scene(**bad)
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_a_huge_size_is_refused_without_building_its_sites():
    """m = 10^6 (n = m - 1: 10^12 sites) is refused at once by counting, not listing, sites."""
    assert n_sites(20, 19) == 371 and n_sites(5, 4, False) == 18
    with pytest.raises(ValueError, match="sites"):
        named_scene("one-point", m=10 ** 6)
    assert n_sites(10 ** 6, 10 ** 6 - 1) > MAX_SITES


def test_a_size_the_machine_cannot_hold_is_refused_with_the_estimate():
    s = named_scene("one-point", m=1000)  # N = 1e6: a valid scene
    with pytest.raises(ValueError, match=r"m, n: .* need an estimated .* GB .* valid: up to about"):
        s.check_memory(available=2 ** 30)
    named_scene("one-point").check_memory(available=2 ** 30)


def test_observables_given_as_one_string_is_one_name(tmp_path):
    assert scene_from_dict({"observables": "positions"}).observables == ("positions",)
    p = tmp_path / "s.toml"
    p.write_text('base = "one-point"\nobservables = "positions"\n')
    assert load_scene_toml(p).observables == ("positions",)


@pytest.mark.parametrize("content, match", [
    (None, "does not exist"),
    ("DIR", "is a folder"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "not UTF-8 text, so not TOML"),
    (b"", "is empty"),
    (b"# only a comment\n", "is empty"),
    (b"m = [[[[[[[[", "not valid TOML"),
    (b"a = " + b"[" * 100000, "not valid TOML"),
    (b"m = 1e999\n", "m"),
    (b"vacancies = 5\n", "vacancies"),
    (b'name = "../escaped"\n', "name"),
    (b"bogus = 1\n", "unknown scene key"),
    (b"x" * (2 << 20), "over 1 MB"),
])
def test_bad_scene_file_is_refused_naming_it(tmp_path, content, match):
    p = tmp_path / "scene.toml"
    if content == "DIR":
        p.mkdir()
    elif content is not None:
        p.write_bytes(content)
    with pytest.raises(ValueError, match=match) as exc:
        load_scene_toml(p)
    msg = str(exc.value)
    assert str(p) in msg and "\n" not in msg


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(raw=st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_garbage_scene_files_give_a_scene_or_one_line(tmp_path, raw):
    p = tmp_path / "garbage.toml"
    p.write_bytes(raw)
    try:
        load_scene_toml(p)
    except ValueError as exc:
        assert "\n" not in str(exc) and str(p) in str(exc)


def test_a_toml_scene_may_name_itself_beside_its_base(tmp_path):
    """``base`` picks the built-in case, ``name`` renames it: both apply (named_scene takes the case
    positionally, so a ``name`` field is an ordinary override)."""
    from sim.scene import named_scene
    from sim.scene_file import load_scene_toml
    p = tmp_path / "mine.toml"
    p.write_text('base = "one-point"\nname = "mine"\nm = 8\nn = 7\n')
    s = load_scene_toml(p)
    ref = named_scene("one-point", m=8)
    assert s.name == "mine" and s.vacancies == ref.vacancies and s.stop_after == ref.stop_after
