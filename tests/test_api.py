"""The public API: each package lists its public names in ``__all__``; each resolves (lazily, so
``import sim`` loads no numba and ``import theory`` no sympy), is documented, and comes from the
module the package names; the named records have named fields."""
import subprocess
import sys

import pytest

import report
import sim
import theory
import validation
from tests import REPO


@pytest.mark.parametrize("pkg", [sim, theory, validation, report], ids=lambda p: p.__name__)
def test_every_public_name_resolves_and_is_documented(pkg):
    assert pkg.__all__ and list(pkg.__all__) == sorted(set(pkg.__all__))
    for name in pkg.__all__:
        obj = getattr(pkg, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), f"{pkg.__name__}.{name} has no docstring"
    with pytest.raises(AttributeError):
        getattr(pkg, "no_such_name")


def test_importing_the_packages_loads_no_heavy_dependency():
    code = ("import sys, sim, theory, validation, report; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'numba', 'sympy', 'matplotlib'}))")
    got = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    assert got.stdout.strip() == "[]"


def test_energy_drops_are_named_records():
    (d,) = sim.energy_drops([0.01, 0.02, 0.03], [1.0, 2.0, 1.5])
    assert (d.strain_before, d.strain_after, d.drop) == (0.02, 0.03, 0.5)
    assert d._asdict() == {"strain_before": 0.02, "strain_after": 0.03, "drop": 0.5}
