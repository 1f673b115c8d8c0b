"""``python -m report.cli`` runs the ``vacfrac`` command line."""
import sys

from report.cli import main

sys.exit(main())
