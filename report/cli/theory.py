"""``vacfrac theory``: the theory's numbers (Kirsch, glide frame, passing strain) as a table or JSON."""
from __future__ import annotations

import json
import sys

from report.cli.inputs import real
from report.cli.interrupts import starts_again


def register(sub) -> None:
    t = sub.add_parser("theory", help="print the theory's numbers (Kirsch, glide frame, passing strain)")
    t.add_argument("--nu", type=real("Poisson's ratio", -1.0, 1.0, True, True), default=1.0 / 3.0,
                   help="Poisson's ratio, -1 < nu < 1 (default 1/3)")
    t.add_argument("--h-over-b", type=real("dipole height over Burgers vector", 0.0, 1e6, True),
                   default=1.0, dest="h_over_b",
                   help="dipole height over Burgers vector, > 0 (default 1)")
    t.add_argument("--moduli", default=None, metavar="CXXXX,CYYYY,CXXYY,CXYXY",
                   help="an orthotropic in-plane stiffness (units of E): the anisotropic hole and "
                        "passing numbers instead (theory.anisotropic_summary)")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=run, resume=starts_again())


def run_moduli(args) -> int:
    from theory.anisotropic_summary import anisotropic_numbers, format_anisotropic_table
    try:
        numbers = anisotropic_numbers(args.moduli, h_over_b=args.h_over_b)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(numbers, indent=1, sort_keys=True) if args.json
          else format_anisotropic_table(numbers))
    return 0


def run(args) -> int:
    if args.moduli is not None:
        return run_moduli(args)
    from theory.summary import format_table, theory_numbers
    try:
        numbers = theory_numbers(nu=args.nu, h_over_b=args.h_over_b)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(numbers, indent=1, sort_keys=True))
    else:
        print(format_table(nu=args.nu, h_over_b=args.h_over_b))
    return 0
