"""vacfrac.report: renders what validation returns: the report (:func:`build_report`: REPORT.md,
index.html, figures), its sections and figures, and the command line (``report.cli``)."""


import importlib as _importlib

#: the public names of the package and the module each comes from (imported on first use, so
#: that importing the package loads no heavy dependency; PEP 562)
_WHERE = {
    "build_report": ".build",
}
__all__ = sorted(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(_importlib.import_module(_WHERE[name], __name__), name)
