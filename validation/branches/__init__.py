"""Every equilibrium branch of a scene, its symmetries and its special points, by continuation
(sim.continuation on sim.equilibria), one job a module:

- :mod:`.record`: the record base (lossless, key-checked JSON); :mod:`.records`: the records.
- :mod:`.path`: the protocol's stable path as a chain of continued branches, where its minima lie.
- :mod:`.diagram`: the bifurcation diagram of the scene's symmetry group: the symmetric branch
  and the tines of its pitchforks, every isotypic block of the Hessian monitored.
- :mod:`.contacts`: contacts opening or closing near a point (non-smooth points);
  :mod:`.modes`: the null vectors' localisation and maps; :mod:`.classify`: branches and
  located points as records; :mod:`.scaling`: the square-root law at a fold, where smooth.
- :mod:`.scene`: one scene's :class:`~.records.Branches`; :mod:`.unchecked`: a minimizer from
  the symmetric start without the minimum check.
- :mod:`.study`: the report's branch study, cached; :mod:`.claims`: what it decides.
"""
from .records import (Branches, BranchPoint, BranchRecord, ContactSwitch, FoldScaling,
                      Localisation, LocatedPoint, Mechanism, NormalForm, NullMode, SpecialPoint,
                      UncheckedRun)
from .scene import (DEFAULT_STEP, RESIDUAL_TOL, STRAIN_LIMITS, branch_end, check_strain_range,
                    scene_branches)
from .path import sweep_for_branches
from .unchecked import unchecked_symmetric_run

__all__ = ["Branches", "BranchPoint", "BranchRecord", "ContactSwitch", "DEFAULT_STEP",
           "FoldScaling", "Localisation", "LocatedPoint", "Mechanism", "NormalForm", "NullMode",
           "RESIDUAL_TOL", "STRAIN_LIMITS", "SpecialPoint", "UncheckedRun", "branch_end",
           "check_strain_range", "scene_branches", "sweep_for_branches", "unchecked_symmetric_run"]
