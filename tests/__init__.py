"""The test suite, one folder per package (theory/, sim/, validation/, report/), each file named
after the module it tests; the helpers shared by all stay here: reference.py (independent
reference implementations), tolerances.py (every tolerance, with its reason), strategies.py
(hypothesis strategies) and crash_hook.py (pauses a real run inside a save)."""
from pathlib import Path

#: the repository's root folder
REPO = Path(__file__).resolve().parent.parent
