"""The README's numbers, rendered from the committed result files (never typed in).

README.md holds generated blocks between ``<!-- generated: NAME -->`` and
``<!-- end generated: NAME -->``; :func:`readme_blocks` renders each from the benchmark files
(report/out/bench/*.json, as read by :func:`report.build.bench_data`), and

    python -m report.readme [README.md]        (make readme; make report runs it)

rewrites them in place. tests/test_readme.py checks that the committed README equals its
rendering, so a result file measured again and not rendered fails the tests.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

from validation.bench.records import PeersResult, PeersSizes

from .build import bench_data
from .format import table
from .paths import REPO_ROOT

README = REPO_ROOT / "README.md"
_BLOCK = re.compile(r"(<!-- generated: (?P<name>[a-z-]+) -->\n)(?P<body>.*?)(<!-- end generated: (?P=name) -->)",
                    re.S)


class ReadmeError(ValueError):
    """A generated block the README lacks, or one no renderer knows."""


def seconds(v: float) -> str:
    """A wall time to 3 significant digits (as the benchmark tables print it).

    >>> seconds(0.1118553989), seconds(31.41183), seconds(200.2677)
    ('0.112 s', '31.4 s', '200 s')
    """
    return f"{v:.3g} s"


def sci(v: float) -> str:
    """A tolerance in short scientific notation.

    >>> sci(1e-09), sci(2.5e-10), sci(0.5)
    ('1e-9', '2.5e-10', '0.5')
    """
    t = f"{v:g}"
    return re.sub(r"e([+-])0*(\d)", lambda m: "e" + m.group(1).replace("+", "") + m.group(2), t)


def peer_name(label: str) -> str:
    """A peer setting's label in words.

    >>> peer_name("lammps table fire dt=0.1")
    'LAMMPS FIRE, dt 0.1'
    >>> peer_name("jax-md fire dt_start=0.5")
    'JAX-MD FIRE, dt_start 0.5'
    """
    words = label.replace("lammps", "LAMMPS").replace("jax-md", "JAX-MD").replace(" table", "").split()
    name = " ".join(w.upper() if w in ("fire", "cg") else w for w in words if "=" not in w)
    opts = " ".join(w.replace("=", " ") for w in words if "=" in w)
    return f"{name}, {opts}" if opts else name


def speed_rows(sizes: PeersSizes) -> list[list[str]]:
    """Per size of ``peers-sizes.json``: m (N), sweep, the suite's verified sweep, the fastest
    converging peer setting and its time, their ratio."""
    return [[f"{r['m']} ({r['N']})", f"0-{100 * r['strain_max']:g} %, {r['pushes']} pushes",
             seconds(r["suite_s"]), peer_name(r["peer"]) if r["peer"] else "—",
             "—" if r["peer_s"] is None else seconds(r["peer_s"]),
             "—" if r["ratio"] is None else f"{r['ratio']:.1f}x"]
            for r in sizes.rows]


def speed_block(bench: dict) -> str:
    """The README's speed table with the machine and day of the runs it comes from."""
    sizes = bench.get("peers-sizes")
    if not isinstance(sizes, PeersSizes):
        return "No benchmark across sizes yet (`make bench-sizes` writes report/out/bench/peers-sizes.json).\n"
    lines = table(("m (N)", "sweep", "suite", "fastest converging peer", "peer", "peer / suite"),
                  speed_rows(sizes))
    runs = [r for k, r in sorted(bench.items()) if k.startswith("peers") and isinstance(r, PeersResult)]
    where, tol = "", ""
    if runs:
        mach = runs[0].machine
        days = sorted({r.date[:10] for r in runs})
        where = (f" Measured on {mach.get('cpu', '?')}, {mach.get('cpu_count', '?')} cores, "
                 f"{', '.join(days)}, one run per size.")
        tols = sorted({r.scene.get("tol_abs") for r in runs} - {None})
        tol = f" to max force {', '.join(sci(t) for t in tols)} E R^2" if tols else ""
    note = (f"Wall time of the whole quasi-static sweep, each state relaxed{tol} and checked to be a "
            f"minimum, against every LAMMPS and JAX-MD setting on the same scene, start, pushes and "
            f"tolerance, the fastest that converges (report/out/bench/peers*.json).{where} The machine "
            f"is shared: ratios from one run carry over, seconds do not.")
    return note + "\n\n" + "\n".join(lines) + "\n"


#: the README's generated blocks: name -> renderer of {bench file stem: record}
RENDERERS = {"speed": speed_block}


def readme_blocks(bench: dict) -> dict[str, str]:
    """{block name: its Markdown} from the benchmark records."""
    return {name: render(bench) for name, render in RENDERERS.items()}


def render_readme(text: str, blocks: dict[str, str]) -> str:
    """``text`` with each generated block replaced by ``blocks[name]`` (ReadmeError when a block
    of ``blocks`` is missing from the text, or the text has one ``blocks`` lacks)."""
    found = [m.group("name") for m in _BLOCK.finditer(text)]
    missing, unknown = set(blocks) - set(found), set(found) - set(blocks)
    if missing or unknown:
        raise ReadmeError(f"README generated blocks: missing {sorted(missing)}, unknown {sorted(unknown)}")
    return _BLOCK.sub(lambda m: m.group(1) + blocks[m.group("name")] + m.group(4), text)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else README
    try:
        text = path.read_text()
        new = render_readme(text, readme_blocks(bench_data()))
    except (OSError, ReadmeError) as exc:
        print(f"{path}: {exc}", file=sys.stderr)
        return 2
    if new != text:
        tmp = path.with_name(f".{path.name}.vacfrac-tmp")
        tmp.write_text(new)
        tmp.replace(path)
    print(f"{path}: {len(RENDERERS)} generated block(s) {'rewritten' if new != text else 'up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
