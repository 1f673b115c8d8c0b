"""``vacfrac theory``: the theory's numbers (Kirsch, glide frame, passing strain) as a table or JSON."""
from __future__ import annotations

from report.cli.inputs import real
from report.cli.interrupts import starts_again
from report.cli.output import dumps


def register(sub) -> None:
    from theory.summary import H_OVER_B_RANGE, NU_RANGE
    t = sub.add_parser("theory", help="print the theory's numbers (Kirsch, glide frame, passing strain)")
    t.add_argument("--nu", type=real("Poisson's ratio", *NU_RANGE), default=1.0 / 3.0,
                   help=f"Poisson's ratio, in [{NU_RANGE[0]:g}, {NU_RANGE[1]:g}] (default 1/3; "
                        "theory.summary.NU_RANGE says why)")
    t.add_argument("--h-over-b", type=real("dipole height over Burgers vector", *H_OVER_B_RANGE),
                   default=1.0, dest="h_over_b",
                   help=f"dipole height over Burgers vector, in [{H_OVER_B_RANGE[0]:g}, "
                        f"{H_OVER_B_RANGE[1]:g}] (default 1)")
    t.add_argument("--moduli", default=None, metavar="CXXXX,CYYYY,CXXYY,CXYXY",
                   help="an orthotropic in-plane stiffness in any unit (E): the anisotropic hole and "
                        "passing numbers instead (theory.anisotropic_summary; --nu does not apply). "
                        "Positive definite with the smallest eigenvalue at least 1e-6 of the "
                        "largest, C_xxyy < C_yyyy, the largest modulus in [1e-250, 1e250]")
    t.add_argument("--json", action="store_true",
                   help="print one JSON object (a value that is not a finite number is null)")
    t.set_defaults(func=run, resume=starts_again())


def run(args) -> int:
    if args.moduli is not None:  # refusals are ValueErrors: one line, exit 2 (inputs.guarded)
        from theory.anisotropic_summary import anisotropic_numbers, format_anisotropic_table
        numbers = anisotropic_numbers(args.moduli, h_over_b=args.h_over_b)
        print(dumps(numbers, indent=1, sort_keys=True) if args.json
              else format_anisotropic_table(numbers))
        return 0
    from theory.summary import format_table, theory_numbers
    if args.json:
        print(dumps(theory_numbers(nu=args.nu, h_over_b=args.h_over_b), indent=1, sort_keys=True))
    else:
        print(format_table(nu=args.nu, h_over_b=args.h_over_b))
    return 0
