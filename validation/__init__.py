"""vacfrac.validation: the simulations read against the theory: a scene's critical strains,
bracketed (:func:`analyse_scene`), the claims table, the branches of minima, stresses against
theory, scans and benchmarks. Takes every folder from its caller: by default nothing is cached
and nothing written (``cache_dir=None``)."""


import importlib as _importlib

#: the public names of the package and the module each comes from (imported on first use, so
#: that importing the package loads no heavy dependency; PEP 562)
_WHERE = {
    "analyse_scene": ".analysis.scene",
    "SceneAnalysis": ".analysis.records",
    "Event": ".analysis.records",
    "EventValue": ".analysis.records",
    "EnergyDrop": ".analysis.records",
    "critical_event": ".analysis.consistency",
    "order_flags": ".analysis.consistency",
    "claims_table": ".paper.claims",
    "report_plan": ".paper.plan",
    "run_tasks": ".executor",
    "AnalysisError": ".failure",
}
__all__ = sorted(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(_importlib.import_module(_WHERE[name], __name__), name)
