"""JSON as the command line writes it: always valid JSON (RFC 8259), which has no NaN or Infinity.

A number that is not finite (an infinite or undefined value: a quantity the case does not have,
a division by a zero the physics allows) is written as ``null``, the same as a value that was not
computed (``sim.store.files.json_safe``, the suite's one rule for it; numpy scalars become plain
numbers). Every ``--json`` and every JSON file of the commands in report/cli goes through
:func:`dumps`, which imports sim.store.files only when the object needs converting:
``vacfrac theory``'s plain floats do not.
"""
from __future__ import annotations

import json


def dumps(obj, **kw) -> str:
    """``json.dumps`` of ``obj`` with every non-finite float as null, refusing anything that would
    not be valid JSON."""
    try:
        return json.dumps(obj, allow_nan=False, **kw)
    except (ValueError, TypeError):  # a NaN or an infinity, or a numpy scalar
        from sim.store.files import json_safe
        return json.dumps(json_safe(obj), allow_nan=False, **kw)
